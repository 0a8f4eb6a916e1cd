//! Report assembly: `reports/<study>/report.md` with the SVG figures beside it and a table of
//! our numbers next to the thesis's (Yuan 2016), with the difference.

use crate::analysis::stages::{ConfigCurves, MeanCurve, Summary};
use crate::analysis::{self, stats, AnalysisOptions};
use crate::figures;
use crate::study::Study;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error(transparent)]
    Analysis(#[from] analysis::AnalysisError),
    #[error(transparent)]
    Figure(#[from] figures::FigureError),
    #[error("{0}")]
    Io(String),
}

/// A number of the thesis and ours.
#[derive(Debug, Clone)]
pub struct Comparison {
    pub quantity: String,
    pub source: String,
    pub thesis: String,
    pub thesis_value: Option<f64>,
    pub ours: Option<f64>,
    pub ours_text: String,
}

impl Comparison {
    fn new(
        quantity: &str,
        source: &str,
        thesis: &str,
        thesis_value: Option<f64>,
        ours: Option<f64>,
    ) -> Self {
        Self {
            quantity: quantity.into(),
            source: source.into(),
            thesis: thesis.into(),
            thesis_value,
            ours,
            ours_text: ours
                .map(|v| format!("{v:.3}"))
                .unwrap_or_else(|| "n/a".into()),
        }
    }
    pub fn difference(&self) -> Option<f64> {
        Some(self.ours? - self.thesis_value?)
    }
}

fn family_has(fam: &str, kv: &str) -> bool {
    fam.split(';').any(|x| x == kv)
}

fn residual(m: &MeanCurve) -> Option<f64> {
    m.sw_mean.last().copied()
}

/// p̄c span of the sharp drop of a mean curve: from mean s_w = 0.95 to mean s_w = residual + 0.05.
pub fn drop_span(m: &MeanCurve) -> Option<(f64, f64)> {
    let r = residual(m)?;
    let a = stats::crossing(&m.pc_norm, &m.sw_mean, 0.95)?;
    let b = stats::crossing(&m.pc_norm, &m.sw_mean, (r + 0.05).min(0.9))?;
    Some((a, b))
}

/// The configuration of a side/trapping family whose N is closest to `n`.
fn closest<'a>(s: &'a Summary, side: &str, trap: &str, n: f64) -> Option<&'a ConfigCurves> {
    s.configs
        .iter()
        .filter(|c| c.side == side && c.trapping == trap)
        .min_by(|a, b| {
            (a.n.ln() - n.ln())
                .abs()
                .total_cmp(&(b.n.ln() - n.ln()).abs())
        })
}

fn mean_of(s: &Summary, id: u64) -> Option<&MeanCurve> {
    s.mean.iter().find(|m| m.config_id == id)
}

