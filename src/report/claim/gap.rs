//! The χ^M − χ^m gap of a `chi_gap_max` claim (mechanics and pendular): which difference, over
//! which bins (issue 25, Deliver 6).

use crate::analysis::mech::ChiBin;
use serde::Deserialize;

/// Below this χ^M a bin's relative gap (χ^M − χ^m)/χ^M is a ratio of two small numbers: such
/// bins are judged on the absolute difference only.
pub const CHI_RELATIVE_MIN: f64 = 0.1;

/// Which difference of χ^M (eq. 6.4) and χ^m (eq. 6.7) a `chi_gap_max` claim takes in each s_w
/// bin. The two split the bins between them at χ^M = [`CHI_RELATIVE_MIN`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GapMeasure {
    /// |(χ^M − χ^m)/χ^M| (per run, then the mean over runs; thesis §6.3.3, figs. 7.14, 7.16),
    /// over the bins with mean χ^M ≥ 0.1.
    Relative,
    /// |χ^M − χ^m| (mean over runs), over the bins with mean χ^M < 0.1.
    Absolute,
}

impl GapMeasure {
    /// The gap of a bin, `None` when this measure does not judge the bin.
    pub fn of_bin(self, b: &ChiBin) -> Option<f64> {
        let chi = b.chi_macro.mean;
        if !chi.is_finite() {
            return None;
        }
        match self {
            GapMeasure::Relative if chi >= CHI_RELATIVE_MIN => Some(b.gap.mean.abs()),
            // Mean over runs of χ^M − χ^m: the difference of the two means (same runs, bin by bin).
            GapMeasure::Absolute if chi < CHI_RELATIVE_MIN => Some((chi - b.chi_micro.mean).abs()),
            _ => None,
        }
    }
    /// How the report names the measure.
    pub fn text(self) -> &'static str {
        match self {
            GapMeasure::Relative => "|χ^M − χ^m|/χ^M",
            GapMeasure::Absolute => "|χ^M − χ^m|",
        }
    }
}

/// The largest gap over the bins in `lo ≤ s_w ≤ hi` that at least half of the `n_runs` runs
/// reach (a rule set after seeing the first bishop data, where 3 of 19 runs made the worst
/// bin; the report says so) and that `gap` judges; NaN and "no bin" without one.
pub fn worst(bins: &[ChiBin], n_runs: usize, lo: f64, hi: f64, gap: GapMeasure) -> (f64, String) {
    let in_range: Vec<&ChiBin> = bins
        .iter()
        .filter(|b| b.sw_lo >= lo - 1e-12 && b.sw_hi <= hi + 1e-12 && 2 * b.sw.n >= n_runs)
        .collect();
    let judged = in_range
        .iter()
        .filter_map(|b| gap.of_bin(b).map(|g| (g, *b)));
    let Some((v, b)) = judged
        .filter(|(g, _)| g.is_finite())
        .max_by(|a, b| a.0.total_cmp(&b.0))
    else {
        return (f64::NAN, format!("no bin ({})", gap.text()));
    };
    let pm = super::super::mech::pm;
    let detail = match gap {
        GapMeasure::Relative => pm(&b.gap),
        GapMeasure::Absolute => format!("χ^M {} − χ^m {}", pm(&b.chi_macro), pm(&b.chi_micro)),
    };
    let other_measure = match gap {
        GapMeasure::Relative => GapMeasure::Absolute,
        GapMeasure::Absolute => GapMeasure::Relative,
    };
    let left = in_range
        .iter()
        .filter(|b| other_measure.of_bin(b).is_some())
        .count();
    let other = match (gap, left) {
        (_, 0) => String::new(),
        (GapMeasure::Relative, k) => format!("; {k} bin(s) with χ^M < 0.1 left to |χ^M − χ^m|"),
        (GapMeasure::Absolute, k) => {
            format!("; {k} bin(s) with χ^M ≥ 0.1 left to the relative gap")
        }
    };
    (
        v,
        format!(
            "{v:.3} ({}, bin s_w {:.2}–{:.2}: {detail}{other})",
            gap.text(),
            b.sw_lo,
            b.sw_hi
        ),
    )
}
