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
use crate::mechanics::WallForces;
use crate::network::PoreNetwork;
use crate::store::schema::define_table;
use crate::study::schema::MechanicsSection;
use arrow_array::RecordBatch;
use arrow_schema::ArrowError;
use mech_curves as mc;
use mech_layers as ml;
use mech_runs as mr;
use mech_windows as mw;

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
        /// Quasi-static: contacts of the elastic solution beyond the Coulomb limit (thesis eq.
        /// 3.30) and in tension; 0 for the path-following solvers (issue 25, Deliver 4).
        over_coulomb: U32,
        in_tension: U32,
        solver: Utf8,
        /// Per run (repeated): oedometric modulus (Pa), reference top stress (Pa), porosity.
        e_oed: F64,
        sigma0: F64,
        porosity: F64,
        /// χ^M (eq. 6.4) with the unloading-probe and the saturated-branch moduli, and those
        /// moduli per run (issue 25, Deliver 2; with the latter χ^M = 1 on the saturated
        /// branch by construction).
        chi_macro_unload: F64OrNull,
        chi_macro_sat: F64OrNull,
        e_oed_unload: F64,
        e_oed_sat: F64OrNull,
        /// Shares of s·A (s = pc, A the section) of the step's vertical fluid forces, downward
        /// positive (mechanics::oedometer::windows): spheres carried by the contact network,
        /// rattlers, lateral walls, top and bottom wall; the depth of the sphere loads'
        /// centroid below the top wall (mean diameters); the box's carried share φ_0 and lever
        /// term φ_0·(1 − ℓ_0).
        load_spheres: F64OrNull,
        load_rattlers: F64OrNull,
        load_lateral: F64OrNull,
        load_top: F64OrNull,
        load_bottom: F64OrNull,
        load_depth: F64OrNull,
        load_phi: F64OrNull,
        load_lever: F64OrNull,
        /// Quasi-static (issue 25, Deliver 3; mechanics::oedometer::reciprocity): χ^M by
        /// reciprocity (the step's loads · the probe's displacement field), its affine part
        /// (the loads' first moment) and the non-affine rest.
        chi_macro_reciprocal: F64OrNull,
        chi_affine: F64OrNull,
        chi_nonaffine: F64OrNull,
    }
);

