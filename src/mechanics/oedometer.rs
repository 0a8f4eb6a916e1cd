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

use super::dem::active_set::{ActiveSet, ActiveSetParams, Load, SolverUsed};
use super::dem::quasi_static::{Increment, QuasiStatic};
use super::dem::seat::{residuals, Seat, Seats};
use super::dem::stiffness::FactorOrdering;
use super::dem::stress::contact_moment;
use super::dem::{DemError, DemState, Explicit, ExplicitParams, WallControl, N_WALLS, V3};
use super::{for_each_step, ForceError, ForceOptions, ForceVectors};
use crate::drainage::Events;
use crate::network::PoreNetwork;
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
    /// (session 10; ARCHITECTURE.md §11): loose states have 1.9–2.3 % (YADE's 1000-sphere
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
    /// Reference top stress (Pa, tension positive), height and box volume.
    pub sigma0: f64,
    pub h0: f64,
    pub volume: f64,
    /// Reference Love–Weber stress (Pa, tension positive).
    pub sigma_c0: Matrix3<f64>,
    /// The layers of `MechStep::layer_dsig_yy`: lower bound y0, thickness dy, cell volumes.
    pub layers: LayerGrid,
    pub steps: Vec<MechStep>,
}

/// Equal layers along y over [y0, y0 + n·dy) (the network's box, as `observe::layers`).
#[derive(Debug, Clone, PartialEq)]
pub struct LayerGrid {
    pub n: usize,
    pub y0: f64,
    pub dy: f64,
    /// V_σ* of each layer (eq. 6.5): Σ of the power-cell volumes of the spheres whose centre is
    /// in the layer (`network::power_cells`; the layers' volumes add up to the network box).
    pub volumes: Vec<f64>,
}

impl LayerGrid {
    fn new(network: &PoreNetwork, state: &DemState, n: usize) -> Self {
        let y0 = network.bbox.min[Y];
        let dy = (network.bbox.max[Y] - y0) / n as f64;
        let mut g = LayerGrid {
            n,
            y0,
            dy,
            volumes: vec![0.0; n],
        };
        let cells = crate::network::power_cells::power_cell_volumes(network, &packing_of(state));
        for (v, x) in cells.iter().zip(&state.spheres.pos) {
            let k = g.of(x.y);
            g.volumes[k] += v;
        }
        g
    }
    /// Layer of a height (clamped to the first and last layer).
    pub fn of(&self, y: f64) -> usize {
        let f = ((y - self.y0) / self.dy).floor();
        if f.is_nan() || f < 0.0 {
            0
        } else {
            (f as usize).min(self.n - 1)
        }
    }
    /// Σ per layer of per-sphere yy moments over the layer's power-cell volume (eq. 6.5–6.6:
    /// the volume-weighted mean of σ*_yy of the layer's spheres).
    fn stress(&self, moment_yy: &[f64], pos: &[V3]) -> Vec<f64> {
        let mut out = vec![0.0; self.n];
        for (m, x) in moment_yy.iter().zip(pos) {
            out[self.of(x.y)] += m;
        }
        out.iter()
            .zip(&self.volumes)
            .map(|(m, v)| if *v > 0.0 { m / v } else { f64::NAN })
            .collect()
    }
}

