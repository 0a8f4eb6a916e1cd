//! Quasi-static elastic increment on a frozen contact network (dem.md §15.3): assemble the
//! tangent stiffness K = Σ_c Gᵀ·D·G of the contacts (6 DOF per sphere, plus the normal DOF of
//! one stress-controlled wall) and solve K·Δq = ΔF with faer's sparse Cholesky.
//!
//! Per contact (1 → 2, arms a_i = r_i − δ/2): the relative displacement of the contact point
//! is Δ = u2 − u1 + a1·n×θ1 + a2·n×θ2 = G·q, the force increment on 2 is −D·Δ with
//! D = kn·nnᵀ + ks·(I − nnᵀ) (ks only where tan φ > 0: frictionless walls carry no shear,
//! dem.md §4.3). No geometric (prestress) term (decision D5), no slip or opening updates:
//! this is the linear elastic response of the current contact state. Zero modes (rattlers,
//! spins) are regularised by a diagonal shift 1e-10·k̄ (decision D6).
//!
//! Factorisation ([`super::stiffness::Factor`], faer supernodal LLᵀ, `Par::Seq`: bit-identical
//! whatever the machine's thread count): the fill-reducing ordering is the geometric nested
//! dissection of the sphere centres by default ([`super::stiffness::nested_dissection_with`],
//! dem.md §14.5; minimum-vertex-cover separators on the best axis, leaves of 16 spheres);
//! faer's AMD is the alternative ([`QsParams`]). Many load cases are solved at once with
//! [`QuasiStatic::solve_batch`] (one pass over L for the whole block of right-hand sides; the
//! triangular solves become matrix–matrix products). Measured (BENCHMARKS.md "Quasi-static at
//! 40k (session 7)", REFD 40,000-sphere state, 240,001 DOF): nnz(L) 2.29e8, factorisation
//! 29 s, 0.40 s per single solve, 0.047 s per right-hand side in blocks of 32.
//!
//! Status: the elastic solve only. The active-set loop (slip, opening, new contacts) and the
//! explicit fallback of dem.md §15.3 are planned.

use super::contact_law::{tangent_matrix, ContactLaw};
use super::state::{Contact, DemState, N_WALLS};
pub use super::stiffness::SHIFT;
use super::stiffness::{
    link_g, nested_dissection_with, DofMap, Factor, FactorOrdering, Link, NdParams,
};
use super::{DemError, V3};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Par};
use nalgebra::Matrix3;

/// Ordering of the factor of [`QuasiStatic`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct QsParams {
    pub ordering: FactorOrdering,
    /// Nested-dissection parameters (used with `FactorOrdering::NestedDissection`).
    pub nd: NdParams,
}

impl Default for QsParams {
    fn default() -> Self {
        QsParams {
            ordering: FactorOrdering::NestedDissection,
            // Measured best at 10k (BENCHMARKS.md "Quasi-static at 40k (session 7)").
            nd: NdParams {
                leaf: 16,
                best_cut: true,
                min_cover: true,
            },
        }
    }
}

/// The factorised stiffness of a frozen contact network.
pub struct QuasiStatic {
    n_spheres: usize,
    /// Stress-controlled wall whose normal displacement is a DOF (index 6·n_spheres).
    wall: Option<usize>,
    contacts: Vec<Contact>,
    arms: Vec<(f64, f64)>,
    /// D of every contact (kept: the increments of every solve need it).
    d: Vec<Matrix3<f64>>,
    factor: Factor,
    /// Number of stored lower-triangle entries of K.
    pub nnz: usize,
}

/// Solution of one load increment.
#[derive(Debug, Clone)]
pub struct Increment {
    /// Displacements and rotations of the spheres.
    pub du: Vec<V3>,
    pub dtheta: Vec<V3>,
    /// Displacement of the stress wall along its axis (0 without one).
    pub du_wall: f64,
    /// Force increment on body 2 of every contact (same order as the network).
    pub dforce: Vec<V3>,
}

