//! The analysis stages. Inputs are the dataset tables joined with `runs`; outputs are plain
//! structs (for figures and the report) and Parquet files in `analysis/`.

use super::load::{self, c, f64s, strs, u64s};
use super::stats::{
    ci95_half, crossing, fit_alpha_bootstrap, fit_power_law, interp, mean_std, welch_ci95,
};
use super::AnalysisError;
use crate::runner::tables::{clusters, curves, layers, runs, subdomains};
use polars::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;

/// Per-run curves of one configuration (all runs share the study's pc grid).
#[derive(Debug, Clone)]
pub struct ConfigCurves {
    pub config_id: u64,
    /// Configuration key without the sample size: configurations of one family differ only by N.
    pub family: String,
    /// Sample size N (number of spheres; mean over runs for file-based studies).
    pub n: f64,
    pub side: String,
    pub trapping: String,
    pub aspect: f64,
    pub pc_norm: Vec<f64>,
    pub run_ids: Vec<String>,
    /// [run][step]
    pub sw: Vec<Vec<f64>>,
    pub sw_with_side: Vec<Vec<f64>>,
    pub depth: Vec<Vec<f64>>,
}

/// Mean curve of a configuration (stage `mean-curves`, also `depth`).
#[derive(Debug, Clone)]
pub struct MeanCurve {
    pub config_id: u64,
    pub pc_norm: Vec<f64>,
    pub n_runs: Vec<u64>,
    pub sw_mean: Vec<f64>,
    pub sw_std: Vec<f64>,
    pub sw_ci95: Vec<f64>,
    pub sws_mean: Vec<f64>,
    pub sws_std: Vec<f64>,
    pub depth_mean: Vec<f64>,
    pub depth_std: Vec<f64>,
}

/// σ(s_w) of one configuration at one target (stage `sigma-vs-n`).
#[derive(Debug, Clone)]
pub struct SigmaPoint {
    pub family: String,
    pub config_id: u64,
    pub target: String,
    pub n: f64,
    pub pc_norm_at: f64,
    pub sw_mean: f64,
    pub sigma: f64,
    pub n_seeds: usize,
    /// Per-seed values at the target pc (for bootstrap fits).
    pub samples: Vec<f64>,
}

/// α of σ = α/√N (thesis eq. 5.1) with a 95 % bootstrap interval, and the exponent b of a
/// free fit σ = a·N^b on the same points (95 % t interval; NaN with fewer than three sizes),
/// which shows whether the data agree with the assumed b = −½.
#[derive(Debug, Clone)]
pub struct AlphaFit {
    pub family: String,
    pub target: String,
    pub alpha: f64,
    pub lo: f64,
    pub hi: f64,
    pub sizes: Vec<f64>,
    /// Fewest seeds of any size in the fit.
    pub min_seeds: usize,
    pub b: f64,
    pub b_lo: f64,
    pub b_hi: f64,
}

/// Bias of the mean s_w of size N against the largest size at the same pc (stage `bias-vs-n`).
#[derive(Debug, Clone)]
pub struct BiasPoint {
    pub family: String,
    pub target: String,
    pub n: f64,
    /// The reference size (largest N of the family).
    pub n_ref: f64,
    pub pc_norm_at: f64,
    pub bias: f64,
    /// Welch 95 % half-interval (t distribution); NaN when a size has one seed.
    pub ci95: f64,
    pub n_seeds: usize,
    pub n_seeds_ref: usize,
}

/// Mean layer saturation profile (stage `layers`).
#[derive(Debug, Clone)]
pub struct LayerProfile {
    pub config_id: u64,
    pub pc_norm: f64,
    /// Layer mid-height / H.
    pub y_mid: Vec<f64>,
    pub sw_mean: Vec<f64>,
    pub sw_std: Vec<f64>,
}

