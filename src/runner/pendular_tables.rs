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
//! The funicular fluid forces are computed once per run, by the "fun" run, and shared with
//! the other models' runs ([`ExtraLoads::funicular`]).

use super::RunError;
use crate::drainage::Events;
use crate::drainage::Trapping;
use crate::mechanics::dem::DemState;
use crate::mechanics::oedometer::{self, ExtraLoads, LoadedRun, StepBridges};
use crate::network::PoreNetwork;
use crate::packing::Packing;
use crate::pendular::cycle::{self, BridgeSteps, Model};
use crate::pendular::table::{BridgeTables, TableSpec};
use crate::store::schema::define_table;
use crate::study::schema::{MechanicsSection, PendularSection};
use arrow_array::RecordBatch;
use bridges as br;
use capillary_stress as cs;

define_table!(
    /// Pendular bridges (issue 15; thesis ch. 7), one row per (model, step): the bridge life
    /// cycle on the run's drainage (`pendular::cycle`).
    bridges, "bridges", rows = |s| s.models * s.steps,
    {
        /// "fun", "pen" or "fun+pen" (research/pendular.md §4).
        model: Utf8,
        step: U32,
        pc: F64,
        pc_norm: F64,
        n_bridges: U32,
        formed: U32,
        ruptured: U32,
        /// N̄_m = 2·N_bridges/N_spheres.
        menisci_per_particle: F64,
        /// Σ V_b (m³).
        volume: F64,
        /// s_fun with side pores unless closed (`curves.sw_with_side`; thesis Listing 7.1).
        sw_funicular: F64,
        sw_pendular: F64,
        /// s_w = s_fun + s_pen (Pen: s_pen).
        sw_total: F64,
        mean_force: F64,
        /// σ^pen (eq. 7.8) over the box volume, Pa, > 0 for attraction.
        sigma_pen_xx: F64,
        sigma_pen_yy: F64,
        sigma_pen_zz: F64,
    }
);

define_table!(
    /// Coupled oedometer drainage split by the source of the capillary forces (issue 14
    /// Deliver 2's fluid-stress tensor; issue 15 Deliver 4), one row per (model, step): with
    /// `[mechanics]` always model "fun" (the `mech_curves` run), and every `[pendular]` model.
    capillary_stress, "capillary_stress", rows = |s| s.mechanics * (1.0 + s.models) * s.steps,
    {
        model: Utf8,
        step: U32,
        pc: F64,
        pc_norm: F64,
        /// Total W saturation of the model (s_fun + s_pen), side pores counted unless closed
        /// (thesis Listing 7.1, as `bridges.sw_total`; `mech_curves.sw` counts interior pores).
        sw: F64,
        eps11: F64,
        /// Δσ^c (Love–Weber contact stress change from the reference, Pa, tension positive).
        dsig_c_xx: F64,
        dsig_c_yy: F64,
        dsig_c_zz: F64,
        /// σ^fun = −(1/V)(Σ_p x_p ⊗ F_p + Σ_w x_w ⊗ F_w) of the funicular fluid forces
        /// (research/dem.md §12.5, D13; Pa, = pc at saturation up to boundary effects).
        sigma_fun_xx: F64,
        sigma_fun_yy: F64,
        sigma_fun_zz: F64,
        sigma_fun_xy: F64,
        sigma_fun_xz: F64,
        sigma_fun_yz: F64,
        /// σ^pen (eq. 7.8, Pa).
        sigma_pen_xx: F64,
        sigma_pen_yy: F64,
        sigma_pen_zz: F64,
        chi_macro: F64OrNull,
        chi_micro: F64OrNull,
        unbalanced: F64,
        n_bridges: U32,
    }
);
use std::sync::{Arc, Mutex};