impl QuasiStatic {
    /// Assembles and factorises K for the real contacts of `state` (its `contacts`), with the
    /// displacement of `wall` (if any) as an extra DOF — the stress-controlled wall of the
    /// oedometer; all other walls are fixed. Default ordering ([`QsParams::default`]).
    pub fn new(state: &DemState, wall: Option<usize>) -> Result<Self, DemError> {
        Self::with_params(state, wall, QsParams::default())
    }

    /// [`QuasiStatic::new`] with the ordering of the factor.
    pub fn with_params(
        state: &DemState,
        wall: Option<usize>,
        params: QsParams,
    ) -> Result<Self, DemError> {
        let n = state.spheres.len();
        let ndof = 6 * n + usize::from(wall.is_some());
        let sp = &state.spheres;
        let mut trip: Vec<Triplet<usize, usize, f64>> = Vec::new();
        let mut arms = Vec::with_capacity(state.contacts.len());
        let mut dm = Vec::with_capacity(state.contacts.len());
        let mut kbar = 0.0;
        let mut rbar = 0.0;
        // G of every contact: the natural numbering (sphere k owns DOFs 6k..6k+5, the wall
        // DOF 6n), no DOF blocked (this solver does not block DOFs).
        let gmap = DofMap {
            block: (0..n as u32).collect(),
            wall,
            blocked: vec![0; n],
        };
        for c in &state.contacts {
            let link = link_of(c, sp);
            arms.push((link.arm1, link.arm2));
            let (dofs, g, nd) = link_g(&link, &gmap);
            let d = dmat(state.law, c);
            dm.push(d);
            let k = g.transpose() * d * g;
            for a in 0..nd {
                for b in 0..nd {
                    let (ra, cb) = (dofs[a], dofs[b]);
                    if ra >= cb && k[(a, b)] != 0.0 {
                        trip.push(Triplet::new(ra, cb, k[(a, b)]));
                    }
                }
            }
            kbar += state.law.tangent(c).0;
        }
        if !state.contacts.is_empty() {
            kbar /= state.contacts.len() as f64;
        } else {
            kbar = 1.0;
        }
        for r in &sp.radius {
            rbar += r * r;
        }
        rbar = if n > 0 { rbar / n as f64 } else { 1.0 };
        for i in 0..n {
            for j in 0..3 {
                trip.push(Triplet::new(6 * i + j, 6 * i + j, SHIFT * kbar));
                trip.push(Triplet::new(
                    6 * i + 3 + j,
                    6 * i + 3 + j,
                    SHIFT * kbar * rbar,
                ));
            }
        }
        if wall.is_some() {
            trip.push(Triplet::new(6 * n, 6 * n, SHIFT * kbar));
        }
        let k =
            SparseColMat::<usize, f64>::try_new_from_triplets(ndof, ndof, &trip).map_err(|e| {
                DemError::Invalid {
                    field: "quasi_static.K".into(),
                    value: format!("{ndof} DOF"),
                    reason: format!("sparse assembly failed: {e:?}"),
                }
            })?;
        let nnz = k.compute_nnz();
        let perm = match params.ordering {
            FactorOrdering::Amd => None,
            FactorOrdering::NestedDissection => {
                // Natural numbering: sphere k owns DOFs 6k..6k+5, the wall DOF 6n.
                let map = DofMap::new(sp, wall, None);
                let links: Vec<Link> = state
                    .contacts
                    .iter()
                    .map(|c| Link {
                        id1: c.id1,
                        id2: c.id2,
                        normal: c.normal,
                        arm1: 0.0,
                        arm2: 0.0,
                    })
                    .collect();
                Some(nested_dissection_with(&sp.pos, &links, &map, params.nd))
            }
        };
        let mut factor = Factor::analyse_symbolic(k.symbolic(), perm.as_deref(), Par::Seq)?;
        factor.factor_matrix(k.as_ref())?;
        Ok(QuasiStatic {
            n_spheres: n,
            wall,
            contacts: state.contacts.clone(),
            arms,
            d: dm,
            factor,
            nnz,
        })
    }

    /// Number of stored entries of the Cholesky factor L.
    pub fn len_l(&self) -> usize {
        self.factor.len_l()
    }

    /// Number of unknowns (6 per sphere, plus the wall DOF).
    pub fn ndof(&self) -> usize {
        6 * self.n_spheres + usize::from(self.wall.is_some())
    }

