//! Discrete element method for spheres between six axis-aligned rigid walls, with YADE's
//! conventions (thesis §3.3.3, eqs. 3.20–3.30; the project research note dem.md §§2–8, §11).
//!
//! * [`contact_law`]: the contact physics, once — sphere–sphere and wall–sphere geometry
//!   (ScGeom), the laws (Ip2 + Law2 + tangent stiffness) behind one trait and enum: linear
//!   (Ip2_FrictMat_FrictMat_FrictPhys + Law2_ScGeom_FrictPhys_CundallStrack, with its SSE2
//!   kernel) and Hertz–Mindlin (MindlinPhys, no damping).
//! * [`state`]: bodies (spheres, walls), materials, contacts — a [`DemState`].
//! * [`detect`]: Verlet candidate list on a cell grid; contact history carried across rebuilds.
//! * [`explicit`]: leap-frog with non-viscous local damping, time step from the global
//!   stiffness, unbalanced force, wall servo (TriaxialStressController semantics); rayon and
//!   bit-identical for any thread count.
//! * [`stress`]: Love–Weber stress with contact-point branches and the first-moment identity.
//! * [`quasi_static`]: elastic load increment on the frozen contact network (faer sparse
//!   Cholesky).
//! * [`stiffness`]: fixed-pattern sparse stiffness over contacts and candidate pairs, reusable
//!   symbolic Cholesky, Morton and nested-dissection orderings.
//! * [`active_set`]: quasi-static load increments with contact opening, Coulomb slip, new
//!   contacts, loaded-rattler detection and an explicit fallback (dem.md §15.3).
//! * [`consolidate`]: consolidation protocols — a loose random cloud (YADE makeCloud), radius
//!   growth to the confining stress at fixed friction or REFD, then the final friction with
//!   six stress-servoed walls (dem.md §8.4–8.5, thesis §4.2.3).
//! * [`seat`]: seating of the loads the frozen network cannot carry (rattlers, mechanisms)
//!   on normal-only contacts with nearby bodies (quasi-static oedometer).
//! * [`io`]: a YADE state (packing text + contacts CSV) and porestudy's own state format.
//!
//! Body ids follow YADE: 0–5 are the walls x_min, x_max, y_min, y_max, z_min, z_max; sphere k
//! is body 6 + k. In a contact body 1 is the wall for wall–sphere pairs and the normal points
//! from body 1 to body 2. Stresses are tension-positive (YADE), overlaps overlap-positive.

pub mod active_set;
pub mod consolidate;
pub mod contact_law;
pub mod detect;
pub mod explicit;
pub mod io;
pub mod quasi_static;
pub mod seat;
pub mod state;
pub mod stiffness;
pub mod stress;

pub use explicit::{Explicit, ExplicitParams, InternalCompaction};
pub use state::{Contact, DemState, Material, Side, Spheres, Wall, WallControl, N_WALLS};

/// 3-vector of f64 (nalgebra).
pub type V3 = nalgebra::Vector3<f64>;

/// Errors of the DEM: bad input (file, field, value) and numerical blow-up.
#[derive(Debug, thiserror::Error)]
pub enum DemError {
    #[error("{file}:{line}: {reason}")]
    Parse {
        file: String,
        line: usize,
        reason: String,
    },
    #[error("{file}: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("invalid DEM input: {field} = {value}: {reason}")]
    Invalid {
        field: String,
        value: String,
        reason: String,
    },
    #[error("DEM blow-up at iteration {iter}: {what}; lower `{parameter}` (now {value}) — {hint}")]
    BlowUp {
        iter: u64,
        what: String,
        parameter: &'static str,
        value: f64,
        hint: &'static str,
    },
    #[error(
        "{stage} did not converge within {iterations} iterations ({detail}); raise `{parameter}` \
         (now {value}) or relax the tolerances"
    )]
    NotConverged {
        stage: &'static str,
        iterations: u64,
        detail: String,
        parameter: &'static str,
        value: f64,
    },
}
