//! Thesis claims: one type for every comparison of a report with the thesis (Yuan 2016). A
//! study's reference file `studies/references/<study>.toml` holds `[[reference]]` rows
//! (hydraulic numbers, compared in `report::compare`), `[[mechanics]]` rows (chapter 6,
//! `report::mech`) and `[[pendular]]` rows (chapter 7, `report::pendular`); each parses into
//! one [`Claim`] with a typed quantity, protocol, expectation and direction. Every row names
//! where the thesis states it (`source`, typed citations: [`Source`]), under which condition
//! (`condition`: trapping, s_w range, model, N, in our words) and, for the rows that give a
//! verdict, where its threshold comes from (`origin`: [`Origin`]). An unknown quantity,
//! direction or protocol value, a key that does not apply to its section and a missing key are
//! errors naming the file, the line and the value.

use super::compare::HydQuantity;
use super::mech::MechQuantity;
use super::pendular::PenQuantity;
use crate::drainage::{Cascade, Side, Trapping};
use crate::pendular::cycle::Model;
use crate::study::StableKey;
use serde::de::Error as _;
use serde::{Deserialize, Deserializer};
use std::fmt::Write as _;

mod gap;
mod row;
mod source;
pub use gap::{worst as worst_gap, GapMeasure, CHI_RELATIVE_MIN};
use row::RawFile;
pub use source::{Citation, Number, Source, SourceError};

/// Reference numbers of the shipped studies, keyed by study name (compiled in, so that the
/// embedded quickstart and installed binaries carry them).
pub const BUILTIN: [(&str, &str); 13] = [
    (
        "chi-verdict",
        include_str!("../../studies/references/chi-verdict.toml"),
    ),
    (
        "culligan-refd",
        include_str!("../../studies/references/culligan-refd.toml"),
    ),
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

/// A reference file that cannot be read or does not describe valid claims.
#[derive(Debug, thiserror::Error)]
pub enum ReferenceError {
    #[error("{file}: {source}")]
    Read {
        file: String,
        source: std::io::Error,
    },
    /// Not valid TOML for a reference file. `line` is 1-based; `None` when the TOML error
    /// carries no position.
    #[error("{file}{}: {message}", .line.map(|l| format!(", line {l}")).unwrap_or_default())]
    Invalid {
        file: String,
        line: Option<usize>,
        message: String,
    },
    /// A row whose keys do not make a claim (`line`: its `quantity`, 1-based).
    #[error("{file}, line {line}: {source}")]
    Claim {
        file: String,
        line: usize,
        source: ClaimError,
    },
}

/// Why a reference-file row is not a valid claim.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ClaimError {
    #[error("`{key}` does not apply to a [[{section}]] claim ({quantity})")]
    KeyNotApplicable {
        key: &'static str,
        section: &'static str,
        quantity: String,
    },
    #[error("{quantity} needs `{key}`")]
    Missing { quantity: String, key: &'static str },
    #[error("{quantity} needs `value` (or `range`)")]
    MissingValue { quantity: String },
    #[error("{quantity}: `direction` applies to a `value`, not to a `range`")]
    DirectionWithRange { quantity: String },
    #[error("{quantity}: give `value` or `range`, not both")]
    ValueAndRange { quantity: String },
    #[error("{quantity}: `condition` is empty (say trapping, s_w range, model and N in words)")]
    EmptyCondition { quantity: String },
    #[error(transparent)]
    Source(#[from] SourceError),
}

/// Where the threshold of a claim comes from (a verdict is only as good as that; issue 25:
/// every threshold is written before the data it judges, and one set afterwards says so).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Origin {
    /// The thesis's own number (or its words, e.g. "above the χ = s_w line": all bins).
    Thesis,
    /// Ours, written before the data it judges were run.
    OursBeforeData,
    /// Ours, written (or changed) after the data it judges had been seen.
    OursAfterData,
}

impl Origin {
    /// The note the verdict tables print beside the thesis's statement (none for the thesis).
    pub fn note(self) -> &'static str {
        match self {
            Origin::Thesis => "",
            Origin::OursBeforeData => " [threshold ours, set before the data]",
            Origin::OursAfterData => " [threshold ours, set after the data were seen]",
        }
    }
}

/// The consolidation protocol of a mechanics configuration (`porosity = { consolidate = … }`
/// of the study file): dense REFD or the thesis script's loose fixed-friction packing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Consolidation {
    Refd,
    Fixed,
}

