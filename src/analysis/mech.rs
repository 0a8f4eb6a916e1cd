//! Stage `bishop` (issue 14; thesis ch. 6): χ^M (eq. 6.4) and χ^m (eq. 6.7) of `[mechanics]`
//! datasets over seeds — per step, binned by s_w, at saturation — the strain–stress linearity
//! (fig. 6.4), the per-run state (E_oed, porosity, coordination) and the local χ of the layers
//! (eqs. 6.8–6.9, figs. 6.7–6.9).
//!
//! Statistics are over runs (seeds are the independent samples): a bin's value for one run is
//! the mean over that run's steps in the bin, and the interval is the 95 % Student t interval of
//! those per-run values. Relative differences are per run, then averaged:
//! (χ^M − χ^m)/χ^M and (χ^M − s_w)/χ^M as the thesis plots them (figs. 7.14, 7.16).

use super::load::{self, f64s, strs, u64s};
use super::stats::{ci95_half, mean_std};
use super::AnalysisError;
use crate::runner::tables::{mech_curves, mech_layers, mech_runs, runs, timings};
use std::collections::BTreeMap;
use std::path::Path;

/// Width of the s_w bins.
pub const SW_BIN: f64 = 0.05;
/// Steps with s_w at or above this are "saturated" (before the first invasion, thesis §6.2).
pub const SATURATED: f64 = 0.9999;

/// Mean and 95 % half-interval over runs (n runs contributed).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Stat {
    pub mean: f64,
    pub ci95: f64,
    pub n: usize,
}

impl Stat {
    pub(crate) fn of(v: &[f64]) -> Stat {
        let v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return Stat {
                mean: f64::NAN,
                ci95: f64::NAN,
                n: 0,
            };
        }
        let (m, s) = mean_std(&v);
        Stat {
            mean: m,
            ci95: if v.len() > 1 {
                ci95_half(s, v.len())
            } else {
                f64::NAN
            },
            n: v.len(),
        }
    }
}

/// One s_w bin of a configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct ChiBin {
    pub sw_lo: f64,
    pub sw_hi: f64,
    pub sw: Stat,
    pub chi_macro: Stat,
    pub chi_micro: Stat,
    /// (χ^M − χ^m)/χ^M.
    pub gap: Stat,
    /// (χ^M − s_w)/χ^M.
    pub above_sw: Stat,
}

/// Local χ of the layers of a configuration, binned by the layer's s_w.
#[derive(Debug, Clone, PartialEq)]
pub struct LocalBin {
    pub sw_lo: f64,
    pub sw_hi: f64,
    pub sw: Stat,
    /// Eq. 6.8 (imposed pc).
    pub chi_pc: Stat,
    /// Eq. 6.9 (local pc: trapped clusters at their own pc).
    pub chi_pc_local: Stat,
}

/// The mechanics of one configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct MechConfig {
    pub config_id: u64,
    pub family: String,
    pub trapping: String,
    pub n: f64,
    pub n_runs: usize,
    pub solver: String,
    /// Per step (the study's schedule): p̄c, and over runs s_w, ε11, χ^M, χ^m.
    pub pc_norm: Vec<f64>,
    pub sw: Vec<Stat>,
    pub eps11: Vec<Stat>,
    /// −(σ^c_11 − σ^c_11(0)) (Pa): the contact-stress change, compression positive.
    pub dsig_c: Vec<Stat>,
    pub chi_macro: Vec<Stat>,
    pub chi_micro: Vec<Stat>,
    pub bins: Vec<ChiBin>,
    /// Saturated steps (s_w ≥ SATURATED, pc > 0): χ^M, χ^m, (χ^M − χ^m)/χ^M.
    pub sat_chi_macro: Stat,
    pub sat_chi_micro: Stat,
    pub sat_gap: Stat,
    /// R² of the per-run linear fit of −Δσ^c_11 against ε11 over all steps (fig. 6.4).
    pub r2: Stat,
    pub r2_min: f64,
    /// Reversibility of the strain–stress path (figs. 6.4, 6.6: "linear and reversible" dense,
    /// "irreversible" loose): per run, [`hysteresis`] of the swelling branch against the
    /// shrinking branch; mean over runs and the largest run.
    pub hysteresis: Stat,
    pub hysteresis_max: f64,
    pub e_oed: Stat,
    pub porosity: Stat,
    pub z: Stat,
    pub z_mechanical: Stat,
    pub rattlers: Stat,
    /// Steps of all runs whose equilibrium left loads unseated / missed the tolerance.
    pub steps_unseated: u64,
    pub local: Vec<LocalBin>,
    /// Mean wall-clock seconds per run (`timings`): packing (incl. consolidation), network +
    /// drainage, observables + mechanics; NaN without timings. Runs sharing a packing book it
    /// once, so the packing mean is over the runs that built it.
    pub seconds: [f64; 3],
}