/// Subdomain statistics of one size at one global saturation (stage `subsampling`).
#[derive(Debug, Clone)]
pub struct SubPoint {
    pub config_id: u64,
    pub at_sw: f64,
    pub size: f64,
    pub n_spheres: f64,
    pub phi_mean: f64,
    pub phi_std: f64,
    pub sw_mean: f64,
    pub sw_std: f64,
    pub phi_values: Vec<f64>,
    pub sw_values: Vec<f64>,
}

/// Trapped-cluster statistics of a configuration (stage `clusters`).
#[derive(Debug, Clone)]
pub struct ClusterStats {
    pub config_id: u64,
    /// Local capillary pressure (p̄c) at trapping of every cluster.
    pub trapped_at_norm: Vec<f64>,
    pub n_pores: Vec<f64>,
    pub volume_fraction: Vec<f64>,
}

/// (family, target, smallest N with |bias| < threshold for it and every larger N).
pub type Representative = (String, String, Option<f64>);

/// Everything the figures and the report need.
#[derive(Debug, Clone, Default)]
pub struct Summary {
    pub configs: Vec<ConfigCurves>,
    pub mean: Vec<MeanCurve>,
    pub sigma: Vec<SigmaPoint>,
    pub alpha: Vec<AlphaFit>,
    pub bias: Vec<BiasPoint>,
    /// (family, target, smallest N with |bias| < threshold for it and every larger N).
    pub representative_n: Vec<Representative>,
    pub layers: Vec<LayerProfile>,
    pub subsampling: Vec<SubPoint>,
    /// (config, at_sw, quantity "porosity"|"saturation", α, lo, hi) for σ_sub = α/√N_sub.
    pub sub_alpha: Vec<(u64, f64, String, f64, f64, f64)>,
    pub clusters: Vec<ClusterStats>,
    /// Stage `bishop` (`[mechanics]` datasets; empty otherwise).
    pub mech: Vec<super::mech::MechConfig>,
    /// Stage `chi-verdict` (`mech_windows` datasets; empty otherwise).
    pub verdict: super::verdict::Verdict,
    /// Stage `pendular` (`[pendular]` datasets; empty otherwise).
    pub pendular: Vec<super::pendular::PenConfig>,
    pub n_runs: usize,
    pub total_seconds: f64,
}

impl Summary {
    pub fn config(&self, id: u64) -> Option<&ConfigCurves> {
        self.configs.iter().find(|c| c.config_id == id)
    }
}

fn target_label(t: Option<f64>) -> String {
    t.map(|v| format!("sw={v}"))
        .unwrap_or_else(|| "residual".into())
}

/// Loads per-run curves grouped by configuration.
pub fn load_curves(dataset: &Path) -> Result<Vec<ConfigCurves>, AnalysisError> {
    let Some(df) = load::table(dataset, &curves::TABLE)? else {
        return Err(AnalysisError::Empty(format!(
            "{}: no curves",
            dataset.display()
        )));
    };
    let df = df.sort(
        [
            runs::COL.config_id.name,
            runs::COL.run_id.name,
            curves::COL.step.name,
        ],
        Default::default(),
    )?;
    let (cfg, run, pc, sw, sws, depth) = (
        u64s(&df, runs::COL.config_id)?,
        strs(&df, runs::COL.run_id)?,
        f64s(&df, curves::COL.pc_norm)?,
        f64s(&df, curves::COL.sw)?,
        f64s(&df, curves::COL.sw_with_side)?,
        f64s(&df, curves::COL.depth_norm)?,
    );
    let (family, side, trapping, aspect, n_sph) = (
        strs(&df, runs::COL.family)?,
        strs(&df, runs::COL.side)?,
        strs(&df, runs::COL.trapping)?,
        f64s(&df, runs::COL.aspect)?,
        f64s(&df, runs::COL.n_spheres)?,
    );
    let mut out: Vec<ConfigCurves> = Vec::new();
    let mut n_sum: Vec<(f64, usize)> = Vec::new();
    for i in 0..cfg.len() {
        if out.last().is_none_or(|c| c.config_id != cfg[i]) {
            out.push(ConfigCurves {
                config_id: cfg[i],
                family: family[i].clone(),
                n: 0.0,
                side: side[i].clone(),
                trapping: trapping[i].clone(),
                aspect: aspect[i],
                pc_norm: Vec::new(),
                run_ids: Vec::new(),
                sw: Vec::new(),
                sw_with_side: Vec::new(),
                depth: Vec::new(),
            });
            n_sum.push((0.0, 0));
        }
        let (c, ns) = (
            out.last_mut().expect("pushed above"),
            n_sum.last_mut().expect("pushed above"),
        );
        if c.run_ids.last() != Some(&run[i]) {
            c.run_ids.push(run[i].clone());
            c.sw.push(Vec::new());
            c.sw_with_side.push(Vec::new());
            c.depth.push(Vec::new());
            ns.0 += n_sph[i];
            ns.1 += 1;
        }
        let k = c.run_ids.len() - 1;
        if k == 0 {
            c.pc_norm.push(pc[i]);
        }
        c.sw[k].push(sw[i]);
        c.sw_with_side[k].push(sws[i]);
        c.depth[k].push(depth[i]);
    }
    for (c, (s, k)) in out.iter_mut().zip(n_sum) {
        c.n = s / k.max(1) as f64;
    }
    Ok(out)
}

