//! The contact law of YADE's FrictMat/FrictPhys spheres (dem.md §§2–4; thesis eqs. 3.25–3.30).

use super::state::{Contact, Material, Wall};
use super::V3;

/// Contact stiffnesses of Ip2_FrictMat_FrictMat_FrictPhys (dem.md §3; thesis eqs. 3.28–3.29):
/// kn = 2·Ea·Ra·Eb·Rb/(Ea·Ra + Eb·Rb), ks = 2·Ea·Ra·νa·Eb·Rb·νb/(Ea·Ra·νa + Eb·Rb·νb),
/// tan φ = tan(min(φa, φb)). For a wall–sphere pair Ra = Rb = r (so kn = E·r, decision D2).
pub fn ip2_stiffness(ma: &Material, ra: f64, mb: &Material, rb: f64) -> (f64, f64, f64) {
    let (ea, eb) = (ma.young * ra, mb.young * rb);
    let kn = 2.0 * ea * eb / (ea + eb);
    let (sa, sb) = (ea * ma.ks_kn, eb * mb.ks_kn);
    let ks = if sa + sb > 0.0 {
        2.0 * sa * sb / (sa + sb)
    } else {
        0.0
    };
    let tan_phi = ma.friction_deg.min(mb.friction_deg).to_radians().tan();
    (kn, ks, tan_phi)
}

/// Current geometry of a pair (ScGeom): normal from 1 to 2, overlap, contact point, torque
/// arms and the incident relative velocity of body 2 w.r.t. body 1 at the contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geom {
    pub normal: V3,
    pub delta: f64,
    pub point: V3,
    /// Torque arms r1 − δ/2 and r2 − δ/2 (dem.md §4 item 6).
    pub arm1: f64,
    pub arm2: f64,
}

/// Kinematics of one body at the half step (leap-frog velocities, dem.md §4.1).
#[derive(Debug, Clone, Copy)]
pub struct Kin {
    pub pos: V3,
    pub vel: V3,
    pub angvel: V3,
}

/// Sphere–sphere geometry, Ig2_Sphere_Sphere_ScGeom (dem.md §2.1):
/// n = (x2 − x1)/l, δ = r1 + r2 − l, c = x1 + (r1 − δ/2)·n.
#[inline]
pub fn sphere_sphere_geom(x1: &V3, r1: f64, x2: &V3, r2: f64) -> Geom {
    let d = x2 - x1;
    let l = d.norm();
    let normal = d / l;
    let delta = r1 + r2 - l;
    Geom {
        normal,
        delta,
        point: x1 + normal * (r1 - 0.5 * delta),
        arm1: r1 - 0.5 * delta,
        arm2: r2 - 0.5 * delta,
    }
}

/// Overlap only (cheap pre-test for candidate pairs).
#[inline]
pub fn sphere_sphere_overlap(x1: &V3, r1: f64, x2: &V3, r2: f64) -> f64 {
    r1 + r2 - (x2 - x1).norm()
}

/// Wall–sphere geometry, Ig2_Box_Sphere_ScGeom with a zero-thickness box (dem.md §2.2):
/// p = projection of the centre on the plane, δ = r − dist, n = inward wall normal,
/// c = ½(p + x − n·r); radius1 = radius2 = r.
#[inline]
pub fn wall_sphere_geom(w: &Wall, x: &V3, r: f64) -> Geom {
    let normal = w.inward_normal();
    let mut p = *x;
    p[w.axis] = w.pos;
    let dist = normal.dot(&(x - p));
    let delta = r - dist;
    Geom {
        normal,
        delta,
        point: (p + x - normal * r) * 0.5,
        arm1: r - 0.5 * delta,
        arm2: r - 0.5 * delta,
    }
}

/// Overlap of a sphere with a wall.
#[inline]
pub fn wall_sphere_overlap(w: &Wall, x: &V3, r: f64) -> f64 {
    let s = match w.side {
        super::state::Side::Min => 1.0,
        super::state::Side::Max => -1.0,
    };
    r - s * (x[w.axis] - w.pos)
}

/// Relative velocity of 2 w.r.t. 1, sphere–sphere with `avoidGranularRatcheting`
/// (dem.md §4.1): v = α·(v2 − v1) − (r2·ω2 + r1·ω1) × n, α = (r1 + r2)/(r1 + r2 − δ).
#[inline]
pub fn sphere_sphere_relvel(g: &Geom, r1: f64, k1: &Kin, r2: f64, k2: &Kin) -> V3 {
    let alpha = (r1 + r2) / (r1 + r2 - g.delta);
    (k2.vel - k1.vel) * alpha - (k2.angvel * r2 + k1.angvel * r1).cross(&g.normal)
}

