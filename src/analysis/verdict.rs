//! Stage `chi-verdict` (issue 25): the boundary-free estimators of `mech_windows` over seeds —
//! saturated χ^M_k, χ^m_k and the fluid-load budget per window k and wall-force mode, the gap
//! χ^M_k − χ^m_k per s_w bin, the modulus three ways, the non-affine part of χ^M (reciprocity)
//! and the elastic-regime counts — and the gap's limit at N → ∞: per bin the weighted
//! least-squares fit of the per-configuration mean gap against D̄/H (H the sample height,
//! D̄ the number-mean diameter), its intercept with a 95 % interval.
//!
//! Statistics are over runs, as stage `bishop` ([`super::mech`]): a bin's value for one run is
//! the mean of its steps in the bin (pc > 0), its interval the 95 % Student t interval over
//! runs. **The fit** weights each configuration by 1/se² (se = the standard error of its mean
//! over runs) and takes the per-point variances as known: Var(a) = Σw·x²/(Σw·Σw·x² − (Σw·x)²),
//! interval ±1.96·√Var(a); χ²/dof of the fit is reported beside it (a value ≫ 1 says the
//! line in D̄/H does not describe the sizes, so the interval is too narrow). With two sizes the
//! line passes through both points (dof 0).

use super::load::{self, f64s, strs, u64s};
use super::mech::{bin_of, Stat, SATURATED, SW_BIN};
use super::stats::t975;
use super::AnalysisError;
use crate::runner::tables::{mech_curves, mech_layers, mech_runs, mech_windows, runs};
use std::collections::BTreeMap;
use std::path::Path;

/// One window of a configuration under one wall-force mode.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowVerdict {
    pub config_id: u64,
    pub family: String,
    pub trapping: String,
    pub walls: String,
    pub k: u32,
    pub n: f64,
    pub n_runs: usize,
    /// D̄/H of the sample (mean over runs).
    pub d_over_h: f64,
    /// Saturated steps: χ^M_k, χ^m_k, χ^M_k with the saturated-branch modulus, φ_k, lever,
    /// and the budget residual 1 − χ^m_k − (lever + lateral + rattlers + below).
    pub sat_chi_macro: Stat,
    pub sat_chi_micro: Stat,
    pub sat_chi_macro_sat: Stat,
    pub sat_phi: Stat,
    pub sat_lever: Stat,
    pub sat_residual: Stat,
    /// Per s_w bin: the absolute and relative gaps and χ^m.
    pub bins: Vec<GapBin>,
}

/// One s_w bin of a window.
#[derive(Debug, Clone, PartialEq)]
pub struct GapBin {
    pub sw_lo: f64,
    pub sw_hi: f64,
    pub sw: Stat,
    pub chi_macro: Stat,
    pub chi_micro: Stat,
    /// χ^M − χ^m and (χ^M − χ^m)/χ^M.
    pub gap_abs: Stat,
    pub gap_rel: Stat,
}

