//! The pendular and capillary-stress tables of a run (issue 15; thesis ch. 7, research
//! pendular.md §4–5):
//! * `bridges` (`[pendular]`): per model × step the bridge life cycle on the run's drainage
//!   (`pendular::cycle`): counts, N̄_m, volume, s_fun / s_pen / s_w, mean force, σ^pen;
//! * `capillary_stress` (`[mechanics]`): per model × step the oedometer response split by the
//!   source of the capillary forces — σ^fun (research/dem.md §12.5) and σ^pen (eq. 7.8) beside
//!   Δσ^c, ε11, χ^M (eq. 6.4) and χ^m (eq. 6.7). Model "fun" is the `mech_curves` run itself;
//!   every other model is a further oedometer run with the bridge forces added to the sphere
//!   loads (eq. 7.7): at the reference gaps in the quasi-static solver (one-way coupling on the
//!   frozen network, as the fluid forces), at the current gaps in the explicit solver
//!   (`mechanics::oedometer::StepBridges`).
//!
//! Bridge tables (`pendular::table`) are built once per process and contact angle (≈ 25 s CPU).

use crate::drainage::Events;
use crate::drainage::Trapping;
use crate::mechanics::dem::DemState;
use crate::mechanics::oedometer::{self, ExtraLoads, LoadedRun, StepBridges};
use crate::network::PoreNetwork;
use crate::packing::Packing;
use crate::pendular::cycle::{self, BridgeSteps, Model};
use crate::pendular::table::{BridgeTables, TableSpec};
use crate::store::schema::{bridges as br, capillary_stress as cs, Batch, TableDef};
use crate::study::schema::{MechanicsSection, PendularSection};
use arrow_array::RecordBatch;
use std::sync::{Arc, Mutex};

/// Bridge tables of a contact angle, built once per process.
fn tables(theta: f64) -> Result<Arc<BridgeTables>, String> {
    static CACHE: Mutex<Vec<(u64, Arc<BridgeTables>)>> = Mutex::new(Vec::new());
    let mut cache = CACHE
        .lock()
        .map_err(|_| "bridge tables: a thread panicked while building them".to_string())?;
    if let Some((_, t)) = cache.iter().find(|(k, _)| *k == theta.to_bits()) {
        return Ok(t.clone());
    }
    let t = Arc::new(
        BridgeTables::build(TableSpec {
            theta,
            ..TableSpec::default()
        })
        .map_err(|e| format!("bridge tables: {e}"))?,
    );
    cache.push((theta.to_bits(), t.clone()));
    Ok(t)
}

/// One model's bridge table and, when asked, its per-step sphere forces.
fn model_steps(
    p: &Packing,
    net: &PoreNetwork,
    events: &Events,
    pen: &PendularSection,
    model: Model,
    with_forces: bool,
) -> Result<(BridgeSteps, StepBridges), String> {
    let spec = pen.spec(model);
    let t = if model == Model::Fun {
        None
    } else {
        Some(tables(spec.theta)?)
    };
    let mut live = Vec::new();
    let steps = cycle::for_each_step(net, p, events, &spec, t.as_deref(), |v| {
        if with_forces {
            live.push(v.bridges.to_vec());
        }
    })
    .map_err(|e| format!("pendular ({}): {e}", model.name()))?;
    let bridges = StepBridges {
        steps: live,
        tables: t,
        // Fun+Pen with trapping keeps each bridge's volume (thesis §7.2 assumption 1).
        constant_volume: model == Model::FunPen && events.trapping == Trapping::With,
        gamma: events.schedule.gamma,
    };
    Ok((steps, bridges))
}