/// The s_w bin of a saturation (bins of width [`SW_BIN`]).
pub(crate) fn bin_of(sw: f64) -> usize {
    ((sw / SW_BIN).floor().max(0.0) as usize).min((1.0 / SW_BIN).round() as usize - 1)
}

/// R² of the least-squares line y = a + b·x.
fn r_squared(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    if x.len() < 3 {
        return f64::NAN;
    }
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx) * (a - mx);
        syy += (b - my) * (b - my);
    }
    if sxx == 0.0 || syy == 0.0 {
        return f64::NAN;
    }
    sxy * sxy / (sxx * syy)
}

struct RunCurve {
    config: u64,
    pc_norm: Vec<f64>,
    sw: Vec<f64>,
    eps: Vec<f64>,
    sig: Vec<f64>,
    chi_m: Vec<f64>,
    chi_mu: Vec<f64>,
}

/// Hysteresis of a run's strain–stress path: the steps after the ε11 peak (swelling) against
/// the path up to the peak (shrinking), linearly interpolated at the same ε11: the largest
/// |Δ(−Δσ^c_11)| over the swelling steps whose ε11 lies in the shrinking range, over the largest
/// |−Δσ^c_11| of the shrinking branch. 0 for a path that retraces itself; NaN without a peak
/// inside the schedule.
pub fn hysteresis(eps: &[f64], dsig: &[f64]) -> f64 {
    let n = eps.len().min(dsig.len());
    let Some(peak) = (0..n).max_by(|&a, &b| eps[a].total_cmp(&eps[b])) else {
        return f64::NAN;
    };
    if peak == 0 || peak + 1 >= n {
        return f64::NAN;
    }
    let mut up: Vec<(f64, f64)> = (0..=peak).map(|k| (eps[k], dsig[k])).collect();
    up.sort_by(|a, b| a.0.total_cmp(&b.0));
    let scale = up.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
    if scale.is_nan() || scale <= 0.0 {
        return f64::NAN;
    }
    let at = |e: f64| -> Option<f64> {
        let j = up.partition_point(|p| p.0 < e);
        if j == 0 {
            return (e == up[0].0).then_some(up[0].1);
        }
        if j >= up.len() {
            return None;
        }
        let (a, b) = (up[j - 1], up[j]);
        let t = if b.0 > a.0 {
            (e - a.0) / (b.0 - a.0)
        } else {
            0.0
        };
        Some(a.1 + t * (b.1 - a.1))
    };
    let mut worst: f64 = 0.0;
    for k in peak + 1..n {
        if let Some(s) = at(eps[k]) {
            worst = worst.max((dsig[k] - s).abs());
        }
    }
    worst / scale
}

/// χ by s_w bins over runs, each run given as [p̄c, s_w, χ^M, χ^m] per step: per run the mean
/// of its steps in the bin (pc > 0: χ is undefined at pc = 0), then statistics over runs.
pub(crate) fn chi_bins(runs: &[[&[f64]; 4]]) -> Vec<ChiBin> {
    let n_bins = (1.0 / SW_BIN).round() as usize;
    let mut bins = Vec::new();
    for b in 0..n_bins {
        let mut v: [Vec<f64>; 5] = Default::default();
        for [pcn, sw, chi_m, chi_mu] in runs {
            let ks: Vec<usize> = (0..sw.len())
                .filter(|&k| {
                    pcn[k] > 0.0
                        && bin_of(sw[k]) == b
                        && chi_m[k].is_finite()
                        && chi_mu[k].is_finite()
                })
                .collect();
            if ks.is_empty() {
                continue;
            }
            let m =
                |f: &dyn Fn(usize) -> f64| ks.iter().map(|&k| f(k)).sum::<f64>() / ks.len() as f64;
            let (s, cm, cmu) = (m(&|k| sw[k]), m(&|k| chi_m[k]), m(&|k| chi_mu[k]));
            v[0].push(s);
            v[1].push(cm);
            v[2].push(cmu);
            v[3].push((cm - cmu) / cm);
            v[4].push((cm - s) / cm);
        }
        if v[0].is_empty() {
            continue;
        }
        bins.push(ChiBin {
            sw_lo: b as f64 * SW_BIN,
            sw_hi: (b + 1) as f64 * SW_BIN,
            sw: Stat::of(&v[0]),
            chi_macro: Stat::of(&v[1]),
            chi_micro: Stat::of(&v[2]),
            gap: Stat::of(&v[3]),
            above_sw: Stat::of(&v[4]),
        });
    }
    bins
}