impl Consolidation {
    /// The study file's name of the protocol.
    pub fn key(self) -> &'static str {
        match self {
            Consolidation::Refd => "refd",
            Consolidation::Fixed => "fixed",
        }
    }
    /// Does a family key carry this protocol? Its porosity label is
    /// `consolidate:<refd|fixed>@…` (`study::schema::ConsolidateSpec::label`).
    pub fn matches_family(self, family: &str) -> bool {
        family
            .split(';')
            .find_map(|kv| kv.strip_prefix("porosity="))
            .and_then(|p| p.strip_prefix("consolidate:"))
            .and_then(|p| p.split('@').next())
            == Some(self.key())
    }
}

/// How our value is judged against the thesis's `value` (mechanics and pendular claims).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// A hit when ours ≤ value (the default of mechanics and pendular claims).
    Below,
    /// A hit when ours ≥ value.
    Above,
    /// No hit or miss: the signed difference ours − value (hydraulic numbers always).
    Near,
}

impl Direction {
    /// Verdict of our value `v` against `value`; "not measurable" for a non-finite `v`.
    pub fn verdict(self, v: f64, value: f64) -> String {
        if !v.is_finite() {
            return "not measurable".into();
        }
        let hit = match self {
            Direction::Below => v <= value,
            Direction::Above => v >= value,
            Direction::Near => return format!("{:+.3}", v - value),
        };
        String::from(if hit { "hit" } else { "**miss**" })
    }
}

/// What the thesis states: one number, or an interval (a drop span `value` – `value_hi`; a
/// pendular `range = [lo, hi]`, a hit inside).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Expected {
    Value(f64),
    Interval(f64, f64),
}

impl Expected {
    /// The number differences are taken from (the lower end of an interval).
    pub fn value(&self) -> f64 {
        match *self {
            Expected::Value(v) | Expected::Interval(v, _) => v,
        }
    }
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
    pub(crate) fn text(&self) -> String {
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

/// Subdomain statistic of a `sub_alpha` number (thesis eqs. 5.3–5.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SubWhat {
    Porosity,
    Saturation,
}

impl SubWhat {
    /// The label the analysis uses.
    pub fn label(&self) -> &'static str {
        match self {
            SubWhat::Porosity => "porosity",
            SubWhat::Saturation => "saturation",
        }
    }
}

/// The drainage protocol a claim applies to (defaults: open side, with-trap, per-step cascade,
/// H/L = 1). Mechanics and pendular claims use only `trapping`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Protocol {
    pub side: Side,
    pub trapping: Trapping,
    pub cascade: Cascade,
    pub aspect: f64,
}

/// A variant of a study enum from its stable key (the text `study::expand` writes into the
/// configuration key).
fn from_key<T: clap::ValueEnum + StableKey + Copy>(k: &str) -> Option<T> {
    T::value_variants().iter().copied().find(|v| v.key() == k)
}

impl Protocol {
    /// Does a family key (configuration key without N, `runner::pipeline::family`) have this
    /// protocol? Datasets written before `cascade` (or `aspect`) entered the key match any.
    pub fn matches_family(&self, family: &str) -> bool {
        let get = |key: &str| {
            family
                .split(';')
                .find_map(|kv| kv.strip_prefix(key).and_then(|r| r.strip_prefix('=')))
        };
        get("side").and_then(from_key::<Side>) == Some(self.side)
            && get("trapping").and_then(from_key::<Trapping>) == Some(self.trapping)
            && get("cascade").is_none_or(|c| from_key::<Cascade>(c) == Some(self.cascade))
            && get("aspect")
                .and_then(|a| a.parse::<f64>().ok())
                .is_none_or(|a| a == self.aspect)
    }

    /// "open-side with-trap", with the cascade and H/L when they are not the defaults.
    pub fn text(&self) -> String {
        let mut s = format!("{}-side {}-trap", self.side.key(), self.trapping.key());
        if self.cascade != Cascade::PerStep {
            s += &format!(" {}", self.cascade.key());
        }
        if self.aspect != 1.0 {
            s += &format!(" H/L = {}", self.aspect);
        }
        s
    }
}

/// Which part of the report a claim belongs to (its section in the reference file).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Domain {
    /// `[[reference]]`: drainage curves, σ, α, bias (thesis ch. 4–5).
    Hydraulic,
    /// `[[mechanics]]`: oedometer drainage and Bishop's χ (ch. 6).
    Mechanics,
    /// `[[pendular]]`: liquid bridges (ch. 7).
    Pendular,
}