/// `bridges` rows of every model, model by model.
fn bridges_batch(
    rid: &str,
    all: &[(Model, BridgeSteps)],
    pc_norm: &[f64],
) -> Result<RecordBatch, String> {
    let cat = |g: &dyn Fn(&BridgeSteps) -> Vec<f64>| -> Vec<f64> {
        all.iter().flat_map(|(_, b)| g(b)).collect()
    };
    let cat_u = |g: &dyn Fn(&BridgeSteps) -> &Vec<u32>| -> Vec<u32> {
        all.iter().flat_map(|(_, b)| g(b).iter().copied()).collect()
    };
    let comp = |i: usize| cat(&|b| b.sigma_pen.iter().map(|s| s[i]).collect());
    let model: Vec<String> = all
        .iter()
        .flat_map(|(m, b)| std::iter::repeat_n(m.name().to_string(), b.step.len()))
        .collect();
    let n = model.len();
    Batch::new(&br::TABLE)
        .set_str(br::RUN_ID, rid, n)
        .set(br::MODEL, model)
        .set(br::STEP, cat_u(&|b| &b.step))
        .set(br::PC, cat(&|b| b.pc.clone()))
        .set(br::PC_NORM, cat(&|b| pc_norm[..b.step.len()].to_vec()))
        .set(br::N_BRIDGES, cat_u(&|b| &b.n_bridges))
        .set(br::FORMED, cat_u(&|b| &b.formed))
        .set(br::RUPTURED, cat_u(&|b| &b.ruptured))
        .set(
            br::MENISCI_PER_PARTICLE,
            cat(&|b| b.menisci_per_particle.clone()),
        )
        .set(br::VOLUME, cat(&|b| b.volume.clone()))
        .set(br::SW_FUNICULAR, cat(&|b| b.sw_funicular.clone()))
        .set(br::SW_PENDULAR, cat(&|b| b.sw_pendular.clone()))
        .set(br::SW_TOTAL, cat(&|b| b.sw_total.clone()))
        .set(br::MEAN_FORCE, cat(&|b| b.mean_force.clone()))
        .set(br::SIGMA_PEN_XX, comp(0))
        .set(br::SIGMA_PEN_YY, comp(1))
        .set(br::SIGMA_PEN_ZZ, comp(2))
        .finish()
        .map_err(|e| format!("bridges: {e}"))
}

/// Rows of `capillary_stress`, filled model by model.
#[derive(Default)]
struct CapRows {
    model: Vec<String>,
    step: Vec<u32>,
    pc: Vec<f64>,
    pc_norm: Vec<f64>,
    sw: Vec<f64>,
    eps11: Vec<f64>,
    dsig_c: [Vec<f64>; 3],
    sig_fun: [Vec<f64>; 6],
    sig_pen: [Vec<f64>; 3],
    chi_macro: Vec<f64>,
    chi_micro: Vec<f64>,
    unbalanced: Vec<f64>,
    n_bridges: Vec<u32>,
}

const PAIRS: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)];

impl CapRows {
    /// Appends one model's run (`sw` its total saturation; `bridges` its table, None for Fun).
    fn push(&mut self, model: Model, lr: &LoadedRun, sw: &[f64], bridges: Option<&BridgeSteps>) {
        let r = &lr.run;
        for (k, m) in r.steps.iter().enumerate() {
            self.model.push(model.name().to_string());
            self.step.push(m.step as u32);
            self.pc.push(m.pc);
            self.pc_norm.push(m.pc_norm);
            self.sw.push(sw.get(k).copied().unwrap_or(f64::NAN));
            self.eps11.push(m.eps11);
            for a in 0..3 {
                self.dsig_c[a].push(m.sigma_c[(a, a)] - r.sigma_c0[(a, a)]);
            }
            let sf = &lr.sigma_fun[k];
            for (o, (a, b)) in PAIRS.into_iter().enumerate() {
                self.sig_fun[o].push(0.5 * (sf[(a, b)] + sf[(b, a)]));
            }
            for a in 0..3 {
                self.sig_pen[a].push(bridges.map_or(0.0, |b| b.sigma_pen[k][a]));
            }
            self.chi_macro.push(m.chi_macro);
            self.chi_micro.push(m.chi_micro);
            self.unbalanced.push(m.unbalanced);
            self.n_bridges.push(bridges.map_or(0, |b| b.n_bridges[k]));
        }
    }