/// The `bishop` stage: empty when the dataset has no `mech_curves`.
pub fn mechanics(dataset: &Path) -> Result<Vec<MechConfig>, AnalysisError> {
    let Some(df) = load::table(dataset, &mech_curves::TABLE)? else {
        return Ok(Vec::new());
    };
    let df = df.sort(
        [
            runs::COL.config_id.name,
            runs::COL.run_id.name,
            mech_curves::COL.step.name,
        ],
        Default::default(),
    )?;
    let (cfg, run, pcn, sw, eps, sig, chim, chimu) = (
        u64s(&df, runs::COL.config_id)?,
        strs(&df, runs::COL.run_id)?,
        f64s(&df, mech_curves::COL.pc_norm)?,
        f64s(&df, mech_curves::COL.sw)?,
        f64s(&df, mech_curves::COL.eps11)?,
        f64s(&df, mech_curves::COL.sigma_c_yy)?,
        f64s(&df, mech_curves::COL.chi_macro)?,
        f64s(&df, mech_curves::COL.chi_micro)?,
    );
    let (family, trapping, n_sph, solver) = (
        strs(&df, runs::COL.family)?,
        strs(&df, runs::COL.trapping)?,
        f64s(&df, runs::COL.n_spheres)?,
        strs(&df, mech_curves::COL.solver)?,
    );
    // Per-run curves, in (config, run, step) order.
    let mut runs: Vec<RunCurve> = Vec::new();
    let mut meta: BTreeMap<u64, (String, String, Vec<f64>, String)> = BTreeMap::new();
    for i in 0..cfg.len() {
        if i == 0 || run[i] != run[i - 1] {
            runs.push(RunCurve {
                config: cfg[i],
                pc_norm: Vec::new(),
                sw: Vec::new(),
                eps: Vec::new(),
                sig: Vec::new(),
                chi_m: Vec::new(),
                chi_mu: Vec::new(),
            });
            let e = meta.entry(cfg[i]).or_insert_with(|| {
                (
                    family[i].clone(),
                    trapping[i].clone(),
                    Vec::new(),
                    solver[i].clone(),
                )
            });
            e.2.push(n_sph[i]);
        }
        let r = runs.last_mut().expect("pushed above");
        r.pc_norm.push(pcn[i]);
        r.sw.push(sw[i]);
        r.eps.push(eps[i]);
        r.sig.push(sig[i]);
        r.chi_m.push(chim[i]);
        r.chi_mu.push(chimu[i]);
    }
    let per_run = per_run_table(dataset)?;
    let secs = seconds(dataset)?;
    let local = local_bins(dataset)?;
    let mut out = Vec::new();
    for (&id, (fam, trap, ns, solver)) in &meta {
        let rs: Vec<&RunCurve> = runs.iter().filter(|r| r.config == id).collect();
        let steps = rs.iter().map(|r| r.sw.len()).min().unwrap_or(0);
        let col = |f: &dyn Fn(&RunCurve, usize) -> f64| -> Vec<Stat> {
            (0..steps)
                .map(|k| Stat::of(&rs.iter().map(|r| f(r, k)).collect::<Vec<_>>()))
                .collect()
        };
        let pc_norm = rs
            .first()
            .map(|r| r.pc_norm[..steps].to_vec())
            .unwrap_or_default();
        let bins = chi_bins(
            &rs.iter()
                .map(|r| [&r.pc_norm[..], &r.sw[..], &r.chi_m[..], &r.chi_mu[..]])
                .collect::<Vec<_>>(),
        );
        // Saturated loading (thesis §6.2): per run, the mean over its saturated steps.
        let sat = |f: &dyn Fn(&RunCurve, usize) -> f64| -> Vec<f64> {
            rs.iter()
                .map(|r| {
                    let ks: Vec<usize> = (0..r.sw.len())
                        .filter(|&k| r.pc_norm[k] > 0.0 && r.sw[k] >= SATURATED)
                        .collect();
                    ks.iter().map(|&k| f(r, k)).sum::<f64>() / ks.len() as f64
                })
                .collect()
        };
        let r2s: Vec<f64> = rs
            .iter()
            .map(|r| {
                let d: Vec<f64> = r.sig.iter().map(|s| -(s - r.sig[0])).collect();
                r_squared(&r.eps, &d)
            })
            .collect();
        let hys: Vec<f64> = rs
            .iter()
            .map(|r| {
                let d: Vec<f64> = r.sig.iter().map(|s| -(s - r.sig[0])).collect();
                hysteresis(&r.eps, &d)
            })
            .collect();
        let pr = per_run.get(&id);
        let g = |k: usize| -> Stat { pr.map(|p| Stat::of(&p[k])).unwrap_or_default() };
        out.push(MechConfig {
            config_id: id,
            family: fam.clone(),
            trapping: trap.clone(),
            n: ns.iter().sum::<f64>() / ns.len().max(1) as f64,
            n_runs: rs.len(),
            solver: solver.clone(),
            pc_norm,
            sw: col(&|r, k| r.sw[k]),
            eps11: col(&|r, k| r.eps[k]),
            dsig_c: col(&|r, k| -(r.sig[k] - r.sig[0])),
            chi_macro: col(&|r, k| r.chi_m[k]),
            chi_micro: col(&|r, k| r.chi_mu[k]),
            bins,
            sat_chi_macro: Stat::of(&sat(&|r, k| r.chi_m[k])),
            sat_chi_micro: Stat::of(&sat(&|r, k| r.chi_mu[k])),
            sat_gap: Stat::of(&sat(&|r, k| (r.chi_m[k] - r.chi_mu[k]) / r.chi_m[k])),
            hysteresis: Stat::of(&hys),
            hysteresis_max: hys
                .iter()
                .copied()
                .filter(|x| x.is_finite())
                .fold(f64::NAN, f64::max),
            r2: Stat::of(&r2s),
            r2_min: r2s
                .iter()
                .copied()
                .filter(|x| x.is_finite())
                .fold(f64::INFINITY, f64::min),
            e_oed: g(0),
            porosity: g(1),
            z: g(2),
            z_mechanical: g(3),
            rattlers: g(4),
            steps_unseated: pr.map(|p| p[5].iter().sum::<f64>() as u64).unwrap_or(0),
            local: local.get(&id).cloned().unwrap_or_default(),
            seconds: secs.get(&id).copied().unwrap_or([f64::NAN; 3]),
        });
    }
    Ok(out)
}

