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
    /// A reference file (`studies/references/<study>.toml`) that cannot be read or parsed.
    #[error(transparent)]
    References(#[from] claim::ReferenceError),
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

pub mod claim;
pub mod compare;
pub mod md;
pub mod mech;
pub mod pendular;
pub mod verdict;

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

/// Everything a report section reads.
pub struct Context<'a> {
    pub study: &'a Study,
    pub summary: &'a Summary,
    pub prov: &'a Provenance,
    pub refs: &'a claim::References,
    pub opts: AnalysisOptions,
}

/// Renders a section's figures into the report folder.
pub type RenderFn = fn(&Summary, &Path) -> Result<Vec<Figure>, ReportError>;
/// Writes a section's text, given its rendered figures (empty when it has none).
pub type TextFn = fn(&Context, &[Figure]) -> String;

/// A report section: its figures and its text. A new section is one function (or two) and one
/// line of [`SECTIONS`].
pub struct Section {
    pub name: &'static str,
    pub figures: Option<RenderFn>,
    pub text: TextFn,
}

/// Name of the drainage figures' section.
pub const FIGURES: &str = "figures";

/// The sections of a report, in order. Sections without data write nothing.
pub const SECTIONS: &[Section] = &[
    Section {
        name: "header",
        figures: None,
        text: header,
    },
    Section {
        name: "thesis",
        figures: None,
        text: thesis_numbers,
    },
    Section {
        name: "configurations",
        figures: None,
        text: configurations,
    },
    Section {
        name: FIGURES,
        figures: Some(render_figures),
        text: drainage_figures,
    },
    Section {
        name: mech::SECTION,
        figures: Some(mech::render),
        text: mech::section,
    },
    Section {
        name: verdict::SECTION,
        figures: Some(verdict::render),
        text: verdict::section,
    },
    Section {
        name: pendular::SECTION,
        figures: Some(pendular::render),
        text: pendular::section,
    },
    Section {
        name: "specification",
        figures: None,
        text: specification,
    },
];

/// The report text: every section of [`SECTIONS`] in order, each with its figures
/// (`figures[k]` for section k; missing entries mean none).
pub fn compose(ctx: &Context, figures: &[Vec<Figure>]) -> String {
    SECTIONS
        .iter()
        .enumerate()
        .map(|(k, sec)| (sec.text)(ctx, figures.get(k).map_or(&[][..], |f| f.as_slice())))
        .collect()
}

/// Runs the analysis of an existing dataset and writes `reports/<study>/report.md` + SVGs.
pub fn build(study: &Study, dataset: &Path, reports_root: &Path) -> Result<PathBuf, ReportError> {
    let prov = check_dataset(study, dataset)?;
    let opts: AnalysisOptions = study.file.analysis.clone().unwrap_or_default();
    let summary = analysis::run_all(dataset, &opts)?;
    let dir = reports_root.join(study.name());
    std::fs::create_dir_all(&dir)
        .map_err(|e| ReportError::Io(format!("{}: {e}", dir.display())))?;
    let refs = claim::for_study(study)?;
    let figures = SECTIONS
        .iter()
        .map(|sec| sec.figures.map_or(Ok(Vec::new()), |r| r(&summary, &dir)))
        .collect::<Result<Vec<_>, _>>()?;
    let ctx = Context {
        study,
        summary: &summary,
        prov: &prov,
        refs: &refs,
        opts,
    };
    let md = compose(&ctx, &figures);
    let path = dir.join("report.md");
    crate::store::write_atomic(&path, md.as_bytes()).map_err(|e| ReportError::Io(e.to_string()))?;
    Ok(path)
}

/// The report text with the drainage figures `figs` (and no mechanics or pendular figures).
pub fn markdown(
    study: &Study,
    s: &Summary,
    figs: &[Figure],
    prov: &Provenance,
    refs: &claim::References,
) -> String {
    let ctx = Context {
        study,
        summary: s,
        prov,
        refs,
        opts: study.file.analysis.clone().unwrap_or_default(),
    };
    let figures: Vec<Vec<Figure>> = SECTIONS
        .iter()
        .map(|sec| {
            if sec.name == FIGURES {
                figs.to_vec()
            } else {
                Vec::new()
            }
        })
        .collect();
    compose(&ctx, &figures)
}

/// Title and provenance.
fn header(ctx: &Context, _: &[Figure]) -> String {
    let (study, s, prov) = (ctx.study, ctx.summary, ctx.prov);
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
    m
}

/// The line that stands in for an empty hydraulic table: no thesis numbers at all, or a
/// pointer to the sections below that evaluate this study's mechanics or pendular claims.
fn no_hydraulic_rows(ctx: &Context) -> String {
    let shown: Vec<&str> = [
        (
            claim::Domain::Mechanics,
            !ctx.summary.mech.is_empty(),
            "the mechanics",
        ),
        (
            claim::Domain::Pendular,
            !ctx.summary.pendular.is_empty(),
            "the pendular bridges",
        ),
    ]
    .into_iter()
    .filter(|(d, data, _)| *data && !ctx.refs.of(*d).is_empty())
    .map(|(.., what)| what)
    .collect();
    if ctx.refs.claims.is_empty() {
        "(no thesis reference numbers for this study)".into()
    } else if shown.is_empty() {
        "(no thesis reference numbers that this dataset measures)".into()
    } else {
        format!(
            "(no thesis numbers on the drainage curves for this study; its thesis claims on {} \
             are evaluated in their sections below)",
            shown.join(" and ")
        )
    }
}

/// Our hydraulic numbers beside the thesis's (`report::compare`).
fn thesis_numbers(ctx: &Context, _: &[Figure]) -> String {
    let mut m = String::new();
    let _ = writeln!(m, "## Our numbers beside the thesis\n");
    if let Some(n) = &ctx.refs.note {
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
        ctx.study.name()
    );
    let rows = compare::compare(ctx.summary, &ctx.opts, ctx.refs);
    if rows.is_empty() {
        let _ = writeln!(m, "{}\n", no_hydraulic_rows(ctx));
    } else {
        let mut t = md::Table::new(&["quantity", "thesis", "source", "ours", "ours − thesis"]);
        for c in &rows {
            let d = c
                .difference
                .map(|d| format!("{d:+.3}"))
                .unwrap_or_else(|| "–".into());
            t.row([&c.quantity, &c.thesis, &c.source, &c.ours, &d]);
        }
        m += &t.finish();
    }
    m
}

/// The drainage configurations with their residual s_w.
fn configurations(ctx: &Context, _: &[Figure]) -> String {
    let s = ctx.summary;
    let mut m = String::new();
    let _ = writeln!(m, "\n## Configurations\n");
    let mut t = md::Table::new(&[
        "config",
        "N",
        "side",
        "trapping",
        "aspect",
        "seeds",
        "residual s_w (mean ± σ)",
    ]);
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
        t.row([
            format!("c{:03}", c.config_id),
            format!("{:.0}", c.n),
            c.side.clone(),
            c.trapping.clone(),
            c.aspect.to_string(),
            c.sw.len().to_string(),
            resid,
        ]);
    }
    m += &t.finish();
    m
}

/// The drainage figures.
fn drainage_figures(_: &Context, figs: &[Figure]) -> String {
    format!("\n## Figures\n\n{}", md::figure_list(figs))
}

/// The study file as the dataset's manifest records it.
fn specification(ctx: &Context, _: &[Figure]) -> String {
    format!(
        "## Study specification\n\n```toml\n{}```\n",
        ctx.study.canonical
    )
}

#[cfg(test)]
mod tests;