    fn finish(self, rid: &str) -> Result<RecordBatch, String> {
        let n = self.step.len();
        let [fxx, fyy, fzz, fxy, fxz, fyz] = self.sig_fun;
        let [dxx, dyy, dzz] = self.dsig_c;
        let [pxx, pyy, pzz] = self.sig_pen;
        Batch::new(&cs::TABLE)
            .set_str(cs::RUN_ID, rid, n)
            .set(cs::MODEL, self.model)
            .set(cs::STEP, self.step)
            .set(cs::PC, self.pc)
            .set(cs::PC_NORM, self.pc_norm)
            .set(cs::SW, self.sw)
            .set(cs::EPS11, self.eps11)
            .set(cs::DSIG_C_XX, dxx)
            .set(cs::DSIG_C_YY, dyy)
            .set(cs::DSIG_C_ZZ, dzz)
            .set(cs::SIGMA_FUN_XX, fxx)
            .set(cs::SIGMA_FUN_YY, fyy)
            .set(cs::SIGMA_FUN_ZZ, fzz)
            .set(cs::SIGMA_FUN_XY, fxy)
            .set(cs::SIGMA_FUN_XZ, fxz)
            .set(cs::SIGMA_FUN_YZ, fyz)
            .set(cs::SIGMA_PEN_XX, pxx)
            .set(cs::SIGMA_PEN_YY, pyy)
            .set(cs::SIGMA_PEN_ZZ, pzz)
            .set(cs::CHI_MACRO, self.chi_macro)
            .set(cs::CHI_MICRO, self.chi_micro)
            .set(cs::UNBALANCED, self.unbalanced)
            .set(cs::N_BRIDGES, self.n_bridges)
            .finish()
            .map_err(|e| format!("capillary_stress: {e}"))
    }
}

/// What a run with `[mechanics]` and/or `[pendular]` adds: `bridges` (every pendular model)
/// and `capillary_stress` ("fun" from `fun_run`, the `mech_curves` run, then every other
/// model). `sw`: the drainage curve's s_w per step.
#[allow(clippy::too_many_arguments)]
pub(crate) fn pendular_tables(
    rid: &str,
    p: &Packing,
    state: Option<&DemState>,
    net: &PoreNetwork,
    events: &Events,
    sw: &[f64],
    pen: Option<&PendularSection>,
    mech: Option<(&MechanicsSection, &LoadedRun)>,
) -> Result<Vec<(&'static TableDef, RecordBatch)>, String> {
    let mut out = Vec::new();
    let mut cap = CapRows::default();
    if let Some((_, fun)) = mech {
        cap.push(Model::Fun, fun, sw, None);
    }
    if let Some(pen) = pen {
        let mut all = Vec::new();
        for &model in &pen.models.0 {
            let with_forces = mech.is_some() && model != Model::Fun;
            let (b, forces) = model_steps(p, net, events, pen, model, with_forces)?;
            if let (Some((m, _)), true) = (mech, with_forces) {
                let st = state.ok_or_else(|| "pendular mechanics: no DEM state".to_string())?;
                let extra = ExtraLoads {
                    no_funicular: !model.funicular(),
                    bridges: Some(forces),
                };
                let opts = super::mech_tables::oedometer_options(m);
                let lr = oedometer::run_loaded(st, net, events, &opts, &extra)
                    .map_err(|e| format!("mechanics ({}): {e}", model.name()))?;
                cap.push(model, &lr, &b.sw_total, Some(&b));
            }
            all.push((model, b));
        }
        out.push((
            &br::TABLE,
            bridges_batch(rid, &all, &events.schedule.pc_norm)?,
        ));
    }
    if mech.is_some() {
        out.push((&cs::TABLE, cap.finish(rid)?));
    }
    Ok(out)
}