/// Per configuration: mean seconds per run of [packing, network + drainage, observe].
fn seconds(dataset: &Path) -> Result<BTreeMap<u64, [f64; 3]>, AnalysisError> {
    let mut out = BTreeMap::new();
    let Some(df) = load::table(dataset, &timings::TABLE)? else {
        return Ok(out);
    };
    let cfg = u64s(&df, runs::COL.config_id)?;
    let (pk, nw, dr, ob) = (
        f64s(&df, timings::COL.packing_s)?,
        f64s(&df, timings::COL.network_s)?,
        f64s(&df, timings::COL.drainage_s)?,
        f64s(&df, timings::COL.observe_s)?,
    );
    // (Σ packing, runs with packing > 0, Σ network + drainage, Σ observe, runs)
    let mut acc: BTreeMap<u64, [f64; 5]> = BTreeMap::new();
    for i in 0..cfg.len() {
        let a = acc.entry(cfg[i]).or_default();
        if pk[i] > 0.0 {
            a[0] += pk[i];
            a[1] += 1.0;
        }
        a[2] += nw[i] + dr[i];
        a[3] += ob[i];
        a[4] += 1.0;
    }
    for (c, a) in acc {
        out.insert(
            c,
            [
                if a[1] > 0.0 { a[0] / a[1] } else { f64::NAN },
                a[2] / a[4],
                a[3] / a[4],
            ],
        );
    }
    Ok(out)
}

/// Per configuration, per run: [E_oed, porosity, Z, Z_m, rattler fraction, steps unseated].
fn per_run_table(dataset: &Path) -> Result<BTreeMap<u64, [Vec<f64>; 6]>, AnalysisError> {
    let mut out: BTreeMap<u64, [Vec<f64>; 6]> = BTreeMap::new();
    let Some(df) = load::table(dataset, &mech_runs::TABLE)? else {
        return Ok(out);
    };
    let cfg = u64s(&df, runs::COL.config_id)?;
    let cols = [
        f64s(&df, mech_runs::COL.e_oed)?,
        f64s(&df, mech_runs::COL.porosity)?,
        f64s(&df, mech_runs::COL.z)?,
        f64s(&df, mech_runs::COL.z_mechanical)?,
        f64s(&df, mech_runs::COL.rattler_fraction)?,
        f64s(&df, mech_runs::COL.steps_unseated)?,
    ];
    for (i, c) in cfg.iter().enumerate() {
        let e = out.entry(*c).or_default();
        for (k, col) in cols.iter().enumerate() {
            e[k].push(col[i]);
        }
    }
    Ok(out)
}

