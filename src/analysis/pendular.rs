//! Stage `pendular` (issue 15; thesis ch. 7): the bridge models of `[pendular]` datasets over
//! seeds — per configuration × model and step the mean ± 95 % interval over runs of s_w, s_pen,
//! N̄_m (`bridges`) and, with `[mechanics]`, ε11, σ̄^fun_11, σ̄^pen_11 (eq. 7.8, normalised by
//! D̄/γ = p̄c/pc, D̄ the number-mean diameter of eq. 4.1) and χ^M, χ^m binned by the model's total
//! s_w (`capillary_stress`; bins as stage `bishop`).

use super::load::{self, f64s, strs, u64s};
use super::mech::{chi_bins, ChiBin, Stat};
use super::AnalysisError;
use crate::runner::tables::{bridges, capillary_stress, runs};
use crate::store::schema::{Col, Utf8};
use std::collections::BTreeMap;
use std::path::Path;

/// One configuration × model.
#[derive(Debug, Clone, PartialEq)]
pub struct PenConfig {
    pub config_id: u64,
    pub trapping: String,
    pub n: f64,
    pub model: String,
    pub n_runs: usize,
    /// Per step: p̄c (first run's schedule) and over runs the rest.
    pub pc_norm: Vec<f64>,
    pub sw: Vec<Stat>,
    pub sw_pendular: Vec<Stat>,
    pub menisci: Vec<Stat>,
    /// With mechanics (empty otherwise).
    pub eps11: Vec<Stat>,
    /// −Δσ^c_11 (Pa, compression positive).
    pub dsig_c: Vec<Stat>,
    pub sigma_fun: Vec<Stat>,
    pub sigma_pen: Vec<Stat>,
    pub bins: Vec<ChiBin>,
}

#[derive(Default)]
struct Run {
    pcn: Vec<f64>,
    sw: Vec<f64>,
    spen: Vec<f64>,
    nm: Vec<f64>,
    eps: Vec<f64>,
    dsig: Vec<f64>,
    sfun: Vec<f64>,
    spenm: Vec<f64>,
    chim: Vec<f64>,
    chimu: Vec<f64>,
    cs_sw: Vec<f64>,
    cs_pcn: Vec<f64>,
}

type Key = (u64, String);

/// The key columns of a pendular table.
struct Keys {
    cfg: Vec<u64>,
    model: Vec<String>,
    run: Vec<String>,
    trap: Vec<String>,
    nsph: Vec<f64>,
}

/// The run keys of a per-(model, step) frame (`model`: the frame's model column).
fn keys(df: &polars::prelude::DataFrame, model: Col<Utf8>) -> Result<Keys, AnalysisError> {
    Ok(Keys {
        cfg: u64s(df, runs::COL.config_id)?,
        model: strs(df, model)?,
        run: strs(df, runs::COL.run_id)?,
        trap: strs(df, runs::COL.trapping)?,
        nsph: f64s(df, runs::COL.n_spheres)?,
    })
}