/// Stage `mean-curves` (and `depth`): per configuration and step, mean, σ, n and 95 % interval
/// of s_w, sw_with_side and D*, computed by a polars group-by over the dataset.
pub fn mean_curves(dataset: &Path) -> Result<(Vec<MeanCurve>, DataFrame), AnalysisError> {
    let df = load::table(dataset, &curves::TABLE)?
        .ok_or_else(|| AnalysisError::Empty("no curves".into()))?;
    let mut agg = df
        .lazy()
        .group_by([c(runs::COL.config_id), c(curves::COL.step)])
        .agg([
            c(curves::COL.pc_norm).mean().alias("pc_norm"),
            len().alias("n_runs"),
            c(curves::COL.sw).mean().alias("sw_mean"),
            c(curves::COL.sw).std(1).alias("sw_std"),
            c(curves::COL.sw_with_side).mean().alias("sws_mean"),
            c(curves::COL.sw_with_side).std(1).alias("sws_std"),
            c(curves::COL.depth_norm).mean().alias("depth_mean"),
            c(curves::COL.depth_norm).std(1).alias("depth_std"),
        ])
        .sort(["config_id", "step"], Default::default())
        .collect()?;
    let (cfg, pc, n, swm, sws, swsm, swss, dm, ds) = (
        u64s(&agg, "config_id")?,
        f64s(&agg, "pc_norm")?,
        u64s(&agg, "n_runs")?,
        f64s(&agg, "sw_mean")?,
        f64s(&agg, "sw_std")?,
        f64s(&agg, "sws_mean")?,
        f64s(&agg, "sws_std")?,
        f64s(&agg, "depth_mean")?,
        f64s(&agg, "depth_std")?,
    );
    let nz = |x: f64| if x.is_finite() { x } else { 0.0 };
    let mut out: Vec<MeanCurve> = Vec::new();
    let mut ci_col = Vec::with_capacity(cfg.len());
    for i in 0..cfg.len() {
        if out.last().is_none_or(|m| m.config_id != cfg[i]) {
            out.push(MeanCurve {
                config_id: cfg[i],
                pc_norm: vec![],
                n_runs: vec![],
                sw_mean: vec![],
                sw_std: vec![],
                sw_ci95: vec![],
                sws_mean: vec![],
                sws_std: vec![],
                depth_mean: vec![],
                depth_std: vec![],
            });
        }
        let m = out.last_mut().expect("pushed above");
        let ci = ci95_half(nz(sws[i]), n[i] as usize);
        ci_col.push(ci);
        m.pc_norm.push(pc[i]);
        m.n_runs.push(n[i]);
        m.sw_mean.push(swm[i]);
        m.sw_std.push(nz(sws[i]));
        m.sw_ci95.push(ci);
        m.sws_mean.push(swsm[i]);
        m.sws_std.push(nz(swss[i]));
        m.depth_mean.push(dm[i]);
        m.depth_std.push(nz(ds[i]));
    }
    agg.with_column(Column::new("sw_ci95".into(), ci_col))?;
    Ok((out, agg))
}