impl Domain {
    /// The reference-file section.
    pub fn section(self) -> &'static str {
        match self {
            Domain::Hydraulic => "reference",
            Domain::Mechanics => "mechanics",
            Domain::Pendular => "pendular",
        }
    }
}

/// What a claim measures, by domain.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    Hydraulic(HydQuantity),
    Mechanics(MechQuantity),
    Pendular(PenQuantity),
}

impl Quantity {
    pub fn domain(&self) -> Domain {
        match self {
            Quantity::Hydraulic(_) => Domain::Hydraulic,
            Quantity::Mechanics(_) => Domain::Mechanics,
            Quantity::Pendular(_) => Domain::Pendular,
        }
    }
    /// The name printed in the claim tables (`SaturatedGap`).
    pub fn name(&self) -> String {
        match self {
            Quantity::Hydraulic(q) => format!("{q:?}"),
            Quantity::Mechanics(q) => format!("{q:?}"),
            Quantity::Pendular(q) => format!("{q:?}"),
        }
    }
}

/// One thesis comparison (any row of a reference file).
#[derive(Debug, Clone, PartialEq)]
pub struct Claim {
    pub quantity: Quantity,
    /// Line of its `quantity` in the reference file (1-based).
    pub line: usize,
    pub protocol: Protocol,
    /// Sample size N at which the thesis quotes it (hydraulic: compared; mechanics: display).
    pub n: Option<f64>,
    /// Reference size of a bias.
    pub n_ref: Option<f64>,
    /// Mean saturation of a σ/bias/α evaluation, or the residual.
    pub target: Option<Target>,
    /// Bias threshold of a representative N (compared only when the study uses the same).
    pub threshold: Option<f64>,
    /// Subdomain statistic of a sub_alpha.
    pub what: Option<SubWhat>,
    /// Hydraulic sub_alpha: global mean s_w; mechanics/pendular: lower s_w bound of the bins.
    pub at: Option<f64>,
    /// Upper s_w bound of the bins (mechanics, pendular; default 1).
    pub sw_max: Option<f64>,
    /// Which χ difference a `chi_gap_max` claim takes (required there, nowhere else).
    pub gap: Option<GapMeasure>,
    /// Pendular claims: the model they judge (default Fun+Pen).
    pub model: Option<Model>,
    /// Mechanics claims: only configurations of this consolidation protocol (default all).
    pub consolidate: Option<Consolidation>,
    /// χ-verdict claims: the window k (mean diameters left out; 0 = the box) and the wall-force
    /// mode of the estimator (`mech_windows`; defaults 0 and YADE's).
    pub window: Option<u32>,
    pub walls: Option<crate::mechanics::WallForces>,
    pub expected: Expected,
    pub direction: Direction,
    /// Where the threshold comes from (hydraulic rows, which give no verdict: the thesis).
    pub origin: Origin,
    /// How the thesis states it (hydraulic default: the value).
    pub text: Option<String>,
    /// The condition the thesis states it under, in our words (trapping, s_w range, model, N).
    pub condition: String,
    /// Thesis section, figure, table or equation.
    pub source: Source,
}

impl Claim {
    /// Verdict of our value `v`: inside the interval, or against the value in the claim's
    /// direction; "not measurable" for a non-finite `v`.
    pub fn verdict(&self, v: f64) -> String {
        match self.expected {
            Expected::Interval(lo, hi) if v.is_finite() => {
                String::from(if (lo..=hi).contains(&v) {
                    "hit"
                } else {
                    "**miss**"
                })
            }
            e => self.direction.verdict(v, e.value()),
        }
    }
    /// The thesis's statement (its text, else the number or the interval).
    pub fn thesis_text(&self) -> String {
        self.text.clone().unwrap_or_else(|| match self.expected {
            Expected::Interval(lo, hi) => format!("{lo} – {hi}"),
            Expected::Value(v) => format!("{v}"),
        })
    }
}

