//! The equilibrium-solver seam of the oedometer protocol ([`super::protocol`]): quasi-static,
//! explicit and active-set are interchangeable implementations of [`Equilibrium`]. A solver
//! only brings the skeleton to equilibrium under the loads of a step; the protocol owns the
//! reference state ([`super::reference`]), the loads ([`super::loads`]) and the records
//! ([`super::records`]).

use super::loads::StepLoads;
use super::quasi_static::Seated;
use super::reference::Reference;
use super::windows::Response;
use super::OedometerError;
use crate::mechanics::dem::DemState;

/// What a solver reached at one step, for the records.
pub(super) enum Solved<'a> {
    /// A state reached along the load path (explicit, active set): its contacts and wall
    /// positions are the step's; `top_stress` is the top wall's contact + fluid stress (Pa).
    Path {
        state: &'a DemState,
        top_stress: f64,
        unbalanced: f64,
        iterations: u64,
        seated: usize,
        fallback: bool,
    },
    /// The elastic increment of the frozen reference network with its seats (quasi-static).
    Elastic(Seated),
}

/// A mechanical equilibrium solver of the oedometer (module docs).
pub(super) trait Equilibrium {
    /// The top-wall stress σ0 of the reference state (Pa, tension positive): the goal the top
    /// wall is held at.
    fn top_stress0(&self) -> f64;
    /// The oedometric modulus E = Δσ_11/Δε_11 for a small change `increment`·σ0 of the top
    /// compression (Pa; `increment` < 0 is an unloading probe), measured on the reference, and
    /// what the probe reached, for the windows' moduli ([`super::windows::moduli`]) and
    /// reciprocity; a solver that cannot say gives `None` (its windows' moduli are then NaN).
    fn probe(
        &mut self,
        reference: &Reference,
        increment: f64,
    ) -> Result<(f64, Option<Response>), OedometerError>;
    /// Brings the skeleton to equilibrium under the loads of step `k`.
    fn solve(&mut self, k: usize, loads: &StepLoads) -> Result<Solved<'_>, OedometerError>;
}