/// Stage `sigma-vs-n`: for each configuration and target mean saturation, the pc at which the
/// mean curve reaches the target (linear interpolation), and the across-seed σ of s_w there
/// (each seed's curve interpolated at that pc); `residual` uses the last step.
pub fn sigma_vs_n(
    configs: &[ConfigCurves],
    means: &[MeanCurve],
    targets: &[Option<f64>],
) -> Vec<SigmaPoint> {
    let mut out = Vec::new();
    for c in configs {
        let Some(m) = means.iter().find(|m| m.config_id == c.config_id) else {
            continue;
        };
        for &t in targets {
            let pc_at = match t {
                Some(v) => match crossing(&m.pc_norm, &m.sw_mean, v) {
                    Some(p) => p,
                    None => continue,
                },
                None => *m.pc_norm.last().unwrap_or(&f64::NAN),
            };
            let samples: Vec<f64> = c.sw.iter().map(|s| interp(&c.pc_norm, s, pc_at)).collect();
            let (mean, sigma) = mean_std(&samples);
            out.push(SigmaPoint {
                family: c.family.clone(),
                config_id: c.config_id,
                target: target_label(t),
                n: c.n,
                pc_norm_at: pc_at,
                sw_mean: mean,
                sigma,
                n_seeds: samples.len(),
                samples,
            });
        }
    }
    out
}

/// α fits per (family, target) on the sizes N ≥ `min_n` (at least two sizes, else all sizes).
pub fn alpha_fits(sigma: &[SigmaPoint], min_n: f64, bootstrap: usize) -> Vec<AlphaFit> {
    let mut groups: BTreeMap<(String, String), Vec<&SigmaPoint>> = BTreeMap::new();
    for s in sigma {
        groups
            .entry((s.family.clone(), s.target.clone()))
            .or_default()
            .push(s);
    }
    let mut out = Vec::new();
    for ((family, target), pts) in groups {
        let mut use_pts: Vec<&SigmaPoint> = pts
            .iter()
            .copied()
            .filter(|p| p.n >= min_n && p.n_seeds >= 2)
            .collect();
        if use_pts.len() < 2 {
            use_pts = pts.iter().copied().filter(|p| p.n_seeds >= 2).collect();
        }
        if use_pts.is_empty() {
            continue;
        }
        let n: Vec<f64> = use_pts.iter().map(|p| p.n).collect();
        let samples: Vec<Vec<f64>> = use_pts.iter().map(|p| p.samples.clone()).collect();
        let (alpha, lo, hi) = fit_alpha_bootstrap(&n, &samples, bootstrap, 0x5eed);
        let sig: Vec<f64> = use_pts.iter().map(|p| p.sigma).collect();
        let (_, b, b_lo, b_hi) = fit_power_law(&n, &sig);
        out.push(AlphaFit {
            family,
            target,
            alpha,
            lo,
            hi,
            sizes: n,
            min_seeds: use_pts.iter().map(|p| p.n_seeds).min().unwrap_or(0),
            b,
            b_lo,
            b_hi,
        });
    }
    out
}

