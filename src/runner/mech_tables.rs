//! The mechanics tables of a run (`[mechanics]` studies, issue 14; thesis §4.2, ch. 6): the
//! run's DEM state is drained under oedometer conditions on its frozen network
//! (`mechanics::oedometer`, one-way coupling, thesis §4.1.2) with the drainage events the
//! runner already computed, then
//! * `mech_curves`: per step ε11, σ^c, top stress, χ^M (eq. 6.4), χ^m (eq. 6.7), solver figures;
//! * `mech_layers`: per step × layer local s_w, pc, Δσ^c_11 and χ by eqs. 6.8 and 6.9;
//! * `mech_runs`: per run E_oed, σ0, h0, porosity, coordination, material, solver.
//!
//! The same batches are written by `porestudy oedometer --parquet` ([`curve_and_layer_batches`]).

use crate::drainage::Events;
use crate::mechanics::dem::consolidate::coordination::coordination;
use crate::mechanics::dem::DemState;
use crate::mechanics::local_chi::{local_chi, LocalChi};
use crate::mechanics::oedometer::{
    self, LoadedRun, MechSolver, MechStep, OedometerOptions, OedometerRun,
};
use crate::network::PoreNetwork;
use crate::store::schema::define_table;
use crate::study::schema::MechanicsSection;
use arrow_array::RecordBatch;
use arrow_schema::ArrowError;
use mech_curves as mc;
use mech_layers as ml;
use mech_runs as mr;

pub(crate) use super::tables::Parts;

define_table!(
    /// Coupled oedometer drainage (issue 14), one row per step: the mechanical curve.
    mech_curves, "mech_curves", rows = |s| s.mechanics * s.steps,
    {
        step: U32,
        pc: F64,
        pc_norm: F64,
        sw: F64,
        /// ε11 = −Δh/h0, compression positive.
        eps11: F64,
        /// Love–Weber contact stress over the reference box volume (Pa, tension positive).
        sigma_c_xx: F64,
        sigma_c_yy: F64,
        sigma_c_zz: F64,
        sigma_c_xy: F64,
        sigma_c_xz: F64,
        sigma_c_yz: F64,
        top_stress: F64,
        chi_macro: F64OrNull,
        chi_micro: F64OrNull,
        chi_micro_identity: F64OrNull,
        unbalanced: F64,
        iterations: U64,
        seated: U32,
        unseated: U32,
        solver: Utf8,
        /// Per run (repeated): oedometric modulus (Pa), reference top stress (Pa), porosity.
        e_oed: F64,
        sigma0: F64,
        porosity: F64,
    }
);

define_table!(
    /// Coupled oedometer drainage, one row per (step, layer): local χ (eqs. 6.8–6.9).
    mech_layers, "mech_layers", rows = |s| s.mechanics * s.steps * s.mech_layers,
    {
        step: U32,
        layer: U32,
        y_lo: F64,
        y_hi: F64,
        sw: F64OrNull,
        pc: F64,
        pc_local: F64OrNull,
        dsig_c_yy: F64,
        chi_pc: F64OrNull,
        chi_pc_local: F64OrNull,
    }
);

define_table!(
    /// Coupled oedometer drainage, one row per run: the consolidated state and its response.
    mech_runs, "mech_runs", rows = |s| s.mechanics,
    {
        n_spheres: U64,
        /// Oedometric modulus measured by a small top-stress increment before drainage (Pa).
        e_oed: F64,
        /// Top-wall stress of the consolidated state (Pa, compression positive).
        sigma0: F64,
        /// Sample height h0 (m) and box volume V (m³) between the walls.
        h0: F64,
        volume: F64,
        /// Box porosity of the DEM state (walls' box).
        porosity: F64,
        /// Coordination Z = 2C/N, mechanical Z_m, rattler fraction (YADE definitions,
        /// mechanics::dem::consolidate::coordination).
        z: F64,
        z_mechanical: F64,
        rattler_fraction: F64,
        sphere_contacts: U64,
        wall_contacts: U64,
        /// Contact law of the state: E (Pa), ks/kn, friction (degrees).
        young: F64,
        ks_kn: F64,
        friction_deg: F64,
        solver: Utf8,
        /// Steps whose equilibrium fell back or left loads unseated (quasi-static), or did not
        /// reach the tolerance (explicit).
        steps_unseated: U32,
    }
);

/// Tables of the coupled oedometer run (`[mechanics]` studies; `porestudy oedometer --parquet`
/// writes the first two).
pub const MECHANICS: [&crate::store::schema::TableDef; 3] = [&mc::TABLE, &ml::TABLE, &mr::TABLE];

/// Oedometer options of a `[mechanics]` section.
pub fn oedometer_options(m: &MechanicsSection) -> OedometerOptions {
    let mut o = OedometerOptions {
        solver: m.solver,
        unb_tol: m.unb_tol,
        modulus_increment: m.modulus_increment,
        layers: m.layers as usize,
        ..Default::default()
    };
    o.explicit.damping = m.damping;
    o
}

