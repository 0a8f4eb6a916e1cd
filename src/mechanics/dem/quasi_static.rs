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
//! Status: the elastic solve only. The active-set loop (slip, opening, new contacts) and the
//! explicit fallback of dem.md §15.3 are planned.

use super::state::{Contact, DemState, N_WALLS};
use super::{DemError, V3};
use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side};
use nalgebra::{Matrix3, SMatrix};

/// Relative diagonal shift regularising zero modes.
pub const SHIFT: f64 = 1e-10;

/// The factorised stiffness of a frozen contact network.
pub struct QuasiStatic {
    n_spheres: usize,
    /// Stress-controlled wall whose normal displacement is a DOF (index 6·n_spheres).
    wall: Option<usize>,
    contacts: Vec<Contact>,
    arms: Vec<(f64, f64)>,
    llt: faer::sparse::linalg::solvers::Llt<usize, f64>,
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

type G = SMatrix<f64, 3, 13>;

impl QuasiStatic {
    /// Assembles and factorises K for the real contacts of `state` (its `contacts`), with the
    /// displacement of `wall` (if any) as an extra DOF — the stress-controlled wall of the
    /// oedometer; all other walls are fixed.
    pub fn new(state: &DemState, wall: Option<usize>) -> Result<Self, DemError> {
        let n = state.spheres.len();
        let ndof = 6 * n + usize::from(wall.is_some());
        let sp = &state.spheres;
        let mut trip: Vec<Triplet<usize, usize, f64>> = Vec::new();
        let mut arms = Vec::with_capacity(state.contacts.len());
        let mut kbar = 0.0;
        let mut rbar = 0.0;
        for c in &state.contacts {
            let (dofs, g, nd) = gmat(c, sp, wall, n, &mut arms);
            let d = dmat(c);
            let k = g.transpose() * d * g;
            for a in 0..nd {
                for b in 0..nd {
                    let (ra, cb) = (dofs[a], dofs[b]);
                    if ra >= cb && k[(a, b)] != 0.0 {
                        trip.push(Triplet::new(ra, cb, k[(a, b)]));
                    }
                }
            }
            kbar += c.kn;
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
        let llt = k.sp_cholesky(Side::Lower).map_err(|e| DemError::Invalid {
            field: "quasi_static.K".into(),
            value: format!("{ndof} DOF"),
            reason: format!("Cholesky failed (not positive definite): {e:?}"),
        })?;
        Ok(QuasiStatic {
            n_spheres: n,
            wall,
            contacts: state.contacts.clone(),
            arms,
            llt,
            nnz,
        })
    }

    /// Solves K·Δq = ΔF for forces `df` on the sphere centres (no torques) and `df_wall` on the
    /// stress wall along its axis: for a goal change Δσ of wall w, df_wall = −Δσ·A·n_w[axis]
    /// (the change of −R, R = σ·A·n_w, dem.md §8.3).
    pub fn solve(&self, df: &[V3], df_wall: f64) -> Increment {
        let n = self.n_spheres;
        let ndof = 6 * n + usize::from(self.wall.is_some());
        let mut rhs = Mat::<f64>::zeros(ndof, 1);
        for (k, f) in df.iter().enumerate().take(n) {
            for j in 0..3 {
                rhs[(6 * k + j, 0)] = f[j];
            }
        }
        if self.wall.is_some() {
            rhs[(6 * n, 0)] = df_wall;
        }
        self.llt.solve_in_place(rhs.as_mut());
        let du: Vec<V3> = (0..n)
            .map(|k| V3::new(rhs[(6 * k, 0)], rhs[(6 * k + 1, 0)], rhs[(6 * k + 2, 0)]))
            .collect();
        let dtheta: Vec<V3> = (0..n)
            .map(|k| {
                V3::new(
                    rhs[(6 * k + 3, 0)],
                    rhs[(6 * k + 4, 0)],
                    rhs[(6 * k + 5, 0)],
                )
            })
            .collect();
        let du_wall = if self.wall.is_some() {
            rhs[(6 * n, 0)]
        } else {
            0.0
        };
        let mut dforce = Vec::with_capacity(self.contacts.len());
        for (c, &(a1, a2)) in self.contacts.iter().zip(&self.arms) {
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
            dforce.push(-(dmat(c) * rel));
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

/// D = kn·nnᵀ + ks·(I − nnᵀ), ks dropped where tan φ = 0 (frictionless, dem.md §4.3).
fn dmat(c: &Contact) -> Matrix3<f64> {
    let nn = c.normal * c.normal.transpose();
    let ks = if c.tan_phi > 0.0 { c.ks } else { 0.0 };
    nn * c.kn + (Matrix3::identity() - nn) * ks
}

/// Skew matrix [n]× with [n]×·θ = n × θ.
fn skew(n: &V3) -> Matrix3<f64> {
    Matrix3::new(0.0, -n.z, n.y, n.z, 0.0, -n.x, -n.y, n.x, 0.0)
}

/// G of one contact in a 3×13 frame (columns: u1, θ1, u2, θ2, wall) with the global DOF of
/// each used column; returns (dofs, G, number of used columns).
fn gmat(
    c: &Contact,
    sp: &super::state::Spheres,
    wall: Option<usize>,
    n: usize,
    arms: &mut Vec<(f64, f64)>,
) -> ([usize; 13], G, usize) {
    let mut g = G::zeros();
    let mut dofs = [0usize; 13];
    let k2 = c.id2 as usize - N_WALLS;
    let a2 = sp.radius[k2] - 0.5 * c.delta;
    let sk = skew(&c.normal);
    let mut col = 0;
    let put = |g: &mut G, dofs: &mut [usize; 13], col: &mut usize, m: &Matrix3<f64>, d0: usize| {
        for j in 0..3 {
            for i in 0..3 {
                g[(i, *col + j)] = m[(i, j)];
            }
            dofs[*col + j] = d0 + j;
        }
        *col += 3;
    };
    put(&mut g, &mut dofs, &mut col, &Matrix3::identity(), 6 * k2);
    put(&mut g, &mut dofs, &mut col, &(sk * a2), 6 * k2 + 3);
    let a1;
    if (c.id1 as usize) < N_WALLS {
        a1 = a2;
        if Some(c.id1 as usize) == wall {
            let ax = wall_axis(c.id1 as usize);
            for i in 0..3 {
                g[(i, col)] = if i == ax { -1.0 } else { 0.0 };
            }
            dofs[col] = 6 * n;
            col += 1;
        }
    } else {
        let k1 = c.id1 as usize - N_WALLS;
        a1 = sp.radius[k1] - 0.5 * c.delta;
        put(&mut g, &mut dofs, &mut col, &(-Matrix3::identity()), 6 * k1);
        put(&mut g, &mut dofs, &mut col, &(sk * a1), 6 * k1 + 3);
    }
    arms.push((a1, a2));
    (dofs, g, col)
}
