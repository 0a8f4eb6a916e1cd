//! Oedometer drainage (issue 14; thesis §4.1.2, §4.2, ch. 6): a consolidated DEM state is
//! drained on its frozen pore network; after each pressure step the fluid forces of the
//! pores (thesis eqs. 3.11–3.19, [`super::force_steps`]) are applied to the grains and walls
//! and the skeleton is brought to mechanical equilibrium under oedometer conditions (lateral
//! walls and bottom fixed, top wall at constant total stress: its contact plus fluid force is
//! kept at the goal, as YADE's TriaxialStressController with stressMask = 2, dem.md §8.5).
//!
//! **One-way coupling on the frozen network** (as the thesis, §4.1.2): the network, its entry
//! pressures and the force vectors are built once on the reference state and never updated
//! while the grains move (strains ~1e-6; YADE does the same, fixtures/yade-mech README §3.4).
//!
//! Solvers ([`MechSolver`]):
//! * `Auto` (default): `QuasiStatic` where it holds, else `Explicit`, decided before the run
//!   from the loads: where more than 1 % of the spheres are *loaded chain spheres* (one or two
//!   contacts in the reference state, a fluid or bridge load above rounding at some step;
//!   [`loaded_chain_spheres`]) the elastic response misses the rearrangement they drive
//!   (measured on YADE's loose 1000-sphere state: they cause its swelling after
//!   breakthrough), so the run is explicit. Dense consolidated states have 0–0.4 % and run
//!   quasi-statically; the run records the solver used and the count.
//! * `QuasiStatic`: the linear elastic response of the reference contact network
//!   (dem.md §15.3, [`super::dem::quasi_static`]). The load of step k is the whole fluid force
//!   field F(k) (the reference state carries none), so each step is a solve against the
//!   factor built once (nested-dissection ordering; steps solved 32 at a time as one block of
//!   right-hand sides); no error accumulates between steps. Loads on rattlers and on spheres
//!   whose contacts leave a mechanism are seated on three neighbours ([`super::dem::seat`];
//!   further solves of the steps that need them, again in blocks). After each solve the
//!   contacts the elastic solution puts beyond the Coulomb limit or into tension are counted
//!   (`MechStep::over_coulomb`, `in_tension`; CLI columns) — checked, not corrected: slip and
//!   opening are not followed: the response is elastic and
//!   reversible — valid in the small-strain dense regime the thesis assumes; on the loose
//!   YADE fixture it misses the swelling after breakthrough (tests/oedometer_yade.rs).
//! * `Explicit`: YADE parity — the fluid forces become permanent forces and the explicit
//!   solver runs 1000-iteration rounds until the unbalanced force is below the tolerance
//!   (YADE's "O.run(1000) until unbalancedForce() < 0.01", dem.md §7, §9).
//! * `ActiveSet`: incremental quasi-static equilibrium that follows the contact network
//!   (dem.md §15.3, [`super::dem::active_set`]): step k applies the increment F(k) − F(k−1)
//!   to the state left by step k − 1; contacts open, slip (Coulomb, radial return) and form;
//!   loaded rattlers are settled; a step where more than 5 % of the contacts change status (or
//!   the iteration fails) is handed to the explicit solver, started from the quasi-static
//!   state, and the step says so (`MechStep::fallback`). Path-dependent like YADE's run, so it
//!   follows the slip of a loose packing after breakthrough that `QuasiStatic` cannot.
//!
//! Records per step (y is vertical, "11" = yy as in the thesis's ε11):
//! * ε11 = −Δh/h0 (compression positive; h the wall gap, YADE's `eps_yy` of the fixtures);
//! * σ^c: Love–Weber stress with contact-point branches over the reference box volume
//!   (thesis eqs. 6.5–6.6 summed over particles; wall contacts count through their sphere's
//!   branch; tension positive) and its change Δσ^c from the reference;
//! * χ^M = (E·ε11 − Δσ^net_11)/pc (thesis eq. 6.4), with Δσ^net_11 = 0: the top wall's total
//!   stress is held by the servo and p_n = 0 (the NW reservoir is at the reference pressure);
//! * χ^m = −Δσ^c_11/pc (thesis eq. 6.7 with compression-positive σ^c);
//! * χ^m from the first-moment identity (dem.md §11.3): at static equilibrium
//!   Σ_p S_p = Σ_wall contacts f ⊗ x_c + Σ_p F_p ⊗ x_p, so Δσ^c follows from the fluid forces
//!   and the wall reactions alone — the check of issue 14 (equal to 1e-6 in quasi-static mode).
//!
//! Layout: [`protocol`] is the one loop (loads → equilibrium → records) and its checks;
//! [`reference`] the reference state computed once; [`loads`] the load fields of every step,
//! evaluated once; [`solver`] the equilibrium-solver seam, implemented by [`quasi_static`],
//! [`explicit`] and [`active_set`]; [`records`] the measurements of a step; [`windows`] the
//! boundary-free estimators and the fluid-load budget (issue 25).

