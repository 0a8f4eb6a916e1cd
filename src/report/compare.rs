//! Our numbers beside the thesis's: the hydraulic claims of a study (`[[reference]]` rows of
//! `studies/references/<study>.toml`, parsed by `report::claim`: quantity, value, N, protocol
//! and thesis source). A reference row is compared only with the measured row of the same
//! quantity, sample size N and protocol (side, trapping, cascade, aspect); without one the
//! report says "not measured", and a measured row that cannot give a number (one seed) says so.

use super::claim::{Claim, Expected, References, Target};
use super::drop_span;
use crate::analysis::stages::{ConfigCurves, MeanCurve, Summary};
use crate::analysis::AnalysisOptions;
use serde::Deserialize;

/// Two N agree when they differ by at most this fraction (box- and file-based studies have a
/// mean N that is not an integer; count-based studies match exactly).
pub const N_TOLERANCE: f64 = 0.02;

/// What a hydraulic reference number (`[[reference]]` row) measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HydQuantity {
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

fn same_n(a: f64, b: f64) -> bool {
    (a - b).abs() <= N_TOLERANCE * b.abs()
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

fn configs_at<'a>(s: &'a Summary, r: &Claim, n: f64) -> Vec<&'a ConfigCurves> {
    s.configs
        .iter()
        .filter(|c| r.protocol.matches_family(&c.family) && same_n(c.n, n))
        .collect()
}

/// Labels of the N present for the protocol (for "not measured" rows).
fn sizes_for(s: &Summary, r: &Claim) -> String {
    let mut ns: Vec<f64> = s
        .configs
        .iter()
        .filter(|c| r.protocol.matches_family(&c.family))
        .map(|c| c.n)
        .collect();
    ns.sort_by(f64::total_cmp);
    ns.dedup();
    if ns.is_empty() {
        format!("no {} configuration", r.protocol.text())
    } else {
        format!(
            "this study has N = {}",
            ns.iter().map(|n| fmt_n(*n)).collect::<Vec<_>>().join(", ")
        )
    }
}

/// A row from a reference and (label, ours text, our value).
fn row(r: &Claim, quantity: String, ours: String, value: Option<f64>) -> Row {
    Row {
        quantity,
        thesis: r.thesis_text(),
        source: r.source.text.clone(),
        difference: value
            .filter(|v| v.is_finite())
            .map(|v| v - r.expected.value()),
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

/// α fits of σ(s_w) = α/√N (thesis eqs. 5.1, 5.2) and the free exponent on the same points.
fn alpha_rows(s: &Summary, r: &Claim, proto: &str, out: &mut Vec<Row>) {
    let t = r.target.unwrap_or(Target::Residual);
    let label = format!("α of σ(s_w) = α/√N at {}, {proto}", t.text());
    let fits: Vec<_> = s
        .alpha
        .iter()
        .filter(|a| r.protocol.matches_family(&a.family) && a.target == t.label())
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

/// Per-configuration numbers of the mean curve: residual s_w, drop span, σ(s_w) at a target.
fn curve_rows(s: &Summary, q: HydQuantity, r: &Claim, proto: &str, out: &mut Vec<Row>) {
    let n = r.n.unwrap_or(f64::NAN);
    let what = match q {
        HydQuantity::ResidualSw => "mean residual s_w (last step)".to_string(),
        HydQuantity::DropSpan => format!(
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
        match q {
            HydQuantity::ResidualSw => {
                let v = m.sw_mean.last().copied().unwrap_or(f64::NAN);
                let sd = m.sw_std.last().copied().unwrap_or(f64::NAN);
                let ours = if seeds >= 2 {
                    format!("{v:.3} ± {sd:.3} (σ)")
                } else {
                    format!("{v:.3} (1 seed: σ not measurable)")
                };
                out.push(row(r, label, ours, Some(v)));
            }
            HydQuantity::DropSpan => match drop_span(m) {
                Some((a, b)) => {
                    let (lo, hi) = match r.expected {
                        Expected::Interval(lo, hi) => (lo, hi),
                        Expected::Value(v) => (v, f64::NAN),
                    };
                    let mut rw = row(
                        r,
                        label,
                        format!(
                            "{a:.2} – {b:.2} (differences {:+.2} / {:+.2})",
                            a - lo,
                            b - hi
                        ),
                        Some(a),
                    );
                    rw.difference = Some(a - lo);
                    out.push(rw);
                }
                None => out.push(row(
                    r,
                    label,
                    "not measurable: the mean curve does not cross the thresholds".into(),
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
                    Some(_) => out.push(row(r, label, "not measurable: 1 seed".into(), None)),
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

/// |bias| of the mean s_w of size N against the reference size.
fn bias_rows(s: &Summary, r: &Claim, proto: &str, out: &mut Vec<Row>) {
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
            r.protocol.matches_family(&b.family)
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

/// Smallest N whose |bias| + 95 % CI stays below the threshold.
fn representative_rows(
    s: &Summary,
    opts: &AnalysisOptions,
    r: &Claim,
    proto: &str,
    out: &mut Vec<Row>,
) {
    let t = r.target.unwrap_or(Target::Residual);
    let thr = r.threshold.unwrap_or(f64::NAN);
    let label = format!(
        "smallest N with |bias| + 95 % CI < {} at {}, {proto}",
        opts.bias_threshold,
        t.text()
    );
    if thr != opts.bias_threshold {
        out.push(row(
            r,
            label,
            format!(
                "not comparable: the thesis's threshold is {thr}, this study's bias_threshold {}",
                opts.bias_threshold
            ),
            None,
        ));
        return;
    }
    let reps: Vec<_> = s
        .representative_n
        .iter()
        .filter(|(fam, tgt, _)| r.protocol.matches_family(fam) && *tgt == t.label())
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

/// α of the subdomain statistics (thesis eqs. 5.3–5.5).
fn sub_alpha_rows(s: &Summary, r: &Claim, proto: &str, out: &mut Vec<Row>) {
    let what = r.what.map_or("", |w| w.label());
    let at = r.at.unwrap_or(f64::NAN);
    let label = format!("α of σ({what} of subdomains) = α/√N_sub at global s_w ≈ {at}, {proto}");
    let fits: Vec<_> = s
        .sub_alpha
        .iter()
        .filter(|(id, a, w, ..)| {
            *w == what
                && (a - at).abs() < 1e-9
                && s.config(*id)
                    .is_some_and(|c| r.protocol.matches_family(&c.family))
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

/// Compares every reference row with the summary; rows in reference order (a reference that
/// matches several families, e.g. two wall-throat modes, gives one row per family).
pub fn compare(s: &Summary, opts: &AnalysisOptions, refs: &References) -> Vec<Row> {
    let mut out = Vec::new();
    for (q, r) in refs.hydraulic() {
        let proto = r.protocol.text();
        match q {
            HydQuantity::Alpha => alpha_rows(s, r, &proto, &mut out),
            HydQuantity::ResidualSw | HydQuantity::DropSpan | HydQuantity::Sigma => {
                curve_rows(s, q, r, &proto, &mut out)
            }
            HydQuantity::Bias => bias_rows(s, r, &proto, &mut out),
            HydQuantity::RepresentativeN => representative_rows(s, opts, r, &proto, &mut out),
            HydQuantity::SubAlpha => sub_alpha_rows(s, r, &proto, &mut out),
        }
    }
    out
}