/// Stage `bias-vs-n`: mean s_w of each size minus that of the largest size of its family, at the
/// pc where the largest size's mean curve reaches the target; Welch's 95 % interval (t
/// distribution with the Welch–Satterthwaite degrees of freedom; NaN with one seed). Returns the points and, per (family, target), the smallest N whose
/// |bias| and every larger size's |bias| stay below `threshold`.
pub fn bias_vs_n(
    configs: &[ConfigCurves],
    sigma: &[SigmaPoint],
    threshold: f64,
) -> (Vec<BiasPoint>, Vec<Representative>) {
    let mut pts = Vec::new();
    let mut rep = Vec::new();
    let mut fams: BTreeMap<String, Vec<&ConfigCurves>> = BTreeMap::new();
    for c in configs {
        fams.entry(c.family.clone()).or_default().push(c);
    }
    for (fam, mut cs) in fams {
        cs.sort_by(|a, b| a.n.total_cmp(&b.n));
        let Some(big) = cs.last() else { continue };
        let targets: Vec<String> = sigma
            .iter()
            .filter(|s| s.config_id == big.config_id)
            .map(|s| s.target.clone())
            .collect();
        for t in targets {
            let Some(ref_pt) = sigma
                .iter()
                .find(|s| s.config_id == big.config_id && s.target == t)
            else {
                continue;
            };
            let pc = ref_pt.pc_norm_at;
            let (m_big, s_big) = mean_std(&ref_pt.samples);
            let mut fam_pts = Vec::new();
            for c in &cs {
                let v: Vec<f64> = c.sw.iter().map(|s| interp(&c.pc_norm, s, pc)).collect();
                let (m, s) = mean_std(&v);
                let ci95 = if c.config_id == big.config_id {
                    0.0
                } else {
                    welch_ci95(s, v.len(), s_big, ref_pt.samples.len())
                };
                fam_pts.push(BiasPoint {
                    family: fam.clone(),
                    target: t.clone(),
                    n: c.n,
                    n_ref: big.n,
                    pc_norm_at: pc,
                    bias: m - m_big,
                    ci95,
                    n_seeds: v.len(),
                    n_seeds_ref: ref_pt.samples.len(),
                });
            }
            // Smallest N from which on every size has its bias confidently below the
            // threshold: the whole 95 % interval inside ±threshold, |bias| + ci95 < threshold
            // (thesis §5.2 asks for a bias below 0.02; with 100 seeds the interval is ≈ 0.005–
            // 0.015 wide, so a point estimate alone would pick sizes by noise). The largest
            // size is the reference (bias 0 by construction) and always qualifies.
            let mut rep_n = None;
            for p in fam_pts.iter().rev() {
                if p.n == big.n || p.bias.abs() + p.ci95 < threshold {
                    rep_n = Some(p.n);
                } else {
                    break;
                }
            }
            // The largest size is the reference (bias 0 by construction): a threshold reached
            // only there is not resolved by the study.
            let resolved = rep_n.filter(|&n| cs.len() > 1 && n < big.n);
            rep.push((fam.clone(), t.clone(), resolved));
            pts.extend(fam_pts);
        }
    }
    (pts, rep)
}

