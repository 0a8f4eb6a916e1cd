//! [`MechSolver::ActiveSet`](super::MechSolver) behind [`Equilibrium`]: incremental
//! quasi-static equilibrium that follows the contact network (dem.md §15.3,
//! [`crate::mechanics::dem::active_set`]): step k applies the increment F(k) − F(k−1) of the
//! permanent load to the state left by step k − 1; contacts open, slip and form; a step the
//! iteration cannot take is handed to the explicit solver (`MechStep::fallback`).

use super::loads::StepLoads;
use super::records::{top_stress_of, v3};
use super::reference::Reference;
use super::solver::{Equilibrium, Solved};
use super::windows::Response;
use super::{OedometerError, OedometerOptions, TOP, Y};
use crate::mechanics::dem::active_set::{ActiveSet, ActiveSetParams, Load, SolverUsed};
use crate::mechanics::dem::stiffness::FactorOrdering;
use crate::mechanics::dem::{DemState, WallControl, N_WALLS, V3};

/// The active-set solver of a run on a copy of the given state (lateral walls and bottom
/// fixed, the top wall servoed at its reference stress).
pub(super) struct ActiveSetSolver<'a> {
    given: &'a DemState,
    /// The state along the load path.
    s: DemState,
    qs: ActiveSet,
    sig0: f64,
    /// The permanent load of the previous step (vertex order).
    prev: Vec<[f64; 3]>,
}

impl<'a> ActiveSetSolver<'a> {
    pub(super) fn new(state: &'a DemState, o: &OedometerOptions) -> Result<Self, OedometerError> {
        let n = state.spheres.len();
        let mut s = state.clone();
        let sig0 = top_stress_of(state);
        for (w, wall) in s.walls.iter_mut().enumerate() {
            wall.control = if w == TOP {
                WallControl::Stress(sig0)
            } else {
                WallControl::Fixed
            };
            wall.vel = 0.0;
        }
        let params = ActiveSetParams {
            explicit: o.explicit,
            ordering: if n > 4000 {
                FactorOrdering::NestedDissection
            } else {
                FactorOrdering::Amd
            },
            ..ActiveSetParams::default()
        };
        let qs = ActiveSet::new(&s, TOP, params)?;
        Ok(ActiveSetSolver {
            given: state,
            s,
            qs,
            sig0,
            prev: vec![[0.0; 3]; N_WALLS + n],
        })
    }
}

impl Equilibrium for ActiveSetSolver<'_> {
    fn top_stress0(&self) -> f64 {
        self.sig0
    }

    fn probe(
        &mut self,
        _r: &Reference,
        increment: f64,
    ) -> Result<(f64, Option<Response>), OedometerError> {
        // On a copy: the top goal × (1 + increment) (compression > 0 in the strain).
        let mut probe = self.s.clone();
        let mut load = Load::zeros(self.given.spheres.len());
        load.wall_goal = self.sig0 * increment;
        let rep = self.qs.step(&mut probe, &load)?;
        Ok((-load.wall_goal / rep.strain, None))
    }

    fn solve(&mut self, k: usize, loads: &StepLoads) -> Result<Solved<'_>, OedometerError> {
        let f = loads.step(k);
        let load = Load {
            sphere_force: f[N_WALLS..]
                .iter()
                .zip(&self.prev[N_WALLS..])
                .map(|(a, b)| v3(a) - v3(b))
                .collect::<Vec<V3>>(),
            wall_goal: 0.0,
            wall_force: f[TOP][Y] - self.prev[TOP][Y],
        };
        self.prev.clear();
        self.prev.extend_from_slice(f);
        let rep = self.qs.step(&mut self.s, &load)?;
        let (fallback, iterations, unbalanced) = match rep.solver {
            SolverUsed::QuasiStatic => (false, rep.iterations as u64, rep.residual),
            SolverUsed::ExplicitFallback {
                iterations,
                unbalanced,
                ..
            } => (true, rep.iterations as u64 + iterations, unbalanced),
        };
        let (area, n_top) = (
            self.given.wall_area(TOP),
            self.given.walls[TOP].inward_normal(),
        );
        Ok(Solved::Path {
            state: &self.s,
            // contact + fluid force on the wall (as `Explicit::wall_stress`)
            top_stress: top_stress_of(&self.s) + n_top.dot(&v3(&f[TOP])) / area,
            unbalanced,
            iterations,
            seated: rep.settled,
            fallback,
        })
    }
}
