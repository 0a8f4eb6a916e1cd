//! Our numbers beside the thesis's, as data: each study has a list of thesis reference numbers
//! (`studies/references/<study>.toml`, `[[reference]]` rows with quantity, value, N, protocol
//! and thesis source). A reference row is compared only with the measured row of the same
//! quantity, sample size N and protocol (side, trapping, cascade, aspect); without one the
//! report says "not measured", and a measured row that cannot give a number (one seed) says so.

use super::drop_span;
use crate::analysis::stages::{ConfigCurves, MeanCurve, Summary};
use crate::analysis::AnalysisOptions;
use serde::de::Error as _;
use serde::{Deserialize, Deserializer};

/// Reference numbers of the shipped studies, keyed by study name (compiled in, so that the
/// embedded quickstart and installed binaries carry them).
pub const BUILTIN: [(&str, &str); 11] = [
    (
        "bishop-40k",
        include_str!("../../studies/references/bishop-40k.toml"),
    ),
    (
        "pendular",
        include_str!("../../studies/references/pendular.toml"),
    ),
    (
        "bishop",
        include_str!("../../studies/references/bishop.toml"),
    ),
    (
        "bishop-large",
        include_str!("../../studies/references/bishop-large.toml"),
    ),
    (
        "bishop-loose",
        include_str!("../../studies/references/bishop-loose.toml"),
    ),
    (
        "quickstart",
        include_str!("../../studies/references/quickstart.toml"),
    ),
    (
        "model-test",
        include_str!("../../studies/references/model-test.toml"),
    ),
    (
        "culligan",
        include_str!("../../studies/references/culligan.toml"),
    ),
    (
        "rev-size",
        include_str!("../../studies/references/rev-size.toml"),
    ),
    (
        "rev-subsampling",
        include_str!("../../studies/references/rev-subsampling.toml"),
    ),
    (
        "rev-boundaries",
        include_str!("../../studies/references/rev-boundaries.toml"),
    ),
];

/// Two N agree when they differ by at most this fraction (box- and file-based studies have a
/// mean N that is not an integer; count-based studies match exactly).
pub const N_TOLERANCE: f64 = 0.02;

/// What a reference number measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    /// α of σ(s_w) = α/√N at a target (thesis eqs. 5.1, 5.2).
    Alpha,
    /// Mean residual s_w (last step) at N.
    ResidualSw,
    /// p̄c span of the sharp drop of the mean curve at N (`value` – `value_hi`).
    DropSpan,
    /// σ(s_w) across seeds at a target and N.
    Sigma,
    /// |bias| of the mean s_w of size N against the largest size `n_ref`.
    Bias,
    /// Smallest N with |bias| + 95 % CI below `threshold` at a target.
    RepresentativeN,
    /// α of σ(subdomain porosity or saturation) = α/√N_sub (eqs. 5.3–5.5).
    SubAlpha,
}

/// One thesis number.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    pub quantity: Quantity,
    /// Mean saturation of the σ/bias/α evaluation (`0.4`) or `"residual"`.
    #[serde(default, deserialize_with = "de_target")]
    pub target: Option<Target>,
    /// Sample size N at which the thesis quotes the number.
    #[serde(default)]
    pub n: Option<f64>,
    /// Reference size of a bias.
    #[serde(default)]
    pub n_ref: Option<f64>,
    #[serde(default = "default_side")]
    pub side: String,
    #[serde(default = "default_trapping")]
    pub trapping: String,
    #[serde(default = "default_cascade")]
    pub cascade: String,
    #[serde(default = "default_aspect")]
    pub aspect: f64,
    /// Bias threshold of a representative N (compared only when the study uses the same).
    #[serde(default)]
    pub threshold: Option<f64>,
    /// `porosity` or `saturation` (sub_alpha).
    #[serde(default)]
    pub what: Option<String>,
    /// Global mean s_w of a sub_alpha.
    #[serde(default)]
    pub at: Option<f64>,
    pub value: f64,
    #[serde(default)]
    pub value_hi: Option<f64>,
    /// How the thesis states it (default: the value).
    #[serde(default)]
    pub text: Option<String>,
    /// Thesis equation, section or figure.
    pub source: String,
}

/// A σ/bias target: a mean saturation or the residual (last step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    Sw(f64),
    Residual,
}