/// Bridge tables of a contact angle, built once per process.
fn tables(theta: f64) -> Result<Arc<BridgeTables>, RunError> {
    static CACHE: Mutex<Vec<(u64, Arc<BridgeTables>)>> = Mutex::new(Vec::new());
    let mut cache = CACHE.lock().map_err(|_| RunError::BridgeTablesPoisoned)?;
    if let Some((_, t)) = cache.iter().find(|(k, _)| *k == theta.to_bits()) {
        return Ok(t.clone());
    }
    let t = Arc::new(
        BridgeTables::build(TableSpec {
            theta,
            ..TableSpec::default()
        })
        .map_err(RunError::BridgeTables)?,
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
) -> Result<(BridgeSteps, StepBridges), RunError> {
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
    .map_err(|source| RunError::Pendular {
        model: model.name(),
        source,
    })?;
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
) -> Result<RecordBatch, RunError> {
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
    br::Columns {
        model,
        step: cat_u(&|b| &b.step),
        pc: cat(&|b| b.pc.clone()),
        pc_norm: cat(&|b| pc_norm[..b.step.len()].to_vec()),
        n_bridges: cat_u(&|b| &b.n_bridges),
        formed: cat_u(&|b| &b.formed),
        ruptured: cat_u(&|b| &b.ruptured),
        menisci_per_particle: cat(&|b| b.menisci_per_particle.clone()),
        volume: cat(&|b| b.volume.clone()),
        sw_funicular: cat(&|b| b.sw_funicular.clone()),
        sw_pendular: cat(&|b| b.sw_pendular.clone()),
        sw_total: cat(&|b| b.sw_total.clone()),
        mean_force: cat(&|b| b.mean_force.clone()),
        sigma_pen_xx: comp(0),
        sigma_pen_yy: comp(1),
        sigma_pen_zz: comp(2),
    }
    .batch(rid)
    .map_err(RunError::table(br::TABLE.name))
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

    fn finish(self, rid: &str) -> Result<RecordBatch, RunError> {
        let [fxx, fyy, fzz, fxy, fxz, fyz] = self.sig_fun;
        let [dxx, dyy, dzz] = self.dsig_c;
        let [pxx, pyy, pzz] = self.sig_pen;
        cs::Columns {
            model: self.model,
            step: self.step,
            pc: self.pc,
            pc_norm: self.pc_norm,
            sw: self.sw,
            eps11: self.eps11,
            dsig_c_xx: dxx,
            dsig_c_yy: dyy,
            dsig_c_zz: dzz,
            sigma_fun_xx: fxx,
            sigma_fun_yy: fyy,
            sigma_fun_zz: fzz,
            sigma_fun_xy: fxy,
            sigma_fun_xz: fxz,
            sigma_fun_yz: fyz,
            sigma_pen_xx: pxx,
            sigma_pen_yy: pyy,
            sigma_pen_zz: pzz,
            chi_macro: self.chi_macro,
            chi_micro: self.chi_micro,
            unbalanced: self.unbalanced,
            n_bridges: self.n_bridges,
        }
        .batch(rid)
        .map_err(RunError::table(cs::TABLE.name))
    }
}

/// Producer of the coupled tables: with `[mechanics]` the oedometer run on the drainage
/// (`mech_curves`, `mech_layers`, `mech_runs`), then with `[mechanics]` and/or `[pendular]`
/// `bridges` and `capillary_stress` ([`pendular_tables`]).
pub(crate) fn coupled_parts(d: &super::tables::RunData) -> Result<super::tables::Parts, RunError> {
    let f = &d.study.file;
    let mut parts = Vec::new();
    let mut fun_run = None;
    if let Some(m) = &f.mechanics {
        // study::expand::validate guarantees a state; a missing one is a runner bug.
        let st = d.state.ok_or_else(|| RunError::NoState {
            packing: super::pipeline::source_name(d.run),
        })?;
        let (tables, lr) =
            super::mech_tables::mech_tables(d.rid, st, d.net, d.events, &d.curve.sw, m)?;
        parts.extend(tables);
        fun_run = Some(FunRun {
            mech: m,
            state: st,
            run: lr,
        });
    }
    if fun_run.is_some() || f.pendular.is_some() {
        // The pendular saturations count side pores unless they are closed (thesis Listing
        // 7.1: getSaturation(True); pendular::cycle), unlike `curves.sw` (interior pores).
        let sw_fun = if d.events.side == crate::drainage::Side::Closed {
            &d.curve.sw
        } else {
            &d.curve.sw_with_side
        };
        parts.extend(pendular_tables(
            d.rid,
            d.packing,
            d.net,
            d.events,
            sw_fun,
            f.pendular.as_ref(),
            fun_run.as_ref(),
        )?);
    }
    Ok(parts)
}

/// The `mech_curves` run of a `[mechanics]` study run (model "fun"): its section, DEM state
/// and result (with the funicular forces that the other models' runs share).
struct FunRun<'a> {
    mech: &'a MechanicsSection,
    state: &'a DemState,
    run: LoadedRun,
}

/// What a run with `[mechanics]` and/or `[pendular]` adds: `bridges` (every pendular model)
/// and `capillary_stress` ("fun" from `fun_run`, the `mech_curves` run, then every other
/// model, on the funicular forces of `fun_run`). `sw`: the drainage curve's s_w per step.
fn pendular_tables(
    rid: &str,
    p: &Packing,
    net: &PoreNetwork,
    events: &Events,
    sw: &[f64],
    pen: Option<&PendularSection>,
    fun_run: Option<&FunRun>,
) -> Result<super::tables::Parts, RunError> {
    let mut out = Vec::new();
    let mut cap = CapRows::default();
    if let Some(fun) = fun_run {
        cap.push(Model::Fun, &fun.run, sw, None);
    }
    if let Some(pen) = pen {
        let mut all = Vec::new();
        for &model in &pen.models.0 {
            let with_forces = fun_run.is_some() && model != Model::Fun;
            let (b, forces) = model_steps(p, net, events, pen, model, with_forces)?;
            if let (Some(fun), true) = (fun_run, with_forces) {
                let extra = ExtraLoads {
                    no_funicular: !model.funicular(),
                    bridges: Some(forces),
                    // Same state, network, events and options as the "fun" run.
                    funicular: Some(fun.run.funicular.clone()),
                };
                let opts = super::mech_tables::oedometer_options(fun.mech);
                let lr = oedometer::run_loaded(fun.state, net, events, &opts, &extra).map_err(
                    |source| RunError::ModelMechanics {
                        model: model.name(),
                        source,
                    },
                )?;
                cap.push(model, &lr, &b.sw_total, Some(&b));
            }
            all.push((model, b));
        }
        out.push((
            &br::TABLE,
            bridges_batch(rid, &all, &events.schedule.pc_norm)?,
        ));
    }
    if fun_run.is_some() {
        out.push((&cs::TABLE, cap.finish(rid)?));
    }
    Ok(out)
}