/// Stage `layers`: mean layer saturation per configuration at the recorded step nearest to
/// each requested p̄c.
pub fn layers(dataset: &Path, at: &[f64]) -> Result<Vec<LayerProfile>, AnalysisError> {
    let Some(df) = load::table(dataset, &layers::TABLE)? else {
        return Ok(Vec::new());
    };
    let agg = df
        .lazy()
        .group_by([
            c(runs::COL.config_id),
            c(layers::COL.step),
            c(layers::COL.layer),
        ])
        .agg([
            c(layers::COL.pc_norm).mean().alias("pc_norm"),
            ((c(layers::COL.y_lo_norm) + c(layers::COL.y_hi_norm)) / lit(2.0))
                .mean()
                .alias("y_mid"),
            c(layers::COL.sw).mean().alias("sw_mean"),
            c(layers::COL.sw).std(1).alias("sw_std"),
        ])
        .sort(["config_id", "step", "layer"], Default::default())
        .collect()?;
    let (cfg, step, pc, ym, swm, sws) = (
        u64s(&agg, "config_id")?,
        u64s(&agg, "step")?,
        f64s(&agg, "pc_norm")?,
        f64s(&agg, "y_mid")?,
        f64s(&agg, "sw_mean")?,
        f64s(&agg, "sw_std")?,
    );
    // Profiles per (config, step).
    let mut profiles: Vec<(u64, u64, LayerProfile)> = Vec::new();
    for i in 0..cfg.len() {
        if profiles
            .last()
            .is_none_or(|p| p.0 != cfg[i] || p.1 != step[i])
        {
            profiles.push((
                cfg[i],
                step[i],
                LayerProfile {
                    config_id: cfg[i],
                    pc_norm: pc[i],
                    y_mid: vec![],
                    sw_mean: vec![],
                    sw_std: vec![],
                },
            ));
        }
        let p = &mut profiles.last_mut().expect("pushed above").2;
        p.y_mid.push(ym[i]);
        p.sw_mean.push(swm[i]);
        p.sw_std.push(if sws[i].is_finite() { sws[i] } else { 0.0 });
    }
    let mut out = Vec::new();
    let mut ids: Vec<u64> = profiles.iter().map(|p| p.0).collect();
    ids.dedup();
    for id in ids {
        for &a in at {
            if let Some(best) = profiles
                .iter()
                .filter(|p| p.0 == id)
                .min_by(|x, y| (x.2.pc_norm - a).abs().total_cmp(&(y.2.pc_norm - a).abs()))
            {
                if !out
                    .iter()
                    .any(|p: &LayerProfile| p.config_id == id && p.pc_norm == best.2.pc_norm)
                {
                    out.push(best.2.clone());
                }
            }
        }
    }
    Ok(out)
}