/// Box-level results of a configuration (first wall-force mode: `mech_curves`).
#[derive(Debug, Clone, PartialEq)]
pub struct BoxVerdict {
    pub config_id: u64,
    pub trapping: String,
    pub n: f64,
    pub n_runs: usize,
    /// Saturated budget: lateral walls', rattlers' shares and the load depth (D̄).
    pub sat_lateral: Stat,
    pub sat_rattlers: Stat,
    pub sat_depth: Stat,
    /// χ^M with the unloading and saturated-branch moduli (saturated steps) and the moduli
    /// relative to the loading probe's.
    pub sat_chi_macro_unload: Stat,
    pub e_unload_ratio: Stat,
    pub e_sat_ratio: Stat,
    /// Per s_w bin: χ^M − χ^m, the non-affine part of χ^M and their difference.
    pub nonaffine: Vec<NonAffineBin>,
    /// Largest share of the contacts beyond the Coulomb limit or in tension at any step, over
    /// runs (quasi-static; 0 for path-following solvers).
    pub elastic_violations: f64,
    /// The non-affine part of χ^M per layer (0 = bottom; `mech_layers.chi_nonaffine`, which
    /// adds up to χ^M_na): mean over the saturated steps and over the steps with
    /// 0.4 ≤ s_w < 0.6 (per run, then over runs).
    pub layers_saturated: Vec<Stat>,
    pub layers_mid: Vec<Stat>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct NonAffineBin {
    pub sw_lo: f64,
    pub gap_abs: Stat,
    pub nonaffine: Stat,
    pub residual: Stat,
}

/// The gap's limit at N → ∞ of one bin (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct GapFit {
    pub family: String,
    pub trapping: String,
    pub walls: String,
    pub k: u32,
    pub relative: bool,
    pub sw_lo: f64,
    pub sw_hi: f64,
    pub sizes: usize,
    pub intercept: f64,
    pub ci95: f64,
    pub slope: f64,
    pub chi2_dof: f64,
}

/// The stage's results.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Verdict {
    pub windows: Vec<WindowVerdict>,
    pub boxes: Vec<BoxVerdict>,
    pub fits: Vec<GapFit>,
}

/// Mean of `v` over the indices `ks` (NaN for none).
fn mean_at(v: &[f64], ks: &[usize]) -> f64 {
    let x: Vec<f64> = ks.iter().map(|&k| v[k]).filter(|x| x.is_finite()).collect();
    if x.is_empty() {
        f64::NAN
    } else {
        x.iter().sum::<f64>() / x.len() as f64
    }
}

/// Rows of one run in one table, by column.
struct RunRows {
    cols: BTreeMap<&'static str, Vec<f64>>,
}

impl RunRows {
    fn c(&self, name: &str) -> &[f64] {
        self.cols.get(name).map(|v| v.as_slice()).unwrap_or(&[])
    }
    fn saturated(&self) -> Vec<usize> {
        let (sw, pcn) = (self.c("sw"), self.c("pc_norm"));
        (0..sw.len())
            .filter(|&k| pcn[k] > 0.0 && sw[k] >= SATURATED)
            .collect()
    }
    fn bin(&self, b: usize) -> Vec<usize> {
        let (sw, pcn) = (self.c("sw"), self.c("pc_norm"));
        (0..sw.len())
            .filter(|&k| pcn[k] > 0.0 && bin_of(sw[k]) == b)
            .collect()
    }
}

fn bins_of(rs: &[RunRows], f: impl Fn(&RunRows, &[usize]) -> f64) -> Vec<(usize, Vec<f64>)> {
    let nb = (1.0 / SW_BIN).round() as usize;
    (0..nb)
        .filter_map(|b| {
            let v: Vec<f64> = rs
                .iter()
                .map(|r| {
                    let ks = r.bin(b);
                    if ks.is_empty() {
                        f64::NAN
                    } else {
                        f(r, &ks)
                    }
                })
                .collect();
            // bins that at least half of the runs reach (as stage `bishop`'s claims)
            let reached = v.iter().filter(|x| x.is_finite()).count();
            (2 * reached >= rs.len() && reached > 0).then_some((b, v))
        })
        .collect()
}

/// (config, walls, k) of a window's rows.
type WindowKey = (u64, String, u64);
/// A window's runs with (family, trapping, N per run, D̄/H per run).
type WindowGroup = (Vec<RunRows>, String, String, Vec<f64>, Vec<f64>);
/// A configuration's runs with (trapping, N per run, contacts per run).
type BoxGroup = (Vec<RunRows>, String, Vec<f64>, Vec<f64>);

