//! Mechanics of the grain skeleton (ARCHITECTURE.md §4): fluid forces on the grains
//! (thesis §3.3, eqs. 3.11–3.19) and the DEM (contacts, solvers, walls; thesis §3.3.3,
//! eqs. 3.20–3.30). Submodules are added as they are built; see ARCHITECTURE.md for what
//! exists and what is planned.
//!
//! Fluid forces (issue 12):
//! * [`pressure`]: the absolute pressure of every pore at a drainage step;
//! * [`fluid_forces`]: the linear map pore pressures → body forces (eqs. 3.12, 3.16–3.19),
//!   split into F^c and F^t*, with every difference from YADE documented;
//! * [`force_steps`]: forces at every step of a curve, updated incrementally;
//! * [`vtk`]: legacy-VTK export of pores as tetrahedra, spheres and force vectors.
//!
//! Oedometer drainage (issue 14): [`oedometer`] couples the drainage, the fluid forces and
//! the DEM ([`dem`]) step by step and records ε11, σ^c, χ^M and χ^m; [`local_chi`] gives the
//! per-layer s_w, local pc and χ of eqs. 6.8–6.9.

pub mod fluid_forces;
pub mod force_steps;
pub mod local_chi;
pub mod oedometer;
pub mod pressure;
pub mod vtk;

pub use fluid_forces::{BodyForces, FluidArea, ForceOptions, ForceVectors, WallForces};
pub use force_steps::{for_each_step, step_summaries, StepSummary};
pub use pressure::pore_pressures;

/// Errors of the fluid-force functions.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ForceError {
    #[error("events have {events} pores but the network has {network}")]
    EventsMismatch { events: usize, network: usize },
    #[error("step {step} is outside the schedule ({len} steps)")]
    StepOutOfRange { step: usize, len: usize },
    #[error("{name} must be finite, got {value}")]
    NonFinite { name: &'static str, value: f64 },
    #[error("{centers} centres and {radii} radii given, but the network has {network} spheres")]
    Spheres {
        centers: usize,
        radii: usize,
        network: usize,
    },
    #[error("column `{name}` has length {len}, expected {expected}")]
    Column {
        name: &'static str,
        len: usize,
        expected: usize,
    },
    #[error("{0}")]
    Invalid(String),
}

pub mod dem;