/// Stage `subsampling`: per configuration and subdomain size, mean and σ of the subdomain
/// porosity and saturation over centres and seeds, at the recorded steps where the global mean
/// s_w is nearest to each requested value; α fits of σ = α/√N_sub (thesis eqs. 5.3–5.5) with
/// N_sub the mean number of spheres in a subdomain.
#[allow(clippy::type_complexity)]
pub fn subsampling(
    dataset: &Path,
    means: &[MeanCurve],
    at_sw: &[f64],
    bootstrap: usize,
) -> Result<(Vec<SubPoint>, Vec<(u64, f64, String, f64, f64, f64)>), AnalysisError> {
    let Some(df) = load::table(dataset, &subdomains::TABLE)? else {
        return Ok((Vec::new(), Vec::new()));
    };
    let df = df.sort(
        [
            runs::COL.config_id.name,
            subdomains::COL.step.name,
            subdomains::COL.size.name,
            runs::COL.run_id.name,
            subdomains::COL.center_id.name,
        ],
        Default::default(),
    )?;
    let (cfg, step, size, nsp, phi, sw) = (
        u64s(&df, runs::COL.config_id)?,
        u64s(&df, subdomains::COL.step)?,
        f64s(&df, subdomains::COL.size)?,
        f64s(&df, subdomains::COL.n_spheres)?,
        f64s(&df, subdomains::COL.porosity)?,
        f64s(&df, subdomains::COL.sw)?,
    );
    let mut out = Vec::new();
    let mut fits = Vec::new();
    let mut ids: Vec<u64> = cfg.clone();
    ids.dedup();
    ids.sort_unstable();
    ids.dedup();
    for id in ids {
        let Some(m) = means.iter().find(|m| m.config_id == id) else {
            continue;
        };
        let steps: Vec<u64> = {
            let mut s: Vec<u64> = (0..cfg.len())
                .filter(|&i| cfg[i] == id)
                .map(|i| step[i])
                .collect();
            s.dedup();
            s
        };
        for &a in at_sw {
            let Some(&st) = steps.iter().min_by(|x, y| {
                let sx = m.sw_mean.get(**x as usize).copied().unwrap_or(f64::NAN);
                let sy = m.sw_mean.get(**y as usize).copied().unwrap_or(f64::NAN);
                (sx - a).abs().total_cmp(&(sy - a).abs())
            }) else {
                continue;
            };
            let mut by_size: BTreeMap<u64, (f64, Vec<f64>, Vec<f64>, Vec<f64>)> = BTreeMap::new();
            for i in (0..cfg.len()).filter(|&i| cfg[i] == id && step[i] == st) {
                let e =
                    by_size
                        .entry(size[i].to_bits())
                        .or_insert((size[i], vec![], vec![], vec![]));
                e.1.push(nsp[i]);
                e.2.push(phi[i]);
                if sw[i].is_finite() {
                    e.3.push(sw[i]);
                }
            }
            let mut ns = Vec::new();
            let mut phis = Vec::new();
            let mut sws = Vec::new();
            for (_, (sz, n, p, s)) in by_size {
                let (pm, ps) = mean_std(&p);
                let (smn, ss) = mean_std(&s);
                let nm = mean_std(&n).0;
                ns.push(nm);
                phis.push(p.clone());
                sws.push(s.clone());
                out.push(SubPoint {
                    config_id: id,
                    at_sw: a,
                    size: sz,
                    n_spheres: nm,
                    phi_mean: pm,
                    phi_std: ps,
                    sw_mean: smn,
                    sw_std: ss,
                    phi_values: p,
                    sw_values: s,
                });
            }
            // As the thesis (§5.3), α is adjusted on the larger subdomains: the upper half of
            // the sizes by N_sub (at least two), where σ follows the 1/√N trend if at all.
            let mut ok: Vec<usize> = (0..ns.len())
                .filter(|&k| ns[k] > 0.0 && phis[k].len() > 1)
                .collect();
            ok.sort_by(|&a, &b| ns[a].total_cmp(&ns[b]));
            let keep_from = (ok.len() / 2).min(ok.len().saturating_sub(2));
            let ok: Vec<usize> = ok[keep_from..].to_vec();
            if ok.len() >= 2 {
                let n2: Vec<f64> = ok.iter().map(|&k| ns[k]).collect();
                let (a_phi, lo, hi) = fit_alpha_bootstrap(
                    &n2,
                    &ok.iter().map(|&k| phis[k].clone()).collect::<Vec<_>>(),
                    bootstrap,
                    0x5eed,
                );
                fits.push((id, a, "porosity".to_string(), a_phi, lo, hi));
                let (a_sw, lo, hi) = fit_alpha_bootstrap(
                    &n2,
                    &ok.iter().map(|&k| sws[k].clone()).collect::<Vec<_>>(),
                    bootstrap,
                    0x5eed,
                );
                fits.push((id, a, "saturation".to_string(), a_sw, lo, hi));
            }
        }
    }
    Ok((out, fits))
}

/// Stage `clusters`: trapped-cluster local capillary pressures and sizes per configuration.
pub fn clusters(dataset: &Path) -> Result<Vec<ClusterStats>, AnalysisError> {
    let Some(df) = load::table(dataset, &clusters::TABLE)? else {
        return Ok(Vec::new());
    };
    let df = df.sort(
        [
            runs::COL.config_id.name,
            runs::COL.run_id.name,
            clusters::COL.cluster_id.name,
        ],
        Default::default(),
    )?;
    let (cfg, pc, np, vf) = (
        u64s(&df, runs::COL.config_id)?,
        f64s(&df, clusters::COL.trapped_at_norm)?,
        f64s(&df, clusters::COL.n_pores)?,
        f64s(&df, clusters::COL.volume_fraction)?,
    );
    let mut out: Vec<ClusterStats> = Vec::new();
    for i in 0..cfg.len() {
        if out.last().is_none_or(|c| c.config_id != cfg[i]) {
            out.push(ClusterStats {
                config_id: cfg[i],
                trapped_at_norm: vec![],
                n_pores: vec![],
                volume_fraction: vec![],
            });
        }
        let c = out.last_mut().expect("pushed above");
        c.trapped_at_norm.push(pc[i]);
        c.n_pores.push(np[i]);
        c.volume_fraction.push(vf[i]);
    }
    Ok(out)
}