    /// Solves K·Δq = ΔF for forces `df` on the sphere centres (no torques) and `df_wall` on the
    /// stress wall along its axis: for a goal change Δσ of wall w, df_wall = −Δσ·A·n_w[axis]
    /// (the change of −R, R = σ·A·n_w, dem.md §8.3).
    pub fn solve(&self, df: &[V3], df_wall: f64) -> Increment {
        self.solve_batch(&[(df, df_wall)])
            .pop()
            .expect("one increment per load")
    }

    /// [`QuasiStatic::solve`] for many loads at once (one right-hand side per load, solved as
    /// one block; each increment equals its single solve up to rounding).
    pub fn solve_batch(&self, loads: &[(&[V3], f64)]) -> Vec<Increment> {
        let n = self.n_spheres;
        let mut rhs = Mat::<f64>::zeros(self.ndof(), loads.len());
        for (col, (df, df_wall)) in loads.iter().enumerate() {
            for (k, f) in df.iter().enumerate().take(n) {
                for j in 0..3 {
                    rhs[(6 * k + j, col)] = f[j];
                }
            }
            if self.wall.is_some() {
                rhs[(6 * n, col)] = *df_wall;
            }
        }
        self.factor.solve_many(rhs.as_mut());
        (0..loads.len())
            .map(|col| {
                let q = rhs.col(col).try_as_col_major().expect("column-major Mat");
                self.increment(q.as_slice())
            })
            .collect()
    }

    /// The increment of one solution vector q.
    fn increment(&self, q: &[f64]) -> Increment {
        let n = self.n_spheres;
        let du: Vec<V3> = (0..n)
            .map(|k| V3::new(q[6 * k], q[6 * k + 1], q[6 * k + 2]))
            .collect();
        let dtheta: Vec<V3> = (0..n)
            .map(|k| V3::new(q[6 * k + 3], q[6 * k + 4], q[6 * k + 5]))
            .collect();
        let du_wall = if self.wall.is_some() { q[6 * n] } else { 0.0 };
        let mut dforce = Vec::with_capacity(self.contacts.len());
        for ((c, &(a1, a2)), d) in self.contacts.iter().zip(&self.arms).zip(&self.d) {
            let k2 = c.id2 as usize - N_WALLS;
            let mut rel = du[k2] + c.normal.cross(&dtheta[k2]) * a2;
            if (c.id1 as usize) < N_WALLS {
                if Some(c.id1 as usize) == self.wall {
                    let mut u = V3::zeros();
                    u[wall_axis(c.id1 as usize)] = du_wall;
                    rel -= u;
                }
            } else {
                let k1 = c.id1 as usize - N_WALLS;
                rel += -du[k1] + c.normal.cross(&dtheta[k1]) * a1;
            }
            dforce.push(-(d * rel));
        }
        Increment {
            du,
            dtheta,
            du_wall,
            dforce,
        }
    }
}

fn wall_axis(w: usize) -> usize {
    w / 2
}

/// D = kn·nnᵀ + ks·(I − nnᵀ) with the law's tangent stiffnesses at the contact's overlap,
/// ks dropped where tan φ = 0 (frictionless, dem.md §4.3).
fn dmat(law: ContactLaw, c: &Contact) -> Matrix3<f64> {
    let (kn, ks) = law.tangent(c);
    let ks = if c.tan_phi > 0.0 { ks } else { 0.0 };
    tangent_matrix(&c.normal, kn, ks, None)
}

/// The frozen link of a contact: torque arms a_i = r_i − δ/2 (a wall contact: a1 = a2).
fn link_of(c: &Contact, sp: &super::state::Spheres) -> Link {
    let a2 = sp.radius[c.id2 as usize - N_WALLS] - 0.5 * c.delta;
    let a1 = if (c.id1 as usize) < N_WALLS {
        a2
    } else {
        sp.radius[c.id1 as usize - N_WALLS] - 0.5 * c.delta
    };
    Link {
        id1: c.id1,
        id2: c.id2,
        normal: c.normal,
        arm1: a1,
        arm2: a2,
    }
}