/// Local χ per configuration, binned by the layer's s_w (per run: mean over its layer-steps in
/// the bin with pc > 0; then over runs).
fn local_bins(dataset: &Path) -> Result<BTreeMap<u64, Vec<LocalBin>>, AnalysisError> {
    let mut out = BTreeMap::new();
    let Some(df) = load::table(dataset, &mech_layers::TABLE)? else {
        return Ok(out);
    };
    let (cfg, run, sw, pc, a, b) = (
        u64s(&df, runs::COL.config_id)?,
        strs(&df, runs::COL.run_id)?,
        f64s(&df, mech_layers::COL.sw)?,
        f64s(&df, mech_layers::COL.pc)?,
        f64s(&df, mech_layers::COL.chi_pc)?,
        f64s(&df, mech_layers::COL.chi_pc_local)?,
    );
    let n_bins = (1.0 / SW_BIN).round() as usize;
    // (config, bin) → run → sums (sw, χ6.8, n6.8, χ6.9, n6.9, n).
    let mut acc: BTreeMap<(u64, usize), BTreeMap<&str, [f64; 6]>> = BTreeMap::new();
    for i in 0..cfg.len() {
        if !(pc[i] > 0.0 && sw[i].is_finite()) {
            continue;
        }
        let e = acc
            .entry((cfg[i], bin_of(sw[i])))
            .or_default()
            .entry(run[i].as_str())
            .or_default();
        e[0] += sw[i];
        e[5] += 1.0;
        if a[i].is_finite() {
            e[1] += a[i];
            e[2] += 1.0;
        }
        if b[i].is_finite() {
            e[3] += b[i];
            e[4] += 1.0;
        }
    }
    for ((c, bin), per) in acc {
        let v = |k: usize, n: usize| -> Vec<f64> {
            per.values()
                .filter(|s| s[n] > 0.0)
                .map(|s| s[k] / s[n])
                .collect()
        };
        let lb = LocalBin {
            sw_lo: bin as f64 * SW_BIN,
            sw_hi: ((bin + 1) as f64 * SW_BIN).min(n_bins as f64 * SW_BIN),
            sw: Stat::of(&v(0, 5)),
            chi_pc: Stat::of(&v(1, 2)),
            chi_pc_local: Stat::of(&v(3, 4)),
        };
        out.entry(c).or_insert_with(Vec::new).push(lb);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn r_squared_of_lines_and_noise() {
        let x: Vec<f64> = (0..10).map(f64::from).collect();
        let y: Vec<f64> = x.iter().map(|v| 3.0 - 2.0 * v).collect();
        assert!((r_squared(&x, &y) - 1.0).abs() < 1e-14);
        let z: Vec<f64> = x.iter().map(|v| (v * 2.1).sin()).collect();
        assert!(r_squared(&x, &z) < 0.5);
        assert!(r_squared(&x[..2], &y[..2]).is_nan());
    }

    #[test]
    fn bins_cover_zero_to_one() {
        assert_eq!(bin_of(0.0), 0);
        assert_eq!(bin_of(0.049), 0);
        assert_eq!(bin_of(0.05), 1);
        assert_eq!(bin_of(1.0), 19);
        assert_eq!(bin_of(0.999), 19);
    }
}

#[cfg(test)]
mod hysteresis_tests {
    use super::hysteresis;

    #[test]
    fn a_path_that_retraces_itself_has_no_hysteresis() {
        // Shrink to a peak and swell back along the same line σ = 2ε.
        let eps = [0.0, 1.0, 2.0, 3.0, 2.5, 1.5, 0.5];
        let sig: Vec<f64> = eps.iter().map(|e| 2.0 * e).collect();
        assert_eq!(hysteresis(&eps, &sig), 0.0);
    }

    #[test]
    fn an_offset_swelling_branch_is_measured_against_the_peak_stress() {
        // Swelling branch 0.6 above the shrinking line (peak stress 6): 0.1.
        let eps = [0.0, 1.0, 2.0, 3.0, 2.5, 1.5];
        let sig = [0.0, 2.0, 4.0, 6.0, 5.6, 3.6];
        assert!((hysteresis(&eps, &sig) - 0.1).abs() < 1e-12);
        // No peak inside the path: undefined.
        assert!(hysteresis(&[0.0, 1.0, 2.0], &[0.0, 1.0, 2.0]).is_nan());
    }
}