impl Target {
    /// The label the analysis uses (`sw=0.4`, `residual`).
    pub fn label(&self) -> String {
        match self {
            Target::Sw(v) => format!("sw={v}"),
            Target::Residual => "residual".into(),
        }
    }
    fn text(&self) -> String {
        match self {
            Target::Sw(v) => format!("s_w = {v}"),
            Target::Residual => "residual".into(),
        }
    }
}

fn de_target<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Target>, D::Error> {
    let v = toml::Value::deserialize(d)?;
    match (
        v.as_float().or(v.as_integer().map(|i| i as f64)),
        v.as_str(),
    ) {
        (Some(f), _) if f > 0.0 && f < 1.0 => Ok(Some(Target::Sw(f))),
        (_, Some("residual")) => Ok(Some(Target::Residual)),
        _ => Err(D::Error::custom(format!(
            "target = {v}: a mean saturation in (0, 1) or \"residual\""
        ))),
    }
}
fn default_side() -> String {
    "open".into()
}
fn default_trapping() -> String {
    "with".into()
}
fn default_cascade() -> String {
    "per-step".into()
}
fn default_aspect() -> f64 {
    1.0
}

/// A study's reference file: a note printed above the table and the rows.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct References {
    #[serde(default)]
    pub note: Option<String>,
    #[serde(default)]
    pub reference: Vec<Reference>,
    /// Thesis claims about the mechanics (`[[mechanics]]`; report::mech).
    #[serde(default)]
    pub mechanics: Vec<super::mech::MechClaim>,
    /// Thesis claims about the pendular bridges (`[[pendular]]`; report::pendular).
    #[serde(default)]
    pub pendular: Vec<super::pendular::PenClaim>,
}

/// Parses a reference file (`what` names it in errors).
pub fn parse(text: &str, what: &str) -> Result<References, String> {
    let f: References = toml::from_str(text).map_err(|e| format!("{what}: {e}"))?;
    for (i, r) in f.reference.iter().enumerate() {
        let need = |ok: bool, key: &str| {
            if ok {
                Ok(())
            } else {
                Err(format!(
                    "{what}: reference {} ({:?}) needs `{key}`",
                    i + 1,
                    r.quantity
                ))
            }
        };
        match r.quantity {
            Quantity::Alpha => need(r.target.is_some(), "target")?,
            Quantity::ResidualSw => need(r.n.is_some(), "n")?,
            Quantity::DropSpan => {
                need(r.n.is_some(), "n")?;
                need(r.value_hi.is_some(), "value_hi")?
            }
            Quantity::Sigma => {
                need(r.n.is_some(), "n")?;
                need(r.target.is_some(), "target")?
            }
            Quantity::Bias => {
                need(r.n.is_some() && r.n_ref.is_some(), "n and n_ref")?;
                need(r.target.is_some(), "target")?
            }
            Quantity::RepresentativeN => {
                need(r.target.is_some(), "target")?;
                need(r.threshold.is_some(), "threshold")?
            }
            Quantity::SubAlpha => need(r.what.is_some() && r.at.is_some(), "what and at")?,
        }
    }
    Ok(f)
}

/// The reference numbers of a study: `references/<name>.toml` beside the study file if it
/// exists, else the built-in list of a shipped study, else none.
pub fn for_study(study: &crate::study::Study) -> Result<References, String> {
    let local = study
        .base_dir
        .join("references")
        .join(format!("{}.toml", study.name()));
    if local.is_file() {
        let text =
            std::fs::read_to_string(&local).map_err(|e| format!("{}: {e}", local.display()))?;
        return parse(&text, &local.display().to_string());
    }
    match BUILTIN.iter().find(|(n, _)| *n == study.name()) {
        Some((n, text)) => parse(text, &format!("built-in references of {n}")),
        None => Ok(References::default()),
    }
}

/// One row of the comparison table.
#[derive(Debug, Clone)]
pub struct Row {
    pub quantity: String,
    pub thesis: String,
    pub source: String,
    pub ours: String,
    /// ours − thesis, when both are numbers.
    pub difference: Option<f64>,
    /// False for "not measured" / "not measurable" rows.
    pub measured: bool,
}

fn family_get<'a>(fam: &'a str, key: &str) -> Option<&'a str> {
    fam.split(';')
        .find_map(|kv| kv.strip_prefix(key).and_then(|r| r.strip_prefix('=')))
}