/// The `pendular` stage: empty when the dataset has no `bridges` table.
pub fn pendular(dataset: &Path) -> Result<Vec<PenConfig>, AnalysisError> {
    let Some(df) = load::table(dataset, &bridges::TABLE)? else {
        return Ok(Vec::new());
    };
    let df = df.sort(
        [
            runs::COL.config_id.name,
            bridges::COL.model.name,
            runs::COL.run_id.name,
            bridges::COL.step.name,
        ],
        Default::default(),
    )?;
    let Keys {
        cfg,
        model,
        run,
        trap,
        nsph,
    } = keys(&df, bridges::COL.model)?;
    let (pcn, sw, spen, nm) = (
        f64s(&df, bridges::COL.pc_norm)?,
        f64s(&df, bridges::COL.sw_total)?,
        f64s(&df, bridges::COL.sw_pendular)?,
        f64s(&df, bridges::COL.menisci_per_particle)?,
    );
    let mut runs: BTreeMap<Key, BTreeMap<String, Run>> = BTreeMap::new();
    let mut meta: BTreeMap<Key, (String, Vec<f64>)> = BTreeMap::new();
    for i in 0..cfg.len() {
        let key = (cfg[i], model[i].clone());
        let r = runs
            .entry(key.clone())
            .or_default()
            .entry(run[i].clone())
            .or_insert_with(|| {
                let e = meta
                    .entry(key.clone())
                    .or_insert_with(|| (trap[i].clone(), Vec::new()));
                e.1.push(nsph[i]);
                Run::default()
            });
        r.pcn.push(pcn[i]);
        r.sw.push(sw[i]);
        r.spen.push(spen[i]);
        r.nm.push(nm[i]);
    }
    if let Some(cs) = load::table(dataset, &capillary_stress::TABLE)? {
        let cs = cs.sort(
            [
                runs::COL.config_id.name,
                capillary_stress::COL.model.name,
                runs::COL.run_id.name,
                capillary_stress::COL.step.name,
            ],
            Default::default(),
        )?;
        let Keys {
            cfg, model, run, ..
        } = keys(&cs, capillary_stress::COL.model)?;
        let (pc, pcn, sw, eps, dsig, sf, sp, cm, cmu) = (
            f64s(&cs, capillary_stress::COL.pc)?,
            f64s(&cs, capillary_stress::COL.pc_norm)?,
            f64s(&cs, capillary_stress::COL.sw)?,
            f64s(&cs, capillary_stress::COL.eps11)?,
            f64s(&cs, capillary_stress::COL.dsig_c_yy)?,
            f64s(&cs, capillary_stress::COL.sigma_fun_yy)?,
            f64s(&cs, capillary_stress::COL.sigma_pen_yy)?,
            f64s(&cs, capillary_stress::COL.chi_macro)?,
            f64s(&cs, capillary_stress::COL.chi_micro)?,
        );
        for i in 0..cfg.len() {
            // Only models with a bridges table (every [pendular] model; "fun" of a
            // mechanics-only dataset has none and is stage bishop's).
            let Some(r) = runs
                .get_mut(&(cfg[i], model[i].clone()))
                .and_then(|m| m.get_mut(&run[i]))
            else {
                continue;
            };
            // eq. 7.8: σ̄ = σ·D̄/γ = σ·p̄c/pc (NaN at pc = 0 → 0 stress there).
            let scale = if pc[i] > 0.0 { pcn[i] / pc[i] } else { 0.0 };
            r.eps.push(eps[i]);
            r.dsig.push(-dsig[i]);
            r.sfun.push(sf[i] * scale);
            r.spenm.push(sp[i] * scale);
            r.chim.push(cm[i]);
            r.chimu.push(cmu[i]);
            r.cs_sw.push(sw[i]);
            r.cs_pcn.push(pcn[i]);
        }
    }
    let mut out = Vec::new();
    for (key, rs) in &runs {
        let rs: Vec<&Run> = rs.values().collect();
        let steps = rs.iter().map(|r| r.sw.len()).min().unwrap_or(0);
        let col = |f: &dyn Fn(&Run) -> &Vec<f64>, steps: usize| -> Vec<Stat> {
            (0..steps)
                .map(|k| Stat::of(&rs.iter().map(|r| f(r)[k]).collect::<Vec<_>>()))
                .collect()
        };
        let msteps = rs.iter().map(|r| r.eps.len()).min().unwrap_or(0);
        let (trapping, ns) = meta.get(key).cloned().unwrap_or_default();
        out.push(PenConfig {
            config_id: key.0,
            trapping,
            n: ns.iter().sum::<f64>() / ns.len().max(1) as f64,
            model: key.1.clone(),
            n_runs: rs.len(),
            pc_norm: rs
                .first()
                .map(|r| r.pcn[..steps].to_vec())
                .unwrap_or_default(),
            sw: col(&|r| &r.sw, steps),
            sw_pendular: col(&|r| &r.spen, steps),
            menisci: col(&|r| &r.nm, steps),
            eps11: col(&|r| &r.eps, msteps),
            dsig_c: col(&|r| &r.dsig, msteps),
            sigma_fun: col(&|r| &r.sfun, msteps),
            sigma_pen: col(&|r| &r.spenm, msteps),
            bins: if msteps > 0 {
                chi_bins(
                    &rs.iter()
                        .map(|r| [&r.cs_pcn[..], &r.cs_sw[..], &r.chim[..], &r.chimu[..]])
                        .collect::<Vec<_>>(),
                )
            } else {
                Vec::new()
            },
        });
    }
    Ok(out)
}