mod active_set;
mod explicit;
mod loads;
mod protocol;
mod quasi_static;
mod reciprocity;
mod records;
mod reference;
mod solver;
pub mod windows;

pub use loads::{
    loaded_chain_spheres, BridgeForces, ExtraLoads, FunicularForces, LoadField, StepBridges,
};
pub use protocol::{run, run_loaded, LoadedRun};
pub use reciprocity::Reciprocal;
pub use reference::LayerGrid;
pub use windows::{LoadBudget, WindowStep};

use super::dem::{DemError, DemState, ExplicitParams, V3};
use super::{ForceError, ForceOptions};
use nalgebra::Matrix3;

/// Index of the servo-controlled top wall (y_max).
pub const TOP: usize = 3;
/// Vertical axis.
const Y: usize = 1;

/// Mechanical equilibrium solver of each step.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    serde::Deserialize,
    clap::ValueEnum,
    serde::Serialize,
)]
#[serde(rename_all = "kebab-case")]
pub enum MechSolver {
    /// Quasi-static unless the fluid loads fall on more than `auto_chain_fraction` of the
    /// spheres as loaded chain spheres (one or two contacts; [`loaded_chain_spheres`]), where
    /// the elastic response is known to miss the rearrangement: then explicit. The run records
    /// the solver used.
    #[default]
    Auto,
    /// Linear elastic response of the frozen contact network (sparse Cholesky).
    QuasiStatic,
    /// YADE-parity explicit DEM, 1000-iteration rounds to the unbalanced-force tolerance.
    Explicit,
    /// Incremental quasi-static steps with contact opening, Coulomb slip and new contacts
    /// (`dem::active_set`), a step falling back to the explicit solver where the contact
    /// network changes too much (issue 13 Deliver 3; the per-step solver is recorded).
    ActiveSet,
}

impl MechSolver {
    pub fn name(self) -> &'static str {
        match self {
            MechSolver::Auto => "auto",
            MechSolver::QuasiStatic => "quasi-static",
            MechSolver::Explicit => "explicit",
            MechSolver::ActiveSet => "active-set",
        }
    }
}

/// Options of a coupled run.
#[derive(Debug, Clone)]
pub struct OedometerOptions {
    pub solver: MechSolver,
    /// Fluid-force options (fluid area of the interfacial term).
    pub forces: ForceOptions,
    /// NW pressure p_n (Pa); the W reservoir is at p_n − pc.
    pub p_n: f64,
    /// Relative change of the top stress used to measure the oedometric modulus E of χ^M.
    pub modulus_increment: f64,
    /// Explicit solver: parameters, unbalanced-force tolerance, iterations per round, cap per
    /// step and settling iterations before the reference is taken.
    pub explicit: ExplicitParams,
    pub unb_tol: f64,
    pub chunk: u64,
    pub max_iter: u64,
    pub settle: u64,
    /// Layers along y for the local stresses (thesis §6.4: 10), over the network's box.
    pub layers: usize,
    /// `Auto`: the largest fraction of the spheres that may be loaded chain spheres for the
    /// quasi-static solver to be used (above it: explicit). 1 %, set after seeing the data
    /// (session 10; BENCHMARKS.md design record §11): loose states have 1.9–2.3 % (YADE's 1000-sphere
    /// state 23, its quasi-static ε11 off the explicit one by 0.49 of max ε11 after
    /// breakthrough; two of ours 19 and 22, off by 0.057 and 0.097); dense REFD states 0–0.4 %
    /// at 1000–40,000 spheres, off by 0.009–0.036 where measured.
    pub auto_chain_fraction: f64,
}