/// Our numbers beside the thesis's.
pub fn comparisons(s: &Summary) -> Vec<Comparison> {
    let mut out = Vec::new();
    let alpha = |side: &str, target: &str| {
        s.alpha.iter().find(|a| {
            family_has(&a.family, &format!("side={side}"))
                && family_has(&a.family, "trapping=with")
                && a.target == target
        })
    };
    for (target, thesis, eq) in [
        ("sw=0.4", 2.4, "eq. 5.2"),
        ("sw=0.2", 0.6, "eq. 5.1"),
        ("residual", 0.6, "§5.5 conclusions"),
    ] {
        if let Some(a) = alpha("open", target).filter(|a| a.sizes.len() >= 2) {
            let mut c = Comparison::new(
                &format!("α of σ(s_w) = α/√N at {target}, open side"),
                eq,
                &format!("{thesis}"),
                Some(thesis),
                Some(a.alpha),
            );
            c.ours_text = format!(
                "{:.3} [{:.3}, {:.3}] ({} sizes)",
                a.alpha,
                a.lo,
                a.hi,
                a.sizes.len()
            );
            out.push(c);
        }
    }
    for (side, trap, thesis, src) in [
        ("open", "with", 0.18, "§4.2.2 (N = 1000)"),
        ("open", "without", 0.0, "§4.2.2 (N = 1000)"),
    ] {
        if let Some(c) = closest(s, side, trap, 1000.0) {
            if let Some(m) = mean_of(s, c.config_id) {
                out.push(Comparison::new(
                    &format!(
                        "residual s_w at p̄c = {:.0}, {side} side, {trap}-trap, N = {:.0}",
                        m.pc_norm.last().unwrap_or(&0.0),
                        c.n
                    ),
                    src,
                    &format!("≈ {thesis}"),
                    Some(thesis),
                    residual(m),
                ));
            }
        }
    }
    if let Some(c) = closest(s, "open", "with", 1000.0) {
        if let Some((a, b)) = mean_of(s, c.config_id).and_then(drop_span) {
            let mut cmp = Comparison::new(
                &format!(
                    "p̄c span of the sharp drop (mean s_w 0.95 → residual + 0.05), N = {:.0}",
                    c.n
                ),
                "§4.2.2",
                "6.5 – 11.0",
                Some(6.5),
                Some(a),
            );
            cmp.ours_text = format!(
                "{a:.2} – {b:.2} (differences {:+.2} / {:+.2})",
                a - 6.5,
                b - 11.0
            );
            out.push(cmp);
        }
    }
    let n_sizes = |fam: &str| s.configs.iter().filter(|c| c.family == fam).count();
    for (fam, target, n) in &s.representative_n {
        if !family_has(fam, "trapping=with") || n_sizes(fam) < 2 {
            continue;
        }
        let mut c = Comparison::new(
            &format!(
                "smallest N with |bias| + 95 % CI < 0.02 at {target}, {}",
                figures::short_family(fam)
            ),
            "§5.2",
            "≈ 20,000",
            Some(20000.0),
            *n,
        );
        c.ours_text = match n {
            Some(v) => format!("{v:.0}"),
            None => "not resolved: only the largest size (the reference) qualifies".into(),
        };
        out.push(c);
    }
    // Bias magnitudes the thesis quotes (§5.2): N = 20,000 against N = 40,000 (0.02 near
    // s_w = 0.4, 0.002 at residual) and N = 100 against N = 40,000 (0.34 and ≈ 0.1). The
    // reference of every bias is the largest N of the family.
    let quoted = [
        (20000.0, "sw=0.4", 0.02, "0.02"),
        (20000.0, "residual", 0.002, "0.002"),
        (100.0, "sw=0.4", 0.34, "0.34"),
        (100.0, "residual", 0.1, "≈ 0.1"),
    ];
    for (n, target, thesis, thesis_text) in quoted {
        for b in s
            .bias
            .iter()
            .filter(|b| b.target == target && b.n == n && family_has(&b.family, "trapping=with"))
        {
            let n_ref = s
                .bias
                .iter()
                .filter(|x| x.family == b.family && x.target == b.target)
                .map(|x| x.n)
                .fold(0.0, f64::max);
            if n_ref <= n {
                continue;
            }
            let mut c = Comparison::new(
                &format!(
                    "bias |s̄_w(N = {n:.0}) − s̄_w(N = {n_ref:.0})| at {target} (p̄c = {:.2}), {}",
                    b.pc_norm_at,
                    figures::short_family(&b.family)
                ),
                "§5.2",
                thesis_text,
                Some(thesis),
                Some(b.bias.abs()),
            );
            c.ours_text = format!("{:.3} ± {:.3}", b.bias.abs(), b.ci95);
            out.push(c);
        }
    }
    // σ of the residual saturation of the smallest size.
    if let Some(p) = s
        .sigma
        .iter()
        .filter(|p| p.target == "residual" && family_has(&p.family, "side=open"))
        .min_by(|a, b| a.n.total_cmp(&b.n))
    {
        out.push(Comparison::new(
            &format!("σ(s_w) of the residual saturation, N = {:.0}", p.n),
            "§5.2 (N = 100)",
            "≈ 0.02",
            Some(0.02),
            Some(p.sigma),
        ));
    }
    for (id, at, what, a, lo, hi) in &s.sub_alpha {
        let (thesis, eq) = match (what.as_str(), *at) {
            ("porosity", _) => (0.065, "eq. 5.3"),
            ("saturation", x) if (x - 0.4).abs() < 0.05 => (2.3, "eq. 5.4"),
            ("saturation", _) => (0.68, "eq. 5.5"),
            _ => continue,
        };
        let mut c = Comparison::new(
            &format!("α of σ({what} of subdomains) at global s_w ≈ {at} (c{id:03})"),
            eq,
            &format!("{thesis}"),
            Some(thesis),
            Some(*a),
        );
        c.ours_text = format!("{a:.3} [{lo:.3}, {hi:.3}]");
        out.push(c);
    }
    out
}

