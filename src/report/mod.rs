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
    #[error(transparent)]
    Store(#[from] crate::store::StoreError),
    /// The dataset was written for a different simulation specification.
    #[error(
        "dataset {dataset} was written for simulation spec hash {found}, but {study_file} has spec \
         hash {expected}: the simulation settings differ, so its numbers do not describe this study. \
         Nothing was changed. Analyse it with the study file that produced it (its specification \
         is in {dataset}/manifest.toml), or run this study (porestudy run; --force moves the old \
         dataset aside)"
    )]
    SpecMismatch {
        dataset: String,
        study_file: String,
        found: String,
        expected: String,
    },
    /// Part files of different specifications in one dataset folder.
    #[error("dataset {dataset}: runs part {part} has spec hash {found}, the manifest {expected}")]
    MixedParts {
        dataset: String,
        part: String,
        found: String,
        expected: String,
    },
}

/// Where a report's numbers come from.
#[derive(Debug, Clone)]
pub struct Provenance {
    /// Spec hash of the dataset (its manifest, checked against every `runs` part).
    pub dataset_spec_hash: String,
    /// Code revisions that wrote the finished runs, with their run counts (from the `runs`
    /// parts' metadata; `unknown` for parts written before revisions were recorded).
    pub data_revisions: Vec<(String, usize)>,
    /// Code revision of this binary (which ran the analysis).
    pub analysis_revision: String,
    /// When the report was generated (UTC).
    pub date: String,
}

/// Checks that `dataset` belongs to `study` (same simulation spec hash in the manifest and in
/// every `runs` part) and collects the provenance for the report. Reads only metadata.
pub fn check_dataset(study: &Study, dataset: &Path) -> Result<Provenance, ReportError> {
    let m = crate::store::Manifest::read(dataset)?;
    if m.spec_hash != study.spec_hash {
        return Err(ReportError::SpecMismatch {
            dataset: dataset.display().to_string(),
            study_file: study.source.clone(),
            found: m.spec_hash,
            expected: study.spec_hash.clone(),
        });
    }
    let runs = dataset.join("runs");
    let mut parts: Vec<PathBuf> = std::fs::read_dir(&runs)
        .map(|rd| {
            rd.flatten()
                .map(|e| e.path())
                .filter(|p| {
                    p.file_name()
                        .map(|n| n.to_string_lossy())
                        .is_some_and(|n| n.starts_with("part-") && n.ends_with(".parquet"))
                })
                .collect()
        })
        .unwrap_or_default();
    parts.sort();
    let mut revs: std::collections::BTreeMap<String, usize> = Default::default();
    for p in &parts {
        let kv = crate::store::part_metadata(p)?;
        let get = |k: &str| kv.iter().find(|(key, _)| key == k).map(|(_, v)| v.clone());
        let h = get("porestudy.spec_hash").unwrap_or_default();
        if h != m.spec_hash {
            return Err(ReportError::MixedParts {
                dataset: dataset.display().to_string(),
                part: p.display().to_string(),
                found: h,
                expected: m.spec_hash,
            });
        }
        *revs
            .entry(get("porestudy.code_revision").unwrap_or_else(|| "unknown".into()))
            .or_default() += 1;
    }
    let mut data_revisions: Vec<(String, usize)> = revs.into_iter().collect();
    data_revisions.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    Ok(Provenance {
        dataset_spec_hash: m.spec_hash,
        data_revisions,
        analysis_revision: crate::provenance::CODE_REVISION.to_string(),
        date: crate::provenance::utc_date_time(crate::provenance::unix_now()),
    })
}

pub mod compare;
pub mod mech;
pub mod pendular;

/// The sharp drop of a mean curve starts where the mean s_w falls below this…
pub const DROP_START: f64 = 0.95;
/// …and ends where it falls below the residual s_w plus this (capped at 0.9).
pub const DROP_END_ABOVE_RESIDUAL: f64 = 0.05;

fn residual(m: &MeanCurve) -> Option<f64> {
    m.sw_mean.last().copied()
}

/// p̄c span of the sharp drop of a mean curve: from mean s_w = [`DROP_START`] to mean s_w =
/// residual + [`DROP_END_ABOVE_RESIDUAL`] (the thesis's "sharp decrease", §4.2.2).
pub fn drop_span(m: &MeanCurve) -> Option<(f64, f64)> {
    let r = residual(m)?;
    let a = stats::crossing(&m.pc_norm, &m.sw_mean, DROP_START)?;
    let b = stats::crossing(
        &m.pc_norm,
        &m.sw_mean,
        (r + DROP_END_ABOVE_RESIDUAL).min(0.9),
    )?;
    Some((a, b))
}