impl Default for OedometerOptions {
    fn default() -> Self {
        Self {
            solver: MechSolver::Auto,
            forces: ForceOptions::default(),
            p_n: 0.0,
            modulus_increment: 0.01,
            explicit: ExplicitParams {
                max_vel: 10.0,
                ..Default::default()
            },
            unb_tol: 0.01,
            chunk: 1000,
            max_iter: 100_000,
            settle: 1000,
            layers: 10,
            auto_chain_fraction: 0.01,
        }
    }
}

/// One row of the mechanical curve (after the step's equilibrium).
#[derive(Debug, Clone, PartialEq)]
pub struct MechStep {
    pub step: usize,
    /// Imposed capillary pressure (Pa) and p̄c = pc·D̄/γ (D̄ number-mean diameter).
    pub pc: f64,
    pub pc_norm: f64,
    /// ε11 = −Δh/h0, compression positive.
    pub eps11: f64,
    /// Love–Weber contact stress over the reference box volume (tension positive), Pa.
    pub sigma_c: Matrix3<f64>,
    /// Stress on the top wall n·F/A (tension positive; contact + fluid), Pa.
    pub top_stress: f64,
    /// χ^M (eq. 6.4), χ^m (eq. 6.7) and χ^m from the first-moment identity.
    pub chi_macro: f64,
    pub chi_micro: f64,
    pub chi_micro_identity: f64,
    /// Explicit: YADE's unbalanced force after the step. Quasi-static: the largest net force
    /// left on a sphere over the largest fluid force on one (≈ 1e-10 when every load is
    /// carried; larger when a sphere could not be seated).
    pub unbalanced: f64,
    /// Iterations (explicit) or solves (quasi-static) of the step.
    pub iterations: u64,
    /// Quasi-static: spheres whose load was seated on three neighbours ([`Seats`]) and spheres
    /// that could not be seated (their residual stays unbalanced).
    pub seated: usize,
    pub unseated: usize,
    /// Active set: the step was handed to the explicit solver (too many contacts changed
    /// status, a loaded rattler could not be settled, or the iteration did not converge).
    pub fallback: bool,
    /// Quasi-static (elastic) solution checked after the solve (issue 13 Deliver 3): contacts
    /// whose shear force exceeds the Coulomb limit tan φ·Fn (thesis eq. 3.30) and contacts
    /// pulled into tension (Fn < 0), which the elastic response does not correct; where these
    /// are many the `active-set` or `explicit` solver is the one to use. 0 for those solvers
    /// (they satisfy both by construction).
    pub over_coulomb: usize,
    pub in_tension: usize,
    /// Total fluid force on the spheres (N).
    pub fluid_sum: V3,
    /// The interior windows' records ([`windows`]; k = 1, 2, 3 mean diameters left out).
    pub windows: Vec<WindowStep>,
    /// The shares of s·A of the step's vertical fluid forces ([`LoadBudget`]).
    pub budget: LoadBudget,
    /// χ^M by reciprocity, its affine and non-affine parts (quasi-static; NaN otherwise).
    pub reciprocal: Reciprocal,
    /// Per layer (0 = bottom): Δσ^c_11 = Σ_{p in layer} ΔS_p,yy / Σ_{p in layer} V_p (Pa,
    /// tension positive; S_p = Σ_c f ⊗ (x_c − x_p), eq. 6.5, V_p the power-cell volume).
    pub layer_dsig_yy: Vec<f64>,
}