/// A figure of the report.
#[derive(Debug, Clone)]
pub struct Figure {
    pub file: String,
    pub caption: String,
}

/// Renders every figure that the summary supports into `dir`.
pub fn render_figures(s: &Summary, dir: &Path) -> Result<Vec<Figure>, ReportError> {
    let mut figs = Vec::new();
    let mut push = |file: String, caption: String| figs.push(Figure { file, caption });
    // Fig. 4.9-style scatter for every configuration (all seeds + mean).
    for c in &s.configs {
        if let Some(m) = mean_of(s, c.config_id) {
            let f = format!("scatter_c{:03}.svg", c.config_id);
            figures::scatter_with_mean(
                &dir.join(&f),
                &format!(
                    "N = {:.0}, {}-side, {}-trap: all seeds",
                    c.n, c.side, c.trapping
                ),
                c,
                m,
            )?;
            push(f, format!("All (p̄c, s_w) points of the {} seeds with their mean curve (cf. thesis fig. 4.9), configuration c{:03}.", c.sw.len(), c.config_id));
        }
    }
    // Figs. 5.1–5.2 per family, 5.3 per family.
    let mut fams: Vec<String> = s.configs.iter().map(|c| c.family.clone()).collect();
    fams.sort();
    fams.dedup();
    for (k, fam) in fams.iter().enumerate() {
        let mut cs: Vec<(&ConfigCurves, &MeanCurve)> = s
            .configs
            .iter()
            .filter(|c| &c.family == fam)
            .filter_map(|c| mean_of(s, c.config_id).map(|m| (c, m)))
            .collect();
        cs.sort_by(|a, b| a.0.n.total_cmp(&b.0.n));
        if cs.len() > 1 {
            let f = format!("mean_by_n_f{k}.svg");
            figures::mean_curves_by_n(
                &dir.join(&f),
                &format!("Mean curves by N ({})", figures::short_family(fam)),
                &cs,
            )?;
            push(f, format!("Mean p̄c–s_w curves by sample size with σ(s_w) beneath (cf. thesis figs. 5.1–5.2), {}.", figures::short_family(fam)));
            let pts: Vec<_> = s
                .sigma
                .iter()
                .filter(|p| &p.family == fam)
                .cloned()
                .collect();
            let fits: Vec<_> = s
                .alpha
                .iter()
                .filter(|a| &a.family == fam)
                .cloned()
                .collect();
            if !pts.is_empty() {
                let f = format!("sigma_vs_n_f{k}.svg");
                figures::sigma_vs_n(
                    &dir.join(&f),
                    &format!("σ(s_w) vs ∛N ({})", figures::short_family(fam)),
                    &pts,
                    &fits,
                )?;
                push(f, format!("σ(s_w) against ∛N on log–log axes with fitted α/√N lines (cf. thesis fig. 5.3), {}.", figures::short_family(fam)));
            }
        }
    }
    // Figs. 5.13–5.14: s_w and D* by aspect ratio (when the study varies it) or by configuration.
    let mut aspects: Vec<f64> = s.configs.iter().map(|c| c.aspect).collect();
    aspects.sort_by(f64::total_cmp);
    aspects.dedup();
    if aspects.len() > 1 {
        for (what, file) in [("sw", "sw_by_aspect.svg"), ("depth", "depth_by_aspect.svg")] {
            let curves: Vec<(String, Vec<(f64, f64)>)> = s
                .configs
                .iter()
                .filter_map(|c| {
                    let m = mean_of(s, c.config_id)?;
                    let y = if what == "sw" {
                        &m.sw_mean
                    } else {
                        &m.depth_mean
                    };
                    Some((
                        format!("H/L = {}, {}-side", c.aspect, c.side),
                        m.pc_norm.iter().copied().zip(y.iter().copied()).collect(),
                    ))
                })
                .collect();
            let ydesc = if what == "sw" {
                "mean s_w (–)"
            } else {
                "penetration depth D* = D_p/H (–)"
            };
            figures::curves_by_label(
                &dir.join(file),
                &format!(
                    "{} by aspect ratio",
                    if what == "sw" { "s_w" } else { "D*" }
                ),
                ydesc,
                &curves,
            )?;
            push(
                file.into(),
                format!(
                    "Mean {} against p̄c by aspect ratio (cf. thesis figs. 5.13–5.14).",
                    if what == "sw" { "s_w" } else { "D*" }
                ),
            );
        }
    } else if !s.mean.is_empty() {
        let curves: Vec<(String, Vec<(f64, f64)>)> = s
            .configs
            .iter()
            .filter_map(|c| {
                let m = mean_of(s, c.config_id)?;
                Some((
                    format!("N = {:.0}, {}-side", c.n, c.side),
                    m.pc_norm
                        .iter()
                        .copied()
                        .zip(m.depth_mean.iter().copied())
                        .collect(),
                ))
            })
            .collect();
        figures::curves_by_label(
            &dir.join("depth.svg"),
            "Penetration depth D*",
            "D* = D_p/H (–)",
            &curves,
        )?;
        push(
            "depth.svg".into(),
            "Mean normalised penetration depth D* against p̄c (thesis eq. 5.6).".into(),
        );
    }
    // Figs. 5.11–5.12: layer profiles per configuration.
    let mut ids: Vec<u64> = s.layers.iter().map(|l| l.config_id).collect();
    ids.dedup();
    for id in ids {
        let ps: Vec<_> = s.layers.iter().filter(|l| l.config_id == id).collect();
        let Some(c) = s.config(id) else { continue };
        let f = format!("layers_c{id:03}.svg");
        figures::layer_profiles(
            &dir.join(&f),
            &format!("Layer saturation, N = {:.0}, {}-side", c.n, c.side),
            &ps,
        )?;
        push(f, format!("Mean layer saturation against height y/H at several p̄c (cf. thesis figs. 5.11–5.12), configuration c{id:03}."));
    }
    // Figs. 5.4–5.6.
    let mut sub_ids: Vec<u64> = s.subsampling.iter().map(|p| p.config_id).collect();
    sub_ids.dedup();
    for id in sub_ids {
        let pts: Vec<_> = s
            .subsampling
            .iter()
            .filter(|p| p.config_id == id)
            .cloned()
            .collect();
        for (sat, name) in [(false, "porosity"), (true, "saturation")] {
            let f = format!("subsampling_{name}_c{id:03}.svg");
            figures::subsampling(&dir.join(&f), &format!("Subdomain {name}"), &pts, sat)?;
            push(f, format!("Subdomain {name} by size, and its σ against ∛N_sub (cf. thesis figs. 5.4–5.6), configuration c{id:03}."));
        }
    }
    if !s.clusters.is_empty() {
        let labelled: Vec<(String, &analysis::stages::ClusterStats)> = s
            .clusters
            .iter()
            .filter_map(|c| {
                s.config(c.config_id)
                    .map(|cc| (format!("N = {:.0}, {}-side", cc.n, cc.side), c))
            })
            .collect();
        figures::cluster_histogram(
            &dir.join("clusters.svg"),
            "Trapped W clusters",
            &labelled,
            25,
        )?;
        push("clusters.svg".into(), "Distribution of the local capillary pressure at which W clusters were trapped (cf. thesis fig. 4.5).".into());
    }
    Ok(figs)
}

