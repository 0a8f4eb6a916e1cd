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
use crate::store::schema::{
    mech_curves as mc, mech_layers as ml, mech_runs as mr, Batch, TableDef,
};
use crate::study::schema::MechanicsSection;
use arrow_array::RecordBatch;
use arrow_schema::ArrowError;

/// Table parts of a run.
pub(crate) type Parts = Vec<(&'static TableDef, RecordBatch)>;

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
) -> Result<(Parts, LoadedRun), String> {
    let at = |e: &dyn std::fmt::Display| format!("mechanics: {e}");
    let lr = oedometer::run_loaded(
        state,
        net,
        events,
        &oedometer_options(m),
        &Default::default(),
    )
    .map_err(|e| at(&e))?;
    let r = &lr.run;
    let lc = local_chi(net, events, r).map_err(|e| at(&e))?;
    let (curves, layers) =
        curve_and_layer_batches(rid, r, sw, &lc, r.porosity).map_err(|e| at(&e))?;
    let runs = runs_batch(rid, state, r, r.porosity, m.unb_tol).map_err(|e| at(&e))?;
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
    let curves = Batch::new(&mc::TABLE)
        .set_str(mc::RUN_ID, rid, n)
        .set(mc::STEP, r.steps.iter().map(|m| m.step as u32).collect())
        .set(mc::PC, f(&|m| m.pc))
        .set(mc::PC_NORM, f(&|m| m.pc_norm))
        .set(mc::SW, sw[..n].to_vec())
        .set(mc::EPS11, f(&|m| m.eps11))
        .set(mc::SIGMA_C_XX, sym(0, 0))
        .set(mc::SIGMA_C_YY, sym(1, 1))
        .set(mc::SIGMA_C_ZZ, sym(2, 2))
        .set(mc::SIGMA_C_XY, sym(0, 1))
        .set(mc::SIGMA_C_XZ, sym(0, 2))
        .set(mc::SIGMA_C_YZ, sym(1, 2))
        .set(mc::TOP_STRESS, f(&|m| m.top_stress))
        .set(mc::CHI_MACRO, f(&|m| m.chi_macro))
        .set(mc::CHI_MICRO, f(&|m| m.chi_micro))
        .set(mc::CHI_MICRO_IDENTITY, f(&|m| m.chi_micro_identity))
        .set(mc::UNBALANCED, f(&|m| m.unbalanced))
        .set(
            mc::ITERATIONS,
            r.steps.iter().map(|m| m.iterations).collect(),
        )
        .set(
            mc::SEATED,
            r.steps.iter().map(|m| m.seated as u32).collect(),
        )
        .set(
            mc::UNSEATED,
            r.steps.iter().map(|m| m.unseated as u32).collect(),
        )
        .set(
            mc::SOLVER,
            r.steps
                .iter()
                .map(|m| m.solver_name(r.solver).to_string())
                .collect(),
        )
        .set(mc::E_OED, vec![r.e_oed; n])
        .set(mc::SIGMA0, vec![r.sigma0; n])
        .set(mc::POROSITY, vec![porosity; n])
        .finish()?;
    let m = lc.step.len();
    let layers = Batch::new(&ml::TABLE)
        .set_str(ml::RUN_ID, rid, m)
        .set(ml::STEP, lc.step.clone())
        .set(ml::LAYER, lc.layer.clone())
        .set(ml::Y_LO, lc.y_lo.clone())
        .set(ml::Y_HI, lc.y_hi.clone())
        .set(ml::SW, lc.sw.clone())
        .set(ml::PC, lc.pc.clone())
        .set(ml::PC_LOCAL, lc.pc_local.clone())
        .set(ml::DSIG_C_YY, lc.dsig_c_yy.clone())
        .set(ml::CHI_PC, lc.chi_pc.clone())
        .set(ml::CHI_PC_LOCAL, lc.chi_pc_local.clone())
        .finish()?;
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
    Batch::new(&mr::TABLE)
        .set_str(mr::RUN_ID, rid, 1)
        .set(mr::N_SPHERES, vec![state.spheres.len() as u64])
        .set(mr::E_OED, vec![r.e_oed])
        .set(mr::SIGMA0, vec![r.sigma0])
        .set(mr::H0, vec![r.h0])
        .set(mr::VOLUME, vec![r.volume])
        .set(mr::POROSITY, vec![porosity])
        .set(mr::Z, vec![z.z])
        .set(mr::Z_MECHANICAL, vec![z.z_mechanical])
        .set(mr::RATTLER_FRACTION, vec![z.rattler_fraction])
        .set(mr::SPHERE_CONTACTS, vec![z.sphere_contacts as u64])
        .set(mr::WALL_CONTACTS, vec![z.wall_contacts as u64])
        .set(mr::YOUNG, vec![state.sphere_mat.young])
        .set(mr::KS_KN, vec![state.sphere_mat.ks_kn])
        .set(mr::FRICTION_DEG, vec![state.sphere_mat.friction_deg])
        .set_str(mr::SOLVER, r.solver.name(), 1)
        .set(mr::STEPS_UNSEATED, vec![bad_steps])
        .finish()
}