/// Per-sphere yy component of S_p = Σ_c f ⊗ (x_c − x_p) (eq. 6.5 numerator) for contact
/// forces `force` (on body 2) of `contacts` at positions `pos`.
fn moments_yy<'a>(
    contacts: impl Iterator<Item = (&'a super::dem::Contact, V3)>,
    pos: &[V3],
) -> Vec<f64> {
    let mut m = vec![0.0; pos.len()];
    for (c, f) in contacts {
        let k2 = c.id2 as usize - N_WALLS;
        m[k2] += f.y * (c.point.y - pos[k2].y);
        if (c.id1 as usize) >= N_WALLS {
            let k1 = c.id1 as usize - N_WALLS;
            m[k1] -= f.y * (c.point.y - pos[k1].y);
        }
    }
    m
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

/// Δσ^c · V from the first-moment identity (dem.md §11.3): wall-contact force changes at the
/// contact points plus the fluid forces at the sphere centres (reference geometry).
fn identity_moment(
    wall_dforce: impl Iterator<Item = (V3, V3)>,
    fluid: &[[f64; 3]],
    pos: &[V3],
) -> Matrix3<f64> {
    let mut m = Matrix3::zeros();
    for (df, x) in wall_dforce {
        m += df * x.transpose();
    }
    for (f, x) in fluid[N_WALLS..].iter().zip(pos) {
        m += V3::new(f[0], f[1], f[2]) * x.transpose();
    }
    m
}

/// Runs the oedometer drainage of `state` on `network` with the drainage `events`
/// (module docs). The fluid forces of the whole schedule are computed first (incrementally).
pub fn run(
    state: &DemState,
    network: &PoreNetwork,
    events: &Events,
    opts: &OedometerOptions,
) -> Result<OedometerRun, OedometerError> {
    run_loaded(state, network, events, opts, &ExtraLoads::default()).map(|r| r.run)
}

/// Loads beside the funicular fluid forces (issue 15, thesis eq. 7.7: F = F^fun + F^pen).
#[derive(Debug, Clone, Default)]
pub struct ExtraLoads {
    /// Leave out the funicular (2PFV) forces (the "Pen" model).
    pub no_funicular: bool,
    /// Pendular bridges of every step.
    pub bridges: Option<StepBridges>,
}

/// The live bridges of every step and how the solvers evaluate their forces: the quasi-static
/// solver at the reference gaps (one-way coupling on the frozen network, as the fluid forces;
/// the bridge stiffness dF/dD ~ F/D_rupt ~ 1–10 N/m is 10⁻⁴ of the contact stiffness, so the
/// linear response does not see it); the explicit solver, with `tables`, at the current gaps
/// every iteration (`pendular::bank`; constant volume or the step's pc), bridges whose curve
/// leaves the tables keeping their reference force.
#[derive(Debug, Clone)]
pub struct StepBridges {
    /// Live bridges after each step (schedule order; sphere indices of the state).
    pub steps: Vec<Vec<crate::pendular::cycle::LiveBridge>>,
    pub tables: Option<std::sync::Arc<crate::pendular::table::BridgeTables>>,
    /// Constant-volume bridges (eq. 7.6; Fun+Pen with trapping), else the reservoir pc (eq. 7.5).
    pub constant_volume: bool,
    /// γ (N/m).
    pub gamma: f64,
}

/// A run with its funicular fluid stress.
#[derive(Debug, Clone)]
pub struct LoadedRun {
    pub run: OedometerRun,
    /// σ^fun per step (Pa; research/dem.md §12.5, decision D13): the first moment of the
    /// funicular forces, −(1/V)(Σ_p x_p ⊗ F_p + Σ_w x_w ⊗ F_w), x_w the centre of wall w's
    /// face of the box, V the box volume; pc·I for a uniform suction in a box (divergence
    /// theorem with centre-applied sphere forces). Zero without funicular forces.
    pub sigma_fun: Vec<Matrix3<f64>>,
}

/// σ^fun of one step's fluid forces (bodies in vertex order: walls 0–5, then spheres).
fn fluid_stress(state: &DemState, f: &[[f64; 3]]) -> Matrix3<f64> {
    let w = &state.walls;
    let centre = V3::new(
        0.5 * (w[0].pos + w[1].pos),
        0.5 * (w[2].pos + w[3].pos),
        0.5 * (w[4].pos + w[5].pos),
    );
    let mut m = Matrix3::zeros();
    for (k, fw) in f[..N_WALLS].iter().enumerate() {
        let mut x = centre;
        x[w[k].axis] = w[k].pos;
        m += x * V3::new(fw[0], fw[1], fw[2]).transpose();
    }
    for (fp, x) in f[N_WALLS..].iter().zip(&state.spheres.pos) {
        m += x * V3::new(fp[0], fp[1], fp[2]).transpose();
    }
    -m / state.box_volume()
}

/// [`run`] with extra loads (module docs; issue 15).
pub fn run_loaded(
    state: &DemState,
    network: &PoreNetwork,
    events: &Events,
    opts: &OedometerOptions,
    extra: &ExtraLoads,
) -> Result<LoadedRun, OedometerError> {
    let n = state.spheres.len();
    if network.n_spheres != n {
        return Err(OedometerError::Mismatch {
            state: n,
            network: network.n_spheres,
        });
    }
    let inc = opts.modulus_increment;
    if !(inc.is_finite() && inc > 0.0 && inc < 0.5) {
        return Err(OedometerError::Invalid {
            field: "modulus_increment",
            value: format!("{inc}"),
            reason: "a small positive fraction of the top stress (e.g. 0.01)",
        });
    }
    let centers: Vec<[f64; 3]> = state.spheres.pos.iter().map(|p| [p.x, p.y, p.z]).collect();
    let fv = ForceVectors::new(network, &centers, &state.spheres.radius, opts.forces)?;
    // Fluid forces of every step (bodies in vertex order: walls 0–5, then sphere k = 6 + k).
    let mut fluid: Vec<Vec<[f64; 3]>> = Vec::with_capacity(events.schedule.pc.len());
    for_each_step(&fv, network, events, opts.p_n, |_, f| {
        fluid.push(f.to_vec())
    })?;
    if opts.layers == 0 {
        return Err(OedometerError::Invalid {
            field: "layers",
            value: "0".into(),
            reason: "at least one layer",
        });
    }
    let n_steps = fluid.len();
    let bridges = extra.bridges.as_ref();
    if let Some(b) = bridges {
        if b.steps.len() != n_steps {
            return Err(OedometerError::Invalid {
                field: "bridges.steps",
                value: format!("{} steps", b.steps.len()),
                reason: "one bridge list per schedule step",
            });
        }
        if let Some(x) = b
            .steps
            .iter()
            .flatten()
            .find(|x| x.i.max(x.j) >= n || x.i == x.j)
        {
            return Err(OedometerError::Invalid {
                field: "bridges.steps",
                value: format!("bridge ({}, {})", x.i, x.j),
                reason: "two distinct spheres of the state",
            });
        }
    }
    let packing = packing_of(state);
    let loaded_chains = loaded_chain_spheres(state, &load_maxima(&fluid, &packing, extra));
    let solver = match opts.solver {
        MechSolver::Auto if loaded_chains as f64 > opts.auto_chain_fraction * n as f64 => {
            MechSolver::Explicit
        }
        MechSolver::Auto => MechSolver::QuasiStatic,
        s => s,
    };
    // The explicit solver evaluates the bridges itself when it has their curves.
    let in_solver = solver == MechSolver::Explicit && bridges.is_some_and(|b| b.tables.is_some());
    let mut sigma_fun = Vec::with_capacity(n_steps);
    for (k, f) in fluid.iter_mut().enumerate() {
        if extra.no_funicular {
            f.iter_mut().for_each(|v| *v = [0.0; 3]);
        }
        sigma_fun.push(fluid_stress(state, f));
        if let (Some(b), false) = (bridges, in_solver) {
            let e = crate::pendular::cycle::sphere_forces(&packing, &b.steps[k]);
            for (v, x) in f[N_WALLS..].iter_mut().zip(&e) {
                for a in 0..3 {
                    v[a] += x[a];
                }
            }
        }
    }
    let grid = LayerGrid::new(network, state, opts.layers);
    let mut run = match solver {
        MechSolver::QuasiStatic | MechSolver::Auto => {
            quasi_static(state, events, &fluid, inc, grid)
        }
        MechSolver::ActiveSet => active_set(state, events, &fluid, opts, grid),
        MechSolver::Explicit => explicit(
            state,
            events,
            &fluid,
            opts,
            grid,
            bridges.filter(|_| in_solver),
        ),
    }?;
    run.requested = opts.solver;
    run.loaded_chains = loaded_chains;
    Ok(LoadedRun { run, sigma_fun })
}

/// Largest load on each sphere over the steps: the funicular forces (unless left out) plus the
/// bridge forces at the reference gaps — what either solver applies.
fn load_maxima(
    fluid: &[Vec<[f64; 3]>],
    packing: &crate::packing::Packing,
    extra: &ExtraLoads,
) -> Vec<f64> {
    let n = packing.len();
    let mut max = vec![0.0f64; n];
    for (k, f) in fluid.iter().enumerate() {
        let b = extra
            .bridges
            .as_ref()
            .map(|b| crate::pendular::cycle::sphere_forces(packing, &b.steps[k]));
        for (j, m) in max.iter_mut().enumerate() {
            let mut v = if extra.no_funicular {
                V3::zeros()
            } else {
                v3(&f[N_WALLS + j])
            };
            if let Some(b) = &b {
                v += v3(&b[j]);
            }
            *m = m.max(v.norm());
        }
    }
    max
}

/// Relative load below which a sphere counts as unloaded (rounding-level forces inside one
/// saturated region; as `ActiveSetParams::rattler_load_tol`).
const CHAIN_LOAD_TOL: f64 = 1e-7;

/// Loaded chain spheres: spheres with one or two contacts in the reference state (links of a
/// force chain, or dangling) whose largest load over the steps exceeds `CHAIN_LOAD_TOL` of the
/// largest sphere load. On such spheres the elastic response of the frozen network does not
/// hold. Measured on YADE's loose 1000-sphere state (tests/oedometer_yade.rs, session 10): its
/// 23 two-contact spheres (all loaded at some step) carry chain forces of 1e3–3e5 N, move by up to
/// 0.35·r in the explicit run, and drive the swelling after breakthrough: the explicit run
/// without their fluid forces follows the elastic curve (ε11 +5.8e-7 against −3.2e-7 at
/// step 60; the quasi-static +6.3e-7), while leaving out the loads on the 158 rattlers or the
/// 76 three-contact spheres does not remove it. Rattlers (no contact) are not counted: their
/// load is seated ([`super::dem::seat`]) as in the explicit run.
pub fn loaded_chain_spheres(state: &DemState, load_max: &[f64]) -> usize {
    let n = state.spheres.len();
    let mut contacts = vec![0u32; n];
    for c in &state.contacts {
        for id in [c.id1, c.id2] {
            if let Some(k) = (id as usize).checked_sub(N_WALLS) {
                contacts[k] += 1;
            }
        }
    }
    let top = load_max.iter().copied().fold(0.0, f64::max);
    contacts
        .iter()
        .zip(load_max)
        .filter(|(&c, &f)| (1..=2).contains(&c) && f > CHAIN_LOAD_TOL * top)
        .count()
}

fn chi(pc: f64, e_oed: f64, eps: f64, dsig_c: f64, dsig_id: f64) -> (f64, f64, f64) {
    // eq. 6.4 (Δσ^net_11 = 0, module docs) and eq. 6.7 (compression positive)
    (e_oed * eps / pc, -dsig_c / pc, -dsig_id / pc)
}

fn quasi_static(
    state: &DemState,
    events: &Events,
    fluid: &[Vec<[f64; 3]>],
    modulus_increment: f64,
    grid: LayerGrid,
) -> Result<OedometerRun, OedometerError> {
    let n = state.spheres.len();
    let qs = QuasiStatic::new(state, Some(TOP))?;
    let h0 = state.box_size()[Y];
    let volume = state.box_volume();
    let area = state.wall_area(TOP);
    let sig0 = top_stress_of(state);
    let sigma_c0 = contact_moment(state.contacts.iter(), &state.spheres) / volume;
    // E from a small increase of the top compression: the load on the wall DOF (along +y) is
    // Δσ·A for a goal change Δσ (tension positive; dem.md §8.3).
    let dsig = sig0 * modulus_increment;
    let probe = qs.solve(&vec![V3::zeros(); n], dsig * area);
    let e_oed = -dsig / (-probe.du_wall / h0);
    let seats = Seats::new(state, seat_skin(state));
    let mut steps = Vec::with_capacity(fluid.len());
    // The steps are solved BATCH at a time (one block solve per seating round).
    let mut solved = Vec::new();
    for (k, f) in fluid.iter().enumerate() {
        if k % BATCH == 0 {
            let loads = fluid[k..(k + BATCH).min(fluid.len())]
                .iter()
                .map(|f| {
                    let df: Vec<V3> = f[N_WALLS..]
                        .iter()
                        .map(|v| V3::new(v[0], v[1], v[2]))
                        .collect();
                    (df, f[TOP][Y])
                })
                .collect();
            solved = solve_seated(&qs, state, &seats, loads)
                .into_iter()
                .rev()
                .collect();
        }
        let seated = solved.pop().expect("a solution per step of the batch");
        let sol = &seated.sol;
        let eps = -sol.du_wall / h0;
        let (over_coulomb, in_tension) = elastic_violations(&state.contacts, &sol.dforce);
        // Δσ^c from the contact force changes on the reference geometry (eqs. 6.5–6.6 summed:
        // Σ f ⊗ (x_c − x_p)), seat contacts included.
        let mut dm = Matrix3::zeros();
        let mut wall_df = Vec::new();
        for (c, d) in state.contacts.iter().zip(&sol.dforce) {
            let k2 = c.id2 as usize - N_WALLS;
            dm += d * (c.point - state.spheres.pos[k2]).transpose();
            if (c.id1 as usize) >= N_WALLS {
                let k1 = c.id1 as usize - N_WALLS;
                dm -= d * (c.point - state.spheres.pos[k1]).transpose();
            } else {
                // force on the sphere from the wall contact
                wall_df.push((*d, c.point));
            }
        }
        let pos = &state.spheres.pos;
        let mut m_yy = moments_yy(state.contacts.iter().zip(sol.dforce.iter().copied()), pos);
        for st in &seated.seats {
            let f_body = st.lambda * st.normal;
            m_yy[st.sphere] -= f_body.y * (st.point.y - pos[st.sphere].y);
            if (st.body as usize) >= N_WALLS {
                let j = st.body as usize - N_WALLS;
                m_yy[j] += f_body.y * (st.point.y - pos[j].y);
            }
        }
        let layer_dsig_yy = grid.stress(&m_yy, pos);
        for st in &seated.seats {
            let xp = state.spheres.pos[st.sphere];
            let f_body = st.lambda * st.normal; // on the seat body; −f_body on the sphere
            if (st.body as usize) < N_WALLS {
                dm -= f_body * (st.point - xp).transpose();
                wall_df.push((-f_body, st.point));
            } else {
                let xj = state.spheres.pos[st.body as usize - N_WALLS];
                dm += f_body * (xp - xj).transpose();
            }
        }
        let dsig_c = dm / volume;
        let dsig_id = identity_moment(wall_df.into_iter(), f, &state.spheres.pos) / volume;
        let pc = events.schedule.pc[k];
        let (chi_macro, chi_micro, chi_micro_identity) =
            chi(pc, e_oed, eps, dsig_c[(Y, Y)], dsig_id[(Y, Y)]);
        steps.push(MechStep {
            step: k,
            pc,
            pc_norm: events.schedule.pc_norm[k],
            eps11: eps,
            sigma_c: sigma_c0 + dsig_c,
            top_stress: sig0,
            chi_macro,
            chi_micro,
            chi_micro_identity,
            unbalanced: seated.residual,
            iterations: seated.solves,
            seated: seated.seats.len() / 3,
            unseated: seated.unseated,
            fallback: false,
            over_coulomb,
            in_tension,
            fluid_sum: sum_spheres(f),
            layer_dsig_yy,
        });
    }
    Ok(OedometerRun {
        solver: MechSolver::QuasiStatic,
        requested: MechSolver::QuasiStatic,
        loaded_chains: 0,
        e_oed,
        sigma0: sig0,
        h0,
        volume,
        sigma_c0,
        layers: grid,
        steps,
    })
}

/// Contacts of the elastic solution beyond the Coulomb limit (|Fs| > tan φ·Fn, thesis eq.
/// 3.30, relative slack 1e-9 for contacts sliding at the reference) and in tension (Fn < 0):
/// reference force plus increment, split along the reference normal.
fn elastic_violations(contacts: &[super::dem::Contact], dforce: &[V3]) -> (usize, usize) {
    let (mut over, mut tension) = (0, 0);
    for (c, d) in contacts.iter().zip(dforce) {
        let f = c.fn_ + c.fs + d;
        let fnorm = c.normal.dot(&f);
        if fnorm < 0.0 {
            tension += 1;
        } else if (f - fnorm * c.normal).norm() > c.tan_phi * fnorm * (1.0 + 1e-9) {
            over += 1;
        }
    }
    (over, tension)
}

/// Relative net force below which a sphere counts as carried by the network.
const SEAT_TOL: f64 = 1e-7;
/// Solves with new seats at most this many times per step.
const MAX_SOLVES: u64 = 8;

/// Seat candidates: bodies within a surface gap of three mean radii (the search widens from
/// one mean radius, [`Seats::seat`]).
fn seat_skin(state: &DemState) -> f64 {
    let r = &state.spheres.radius;
    3.0 * r.iter().sum::<f64>() / r.len().max(1) as f64
}

/// An elastic solve with the loads the network cannot carry seated ([`Seats`]).
struct Seated {
    sol: Increment,
    seats: Vec<Seat>,
    residual: f64,
    unseated: usize,
    solves: u64,
}

/// Steps solved together ([`QuasiStatic::solve_batch`]): the block of right-hand sides.
const BATCH: usize = 32;

/// One load of [`solve_seated`] on its way.
struct Job {
    load: Vec<V3>,
    load_w: f64,
    scale: f64,
    flagged: Vec<bool>,
    failed: Vec<bool>,
    seats: Vec<Seat>,
    solves: u64,
}

/// Solves every load (`df` on the spheres, `fw` on the top wall along y); a sphere whose net
/// force after the solve exceeds `SEAT_TOL` of the largest load has that residual moved onto
/// three seats (the seat bodies get +λ n̂, the top wall through its DOF), and the solve is
/// repeated until no new sphere is found (at most `MAX_SOLVES` solves). The loads are
/// independent: each round solves all loads still open as one block, so every load goes
/// through the same sequence of solves as alone (results equal to rounding).
fn solve_seated(
    qs: &QuasiStatic,
    state: &DemState,
    seats: &Seats,
    loads: Vec<(Vec<V3>, f64)>,
) -> Vec<Seated> {
    let n = state.spheres.len();
    let mut jobs: Vec<Job> = loads
        .into_iter()
        .map(|(df, fw)| Job {
            scale: df
                .iter()
                .map(|v| v.norm())
                .fold(0.0, f64::max)
                .max(f64::MIN_POSITIVE),
            load: df,
            load_w: fw,
            flagged: vec![false; n],
            failed: vec![false; n],
            seats: Vec::new(),
            solves: 0,
        })
        .collect();
    let mut out: Vec<Option<Seated>> = jobs.iter().map(|_| None).collect();
    let mut open: Vec<usize> = (0..jobs.len()).collect();
    while !open.is_empty() {
        let sols = {
            let rhs: Vec<(&[V3], f64)> = open
                .iter()
                .map(|&j| (jobs[j].load.as_slice(), jobs[j].load_w))
                .collect();
            qs.solve_batch(&rhs)
        };
        let mut still = Vec::new();
        for (&j, sol) in open.iter().zip(sols) {
            let job = &mut jobs[j];
            job.solves += 1;
            let tol = SEAT_TOL * job.scale;
            let r = residuals(state, &sol, &job.load);
            let mut todo = Vec::new();
            for (p, rp) in r.iter().enumerate() {
                if rp.norm() > tol && !job.failed[p] {
                    job.flagged[p] = true;
                    todo.push(p);
                }
            }
            if todo.is_empty() || job.solves >= MAX_SOLVES {
                let residual = r.iter().map(|v| v.norm()).fold(0.0, f64::max) / job.scale;
                let unseated = r.iter().filter(|v| v.norm() > tol).count();
                out[j] = Some(Seated {
                    sol,
                    seats: std::mem::take(&mut job.seats),
                    residual,
                    unseated,
                    solves: job.solves,
                });
                continue;
            }
            for p in todo {
                // The whole load of a sphere the network cannot hold goes onto its seats (for
                // a rattler that is its residual; for a sphere in a mechanism its residual has
                // torque parts that a force transfer cannot remove).
                let carry = if job.load[p].norm() > 0.0 {
                    job.load[p]
                } else {
                    r[p]
                };
                match seats.seat(state, p, &carry, &job.flagged) {
                    Some(three) => {
                        job.load[p] -= carry;
                        for st in three {
                            let f_body = st.lambda * st.normal;
                            match st.body as usize {
                                b if b == TOP => job.load_w += f_body[Y],
                                b if b < N_WALLS => {} // a fixed wall takes it as a reaction
                                b => job.load[b - N_WALLS] += f_body,
                            }
                            job.seats.push(st);
                        }
                    }
                    None => job.failed[p] = true,
                }
            }
            still.push(j);
        }
        open = still;
    }
    out.into_iter()
        .map(|s| s.expect("every load solved"))
        .collect()
}

/// Top-wall stress of a state from its contacts (inward normal · contact force / area).
fn top_stress_of(state: &DemState) -> f64 {
    let n_in = state.walls[TOP].inward_normal();
    let mut f = V3::zeros();
    for c in state.contacts.iter().filter(|c| c.id1 as usize == TOP) {
        f -= c.fn_ + c.fs; // the contact applies f to the sphere and −f to the wall
    }
    n_in.dot(&f) / state.wall_area(TOP)
}

fn sum_spheres(f: &[[f64; 3]]) -> V3 {
    f[N_WALLS..]
        .iter()
        .fold(V3::zeros(), |a, v| a + V3::new(v[0], v[1], v[2]))
}

fn explicit(
    state: &DemState,
    events: &Events,
    fluid: &[Vec<[f64; 3]>],
    o: &OedometerOptions,
    grid: LayerGrid,
    bridges: Option<&StepBridges>,
) -> Result<OedometerRun, OedometerError> {
    let n = state.spheres.len();
    let mut s = Explicit::new(state.clone(), o.explicit)?;
    let goal = s.wall_stress(TOP);
    for w in 0..N_WALLS {
        s.set_wall_control(w, WallControl::Fixed);
    }
    s.set_wall_control(TOP, WallControl::Stress(goal));
    s.run(o.settle)?;
    let reference = s.snapshot();
    let h0 = reference.box_size()[Y];
    let volume = reference.box_volume();
    let sigma_c0 = contact_moment(reference.contacts.iter(), &reference.spheres) / volume;
    let ref_layers = contact_layers(&grid, &reference, &reference.spheres.pos);
    let sig0 = s.wall_stress(TOP);
    // E on a copy: top goal × (1 + increment), the same number of iterations as one round.
    let e_oed = {
        let mut m = Explicit::new(reference.clone(), o.explicit)?;
        for w in 0..N_WALLS {
            m.set_wall_control(w, WallControl::Fixed);
        }
        m.set_wall_control(TOP, WallControl::Stress(goal * (1.0 + o.modulus_increment)));
        m.relax(o.unb_tol, o.chunk, o.max_iter)?;
        let h1 = m.state().box_size()[Y];
        -(m.wall_stress(TOP) - sig0) / (h0 / h1).ln()
    };
    let mut steps = Vec::with_capacity(fluid.len());
    for (k, f) in fluid.iter().enumerate() {
        // Bridges of the step as gap-dependent pair forces; those outside the tables keep
        // their reference force as a permanent force.
        let mut fixed = vec![V3::zeros(); n];
        if let Some(b) = bridges {
            s.set_bridges(Some(step_bank(
                b,
                k,
                state,
                events.schedule.pc[k],
                &mut fixed,
            )?));
        }
        for (j, v) in f[N_WALLS..].iter().enumerate().take(n) {
            s.set_perm_force(j, V3::new(v[0], v[1], v[2]) + fixed[j]);
        }
        for (w, v) in f[..N_WALLS].iter().enumerate() {
            s.set_wall_perm_force(w, V3::new(v[0], v[1], v[2]));
        }
        let iters = s.relax(o.unb_tol, o.chunk, o.max_iter)?;
        let snap = s.snapshot();
        let h = snap.box_size()[Y];
        let change = state_change(&reference, &ref_layers, &snap, f, &grid, &sigma_c0, volume);
        steps.push(path_step(
            events,
            e_oed,
            change,
            f,
            PathStep {
                k,
                eps: -(h - h0) / h0,
                top_stress: s.wall_stress(TOP),
                unbalanced: s.unbalanced_force(),
                iterations: iters,
                seated: 0,
                fallback: false,
            },
        ));
    }
    Ok(OedometerRun {
        solver: MechSolver::Explicit,
        requested: MechSolver::Explicit,
        loaded_chains: 0,
        e_oed,
        sigma0: sig0,
        h0,
        volume,
        sigma_c0,
        layers: grid,
        steps,
    })
}

/// Force on the body from the step's fluid forces (vertex order: walls 0–5, then spheres).
fn v3(v: &[f64; 3]) -> V3 {
    V3::new(v[0], v[1], v[2])
}

/// [`MechSolver::ActiveSet`] (module docs): incremental quasi-static steps on a copy of the
/// state (lateral walls and bottom fixed, the top wall servoed at its reference stress).
fn active_set(
    state: &DemState,
    events: &Events,
    fluid: &[Vec<[f64; 3]>],
    o: &OedometerOptions,
    grid: LayerGrid,
) -> Result<OedometerRun, OedometerError> {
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
    let mut qs = ActiveSet::new(&s, TOP, params)?;
    let h0 = state.box_size()[Y];
    let volume = state.box_volume();
    let sigma_c0 = contact_moment(state.contacts.iter(), &state.spheres) / volume;
    let ref_layers = contact_layers(&grid, state, &state.spheres.pos);
    // E on a copy: the top goal × (1 + increment) (compression > 0 in the strain).
    let e_oed = {
        let mut probe = s.clone();
        let mut load = Load::zeros(n);
        load.wall_goal = sig0 * o.modulus_increment;
        let rep = qs.step(&mut probe, &load)?;
        -load.wall_goal / rep.strain
    };
    let area = state.wall_area(TOP);
    let n_top = state.walls[TOP].inward_normal();
    let mut prev = vec![[0.0; 3]; N_WALLS + n];
    let mut steps = Vec::with_capacity(fluid.len());
    for (k, f) in fluid.iter().enumerate() {
        let load = Load {
            sphere_force: f[N_WALLS..]
                .iter()
                .zip(&prev[N_WALLS..])
                .map(|(a, b)| v3(a) - v3(b))
                .collect(),
            wall_goal: 0.0,
            wall_force: f[TOP][Y] - prev[TOP][Y],
        };
        prev.clone_from(f);
        let rep = qs.step(&mut s, &load)?;
        let (fallback, iterations, unbalanced) = match rep.solver {
            SolverUsed::QuasiStatic => (false, rep.iterations as u64, rep.residual),
            SolverUsed::ExplicitFallback {
                iterations,
                unbalanced,
                ..
            } => (true, rep.iterations as u64 + iterations, unbalanced),
        };
        let change = state_change(state, &ref_layers, &s, f, &grid, &sigma_c0, volume);
        steps.push(path_step(
            events,
            e_oed,
            change,
            f,
            PathStep {
                k,
                eps: -(s.box_size()[Y] - h0) / h0,
                // contact + fluid force on the wall (as `Explicit::wall_stress`)
                top_stress: top_stress_of(&s) + n_top.dot(&v3(&f[TOP])) / area,
                unbalanced,
                iterations,
                seated: rep.settled,
                fallback,
            },
        ));
    }
    Ok(OedometerRun {
        solver: MechSolver::ActiveSet,
        requested: MechSolver::ActiveSet,
        loaded_chains: 0,
        e_oed,
        sigma0: sig0,
        h0,
        volume,
        sigma_c0,
        layers: grid,
        steps,
    })
}

/// Per-layer contact stress σ^c_11 of `st` (moments at its positions, layers by `layer_pos`).
fn contact_layers(grid: &LayerGrid, st: &DemState, layer_pos: &[V3]) -> Vec<f64> {
    grid.stress(
        &moments_yy(
            st.contacts.iter().map(|c| (c, c.fn_ + c.fs)),
            &st.spheres.pos,
        ),
        layer_pos,
    )
}

/// A path-following step's stresses against the reference (explicit and active-set modes).
struct StateChange {
    sigma_c: Matrix3<f64>,
    dsig_c: Matrix3<f64>,
    layer_dsig_yy: Vec<f64>,
    dsig_id: Matrix3<f64>,
}

/// What a path-following step (explicit, active set) measured besides its stresses.
struct PathStep {
    k: usize,
    eps: f64,
    top_stress: f64,
    unbalanced: f64,
    iterations: u64,
    seated: usize,
    fallback: bool,
}

/// The record of a path-following step: χ^M and χ^m (eqs. 6.4, 6.7) from its strain and
/// stress change.
fn path_step(
    events: &Events,
    e_oed: f64,
    change: StateChange,
    f: &[[f64; 3]],
    p: PathStep,
) -> MechStep {
    let pc = events.schedule.pc[p.k];
    let (chi_macro, chi_micro, chi_micro_identity) = chi(
        pc,
        e_oed,
        p.eps,
        change.dsig_c[(Y, Y)],
        change.dsig_id[(Y, Y)],
    );
    MechStep {
        step: p.k,
        pc,
        pc_norm: events.schedule.pc_norm[p.k],
        eps11: p.eps,
        sigma_c: change.sigma_c,
        top_stress: p.top_stress,
        chi_macro,
        chi_micro,
        chi_micro_identity,
        unbalanced: p.unbalanced,
        iterations: p.iterations,
        seated: p.seated,
        unseated: 0,
        fallback: p.fallback,
        over_coulomb: 0,
        in_tension: 0,
        fluid_sum: sum_spheres(f),
        layer_dsig_yy: change.layer_dsig_yy,
    }
}

/// Love–Weber σ^c of `now` and its change from the reference (eqs. 6.5–6.6); per layer by the
/// reference heights (as the network) with the moments at the current positions; and Δσ^c
/// from the first-moment identity (dem.md §11.3) as a difference from the reference (no
/// permanent forces there): Δ Σ_wall contacts f_{w→s} ⊗ x_c + Σ_p F_p ⊗ x_p.
fn state_change(
    reference: &DemState,
    ref_layers: &[f64],
    now: &DemState,
    f: &[[f64; 3]],
    grid: &LayerGrid,
    sigma_c0: &Matrix3<f64>,
    volume: f64,
) -> StateChange {
    let sigma_c = contact_moment(now.contacts.iter(), &now.spheres) / volume;
    let dsig_c = sigma_c - sigma_c0;
    let layer_dsig_yy = contact_layers(grid, now, &reference.spheres.pos)
        .iter()
        .zip(ref_layers)
        .map(|(a, b)| a - b)
        .collect();
    let wall = |c: &&super::dem::Contact| (c.id1 as usize) < N_WALLS;
    let walls_now = now
        .contacts
        .iter()
        .filter(wall)
        .map(|c| (c.fn_ + c.fs, c.point));
    let walls_ref = reference
        .contacts
        .iter()
        .filter(wall)
        .map(|c| (-(c.fn_ + c.fs), c.point));
    let dsig_id = identity_moment(walls_now.chain(walls_ref), f, &now.spheres.pos) / volume;
    StateChange {
        sigma_c,
        dsig_c,
        layer_dsig_yy,
        dsig_id,
    }
}

/// The bank of step `k`'s bridges for the explicit solver; bridges without a table curve add
/// their reference force (attractive, along the centre line) to `fixed`.
fn step_bank(
    b: &StepBridges,
    k: usize,
    state: &DemState,
    pc: f64,
    fixed: &mut [V3],
) -> Result<crate::pendular::bank::BridgeBank, OedometerError> {
    let mut bank = crate::pendular::bank::BridgeBank::new();
    let Some(t) = b.tables.as_deref() else {
        return Ok(bank);
    };
    let (pos, r) = (&state.spheres.pos, &state.spheres.radius);
    for x in &b.steps[k] {
        let curve = if b.constant_volume {
            t.volume_curve(r[x.i], r[x.j], x.volume, b.gamma)
        } else {
            t.pc_curve(r[x.i], r[x.j], pc, b.gamma)
        };
        match curve {
            Ok(c) => bank
                .push(x.i, x.j, r[x.i] + r[x.j], x.volume, &c)
                .map_err(|e| OedometerError::Invalid {
                    field: "bridges",
                    value: format!("({}, {})", x.i, x.j),
                    reason: if matches!(e, crate::pendular::bank::BankError::Axis { .. }) {
                        "bridge curves from different tables"
                    } else {
                        "not a valid sphere pair"
                    },
                })?,
            Err(_) => {
                let l = pos[x.j] - pos[x.i];
                let d = l / l.norm().max(f64::MIN_POSITIVE) * x.force;
                fixed[x.i] += d;
                fixed[x.j] -= d;
            }
        }
    }
    Ok(bank)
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