/// Runs the analysis of an existing dataset and writes `reports/<study>/report.md` + SVGs.
pub fn build(study: &Study, dataset: &Path, reports_root: &Path) -> Result<PathBuf, ReportError> {
    let opts = AnalysisOptions::from_table(study.file.analysis.as_ref())?;
    let summary = analysis::run_all(dataset, &opts)?;
    let dir = reports_root.join(study.name());
    std::fs::create_dir_all(&dir)
        .map_err(|e| ReportError::Io(format!("{}: {e}", dir.display())))?;
    let figs = render_figures(&summary, &dir)?;
    let md = markdown(study, &summary, &figs);
    let path = dir.join("report.md");
    crate::store::write_atomic(&path, md.as_bytes()).map_err(|e| ReportError::Io(e.to_string()))?;
    Ok(path)
}

/// The report text.
pub fn markdown(study: &Study, s: &Summary, figs: &[Figure]) -> String {
    let mut m = String::new();
    let _ = writeln!(
        m,
        "# {}\n",
        study.file.title.as_deref().unwrap_or(study.name())
    );
    let _ = writeln!(
        m,
        "Study `{}` (spec hash `{}`), porestudy {}. {} runs in {} configurations; {:.1} CPU-s of simulation in total.\n",
        study.name(),
        study.spec_hash,
        crate::store::VERSION,
        s.n_runs,
        s.configs.len(),
        s.total_seconds
    );
    let planned = study.file.seeds.as_ref().map(|s| s.0.len()).unwrap_or(0);
    let present = s.configs.iter().map(|c| c.sw.len()).max().unwrap_or(0);
    if planned > present {
        let _ = writeln!(
            m,
            "**Partial dataset:** {present} of the {planned} seeds of the study per configuration (run with `--max-seeds`); rerunning the study completes it.\n"
        );
    }
    let _ = writeln!(m, "Pressures are normalised as p̄c = pc·D̄/γ (thesis eq. 4.1) with D̄ the number-mean sphere diameter of each packing.\n");
    let _ = writeln!(m, "## Our numbers beside the thesis\n");
    let _ = writeln!(m, "| quantity | thesis | source | ours | ours − thesis |");
    let _ = writeln!(m, "|---|---|---|---|---|");
    for c in comparisons(s) {
        let d = c
            .difference()
            .map(|d| format!("{d:+.3}"))
            .unwrap_or_else(|| "–".into());
        // A `|` inside a cell would end it (GitHub-flavoured Markdown tables).
        let cell = |t: &str| t.replace('|', "\\|");
        let _ = writeln!(
            m,
            "| {} | {} | {} | {} | {} |",
            cell(&c.quantity),
            cell(&c.thesis),
            cell(&c.source),
            cell(&c.ours_text),
            d
        );
    }
    let _ = writeln!(m, "\n## Configurations\n");
    let _ = writeln!(
        m,
        "| config | N | side | trapping | aspect | seeds | residual s_w (mean ± σ) |"
    );
    let _ = writeln!(m, "|---|---|---|---|---|---|---|");
    for c in &s.configs {
        let (r, sd) = mean_of(s, c.config_id)
            .map(|m| {
                (
                    *m.sw_mean.last().unwrap_or(&f64::NAN),
                    *m.sw_std.last().unwrap_or(&f64::NAN),
                )
            })
            .unwrap_or((f64::NAN, f64::NAN));
        let _ = writeln!(
            m,
            "| c{:03} | {:.0} | {} | {} | {} | {} | {:.3} ± {:.3} |",
            c.config_id,
            c.n,
            c.side,
            c.trapping,
            c.aspect,
            c.sw.len(),
            r,
            sd
        );
    }
    let _ = writeln!(m, "\n## Figures\n");
    for f in figs {
        let _ = writeln!(m, "![{}]({})\n\n*{}*\n", f.file, f.file, f.caption);
    }
    let _ = writeln!(
        m,
        "## Study specification\n\n```toml\n{}```",
        study.canonical
    );
    m
}
