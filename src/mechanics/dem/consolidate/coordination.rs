//! Coordination numbers and rattlers of a DEM state, with YADE's definitions
//! (`utils.avgNumInteractions`, py/_utils.cpp): only sphere–sphere contacts count (walls are
//! not dynamic bodies).
//!
//! * Z = 2C/N, C the number of real sphere–sphere contacts, N the number of spheres
//!   (`avgNumInteractions()`; the thesis script's state has Z = 3.8, dem.md §13.1).
//! * Mechanical coordination Z_m = (2C − N₁)/(N − N₀ − N₁) (`avgNumInteractions(skipFree=True)`,
//!   Thornton 2000), N₀ and N₁ the spheres with zero and one sphere contact.
//! * Rattlers: spheres with fewer than 2 sphere contacts, fraction (N₀ + N₁)/N — the spheres
//!   Z_m leaves out. (A rattler in the stricter sense carries no load; a sphere with one
//!   contact cannot be in equilibrium unless that force vanishes.)
//!
//! Also reported: Z_walls = (2C + C_w)/N, counting each sphere–wall contact once.

use super::super::state::{DemState, N_WALLS};

/// Coordination statistics of a state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coordination {
    pub spheres: usize,
    /// Real sphere–sphere contacts C.
    pub sphere_contacts: usize,
    /// Real sphere–wall contacts C_w.
    pub wall_contacts: usize,
    /// Z = 2C/N.
    pub z: f64,
    /// (2C + C_w)/N.
    pub z_with_walls: f64,
    /// Z_m = (2C − N₁)/(N − N₀ − N₁).
    pub z_mechanical: f64,
    /// (N₀ + N₁)/N.
    pub rattler_fraction: f64,
}

/// Counts the contacts of `st` (its `contacts` list: real contacts).
pub fn coordination(st: &DemState) -> Coordination {
    let n = st.spheres.len();
    let mut per = vec![0usize; n];
    let (mut c, mut cw) = (0usize, 0usize);
    for k in &st.contacts {
        let (i1, i2) = (k.id1 as usize, k.id2 as usize);
        if i1 < N_WALLS {
            cw += 1;
        } else {
            c += 1;
            per[i1 - N_WALLS] += 1;
            per[i2 - N_WALLS] += 1;
        }
    }
    let n0 = per.iter().filter(|&&p| p == 0).count();
    let n1 = per.iter().filter(|&&p| p == 1).count();
    let nf = n.max(1) as f64;
    let active = n - n0 - n1;
    Coordination {
        spheres: n,
        sphere_contacts: c,
        wall_contacts: cw,
        z: 2.0 * c as f64 / nf,
        z_with_walls: (2 * c + cw) as f64 / nf,
        z_mechanical: if active > 0 {
            (2 * c - n1) as f64 / active as f64
        } else {
            0.0
        },
        rattler_fraction: (n0 + n1) as f64 / nf,
    }
}
