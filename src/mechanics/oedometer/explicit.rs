//! [`MechSolver::Explicit`](super::MechSolver) behind [`Equilibrium`]: YADE parity — the step's
//! permanent loads become permanent forces and the explicit solver runs 1000-iteration rounds
//! until the unbalanced force is below the tolerance (YADE's "O.run(1000) until
//! unbalancedForce() < 0.01", dem.md §7, §9); bridges with table curves act as gap-dependent
//! pair forces ([`StepLoads::bank`]).

use super::loads::StepLoads;
use super::records::v3;
use super::reference::Reference;
use super::solver::{Equilibrium, Solved};
use super::windows::Response;
use super::{OedometerError, OedometerOptions, TOP, Y};
use crate::drainage::Events;
use crate::mechanics::dem::{DemState, Explicit, WallControl, N_WALLS, V3};

/// The explicit solver of a run: lateral walls and bottom fixed, the top wall servoed at the
/// stress of the given state.
pub(super) struct ExplicitSolver<'a> {
    s: Explicit,
    /// The top wall's goal (the given state's top stress).
    goal: f64,
    /// The given state (reference positions of the bridges without a table curve).
    given: &'a DemState,
    events: &'a Events,
    o: &'a OedometerOptions,
    /// The state of the last step.
    last: Option<DemState>,
}

impl<'a> ExplicitSolver<'a> {
    /// The solver and the reference state: `state` settled for `o.settle` iterations under
    /// the oedometer walls.
    pub(super) fn new(
        state: &'a DemState,
        events: &'a Events,
        o: &'a OedometerOptions,
    ) -> Result<(Self, DemState), OedometerError> {
        let mut s = Explicit::new(state.clone(), o.explicit)?;
        let goal = s.wall_stress(TOP);
        for w in 0..N_WALLS {
            s.set_wall_control(w, WallControl::Fixed);
        }
        s.set_wall_control(TOP, WallControl::Stress(goal));
        s.run(o.settle)?;
        let reference = s.snapshot();
        let solver = ExplicitSolver {
            s,
            goal,
            given: state,
            events,
            o,
            last: None,
        };
        Ok((solver, reference))
    }
}

impl Equilibrium for ExplicitSolver<'_> {
    fn top_stress0(&self) -> f64 {
        self.s.wall_stress(TOP)
    }

    fn probe(
        &mut self,
        r: &Reference,
        increment: f64,
    ) -> Result<(f64, Option<Response>), OedometerError> {
        // On a copy: top goal × (1 + increment), relaxed as one step.
        let o = self.o;
        let mut m = Explicit::new(r.state.as_ref().clone(), o.explicit)?;
        for w in 0..N_WALLS {
            m.set_wall_control(w, WallControl::Fixed);
        }
        m.set_wall_control(TOP, WallControl::Stress(self.goal * (1.0 + increment)));
        m.relax(o.unb_tol, o.chunk, o.max_iter)?;
        let h1 = m.state().box_size()[Y];
        let e = -(m.wall_stress(TOP) - r.sigma0) / (r.h0 / h1).ln();
        Ok((e, Some(Response::path(&r.state, m.state()))))
    }

    fn solve(&mut self, k: usize, loads: &StepLoads) -> Result<Solved<'_>, OedometerError> {
        let n = self.given.spheres.len();
        let f = loads.step(k);
        // Bridges of the step as gap-dependent pair forces; those outside the tables keep
        // their reference force as a permanent force.
        let mut fixed = vec![V3::zeros(); n];
        let pc = self.events.schedule.pc[k];
        if let Some(bank) = loads.bank(k, self.given, pc, &mut fixed)? {
            self.s.set_bridges(Some(bank));
        }
        for (j, v) in f[N_WALLS..].iter().enumerate().take(n) {
            self.s.set_perm_force(j, v3(v) + fixed[j]);
        }
        for (w, v) in f[..N_WALLS].iter().enumerate() {
            self.s.set_wall_perm_force(w, v3(v));
        }
        let o = self.o;
        let iterations = self.s.relax(o.unb_tol, o.chunk, o.max_iter)?;
        let state = self.last.insert(self.s.snapshot());
        Ok(Solved::Path {
            state,
            top_stress: self.s.wall_stress(TOP),
            unbalanced: self.s.unbalanced_force(),
            iterations,
            seated: 0,
            fallback: false,
        })
    }
}