/// Relative velocity, wall–sphere without the ratcheting correction (dem.md §4.2):
/// v = (v_s + ω_s × (c − x_s)) − v_w (walls do not rotate).
#[inline]
pub fn wall_sphere_relvel(g: &Geom, w: &Wall, k2: &Kin) -> V3 {
    let mut vw = V3::zeros();
    vw[w.axis] = w.vel;
    k2.vel + k2.angvel.cross(&(g.point - k2.pos)) - vw
}

/// One step of Law2_ScGeom_FrictPhys_CundallStrack on a contact whose geometry is `g`,
/// relative velocity `vrel`, body spins `w1 + w2 = wsum` (dem.md §4):
/// * rotate the stored shear force with the old normal (ScGeom::rotate, first order):
///   Fs ← Fs − Fs × (n_old × n_new); Fs ← Fs − Fs × ((dt/2)(n_old·wsum) n_old);
///   skipped for a new contact (`is_new`);
/// * Fn = kn·max(δ, 0)·n (eqs. 3.25–3.26);
/// * Fs ← Fs − ks·Δus, Δus = dt·(vrel − (n·vrel) n) (eq. 3.27);
/// * Coulomb cap |Fs| ≤ tan φ·|Fn| by radial return (eq. 3.30).
///
/// Updates normal, overlap, point and forces of `c`.
#[inline(always)]
pub fn cundall_strack(c: &mut Contact, g: &Geom, vrel: &V3, wsum: &V3, dt: f64, is_new: bool) {
    let mut fs = c.fs;
    if !is_new {
        let o = c.normal.cross(&g.normal);
        let t = c.normal * (0.5 * dt * c.normal.dot(wsum));
        fs -= fs.cross(&o);
        fs -= fs.cross(&t);
    } else {
        fs = V3::zeros();
    }
    let n = g.normal;
    c.normal = n;
    c.delta = g.delta;
    c.point = g.point;
    c.fn_ = n * (c.kn * g.delta.max(0.0));
    let vt = vrel - n * n.dot(vrel);
    fs -= vt * (dt * c.ks);
    let max_fs2 = c.fn_.norm_squared() * c.tan_phi * c.tan_phi;
    let fs2 = fs.norm_squared();
    if fs2 > max_fs2 {
        fs *= max_fs2.sqrt() / fs2.sqrt();
    }
    c.fs = fs;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mat(e: f64, nu: f64, phi: f64) -> Material {
        Material {
            young: e,
            ks_kn: nu,
            friction_deg: phi,
            density: 2600.0,
        }
    }

    #[test]
    fn ip2_equal_materials() {
        let m = mat(15e7, 0.4, 30.0);
        let (kn, ks, t) = ip2_stiffness(&m, 0.5, &m, 0.8);
        let want = 2.0 * 15e7 * 0.5 * 0.8 / 1.3;
        assert!((kn - want).abs() <= 1e-15 * want);
        assert!((ks - 0.4 * want).abs() <= 1e-15 * want);
        assert!((t - 30f64.to_radians().tan()).abs() < 1e-15);
        // Wall: Ra = Rb = r gives kn = E·r (dem.md §3), and the frictionless wall wins.
        let w = mat(15e7, 0.4, 0.0);
        let (kn, _, t) = ip2_stiffness(&w, 0.7, &m, 0.7);
        assert!((kn - 15e7 * 0.7).abs() <= 1e-15 * kn);
        assert_eq!(t, 0.0);
    }

    #[test]
    fn coulomb_cap_is_radial_return() {
        let mut c = Contact {
            id1: 6,
            id2: 7,
            kn: 1e6,
            ks: 4e5,
            tan_phi: 0.5,
            normal: V3::y(),
            delta: 0.0,
            point: V3::zeros(),
            fn_: V3::zeros(),
            fs: V3::zeros(),
        };
        let g = Geom {
            normal: V3::y(),
            delta: 1e-3,
            point: V3::zeros(),
            arm1: 1.0,
            arm2: 1.0,
        };
        // Large slip along x: |Fs| capped at tanφ·kn·δ = 500 N, opposing the slip.
        cundall_strack(
            &mut c,
            &g,
            &V3::new(1.0, 0.0, 0.0),
            &V3::zeros(),
            1e-2,
            false,
        );
        assert!((c.fn_.y - 1e3).abs() < 1e-9);
        assert!((c.fs.x + 500.0).abs() < 1e-9 && c.fs.y == 0.0);
        // Small slip: elastic increment −ks·v·dt.
        let mut c2 = c;
        c2.fs = V3::zeros();
        cundall_strack(
            &mut c2,
            &g,
            &V3::new(0.0, 0.0, 1e-2),
            &V3::zeros(),
            1e-2,
            false,
        );
        assert!((c2.fs.z + 4e5 * 1e-4).abs() < 1e-9);
    }
}
