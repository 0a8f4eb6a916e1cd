//! Love–Weber stress with contact-point branches and the first-moment identity
//! (dem.md §11.1–§11.3; thesis eq. 6.5).

use super::state::{Contact, Spheres, N_WALLS};
use nalgebra::Matrix3;

/// Σ_p S_p with S_p = Σ_{c∈p} f_{c→p} ⊗ (x_c − x_p) over spheres (dem.md §11.3; σ_ij = f_i·l_j,
/// tension > 0). Divided by a volume this is the Love–Weber stress with contact-point
/// branches (the fixtures' `cs_*`; thesis eq. 6.5 summed over particles).
pub fn contact_moment<'a>(
    contacts: impl Iterator<Item = &'a Contact>,
    sp: &Spheres,
) -> Matrix3<f64> {
    let mut s = Matrix3::zeros();
    for c in contacts {
        let f2 = c.fn_ + c.fs;
        let k2 = c.id2 as usize - N_WALLS;
        s += f2 * (c.point - sp.pos[k2]).transpose();
        if c.id1 as usize >= N_WALLS {
            let k1 = c.id1 as usize - N_WALLS;
            s -= f2 * (c.point - sp.pos[k1]).transpose();
        }
    }
    s
}

/// Per-particle stress σ*_p = S_p / V_p (thesis eq. 6.5) with S_p = Σ_{c∈p} f_{c→p} ⊗ (x_c − x_p)
/// and V_p the particle's volume share, e.g. its power-cell volume
/// (`network::power_cells::power_cell_volumes`, which tile the box so that Σ_p V_p σ*_p is the
/// Love–Weber moment, eq. 6.6). A sphere with V_p = 0 (hidden: no power cell) gets NaN.
pub fn particle_stresses<'a>(
    contacts: impl Iterator<Item = &'a Contact>,
    sp: &Spheres,
    volumes: &[f64],
) -> Vec<Matrix3<f64>> {
    let mut s = vec![Matrix3::zeros(); sp.len()];
    for c in contacts {
        let f2 = c.fn_ + c.fs;
        let k2 = c.id2 as usize - N_WALLS;
        s[k2] += f2 * (c.point - sp.pos[k2]).transpose();
        if c.id1 as usize >= N_WALLS {
            let k1 = c.id1 as usize - N_WALLS;
            s[k1] -= f2 * (c.point - sp.pos[k1]).transpose();
        }
    }
    s.iter()
        .zip(volumes)
        .map(|(m, v)| {
            if *v > 0.0 {
                m / *v
            } else {
                Matrix3::from_element(f64::NAN)
            }
        })
        .collect()
}

/// Love–Weber stress (1/V) Σ_p S_p (tension > 0); pass V = box volume (decision D8).
pub fn love_weber<'a>(
    contacts: impl Iterator<Item = &'a Contact>,
    sp: &Spheres,
    volume: f64,
) -> Matrix3<f64> {
    contact_moment(contacts, sp) / volume
}

/// Right-hand side of the first-moment identity (dem.md §11.3): at static equilibrium
/// Σ_p S_p = Σ_{wall contacts} f_{w→s} ⊗ x_c + Σ_p F_p ⊗ x_p, with F_p the non-contact
/// (permanent, e.g. fluid) force on sphere p.
pub fn applied_moment<'a>(
    contacts: impl Iterator<Item = &'a Contact>,
    sp: &Spheres,
) -> Matrix3<f64> {
    let mut m = Matrix3::zeros();
    for c in contacts.filter(|c| (c.id1 as usize) < N_WALLS) {
        m += (c.fn_ + c.fs) * c.point.transpose();
    }
    for k in 0..sp.len() {
        m += sp.perm_force[k] * sp.pos[k].transpose();
    }
    m
}