/// Does a family key (configuration key without N) have the reference's protocol?
fn protocol_matches(fam: &str, r: &Reference) -> bool {
    family_get(fam, "side") == Some(r.side.as_str())
        && family_get(fam, "trapping") == Some(r.trapping.as_str())
        && family_get(fam, "cascade").is_none_or(|c| c == r.cascade)
        && family_get(fam, "aspect")
            .and_then(|a| a.parse::<f64>().ok())
            .is_none_or(|a| a == r.aspect)
}

fn same_n(a: f64, b: f64) -> bool {
    (a - b).abs() <= N_TOLERANCE * b.abs()
}

fn protocol_text(r: &Reference) -> String {
    let mut s = format!("{}-side {}-trap", r.side, r.trapping);
    if r.cascade != "per-step" {
        s += &format!(" {}", r.cascade);
    }
    if r.aspect != 1.0 {
        s += &format!(" H/L = {}", r.aspect);
    }
    s
}

fn fmt_n(n: f64) -> String {
    if (n - n.round()).abs() < 1e-9 {
        format!("{n:.0}")
    } else {
        format!("{n:.1}")
    }
}

fn mean_of(s: &Summary, id: u64) -> Option<&MeanCurve> {
    s.mean.iter().find(|m| m.config_id == id)
}

fn configs_at<'a>(s: &'a Summary, r: &Reference, n: f64) -> Vec<&'a ConfigCurves> {
    s.configs
        .iter()
        .filter(|c| protocol_matches(&c.family, r) && same_n(c.n, n))
        .collect()
}

/// Labels of the N present for the protocol (for "not measured" rows).
fn sizes_for(s: &Summary, r: &Reference) -> String {
    let mut ns: Vec<f64> = s
        .configs
        .iter()
        .filter(|c| protocol_matches(&c.family, r))
        .map(|c| c.n)
        .collect();
    ns.sort_by(f64::total_cmp);
    ns.dedup();
    if ns.is_empty() {
        format!("no {} configuration", protocol_text(r))
    } else {
        format!(
            "this study has N = {}",
            ns.iter().map(|n| fmt_n(*n)).collect::<Vec<_>>().join(", ")
        )
    }
}

fn thesis_text(r: &Reference) -> String {
    r.text.clone().unwrap_or_else(|| match r.value_hi {
        Some(hi) => format!("{} – {}", r.value, hi),
        None => format!("{}", r.value),
    })
}

/// A row from a reference and (label, ours text, our value).
fn row(r: &Reference, quantity: String, ours: String, value: Option<f64>) -> Row {
    Row {
        quantity,
        thesis: thesis_text(r),
        source: r.source.clone(),
        difference: value.filter(|v| v.is_finite()).map(|v| v - r.value),
        measured: value.is_some_and(f64::is_finite),
        ours,
    }
}

fn interval(v: f64, lo: f64, hi: f64) -> String {
    if lo.is_finite() && hi.is_finite() {
        format!("{v:.3} [{lo:.3}, {hi:.3}]")
    } else {
        format!("{v:.3} (no interval)")
    }
}