impl MechStep {
    /// The solver that produced this step: the run's, or "explicit-fallback" for an
    /// active-set step handed to the explicit solver.
    pub fn solver_name(&self, run: MechSolver) -> &'static str {
        if self.fallback {
            "explicit-fallback"
        } else {
            run.name()
        }
    }
}

/// A coupled run: the reference and one row per schedule step.
#[derive(Debug, Clone)]
pub struct OedometerRun {
    /// The solver that ran (never `Auto`) and the one asked for.
    pub solver: MechSolver,
    pub requested: MechSolver,
    /// Loaded chain spheres of the run ([`loaded_chain_spheres`]): the diagnostic of `Auto`,
    /// computed for every solver.
    pub loaded_chains: usize,
    /// Oedometric modulus measured on the reference state (Pa), as `modulus_increment`
    /// describes: E = Δσ_11/Δε_11 for a small increase of the top compression.
    pub e_oed: f64,
    /// The same from a decrease of the top compression by the same fraction (unloading), and
    /// from the saturated branch (issue 25, Deliver 2: E_sat = Σ pc²/Σ pc·ε11 over the steps
    /// before the first entry; χ^M with it is 1 on that branch by construction).
    pub e_oed_unload: f64,
    pub e_oed_sat: f64,
    /// Reference top stress (Pa, tension positive), height and box volume.
    pub sigma0: f64,
    pub h0: f64,
    pub volume: f64,
    /// Reference Love–Weber stress (Pa, tension positive).
    pub sigma_c0: Matrix3<f64>,
    /// Box porosity of the given state (its spheres in the box of its walls).
    pub porosity: f64,
    /// The layers of `MechStep::layer_dsig_yy`: lower bound y0, thickness dy, cell volumes.
    pub layers: LayerGrid,
    /// The interior windows ([`windows`]) and their moduli.
    pub windows: Vec<WindowRun>,
    pub steps: Vec<MechStep>,
}

/// An interior window of a run: its bounds, volume and moduli (issue 25, Deliver 1–2).
#[derive(Debug, Clone, PartialEq)]
pub struct WindowRun {
    pub k: u32,
    pub y_lo: f64,
    pub y_hi: f64,
    /// Σ of its spheres' power-cell volumes (m³).
    pub volume: f64,
    /// E_k from the loading probe (−Δσ^c_k/ε_k) and from the saturated branch (Pa).
    pub e_oed: f64,
    pub e_oed_sat: f64,
}