/// Stage `chi-verdict` of a dataset (empty without `mech_windows`).
pub fn verdict(dataset: &Path) -> Result<Verdict, AnalysisError> {
    let Some(df) = load::table(dataset, &mech_windows::TABLE)? else {
        return Ok(Verdict::default());
    };
    let w = mech_windows::COL;
    let df = df.sort(
        [
            runs::COL.config_id.name,
            w.walls.name,
            w.k.name,
            runs::COL.run_id.name,
            w.step.name,
        ],
        Default::default(),
    )?;
    let (cfg, run, walls, k) = (
        u64s(&df, runs::COL.config_id)?,
        strs(&df, runs::COL.run_id)?,
        strs(&df, w.walls)?,
        u64s(&df, w.k)?,
    );
    let (family, trapping, n_sph, d_mean) = (
        strs(&df, runs::COL.family)?,
        strs(&df, runs::COL.trapping)?,
        f64s(&df, runs::COL.n_spheres)?,
        f64s(&df, runs::COL.d_mean)?,
    );
    let names: [(&'static str, Vec<f64>); 10] = [
        ("sw", f64s(&df, w.sw)?),
        ("pc_norm", f64s(&df, w.pc_norm)?),
        ("chi_macro", f64s(&df, w.chi_macro)?),
        ("chi_micro", f64s(&df, w.chi_micro)?),
        ("chi_macro_sat", f64s(&df, w.chi_macro_sat)?),
        ("phi", f64s(&df, w.phi)?),
        ("lever", f64s(&df, w.lever)?),
        ("below", f64s(&df, w.below)?),
        ("lateral", f64s(&df, w.lateral)?),
        ("rattlers", f64s(&df, w.rattlers)?),
    ];
    let h0 = run_h0(dataset)?;
    // Group rows by (config, walls, k), then by run.
    let mut groups: BTreeMap<WindowKey, WindowGroup> = BTreeMap::new();
    for i in 0..cfg.len() {
        let key = (cfg[i], walls[i].clone(), k[i]);
        let g = groups.entry(key).or_insert_with(|| {
            (
                Vec::new(),
                family[i].clone(),
                trapping[i].clone(),
                Vec::new(),
                Vec::new(),
            )
        });
        if i == 0 || run[i] != run[i - 1] || walls[i] != walls[i - 1] || k[i] != k[i - 1] {
            g.0.push(RunRows {
                cols: BTreeMap::new(),
            });
            g.3.push(n_sph[i]);
            g.4.push(h0.get(&run[i]).map_or(f64::NAN, |h| d_mean[i] / h));
        }
        let r = g.0.last_mut().expect("pushed above");
        for (name, col) in &names {
            r.cols.entry(name).or_default().push(col[i]);
        }
    }
    let mut out = Verdict::default();
    for ((id, wl, kk), (rs, fam, trap, ns, dh)) in &groups {
        let sat = |f: &dyn Fn(&RunRows, &[usize]) -> f64| -> Stat {
            Stat::of(&rs.iter().map(|r| f(r, &r.saturated())).collect::<Vec<_>>())
        };
        let residual = |r: &RunRows, ks: &[usize]| -> f64 {
            let v: Vec<f64> = ks
                .iter()
                .map(|&k| {
                    1.0 - r.c("chi_micro")[k]
                        - (r.c("lever")[k]
                            + r.c("lateral")[k]
                            + r.c("rattlers")[k]
                            + r.c("below")[k])
                })
                .collect();
            mean_at(&v, &(0..v.len()).collect::<Vec<_>>())
        };
        let bins = bins_of(rs, |r, ks| {
            mean_at(r.c("chi_macro"), ks) - mean_at(r.c("chi_micro"), ks)
        });
        let rel = bins_of(rs, |r, ks| {
            let v: Vec<f64> = ks
                .iter()
                .map(|&k| (r.c("chi_macro")[k] - r.c("chi_micro")[k]) / r.c("chi_macro")[k])
                .collect();
            mean_at(&v, &(0..v.len()).collect::<Vec<_>>())
        });
        let per = |b: usize, f: &dyn Fn(&RunRows, &[usize]) -> f64| -> Stat {
            Stat::of(
                &rs.iter()
                    .map(|r| {
                        let ks = r.bin(b);
                        if ks.is_empty() {
                            f64::NAN
                        } else {
                            f(r, &ks)
                        }
                    })
                    .collect::<Vec<_>>(),
            )
        };
        let gap_bins = bins
            .iter()
            .zip(&rel)
            .map(|((b, abs), (_, relv))| GapBin {
                sw_lo: *b as f64 * SW_BIN,
                sw_hi: (*b + 1) as f64 * SW_BIN,
                sw: per(*b, &|r, ks| mean_at(r.c("sw"), ks)),
                chi_macro: per(*b, &|r, ks| mean_at(r.c("chi_macro"), ks)),
                chi_micro: per(*b, &|r, ks| mean_at(r.c("chi_micro"), ks)),
                gap_abs: Stat::of(abs),
                gap_rel: Stat::of(relv),
            })
            .collect();
        out.windows.push(WindowVerdict {
            config_id: *id,
            family: fam.clone(),
            trapping: trap.clone(),
            walls: wl.clone(),
            k: *kk as u32,
            n: ns.iter().sum::<f64>() / ns.len().max(1) as f64,
            n_runs: rs.len(),
            d_over_h: Stat::of(dh).mean,
            sat_chi_macro: sat(&|r, ks| mean_at(r.c("chi_macro"), ks)),
            sat_chi_micro: sat(&|r, ks| mean_at(r.c("chi_micro"), ks)),
            sat_chi_macro_sat: sat(&|r, ks| mean_at(r.c("chi_macro_sat"), ks)),
            sat_phi: sat(&|r, ks| mean_at(r.c("phi"), ks)),
            sat_lever: sat(&|r, ks| mean_at(r.c("lever"), ks)),
            sat_residual: sat(&residual),
            bins: gap_bins,
        });
    }
    out.boxes = boxes(dataset)?;
    out.fits = fits(&out.windows);
    Ok(out)
}

/// h0 of every run (`mech_runs`).
fn run_h0(dataset: &Path) -> Result<BTreeMap<String, f64>, AnalysisError> {
    let mut out = BTreeMap::new();
    if let Some(df) = load::table(dataset, &mech_runs::TABLE)? {
        let (run, h0) = (strs(&df, runs::COL.run_id)?, f64s(&df, mech_runs::COL.h0)?);
        for (r, h) in run.into_iter().zip(h0) {
            out.insert(r, h);
        }
    }
    Ok(out)
}

/// Box-level results per configuration (`mech_curves`, `mech_runs`).
fn boxes(dataset: &Path) -> Result<Vec<BoxVerdict>, AnalysisError> {
    let Some(df) = load::table(dataset, &mech_curves::TABLE)? else {
        return Ok(Vec::new());
    };
    let m = mech_curves::COL;
    let df = df.sort(
        [runs::COL.config_id.name, runs::COL.run_id.name, m.step.name],
        Default::default(),
    )?;
    let (cfg, run, trap, nsph) = (
        u64s(&df, runs::COL.config_id)?,
        strs(&df, runs::COL.run_id)?,
        strs(&df, runs::COL.trapping)?,
        f64s(&df, runs::COL.n_spheres)?,
    );
    let names: [(&'static str, Vec<f64>); 14] = [
        ("sw", f64s(&df, m.sw)?),
        ("pc_norm", f64s(&df, m.pc_norm)?),
        ("lateral", f64s(&df, m.load_lateral)?),
        ("rattlers", f64s(&df, m.load_rattlers)?),
        ("depth", f64s(&df, m.load_depth)?),
        ("chi_macro", f64s(&df, m.chi_macro)?),
        ("chi_micro", f64s(&df, m.chi_micro)?),
        ("chi_macro_unload", f64s(&df, m.chi_macro_unload)?),
        ("e_oed", f64s(&df, m.e_oed)?),
        ("e_oed_unload", f64s(&df, m.e_oed_unload)?),
        ("e_oed_sat", f64s(&df, m.e_oed_sat)?),
        ("chi_nonaffine", f64s(&df, m.chi_nonaffine)?),
        ("over_coulomb", f64s(&df, m.over_coulomb)?),
        ("in_tension", f64s(&df, m.in_tension)?),
    ];
    let contacts = run_contacts(dataset)?;
    // The step saturations of every run, for the layer table.
    let mut step_sw: BTreeMap<(String, u64), f64> = BTreeMap::new();
    {
        let steps = u64s(&df, m.step)?;
        for i in 0..run.len() {
            step_sw.insert((run[i].clone(), steps[i]), names[0].1[i]);
        }
    }
    let layer_stats = layer_nonaffine(dataset, &step_sw)?;
    let mut groups: BTreeMap<u64, BoxGroup> = BTreeMap::new();
    for i in 0..cfg.len() {
        let g = groups
            .entry(cfg[i])
            .or_insert_with(|| (Vec::new(), trap[i].clone(), Vec::new(), Vec::new()));
        if i == 0 || run[i] != run[i - 1] {
            g.0.push(RunRows {
                cols: BTreeMap::new(),
            });
            g.2.push(nsph[i]);
            g.3.push(contacts.get(&run[i]).copied().unwrap_or(f64::NAN));
        }
        let r = g.0.last_mut().expect("pushed above");
        for (name, col) in &names {
            r.cols.entry(name).or_default().push(col[i]);
        }
    }
    let mut out = Vec::new();
    for (id, (rs, trap, ns, nc)) in &groups {
        let sat = |name: &str| -> Stat {
            Stat::of(
                &rs.iter()
                    .map(|r| mean_at(r.c(name), &r.saturated()))
                    .collect::<Vec<_>>(),
            )
        };
        let ratio = |name: &str| -> Stat {
            Stat::of(
                &rs.iter()
                    .map(|r| r.c(name).first().copied().unwrap_or(f64::NAN) / r.c("e_oed")[0])
                    .collect::<Vec<_>>(),
            )
        };
        let gap = |r: &RunRows, ks: &[usize]| {
            mean_at(r.c("chi_macro"), ks) - mean_at(r.c("chi_micro"), ks)
        };
        let na = |r: &RunRows, ks: &[usize]| mean_at(r.c("chi_nonaffine"), ks);
        let nonaffine = bins_of(rs, gap)
            .into_iter()
            .zip(bins_of(rs, na))
            .zip(bins_of(rs, |r, ks| gap(r, ks) - na(r, ks)))
            .map(|(((b, g), (_, n)), (_, res))| NonAffineBin {
                sw_lo: b as f64 * SW_BIN,
                gap_abs: Stat::of(&g),
                nonaffine: Stat::of(&n),
                residual: Stat::of(&res),
            })
            .collect();
        let elastic_violations = rs
            .iter()
            .zip(nc)
            .map(|(r, c)| {
                r.c("over_coulomb")
                    .iter()
                    .zip(r.c("in_tension"))
                    .map(|(a, b)| (a + b) / c)
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        out.push(BoxVerdict {
            config_id: *id,
            trapping: trap.clone(),
            n: ns.iter().sum::<f64>() / ns.len().max(1) as f64,
            n_runs: rs.len(),
            sat_lateral: sat("lateral"),
            sat_rattlers: sat("rattlers"),
            sat_depth: sat("depth"),
            sat_chi_macro_unload: sat("chi_macro_unload"),
            e_unload_ratio: ratio("e_oed_unload"),
            e_sat_ratio: ratio("e_oed_sat"),
            nonaffine,
            elastic_violations,
            layers_saturated: layer_stats.get(&(*id, 0)).cloned().unwrap_or_default(),
            layers_mid: layer_stats.get(&(*id, 1)).cloned().unwrap_or_default(),
        });
    }
    Ok(out)
}

/// Per run: (sum, count) of one layer's non-affine terms.
type LayerSums = BTreeMap<String, (f64, usize)>;

/// Per (configuration, class): the non-affine part of χ^M per layer, class 0 the saturated
/// steps (s_w ≥ SATURATED, pc > 0), class 1 the steps with 0.4 ≤ s_w < 0.6 (`step_sw`: the
/// run's s_w per step).
fn layer_nonaffine(
    dataset: &Path,
    step_sw: &BTreeMap<(String, u64), f64>,
) -> Result<BTreeMap<(u64, usize), Vec<Stat>>, AnalysisError> {
    let mut out = BTreeMap::new();
    let Some(df) = load::table(dataset, &mech_layers::TABLE)? else {
        return Ok(out);
    };
    let l = mech_layers::COL;
    let (cfg, run, step, layer, pc, na) = (
        u64s(&df, runs::COL.config_id)?,
        strs(&df, runs::COL.run_id)?,
        u64s(&df, l.step)?,
        u64s(&df, l.layer)?,
        f64s(&df, l.pc)?,
        f64s(&df, l.chi_nonaffine)?,
    );
    // (config, class, layer) → run → (sum, count)
    let mut acc: BTreeMap<(u64, usize, usize), LayerSums> = BTreeMap::new();
    for i in 0..cfg.len() {
        let Some(&sw) = step_sw.get(&(run[i].clone(), step[i])) else {
            continue;
        };
        let class = if sw >= SATURATED && pc[i] > 0.0 {
            0
        } else if (0.4..0.6).contains(&sw) {
            1
        } else {
            continue;
        };
        if !na[i].is_finite() {
            continue;
        }
        let e = acc
            .entry((cfg[i], class, layer[i] as usize))
            .or_default()
            .entry(run[i].clone())
            .or_insert((0.0, 0));
        e.0 += na[i];
        e.1 += 1;
    }
    for ((c, class, layer), runs) in acc {
        let v: Vec<f64> = runs.values().map(|(s, n)| s / *n as f64).collect();
        let stats: &mut Vec<Stat> = out.entry((c, class)).or_default();
        if stats.len() <= layer {
            stats.resize(layer + 1, Stat::default());
        }
        stats[layer] = Stat::of(&v);
    }
    Ok(out)
}

/// Contacts (sphere–sphere + wall) of every run's state (`mech_runs`).
fn run_contacts(dataset: &Path) -> Result<BTreeMap<String, f64>, AnalysisError> {
    let mut out = BTreeMap::new();
    if let Some(df) = load::table(dataset, &mech_runs::TABLE)? {
        let run = strs(&df, runs::COL.run_id)?;
        let (s, w) = (
            f64s(&df, mech_runs::COL.sphere_contacts)?,
            f64s(&df, mech_runs::COL.wall_contacts)?,
        );
        for i in 0..run.len() {
            out.insert(run[i].clone(), s[i] + w[i]);
        }
    }
    Ok(out)
}

/// The weighted fit of y against x with standard errors `se` (module docs): (intercept, its
/// 95 % half-interval, slope, χ²/dof). NaN with fewer than two finite points.
pub fn wls_intercept(x: &[f64], y: &[f64], se: &[f64]) -> (f64, f64, f64, f64) {
    let pts: Vec<(f64, f64, f64)> = x
        .iter()
        .zip(y)
        .zip(se)
        .filter(|((x, y), s)| x.is_finite() && y.is_finite() && s.is_finite() && **s > 0.0)
        .map(|((x, y), s)| (*x, *y, 1.0 / (s * s)))
        .collect();
    if pts.len() < 2 {
        return (f64::NAN, f64::NAN, f64::NAN, f64::NAN);
    }
    let (sw, swx, swxx, swy, swxy) = pts.iter().fold((0.0, 0.0, 0.0, 0.0, 0.0), |a, (x, y, w)| {
        (
            a.0 + w,
            a.1 + w * x,
            a.2 + w * x * x,
            a.3 + w * y,
            a.4 + w * x * y,
        )
    });
    let det = sw * swxx - swx * swx;
    if det <= 0.0 {
        return (f64::NAN, f64::NAN, f64::NAN, f64::NAN);
    }
    let a = (swxx * swy - swx * swxy) / det;
    let b = (sw * swxy - swx * swy) / det;
    let var_a = swxx / det;
    let chi2: f64 = pts
        .iter()
        .map(|(x, y, w)| w * (y - a - b * x).powi(2))
        .sum();
    let dof = pts.len() as f64 - 2.0;
    (
        a,
        1.96 * var_a.sqrt(),
        b,
        if dof > 0.0 { chi2 / dof } else { f64::NAN },
    )
}

/// The N → ∞ fits of every (family, trapping, walls, k, bin, gap kind).
fn fits(ws: &[WindowVerdict]) -> Vec<GapFit> {
    let mut groups: BTreeMap<(String, String, String, u32), Vec<&WindowVerdict>> = BTreeMap::new();
    for w in ws {
        groups
            .entry((w.family.clone(), w.trapping.clone(), w.walls.clone(), w.k))
            .or_default()
            .push(w);
    }
    let mut out = Vec::new();
    for ((fam, trap, walls, k), g) in groups {
        let mut los: Vec<f64> = g
            .iter()
            .flat_map(|w| w.bins.iter().map(|b| b.sw_lo))
            .collect();
        los.sort_by(f64::total_cmp);
        los.dedup();
        for lo in los {
            for relative in [false, true] {
                let (mut x, mut y, mut se) = (Vec::new(), Vec::new(), Vec::new());
                for w in &g {
                    if let Some(b) = w.bins.iter().find(|b| (b.sw_lo - lo).abs() < 1e-9) {
                        let s = if relative { b.gap_rel } else { b.gap_abs };
                        x.push(w.d_over_h);
                        y.push(s.mean);
                        se.push(s.ci95 / t975(s.n as f64 - 1.0));
                    }
                }
                let (a, ci, b, chi2) = wls_intercept(&x, &y, &se);
                out.push(GapFit {
                    family: fam.clone(),
                    trapping: trap.clone(),
                    walls: walls.clone(),
                    k,
                    relative,
                    sw_lo: lo,
                    sw_hi: lo + SW_BIN,
                    sizes: x.len(),
                    intercept: a,
                    ci95: ci,
                    slope: b,
                    chi2_dof: chi2,
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::wls_intercept;

    /// Points on a line are fitted exactly; the interval of the intercept shrinks as the
    /// errors do and matches the closed form for two points with equal errors.
    #[test]
    fn weighted_fit_recovers_a_line_and_its_intercept_interval() {
        let x = [0.05, 0.1, 0.2];
        let y: Vec<f64> = x.iter().map(|x| 0.01 + 0.8 * x).collect();
        let (a, ci, b, chi2) = wls_intercept(&x, &y, &[0.001; 3]);
        assert!((a - 0.01).abs() < 1e-12 && (b - 0.8).abs() < 1e-12);
        assert!(chi2.abs() < 1e-12);
        let (_, ci2, _, _) = wls_intercept(&x, &y, &[0.0005; 3]);
        assert!((ci2 / ci - 0.5).abs() < 1e-12);
        // Two points, equal σ: Var(a) = σ²(x1² + x2²)/(x2 − x1)².
        let (_, ci, _, chi2) = wls_intercept(&[0.1, 0.2], &[1.0, 2.0], &[0.1, 0.1]);
        let var: f64 = 0.01 * (0.01 + 0.04) / 0.01;
        assert!((ci - 1.96 * var.sqrt()).abs() < 1e-12);
        assert!(chi2.is_nan());
        // Fewer than two usable points: NaN.
        assert!(wls_intercept(&[0.1], &[1.0], &[0.1]).0.is_nan());
    }
}