/// Compares every reference row with the summary; rows in reference order (a reference that
/// matches several families, e.g. two wall-throat modes, gives one row per family).
pub fn compare(s: &Summary, opts: &AnalysisOptions, refs: &[Reference]) -> Vec<Row> {
    let mut out = Vec::new();
    for r in refs {
        let proto = protocol_text(r);
        match r.quantity {
            Quantity::Alpha => {
                let t = r.target.unwrap_or(Target::Residual);
                let label = format!("α of σ(s_w) = α/√N at {}, {proto}", t.text());
                let fits: Vec<_> = s
                    .alpha
                    .iter()
                    .filter(|a| protocol_matches(&a.family, r) && a.target == t.label())
                    .collect();
                if fits.is_empty() {
                    out.push(row(
                        r,
                        label.clone(),
                        "not measured: no σ(s_w) of this protocol at this target".into(),
                        None,
                    ));
                }
                for a in fits {
                    let sizes = a
                        .sizes
                        .iter()
                        .map(|n| fmt_n(*n))
                        .collect::<Vec<_>>()
                        .join(", ");
                    if a.sizes.len() < 2 {
                        out.push(row(
                            r,
                            label.clone(),
                            format!("not measurable: one size with ≥ 2 seeds (N = {sizes})"),
                            None,
                        ));
                        continue;
                    }
                    out.push(row(
                        r,
                        format!(
                            "{label} (fit over N = {sizes}; ≥ {} seeds each)",
                            a.min_seeds
                        ),
                        interval(a.alpha, a.lo, a.hi),
                        Some(a.alpha),
                    ));
                    // The thesis assumes σ ∝ N^(−1/2); the free exponent on the same points.
                    let agree = if a.b_lo.is_finite() {
                        // (A hair of slack: an exact law gives b = −0.5 up to rounding.)
                        if a.b_lo <= -0.5 + 1e-12 && -0.5 - 1e-12 <= a.b_hi {
                            "; −0.5 inside the 95 % CI"
                        } else {
                            "; −0.5 outside the 95 % CI"
                        }
                    } else {
                        "; no CI with 2 sizes"
                    };
                    out.push(Row {
                        quantity: format!(
                            "exponent b of a free fit σ(s_w) = a·N^b at {}, {proto} (same points)",
                            t.text()
                        ),
                        thesis: "−0.5 (assumed)".into(),
                        source: format!("form of {}", r.source),
                        ours: format!("{}{agree}", interval(a.b, a.b_lo, a.b_hi)),
                        difference: Some(a.b + 0.5).filter(|d| d.is_finite()),
                        measured: a.b.is_finite(),
                    });
                }
            }
            Quantity::ResidualSw | Quantity::DropSpan | Quantity::Sigma => {
                let n = r.n.unwrap_or(f64::NAN);
                let what = match r.quantity {
                    Quantity::ResidualSw => "mean residual s_w (last step)".to_string(),
                    Quantity::DropSpan => format!(
                        "p̄c span of the sharp drop (mean s_w {} → residual + {})",
                        super::DROP_START,
                        super::DROP_END_ABOVE_RESIDUAL
                    ),
                    _ => format!(
                        "σ(s_w) across seeds at {}",
                        r.target.unwrap_or(Target::Residual).text()
                    ),
                };
                let label = format!("{what}, N = {}, {proto}", fmt_n(n));
                let cs = configs_at(s, r, n);
                if cs.is_empty() {
                    out.push(row(
                        r,
                        label.clone(),
                        format!("not measured at N = {} ({})", fmt_n(n), sizes_for(s, r)),
                        None,
                    ));
                }
                for c in cs {
                    let Some(m) = mean_of(s, c.config_id) else {
                        continue;
                    };
                    let seeds = c.sw.len();
                    let label = format!("{label} (c{:03}, {seeds} seeds)", c.config_id);
                    match r.quantity {
                        Quantity::ResidualSw => {
                            let v = m.sw_mean.last().copied().unwrap_or(f64::NAN);
                            let sd = m.sw_std.last().copied().unwrap_or(f64::NAN);
                            let ours = if seeds >= 2 {
                                format!("{v:.3} ± {sd:.3} (σ)")
                            } else {
                                format!("{v:.3} (1 seed: σ not measurable)")
                            };
                            out.push(row(r, label, ours, Some(v)));
                        }
                        Quantity::DropSpan => match drop_span(m) {
                            Some((a, b)) => {
                                let mut rw = row(
                                    r,
                                    label,
                                    format!(
                                        "{a:.2} – {b:.2} (differences {:+.2} / {:+.2})",
                                        a - r.value,
                                        b - r.value_hi.unwrap_or(f64::NAN)
                                    ),
                                    Some(a),
                                );
                                rw.difference = Some(a - r.value);
                                out.push(rw);
                            }
                            None => out.push(row(
                                r,
                                label,
                                "not measurable: the mean curve does not cross the thresholds"
                                    .into(),
                                None,
                            )),
                        },
                        _ => {
                            let t = r.target.unwrap_or(Target::Residual).label();
                            match s
                                .sigma
                                .iter()
                                .find(|p| p.config_id == c.config_id && p.target == t)
                            {
                                Some(p) if p.n_seeds >= 2 => out.push(row(
                                    r,
                                    format!("{label} at p̄c = {:.2}", p.pc_norm_at),
                                    format!("{:.3}", p.sigma),
                                    Some(p.sigma),
                                )),
                                Some(_) => {
                                    out.push(row(r, label, "not measurable: 1 seed".into(), None))
                                }
                                None => out.push(row(
                                    r,
                                    label,
                                    "not measured: the mean curve does not reach the target".into(),
                                    None,
                                )),
                            }
                        }
                    }
                }
            }
            Quantity::Bias => {
                let (n, n_ref) = (r.n.unwrap_or(f64::NAN), r.n_ref.unwrap_or(f64::NAN));
                let t = r.target.unwrap_or(Target::Residual);
                let label = format!(
                    "bias |s̄_w(N = {}) − s̄_w(N = {})| at {}, {proto}",
                    fmt_n(n),
                    fmt_n(n_ref),
                    t.text()
                );
                let pts: Vec<_> = s
                    .bias
                    .iter()
                    .filter(|b| {
                        protocol_matches(&b.family, r)
                            && b.target == t.label()
                            && same_n(b.n, n)
                            && same_n(b.n_ref, n_ref)
                    })
                    .collect();
                if pts.is_empty() {
                    out.push(row(
                        r,
                        label.clone(),
                        format!(
                            "not measured: needs N = {} and N = {} ({})",
                            fmt_n(n),
                            fmt_n(n_ref),
                            sizes_for(s, r)
                        ),
                        None,
                    ));
                }
                for b in pts {
                    let label = format!("{label} (p̄c = {:.2})", b.pc_norm_at);
                    if b.ci95.is_nan() {
                        out.push(row(
                            r,
                            label,
                            format!("{:.3} (1 seed: no interval)", b.bias.abs()),
                            Some(b.bias.abs()),
                        ));
                    } else {
                        out.push(row(
                            r,
                            label,
                            format!("{:.3} ± {:.3} (95 %, Welch t)", b.bias.abs(), b.ci95),
                            Some(b.bias.abs()),
                        ));
                    }
                }
            }
            Quantity::RepresentativeN => {
                let t = r.target.unwrap_or(Target::Residual);
                let thr = r.threshold.unwrap_or(f64::NAN);
                let label = format!(
                    "smallest N with |bias| + 95 % CI < {} at {}, {proto}",
                    opts.bias_threshold,
                    t.text()
                );
                if thr != opts.bias_threshold {
                    out.push(row(r, label, format!("not comparable: the thesis's threshold is {thr}, this study's bias_threshold {}", opts.bias_threshold), None));
                    continue;
                }
                let reps: Vec<_> = s
                    .representative_n
                    .iter()
                    .filter(|(fam, tgt, _)| protocol_matches(fam, r) && *tgt == t.label())
                    .collect();
                if reps.is_empty() {
                    out.push(row(
                        r,
                        label.clone(),
                        "not measured: no bias of this protocol at this target".into(),
                        None,
                    ));
                }
                for (fam, _, n) in reps {
                    let sizes = s.configs.iter().filter(|c| &c.family == fam).count();
                    let largest = s
                        .configs
                        .iter()
                        .filter(|c| &c.family == fam)
                        .map(|c| c.n)
                        .fold(0.0, f64::max);
                    let ours = match n {
                        _ if sizes < 2 => "not measurable: one size".to_string(),
                        Some(v) => fmt_n(*v),
                        None => format!(
                            "not resolved: only the largest size (N = {}, the reference) qualifies",
                            fmt_n(largest)
                        ),
                    };
                    out.push(row(r, label.clone(), ours, n.filter(|_| sizes >= 2)));
                }
            }
            Quantity::SubAlpha => {
                let what = r.what.clone().unwrap_or_default();
                let at = r.at.unwrap_or(f64::NAN);
                let label = format!(
                    "α of σ({what} of subdomains) = α/√N_sub at global s_w ≈ {at}, {proto}"
                );
                let fits: Vec<_> = s
                    .sub_alpha
                    .iter()
                    .filter(|(id, a, w, ..)| {
                        *w == what
                            && (a - at).abs() < 1e-9
                            && s.config(*id)
                                .is_some_and(|c| protocol_matches(&c.family, r))
                    })
                    .collect();
                if fits.is_empty() {
                    out.push(row(
                        r,
                        label.clone(),
                        "not measured: no subdomain statistics at this s_w".into(),
                        None,
                    ));
                }
                for (id, _, _, a, lo, hi) in fits {
                    out.push(row(
                        r,
                        format!("{label} (c{id:03})"),
                        interval(*a, *lo, *hi),
                        Some(*a),
                    ));
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod builtin_tests {
    use super::{parse, BUILTIN};

    /// Every shipped reference file parses, and names a study that exists in studies/.
    #[test]
    fn every_builtin_reference_file_parses() {
        for (name, text) in BUILTIN {
            parse(text, name).unwrap_or_else(|e| panic!("{name}: {e}"));
            let study = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("studies")
                .join(format!("{name}.toml"));
            assert!(study.exists(), "{name}: no study file {}", study.display());
        }
    }
}