/// Errors of a coupled run.
#[derive(Debug, thiserror::Error)]
pub enum OedometerError {
    #[error(transparent)]
    Dem(#[from] DemError),
    #[error(transparent)]
    Forces(#[from] ForceError),
    #[error(transparent)]
    Drainage(#[from] crate::drainage::DrainageError),
    #[error("the DEM state has {state} spheres but the network has {network}")]
    Mismatch { state: usize, network: usize },
    #[error("invalid oedometer option {field} = {value}: {reason}")]
    Invalid {
        field: &'static str,
        value: String,
        reason: &'static str,
    },
}

/// The packing of a DEM state: its spheres inside the box of its six walls.
pub fn packing_of(state: &DemState) -> crate::packing::Packing {
    let w = &state.walls;
    crate::packing::Packing {
        bbox: crate::packing::Aabb {
            min: [w[0].pos, w[2].pos, w[4].pos],
            max: [w[1].pos, w[3].pos, w[5].pos],
        },
        centers: state.spheres.pos.iter().map(|p| [p.x, p.y, p.z]).collect(),
        radii: state.spheres.radius.clone(),
    }
}

/// The thesis script's schedule (YADE example drainage-2PFV-Yuan_and_Chareyre_2017.py; the
/// fixtures' oedometer run): pg_k = 1e-5 + 0.1·k for k < `steps`, pc = pg·γ/d_script with the
/// script's `meanDiameter` d_script = (r_max + r_min)/2 (a mean of two radii, 0.709× the
/// number-mean diameter of its packing).
pub fn script_schedule(radii: &[f64], gamma: f64, steps: usize) -> Vec<f64> {
    let rmax = radii.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let rmin = radii.iter().cloned().fold(f64::INFINITY, f64::min);
    let d = 0.5 * (rmax + rmin);
    (0..steps)
        .map(|k| (1e-5 + 0.1 * k as f64) * gamma / d)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::records::elastic_violations;
    use super::*;
    use crate::mechanics::dem::Contact;

    /// A contact along y carrying Fn = 100 N and Fs = 50 N (tan 30° · 100 = 57.7 N limit).
    fn contact() -> Contact {
        Contact {
            id1: 6,
            id2: 7,
            kn: 1e6,
            ks: 4e5,
            tan_phi: 30f64.to_radians().tan(),
            normal: V3::y(),
            delta: 1e-4,
            point: V3::zeros(),
            fn_: V3::new(0.0, 100.0, 0.0),
            fs: V3::new(50.0, 0.0, 0.0),
        }
    }

    #[test]
    fn elastic_violations_count_coulomb_excess_and_tension() {
        let c = [contact()];
        // Within the limit: 55 N of shear on 100 N normal.
        assert_eq!(elastic_violations(&c, &[V3::new(5.0, 0.0, 0.0)]), (0, 0));
        // Beyond it: 60 N > 57.7 N.
        assert_eq!(elastic_violations(&c, &[V3::new(10.0, 0.0, 0.0)]), (1, 0));
        // Less normal force lowers the limit: 50 N of shear on 80 N (limit 46.2 N).
        assert_eq!(elastic_violations(&c, &[V3::new(0.0, -20.0, 0.0)]), (1, 0));
        // Pulled apart: tension, counted once.
        assert_eq!(elastic_violations(&c, &[V3::new(0.0, -150.0, 0.0)]), (0, 1));
        // The shear direction does not matter (|Fs| is compared).
        assert_eq!(elastic_violations(&c, &[V3::new(-110.0, 0.0, 0.0)]), (1, 0));
    }

    /// Sphere k of a 5-sphere state with contacts (a, b) between body ids.
    fn state_with(contacts: &[(u32, u32)]) -> DemState {
        let m = crate::mechanics::dem::Material {
            young: 1e8,
            ks_kn: 0.4,
            friction_deg: 30.0,
            density: 2600.0,
        };
        let mut st = DemState::new_box([0.0; 3], [10.0; 3], m, m);
        for k in 0..5 {
            st.spheres
                .push(V3::new(1.0 + 2.0 * k as f64, 5.0, 5.0), 1.0, 2600.0);
        }
        st.contacts = contacts
            .iter()
            .map(|&(id1, id2)| Contact {
                id1,
                id2,
                ..contact()
            })
            .collect();
        st
    }

    #[test]
    fn loaded_chain_spheres_count_one_and_two_contact_spheres_with_a_load() {
        // Sphere 0 (id 6): wall 0 + sphere 1 → 2 contacts; sphere 1: 2 (0, 2); sphere 2: 3
        // (1, 3, wall 2); sphere 3: 1 (2); sphere 4: none (a rattler).
        let st = state_with(&[(0, 6), (6, 7), (7, 8), (2, 8), (8, 9)]);
        let all = [1.0; 5];
        // Chains 0, 1 and 3; not the three-contact sphere 2, not the rattler 4.
        assert_eq!(loaded_chain_spheres(&st, &all), 3);
        // An unloaded chain sphere does not count, nor one at rounding level (1e-9 < 1e-7).
        assert_eq!(loaded_chain_spheres(&st, &[1.0, 0.0, 1.0, 1e-9, 1.0]), 1);
        // No load at all: nothing to count.
        assert_eq!(loaded_chain_spheres(&st, &[0.0; 5]), 0);
    }
}
