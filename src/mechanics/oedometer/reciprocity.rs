//! Where the gap χ^M − χ^m comes from (issue 25, Deliver 3): reciprocity on the frozen
//! network (quasi-static solver only).
//!
//! **Betti.** The stiffness K of the frozen network is symmetric, so for the probe (a load L
//! on the top wall's degree of freedom, displacement field u^P) and step k (loads F_k, the
//! step's fluid forces after seating, displacements u_k): L·u_k,wall = u^P · F_k. The strain
//! of a step is therefore the dot product of its loads with the probe's displacement field
//! (research/dem.md §11.3): ε_k = −(Σ_p u^P_p·F_p + u^P_wall·F_top)/(L·h0). The fluid forces
//! carry no torque, so rotations do not enter.
//!
//! **Affine and non-affine parts.** Write u^P = u^aff + u^na with the affine oedometric field
//! u^aff(y) = u^P_wall·(y − y_bot)/h0 ŷ. With E = −L/(A·u^P_wall/h0) (the probe's modulus,
//! compression positive) the affine part of χ^M = E·ε/pc is
//!   χ^M_aff = −(Σ_p (y_p − y_bot)·F_p,y + h0·F_top,y)/(V·pc),
//! the first moment of the loads about the bottom — the fluid part of σ^c by the first-moment
//! identity (dem.md §11.3), i.e. χ^m up to the offsets of the wall contact points from the
//! wall planes. The rest, χ^M_na = −E/(h0·pc·L)·Σ_p u^na_p·F_p, is the hypothesis for the gap
//! χ^M − χ^m; each sphere's term is its share, summed per layer to see where the gap sits.

use super::reference::Reference;
use super::{TOP, Y};
use crate::mechanics::dem::seat::Seat;
use crate::mechanics::dem::{N_WALLS, V3};

/// The probe's displacement field (quasi-static).
pub(super) struct Reciprocity {
    /// Sphere displacements and the top wall's under the probe load `load` (N along y on the
    /// wall's degree of freedom).
    pub u: Vec<V3>,
    pub u_wall: f64,
    pub load: f64,
}

/// The reciprocity terms of one step (χ units).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Reciprocal {
    /// χ^M from Betti (the step's loads · the probe's field).
    pub chi_macro: f64,
    /// Its affine part (first moment of the loads) and the non-affine rest.
    pub chi_affine: f64,
    pub chi_nonaffine: f64,
    /// The non-affine part per layer of the run's grid (sums to `chi_nonaffine`).
    pub layers: Vec<f64>,
}

impl Reciprocal {
    /// Not measured (a path-following solver: no reciprocity on a changing network).
    pub(super) fn nan(layers: usize) -> Self {
        Reciprocal {
            chi_macro: f64::NAN,
            chi_affine: f64::NAN,
            chi_nonaffine: f64::NAN,
            layers: vec![f64::NAN; layers],
        }
    }
}

impl Reciprocity {
    /// The terms of a step with fluid forces `f` (vertex order) and the seats of its solve.
    pub(super) fn step(
        &self,
        r: &Reference,
        e_oed: f64,
        pc: f64,
        f: &[[f64; 3]],
        seats: &[Seat],
    ) -> Reciprocal {
        let st = &r.state;
        let n = st.spheres.len();
        // The loads the network carried: the fluid forces with the seated parts moved onto
        // the seat bodies (fixed walls take theirs as reactions).
        let mut load: Vec<V3> = f[N_WALLS..N_WALLS + n]
            .iter()
            .map(|v| V3::new(v[0], v[1], v[2]))
            .collect();
        let mut load_top = f[TOP][Y];
        for s in seats {
            let lf = s.lambda * s.normal;
            load[s.sphere] -= lf;
            match s.body as usize {
                TOP => load_top += lf.y,
                b if b < N_WALLS => {}
                b => load[b - N_WALLS] += lf,
            }
        }
        let y_bot = st.walls[super::windows::BOTTOM].pos;
        let h0 = r.h0;
        let scale = -e_oed / (h0 * pc * self.load);
        let mut layers = vec![0.0; r.grid.n];
        let (mut total, mut affine) = (0.0, self.u_wall * load_top);
        for (p, (u, fp)) in self.u.iter().zip(&load).enumerate() {
            let y = st.spheres.pos[p].y;
            let aff = self.u_wall * (y - y_bot) / h0;
            total += u.dot(fp);
            affine += aff * fp.y;
            let na = (u - V3::new(0.0, aff, 0.0)).dot(fp);
            layers[r.grid.of(y)] += scale * na;
        }
        total += self.u_wall * load_top;
        Reciprocal {
            chi_macro: scale * total,
            chi_affine: scale * affine,
            chi_nonaffine: scale * (total - affine),
            layers,
        }
    }
}