/// 1-based line of a byte offset.
fn line_of(text: &str, at: usize) -> usize {
    text.as_bytes()[..at.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// A study's reference file: a note printed above the thesis table and the claims in file
/// order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct References {
    pub note: Option<String>,
    pub claims: Vec<Claim>,
}

impl References {
    /// The claims of one domain, in file order.
    pub fn of(&self, d: Domain) -> Vec<&Claim> {
        self.claims
            .iter()
            .filter(|c| c.quantity.domain() == d)
            .collect()
    }
    /// The hydraulic claims with their quantity.
    pub fn hydraulic(&self) -> impl Iterator<Item = (HydQuantity, &Claim)> {
        self.claims.iter().filter_map(|c| match c.quantity {
            Quantity::Hydraulic(q) => Some((q, c)),
            _ => None,
        })
    }
}

/// Parses a reference file (`file` names it in errors).
pub fn parse(text: &str, file: &str) -> Result<References, ReferenceError> {
    let invalid = |line: Option<usize>, message: String| ReferenceError::Invalid {
        file: file.to_string(),
        line,
        message,
    };
    let raw: RawFile = toml::from_str(text).map_err(|e| {
        invalid(
            e.span().map(|s| line_of(text, s.start)),
            e.message().trim_end().to_string(),
        )
    })?;
    let mut claims = Vec::new();
    macro_rules! take {
        ($rows:expr, $wrap:expr) => {
            for r in $rows {
                let line = line_of(text, r.quantity.span().start);
                let q = $wrap(*r.quantity.get_ref());
                claims.push(
                    r.into_claim(q, line)
                        .map_err(|source| ReferenceError::Claim {
                            file: file.to_string(),
                            line,
                            source,
                        })?,
                );
            }
        };
    }
    take!(raw.reference, Quantity::Hydraulic);
    take!(raw.mechanics, Quantity::Mechanics);
    take!(raw.pendular, Quantity::Pendular);
    Ok(References {
        note: raw.note,
        claims,
    })
}

/// The reference numbers of a study: `references/<name>.toml` beside the study file if it
/// exists, else the built-in list of a shipped study, else none.
pub fn for_study(study: &crate::study::Study) -> Result<References, ReferenceError> {
    let local = study
        .base_dir
        .join("references")
        .join(format!("{}.toml", study.name()));
    if local.is_file() {
        let file = local.display().to_string();
        let text = std::fs::read_to_string(&local).map_err(|source| ReferenceError::Read {
            file: file.clone(),
            source,
        })?;
        return parse(&text, &file);
    }
    match BUILTIN.iter().find(|(n, _)| *n == study.name()) {
        Some((n, text)) => parse(text, &format!("built-in references of {n}")),
        None => Ok(References::default()),
    }
}

/// Our value of a mechanics or pendular claim on one configuration.
pub(crate) struct Measured {
    pub config_id: u64,
    pub n: f64,
    pub trapping: String,
    pub value: f64,
    pub text: String,
}

/// The verdict table of mechanics or pendular claims: one row per claim and configuration
/// that `measure` returns, or a "not measured (no {what} {trapping}-trap configuration)" row.
pub(crate) fn verdict_table(
    claims: &[&Claim],
    what: impl Fn(&Claim) -> String,
    measure: impl Fn(&Claim) -> Vec<Measured>,
) -> String {
    let mut t = super::md::Table::new(&[
        "claim",
        "thesis",
        "condition",
        "source",
        "config",
        "N",
        "trapping",
        "ours",
        "verdict",
    ]);
    for cl in claims {
        let thesis = format!(
            "{}{}",
            cl.text.as_deref().unwrap_or_default(),
            cl.origin.note()
        );
        let trap = cl.protocol.trapping.key();
        let rows = measure(cl);
        if rows.is_empty() {
            let none = format!("not measured (no {}{trap}-trap configuration)", what(cl));
            t.row([
                cl.quantity.name(),
                thesis.clone(),
                cl.condition.clone(),
                cl.source.text.clone(),
                "–".into(),
                "–".into(),
                trap.into(),
                none,
                "–".into(),
            ]);
        }
        for r in rows {
            // A limit at N → ∞ (a fit over the configurations) has no one configuration.
            let (config, n) = if r.n.is_infinite() {
                ("fit".to_string(), "→ ∞".to_string())
            } else {
                (format!("c{:03}", r.config_id), format!("{:.0}", r.n))
            };
            t.row([
                cl.quantity.name(),
                thesis.clone(),
                cl.condition.clone(),
                cl.source.text.clone(),
                config,
                n,
                r.trapping,
                r.text,
                cl.verdict(r.value),
            ]);
        }
    }
    let mut m = t.finish();
    let _ = writeln!(m);
    m
}

#[cfg(test)]
mod tests;