fn mean_of(s: &Summary, id: u64) -> Option<&MeanCurve> {
    s.mean.iter().find(|m| m.config_id == id)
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
    let prov = check_dataset(study, dataset)?;
    let opts: AnalysisOptions = study.file.analysis.clone().unwrap_or_default();
    let summary = analysis::run_all(dataset, &opts)?;
    let dir = reports_root.join(study.name());
    std::fs::create_dir_all(&dir)
        .map_err(|e| ReportError::Io(format!("{}: {e}", dir.display())))?;
    let refs = compare::for_study(study).map_err(ReportError::Io)?;
    let figs = render_figures(&summary, &dir)?;
    let mech_figs = mech::render(&summary, &dir)?;
    let pen_figs = pendular::render(&summary, &dir)?;
    let mut md = markdown(study, &summary, &figs, &prov, &refs);
    let spec_at = md.rfind("## Study specification").unwrap_or(md.len());
    md.insert_str(
        spec_at,
        &(mech::section(&summary, &refs.mechanics, &mech_figs)
            + &pendular::section(&summary, &refs.pendular, &pen_figs)),
    );
    let path = dir.join("report.md");
    crate::store::write_atomic(&path, md.as_bytes()).map_err(|e| ReportError::Io(e.to_string()))?;
    Ok(path)
}

/// The report text.
pub fn markdown(
    study: &Study,
    s: &Summary,
    figs: &[Figure],
    prov: &Provenance,
    refs: &compare::References,
) -> String {
    let opts = study.file.analysis.clone().unwrap_or_default();
    let mut m = String::new();
    let _ = writeln!(
        m,
        "# {}\n",
        study.file.title.as_deref().unwrap_or(study.name())
    );
    let data_revs = prov
        .data_revisions
        .iter()
        .map(|(r, n)| format!("`{r}` ({n} runs)"))
        .collect::<Vec<_>>()
        .join(", ");
    let _ = writeln!(
        m,
        "Study `{}`, dataset spec hash `{}`. Data written by code revision {}; analysed by \
         porestudy {} at revision `{}` on {}. {} runs in {} configurations; {:.1} CPU-s of \
         simulation in total.\n",
        study.name(),
        prov.dataset_spec_hash,
        if data_revs.is_empty() {
            "–".to_string()
        } else {
            data_revs
        },
        crate::store::VERSION,
        prov.analysis_revision,
        prov.date,
        s.n_runs,
        s.configs.len(),
        s.total_seconds
    );
    if prov.data_revisions.len() > 1 {
        let _ = writeln!(
            m,
            "**Mixed code revisions:** the runs of this dataset were written by {} different \
             revisions; numbers may mix results of different code.\n",
            prov.data_revisions.len()
        );
    }
    let planned = study.file.seeds.as_ref().map(|s| s.0.len()).unwrap_or(0);
    let present = s.configs.iter().map(|c| c.sw.len()).max().unwrap_or(0);
    if planned > present {
        let _ = writeln!(
            m,
            "**Partial dataset:** {present} of the {planned} seeds of the study per configuration (a run with `--max-seeds`, or runs that failed — the run log names them); rerunning the study completes it where the failure was not deterministic.\n"
        );
    }
    let _ = writeln!(m, "Pressures are normalised as p̄c = pc·D̄/γ (thesis eq. 4.1) with D̄ the number-mean sphere diameter of each packing.\n");
    let _ = writeln!(m, "## Our numbers beside the thesis\n");
    if let Some(n) = &refs.note {
        let _ = writeln!(m, "{n}\n");
    }
    let _ = writeln!(
        m,
        "Each thesis number is compared only with our number of the same quantity, sample size N \
         (within {:.0} %) and protocol (side, trapping); where this study has no such measurement \
         the row says *not measured*, and where it cannot give one (a single seed) *not \
         measurable*. Intervals are 95 %: bootstrap over seeds for α, Student t for the free \
         exponent and Welch t for biases. Thesis numbers and sources: \
         `studies/references/{}.toml`.\n",
        compare::N_TOLERANCE * 100.0,
        study.name()
    );
    let rows = compare::compare(s, &opts, &refs.reference);
    if rows.is_empty() {
        let _ = writeln!(m, "(no thesis reference numbers for this study)\n");
    } else {
        let _ = writeln!(m, "| quantity | thesis | source | ours | ours − thesis |");
        let _ = writeln!(m, "|---|---|---|---|---|");
        // A `|` inside a cell would end it (GitHub-flavoured Markdown tables).
        let cell = |t: &str| t.replace('|', "\\|");
        for c in &rows {
            let d = c
                .difference
                .map(|d| format!("{d:+.3}"))
                .unwrap_or_else(|| "–".into());
            let _ = writeln!(
                m,
                "| {} | {} | {} | {} | {} |",
                cell(&c.quantity),
                cell(&c.thesis),
                cell(&c.source),
                cell(&c.ours),
                d
            );
        }
    }
    let _ = writeln!(m, "\n## Configurations\n");
    let _ = writeln!(
        m,
        "| config | N | side | trapping | aspect | seeds | residual s_w (mean ± σ) |"
    );
    let _ = writeln!(m, "|---|---|---|---|---|---|---|");
    for c in &s.configs {
        let resid = mean_of(s, c.config_id)
            .map(|m| {
                let r = *m.sw_mean.last().unwrap_or(&f64::NAN);
                if c.sw.len() >= 2 {
                    format!("{r:.3} ± {:.3}", m.sw_std.last().unwrap_or(&f64::NAN))
                } else {
                    format!("{r:.3} (1 seed: σ not measurable)")
                }
            })
            .unwrap_or_else(|| "–".into());
        let _ = writeln!(
            m,
            "| c{:03} | {:.0} | {} | {} | {} | {} | {} |",
            c.config_id,
            c.n,
            c.side,
            c.trapping,
            c.aspect,
            c.sw.len(),
            resid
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