/// The three mechanics batches of one run.
pub(crate) fn mech_tables(
    rid: &str,
    state: &DemState,
    net: &PoreNetwork,
    events: &Events,
    sw: &[f64],
    m: &MechanicsSection,
) -> Result<(Parts, LoadedRun), super::RunError> {
    use super::RunError::{Mechanics, MechanicsTable};
    let lr = oedometer::run_loaded(
        state,
        net,
        events,
        &oedometer_options(m),
        &Default::default(),
    )
    .map_err(Mechanics)?;
    let r = &lr.run;
    let lc = local_chi(net, events, r).map_err(Mechanics)?;
    let (curves, layers) =
        curve_and_layer_batches(rid, r, sw, &lc, r.porosity).map_err(MechanicsTable)?;
    let runs = runs_batch(rid, state, r, r.porosity, m.unb_tol).map_err(MechanicsTable)?;
    Ok((
        vec![
            (&mc::TABLE, curves),
            (&ml::TABLE, layers),
            (&mr::TABLE, runs),
        ],
        lr,
    ))
}

/// `mech_curves` and `mech_layers` of a coupled run (`sw`: the drainage curve's s_w per step).
pub fn curve_and_layer_batches(
    rid: &str,
    r: &OedometerRun,
    sw: &[f64],
    lc: &LocalChi,
    porosity: f64,
) -> Result<(RecordBatch, RecordBatch), ArrowError> {
    let n = r.steps.len();
    if sw.len() < n {
        return Err(ArrowError::InvalidArgumentError(format!(
            "{} saturations for {n} mechanical steps",
            sw.len()
        )));
    }
    let f = |g: &dyn Fn(&MechStep) -> f64| -> Vec<f64> { r.steps.iter().map(g).collect() };
    // σ^c is symmetric at equilibrium; the stored off-diagonals are the symmetric parts.
    let sym = |i: usize, j: usize| f(&|m| 0.5 * (m.sigma_c[(i, j)] + m.sigma_c[(j, i)]));
    let curves = mc::Columns {
        step: r.steps.iter().map(|m| m.step as u32).collect(),
        pc: f(&|m| m.pc),
        pc_norm: f(&|m| m.pc_norm),
        sw: sw[..n].to_vec(),
        eps11: f(&|m| m.eps11),
        sigma_c_xx: sym(0, 0),
        sigma_c_yy: sym(1, 1),
        sigma_c_zz: sym(2, 2),
        sigma_c_xy: sym(0, 1),
        sigma_c_xz: sym(0, 2),
        sigma_c_yz: sym(1, 2),
        top_stress: f(&|m| m.top_stress),
        chi_macro: f(&|m| m.chi_macro),
        chi_micro: f(&|m| m.chi_micro),
        chi_micro_identity: f(&|m| m.chi_micro_identity),
        unbalanced: f(&|m| m.unbalanced),
        iterations: r.steps.iter().map(|m| m.iterations).collect(),
        seated: r.steps.iter().map(|m| m.seated as u32).collect(),
        unseated: r.steps.iter().map(|m| m.unseated as u32).collect(),
        solver: r
            .steps
            .iter()
            .map(|m| m.solver_name(r.solver).to_string())
            .collect(),
        e_oed: vec![r.e_oed; n],
        sigma0: vec![r.sigma0; n],
        porosity: vec![porosity; n],
    }
    .batch(rid)?;
    let layers = ml::Columns {
        step: lc.step.clone(),
        layer: lc.layer.clone(),
        y_lo: lc.y_lo.clone(),
        y_hi: lc.y_hi.clone(),
        sw: lc.sw.clone(),
        pc: lc.pc.clone(),
        pc_local: lc.pc_local.clone(),
        dsig_c_yy: lc.dsig_c_yy.clone(),
        chi_pc: lc.chi_pc.clone(),
        chi_pc_local: lc.chi_pc_local.clone(),
    }
    .batch(rid)?;
    Ok((curves, layers))
}

/// `mech_runs`: one row describing the state and its response.
fn runs_batch(
    rid: &str,
    state: &DemState,
    r: &OedometerRun,
    porosity: f64,
    unb_tol: f64,
) -> Result<RecordBatch, ArrowError> {
    let z = coordination(state);
    let bad_steps = r
        .steps
        .iter()
        .filter(|m| match r.solver {
            MechSolver::QuasiStatic | MechSolver::Auto => m.unseated > 0,
            MechSolver::Explicit => m.unbalanced > unb_tol,
            MechSolver::ActiveSet => m.fallback,
        })
        .count() as u32;
    mr::Columns {
        n_spheres: vec![state.spheres.len() as u64],
        e_oed: vec![r.e_oed],
        sigma0: vec![r.sigma0],
        h0: vec![r.h0],
        volume: vec![r.volume],
        porosity: vec![porosity],
        z: vec![z.z],
        z_mechanical: vec![z.z_mechanical],
        rattler_fraction: vec![z.rattler_fraction],
        sphere_contacts: vec![z.sphere_contacts as u64],
        wall_contacts: vec![z.wall_contacts as u64],
        young: vec![state.sphere_mat.young],
        ks_kn: vec![state.sphere_mat.ks_kn],
        friction_deg: vec![state.sphere_mat.friction_deg],
        solver: vec![r.solver.name().to_string()],
        steps_unseated: vec![bad_steps],
    }
    .batch(rid)
}