define_table!(
    /// Boundary-free estimators (issue 25, Deliver 1), one row per (step, window): window k
    /// leaves out k mean diameters at the top and at the bottom (k = 0: the box, its values
    /// those of `mech_curves`); mechanics::oedometer::windows.
    mech_windows, "mech_windows", rows = |s| s.mechanics * s.steps * 4.0,
    {
        step: U32,
        /// How the walls took the interfacial forces ("yade" or "normal"; `[mechanics]
        /// wall_forces`).
        walls: Utf8,
        k: U32,
        /// Bounds of the window's sphere centres (m; null for the box) and Σ of their
        /// power-cell volumes (m³; the box volume for k = 0).
        y_lo: F64OrNull,
        y_hi: F64OrNull,
        volume: F64,
        pc: F64,
        pc_norm: F64,
        sw: F64,
        /// Δσ^c_11 of the window (Pa, tension positive; eqs. 6.5–6.6) and the same from the
        /// first-moment identity on the window.
        dsig_c_yy: F64OrNull,
        dsig_c_yy_identity: F64OrNull,
        /// ε11 of the window (compression positive): minus the slope of u_y against y.
        eps11: F64OrNull,
        /// The window's moduli (loading probe, saturated branch; Pa).
        e_oed: F64OrNull,
        e_oed_sat: F64OrNull,
        /// χ^M_k = E_k·ε_k/pc (eq. 6.4), with E_sat,k, and χ^m_k = −Δσ^c_k/pc (eq. 6.7).
        chi_macro: F64OrNull,
        chi_macro_sat: F64OrNull,
        chi_micro: F64OrNull,
        chi_micro_identity: F64OrNull,
        /// φ_k (downward load entering the window over s·A), the lever term φ_k·(1 − ℓ_k) and
        /// the share of s·A on spheres below the window.
        phi: F64OrNull,
        lever: F64OrNull,
        below: F64OrNull,
        /// The run's shares of s·A on the lateral walls and on rattlers (`mech_curves`
        /// load_lateral, load_rattlers of this wall-force mode).
        lateral: F64OrNull,
        rattlers: F64OrNull,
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
        /// The layer's share of the non-affine part of χ^M (quasi-static; reciprocity).
        chi_nonaffine: F64OrNull,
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
pub const MECHANICS: [&crate::store::schema::TableDef; 4] =
    [&mc::TABLE, &ml::TABLE, &mr::TABLE, &mw::TABLE];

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
    o.forces.wall_forces = m.wall_forces.0.first().copied().unwrap_or_default();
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
    let o = oedometer_options(m);
    let lr =
        oedometer::run_loaded(state, net, events, &o, &Default::default()).map_err(Mechanics)?;
    let r = &lr.run;
    let lc = local_chi(net, events, r).map_err(Mechanics)?;
    let (curves, layers) =
        curve_and_layer_batches(rid, r, sw, &lc, r.porosity).map_err(MechanicsTable)?;
    let runs = runs_batch(rid, state, r, r.porosity, m.unb_tol).map_err(MechanicsTable)?;
    let mut rows = mw::Columns::default();
    window_rows(&mut rows, r, sw, o.forces.wall_forces);
    for &walls in m.wall_forces.0.iter().skip(1) {
        let mut ow = o.clone();
        ow.forces.wall_forces = walls;
        let rw = oedometer::run(state, net, events, &ow).map_err(Mechanics)?;
        window_rows(&mut rows, &rw, sw, walls);
    }
    let windows = rows.batch(rid).map_err(MechanicsTable)?;
    Ok((
        vec![
            (&mc::TABLE, curves),
            (&ml::TABLE, layers),
            (&mr::TABLE, runs),
            (&mw::TABLE, windows),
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
        over_coulomb: r.steps.iter().map(|m| m.over_coulomb as u32).collect(),
        in_tension: r.steps.iter().map(|m| m.in_tension as u32).collect(),
        e_oed: vec![r.e_oed; n],
        sigma0: vec![r.sigma0; n],
        porosity: vec![porosity; n],
        chi_macro_unload: f(&|m| r.e_oed_unload * m.eps11 / m.pc),
        chi_macro_sat: f(&|m| r.e_oed_sat * m.eps11 / m.pc),
        e_oed_unload: vec![r.e_oed_unload; n],
        e_oed_sat: vec![r.e_oed_sat; n],
        load_spheres: f(&|m| m.budget.spheres),
        load_rattlers: f(&|m| m.budget.rattlers),
        load_lateral: f(&|m| m.budget.lateral),
        load_top: f(&|m| m.budget.top),
        load_bottom: f(&|m| m.budget.bottom),
        load_depth: f(&|m| m.budget.depth),
        load_phi: f(&|m| m.budget.phi),
        load_lever: f(&|m| m.budget.lever),
        chi_macro_reciprocal: f(&|m| m.reciprocal.chi_macro),
        chi_affine: f(&|m| m.reciprocal.chi_affine),
        chi_nonaffine: f(&|m| m.reciprocal.chi_nonaffine),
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
        chi_nonaffine: r
            .steps
            .iter()
            .flat_map(|m| m.reciprocal.layers.iter().copied())
            .collect(),
    }
    .batch(rid)?;
    Ok((curves, layers))
}

/// The `mech_windows` rows of a run (walls taking the fluid forces as `walls`): per step the
/// box (k = 0, the `mech_curves` values) and the interior windows.
pub fn window_rows(c: &mut mw::Columns, r: &OedometerRun, sw: &[f64], walls: WallForces) {
    let walls = match walls {
        WallForces::Yade => "yade",
        WallForces::Normal => "normal",
    };
    for (i, m) in r.steps.iter().enumerate() {
        let sw_i = sw.get(i).copied().unwrap_or(f64::NAN);
        let mut row = |k: u32, bounds: (f64, f64, f64), vals: [f64; 12]| {
            c.step.push(m.step as u32);
            c.walls.push(walls.to_string());
            c.k.push(k);
            c.y_lo.push(bounds.0);
            c.y_hi.push(bounds.1);
            c.volume.push(bounds.2);
            c.pc.push(m.pc);
            c.pc_norm.push(m.pc_norm);
            c.sw.push(sw_i);
            let [ds, dsi, eps, e, es, cm, cms, cmi, cmid, phi, lever, below] = vals;
            c.dsig_c_yy.push(ds);
            c.dsig_c_yy_identity.push(dsi);
            c.eps11.push(eps);
            c.e_oed.push(e);
            c.e_oed_sat.push(es);
            c.chi_macro.push(cm);
            c.chi_macro_sat.push(cms);
            c.chi_micro.push(cmi);
            c.chi_micro_identity.push(cmid);
            c.phi.push(phi);
            c.lever.push(lever);
            c.below.push(below);
            c.lateral.push(m.budget.lateral);
            c.rattlers.push(m.budget.rattlers);
        };
        // k = 0: the box, as `mech_curves` records it.
        let b = &m.budget;
        row(
            0,
            (f64::NAN, f64::NAN, r.volume),
            [
                -m.chi_micro * m.pc,
                -m.chi_micro_identity * m.pc,
                m.eps11,
                r.e_oed,
                r.e_oed_sat,
                m.chi_macro,
                r.e_oed_sat * m.eps11 / m.pc,
                m.chi_micro,
                m.chi_micro_identity,
                b.phi,
                b.lever,
                0.0,
            ],
        );
        for (w, ws) in r.windows.iter().zip(&m.windows) {
            row(
                w.k,
                (w.y_lo, w.y_hi, w.volume),
                [
                    ws.dsig_yy,
                    ws.dsig_yy_identity,
                    ws.eps,
                    w.e_oed,
                    w.e_oed_sat,
                    w.e_oed * ws.eps / m.pc,
                    w.e_oed_sat * ws.eps / m.pc,
                    -ws.dsig_yy / m.pc,
                    -ws.dsig_yy_identity / m.pc,
                    ws.phi,
                    ws.lever,
                    ws.below,
                ],
            );
        }
    }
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
