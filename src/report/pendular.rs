//! The pendular part of a report (`[pendular]` datasets; stage `analysis::pendular`): figures
//! in the manner of thesis figs. 7.6–7.16, a per-model table, and the chapter-7
//! claims of `studies/references/<study>.toml` (`[[pendular]]` rows) evaluated per
//! configuration.

use super::claim::{self, Claim, Domain, GapMeasure, Measured, Quantity};
use super::md::{figure_list, Table};
use super::{Context, Figure, ReportError};
use crate::analysis::mech::Stat;
use crate::analysis::pendular::PenConfig;
use crate::analysis::stages::Summary;
use crate::figures::{self, Series};
use crate::pendular::cycle::Model;
use crate::study::StableKey;
use serde::Deserialize;
use std::fmt::Write as _;
use std::path::Path;

/// What a pendular claim (`[[pendular]]` row, a `claim::Claim`) measures (thesis §7.4; research/pendular.md §9).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PenQuantity {
    /// s_pen at the last step of Fun+Pen (thesis: 0.03–0.05 of the pores).
    PendularShare,
    /// Largest s_w(Fun+Pen) − s_w(Fun) over the steps where Fun's s_w ≥ `at` (thesis: the
    /// pendular effect on the WRC is negligible above s_w = 0.25).
    WrcShift,
    /// Share of the final ε11 due to the bridges: (ε(Fun+Pen) − ε(Fun))/ε(Fun+Pen) at the
    /// last step (thesis: ≈ 30 % with trapping, dominant without).
    BridgeStrainShare,
    /// Largest χ gap of the claim's `model` (default Fun+Pen; `claim::worst_gap`: relative or
    /// absolute by the claim's `gap`) over the bins in `at` ≤ s_w ≤ `sw_max` reached by half
    /// of the runs (thesis §7.4.2: < 1 % above s_w = 0.3; below, Fun+Pen < 1 % with trapping,
    /// < 5 % without).
    ChiGapMax,
    /// σ̄^pen_11/σ̄^fun_11 of Fun+Pen at the last step (thesis figs. 7.11–7.12: with trapping
    /// fun > pen, without trapping pen dominates).
    PenOverFun,
    /// N̄_m(Fun+Pen)/N̄_m(Pen) at the last step (thesis fig. 7.6: the two merge near
    /// s_w ≈ 0.03).
    MenisciMerge,
    /// Largest total s_w at which Pen's N̄_m (interpolated at Fun+Pen's s_w) is within 10 % of
    /// Fun+Pen's (thesis §7.4.1: Pen is valid only below s_w ≈ 0.05).
    PenValidity,
    /// s_w at which Fun+Pen's N̄_m first exceeds half its maximum (thesis fig. 7.6: it
    /// rises when s_w < 0.2).
    MenisciRise,
}

/// [`super::mech::pm`], with values that print as zero shown as zero (no "-0.000" from
/// rounding residues).
fn pm(s: &Stat) -> String {
    super::mech::pm(&Stat {
        mean: if s.mean.abs() < 5e-4 { 0.0 } else { s.mean },
        ..*s
    })
}

fn find<'a>(s: &'a Summary, c: &PenConfig, model: &str) -> Option<&'a PenConfig> {
    s.pendular
        .iter()
        .find(|x| x.config_id == c.config_id && x.model == model)
}

fn last(v: &[Stat]) -> f64 {
    v.last().map_or(f64::NAN, |s| s.mean)
}

/// Our value of a claim for one configuration (its entry of the claim's model), and its text.
fn measure(s: &Summary, c: &PenConfig, cl: &Claim, q: PenQuantity) -> (f64, String) {
    let at = cl.at;
    let fun = find(s, c, "fun");
    match q {
        PenQuantity::PendularShare => {
            let v = c.sw_pendular.last().copied().unwrap_or_default();
            (v.mean, format!("{} (total s_w {:.3})", pm(&v), last(&c.sw)))
        }
        PenQuantity::WrcShift => {
            let Some(f) = fun else {
                return (f64::NAN, "no Fun model".into());
            };
            let lo = at.unwrap_or(0.25);
            let mut worst = (f64::NAN, f64::NAN);
            for (k, (a, b)) in c.sw.iter().zip(&f.sw).enumerate() {
                if b.mean >= lo {
                    let d = a.mean - b.mean;
                    if worst.0.is_nan() || d > worst.0 {
                        worst = (d, c.pc_norm.get(k).copied().unwrap_or(f64::NAN));
                    }
                }
            }
            (worst.0, format!("{:.4} (at p̄c {:.2})", worst.0, worst.1))
        }
        PenQuantity::BridgeStrainShare => {
            let Some(f) = fun else {
                return (f64::NAN, "no Fun model".into());
            };
            let (e, ef) = (last(&c.eps11), last(&f.eps11));
            let v = (e - ef) / e;
            (v, format!("{v:.3} (ε11 Fun+Pen {e:.3e}, Fun {ef:.3e})"))
        }
        PenQuantity::ChiGapMax => claim::worst_gap(
            &c.bins,
            c.n_runs,
            at.unwrap_or(0.0),
            cl.sw_max.unwrap_or(1.0),
            cl.gap.unwrap_or(GapMeasure::Relative),
        ),
        PenQuantity::PenOverFun => {
            let (p, f) = (last(&c.sigma_pen), last(&c.sigma_fun));
            (p / f, format!("{:.3} (σ̄^pen {p:.3}, σ̄^fun {f:.3})", p / f))
        }
        PenQuantity::MenisciMerge => {
            let Some(pen) = find(s, c, "pen") else {
                return (f64::NAN, "no Pen model".into());
            };
            let (a, b) = (last(&c.menisci), last(&pen.menisci));
            (
                a / b,
                format!(
                    "{:.3} (N̄_m {a:.2} vs Pen {b:.2} at s_w {:.3})",
                    a / b,
                    last(&c.sw)
                ),
            )
        }
        PenQuantity::PenValidity => {
            let Some(pen) = find(s, c, "pen") else {
                return (f64::NAN, "no Pen model".into());
            };
            // Pen's (s_w, N̄_m) sorted by s_w, linear interpolation inside its range.
            let mut pts: Vec<(f64, f64)> = pen
                .sw
                .iter()
                .zip(&pen.menisci)
                .map(|(a, b)| (a.mean, b.mean))
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let at = |x: f64| -> Option<f64> {
                let j = pts.partition_point(|p| p.0 < x);
                if j == 0 || j >= pts.len() {
                    return None;
                }
                let (a, b) = (pts[j - 1], pts[j]);
                let t = if b.0 > a.0 {
                    (x - a.0) / (b.0 - a.0)
                } else {
                    0.0
                };
                Some(a.1 + t * (b.1 - a.1))
            };
            let best =
                c.sw.iter()
                    .zip(&c.menisci)
                    .filter_map(|(w, m)| {
                        let p = at(w.mean)?;
                        ((p - m.mean).abs() <= 0.1 * p).then_some(w.mean)
                    })
                    .fold(f64::NAN, f64::max);
            (best, format!("s_w ≤ {best:.3}"))
        }
        PenQuantity::MenisciRise => {
            let max = c.menisci.iter().map(|m| m.mean).fold(0.0, f64::max);
            match c.menisci.iter().position(|m| m.mean > 0.5 * max) {
                Some(k) if max > 0.0 => (
                    c.sw[k].mean,
                    format!(
                        "s_w {:.3} (N̄_m {:.2} of max {:.2})",
                        c.sw[k].mean, c.menisci[k].mean, max
                    ),
                ),
                _ => (f64::NAN, "no bridges".into()),
            }
        }
    }
}

/// Heading of the section (also the name its figures are registered under).
pub const SECTION: &str = "pendular";

/// The pendular section of the report (empty without pendular data).
pub fn section(ctx: &Context, figs: &[Figure]) -> String {
    let s = ctx.summary;
    let mut m = String::new();
    if s.pendular.is_empty() {
        return m;
    }
    let _ = writeln!(m, "## Pendular bridges: Fun, Pen and Fun+Pen\n");
    let _ = writeln!(
        m,
        "Liquid bridges (axisymmetric Young–Laplace, thesis eqs. 7.1–7.6; `pendular`) superposed \
         on each run's drainage (thesis §7.3, research/pendular.md §4): Fun+Pen forms a bridge on a \
         triangulation edge when all its pores are NW (at that step's pc; distant pairs if D < \
         D_rupt(pc)), keeps its volume with trapping and follows the reservoir pc without; Pen \
         puts a bridge on every edge from the first step at the reservoir pc, with no funicular \
         water. Saturations count side pores (thesis Listing 7.1). With mechanics, the bridge forces \
         (eq. 7.4) join the fluid forces (eq. 7.7): at the reference gaps in the quasi-static solver \
         (one-way coupling on the frozen network, as the fluid forces), at the current gaps in the \
         explicit one; σ̄^fun and \
         σ̄^pen are normalised by D̄/γ (eq. 7.8, D̄ the number-mean diameter). Intervals: 95 % \
         Student t over runs.\n"
    );
    let claims = ctx.refs.of(Domain::Pendular);
    if !claims.is_empty() {
        let _ = writeln!(m, "### Thesis claims (chapter 7), per configuration\n");
        let model = |cl: &Claim| cl.model.unwrap_or(Model::FunPen).name();
        let what = |cl: &Claim| format!("{} ", model(cl));
        m += &claim::verdict_table(&claims, what, |cl| {
            let Quantity::Pendular(q) = cl.quantity else {
                return Vec::new();
            };
            s.pendular
                .iter()
                .filter(|c| c.model == model(cl) && c.trapping == cl.protocol.trapping.key())
                .map(|c| {
                    let (value, text) = measure(s, c, cl, q);
                    Measured {
                        config_id: c.config_id,
                        n: c.n,
                        trapping: c.trapping.clone(),
                        value,
                        text,
                    }
                })
                .collect()
        });
    }
    let _ = writeln!(m, "### Models at the end of drainage\n");
    let mut t = Table::new(&[
        "config",
        "N",
        "trapping",
        "model",
        "runs",
        "s_w",
        "s_pen",
        "N̄_m",
        "ε11 (10⁻⁶)",
        "σ̄^fun_11",
        "σ̄^pen_11",
    ]);
    for c in &s.pendular {
        let l = |v: &[Stat]| v.last().copied().unwrap_or_default();
        let e = l(&c.eps11);
        let e6 = Stat {
            mean: e.mean * 1e6,
            ci95: e.ci95 * 1e6,
            n: e.n,
        };
        t.row([
            format!("c{:03}", c.config_id),
            format!("{:.0}", c.n),
            c.trapping.clone(),
            c.model.clone(),
            c.n_runs.to_string(),
            pm(&l(&c.sw)),
            pm(&l(&c.sw_pendular)),
            pm(&l(&c.menisci)),
            pm(&e6),
            pm(&l(&c.sigma_fun)),
            pm(&l(&c.sigma_pen)),
        ]);
    }
    m += &t.finish();
    let _ = writeln!(m, "\n### Figures (pendular)\n");
    m += &figure_list(figs);
    m
}

fn label(c: &PenConfig) -> String {
    format!("{}, N = {:.0}, {}-trap", c.model, c.n, c.trapping)
}

/// The pendular figures.
pub fn render(s: &Summary, dir: &Path) -> Result<Vec<Figure>, ReportError> {
    let mut figs = Vec::new();
    if s.pendular.is_empty() {
        return Ok(figs);
    }
    let mut push = |file: &str, caption: String| {
        figs.push(Figure {
            file: file.into(),
            caption,
        })
    };
    let all: Vec<&PenConfig> = s.pendular.iter().collect();
    let xy = |x: &dyn Fn(usize) -> f64, y: &dyn Fn(usize) -> f64, n: usize| {
        (0..n).map(|k| (x(k), y(k))).collect::<Vec<_>>()
    };
    // Figs. 7.6–7.7: water retention with and without bridges.
    let series: Vec<Series> = all
        .iter()
        .map(|c| {
            let mut se = Series::line(
                label(c),
                xy(&|k| c.sw[k].mean, &|k| c.pc_norm[k], c.sw.len()),
            );
            se.dashed = c.model == "pen";
            se
        })
        .collect();
    figures::line_chart(
        &dir.join("pen_wrc.svg"),
        "Water retention: funicular + pendular water (mean over runs)",
        "total wetting saturation s_w = s_fun + s_pen (–)",
        "p̄c = pc·D̄/γ (–)",
        None,
        &series,
    )?;
    push(
        "pen_wrc.svg",
        "p̄c against the total s_w per model (cf. thesis figs. 7.6–7.7; Pen dashed).".into(),
    );
    // Fig. 7.6: menisci per particle against s_w.
    let series: Vec<Series> = all
        .iter()
        .filter(|c| c.model != "fun")
        .map(|c| {
            let mut se = Series::line(
                label(c),
                xy(&|k| c.sw[k].mean, &|k| c.menisci[k].mean, c.sw.len()),
            );
            se.dashed = c.model == "pen";
            se
        })
        .collect();
    figures::line_chart(
        &dir.join("pen_menisci.svg"),
        "Menisci per particle N̄_m = 2·N_bridges/N (mean over runs)",
        "total wetting saturation s_w (–)",
        "N̄_m (–)",
        None,
        &series,
    )?;
    push(
        "pen_menisci.svg",
        "N̄_m against s_w for Fun+Pen (solid) and Pen (dashed) (cf. thesis fig. 7.6).".into(),
    );
    let mech: Vec<&PenConfig> = all
        .iter()
        .copied()
        .filter(|c| !c.eps11.is_empty())
        .collect();
    if mech.is_empty() {
        return Ok(figs);
    }
    // Figs. 7.8–7.9: ε11 against p̄c.
    let series: Vec<Series> = mech
        .iter()
        .map(|c| {
            let mut se = Series::line(
                label(c),
                xy(&|k| c.pc_norm[k], &|k| c.eps11[k].mean * 1e6, c.eps11.len()),
            );
            se.dashed = c.model == "pen";
            se
        })
        .collect();
    figures::line_chart(
        &dir.join("pen_eps11.svg"),
        "One-dimensional strain per model (mean over runs)",
        "p̄c = pc·D̄/γ (–)",
        "ε11 (10⁻⁶, compression > 0)",
        None,
        &series,
    )?;
    push(
        "pen_eps11.svg",
        "ε11 against p̄c for Fun, Fun+Pen and Pen (cf. thesis figs. 7.8–7.9).".into(),
    );
    // Fig. 7.10: contact stress against strain.
    let series: Vec<Series> = mech
        .iter()
        .map(|c| {
            let mut se = Series::line(
                label(c),
                xy(
                    &|k| c.eps11[k].mean * 1e6,
                    &|k| c.dsig_c[k].mean / 1e3,
                    c.eps11.len(),
                ),
            );
            se.dashed = c.model == "pen";
            se
        })
        .collect();
    figures::line_chart(
        &dir.join("pen_strain_stress.svg"),
        "Contact stress against strain per model (mean over runs)",
        "ε11 (10⁻⁶)",
        "−Δσ^c_11 (kPa)",
        None,
        &series,
    )?;
    push("pen_strain_stress.svg", "−Δσ^c_11 against ε11 along the drainage for each model (cf. thesis fig. 7.10: linear and reversible).".into());
    // Figs. 7.14/7.16: (χ^M − χ^m)/χ^M against s_w, Fun and Fun+Pen.
    let series: Vec<Series> = mech
        .iter()
        .filter(|c| c.model != "pen")
        .map(|c| {
            let mut g = Series::line(
                label(c),
                c.bins.iter().map(|b| (b.sw.mean, b.gap.mean)).collect(),
            );
            g.err = Some(c.bins.iter().map(|b| b.gap.ci95).collect());
            g.dashed = c.model == "fun";
            g
        })
        .collect();
    figures::line_chart(
        &dir.join("pen_gap.svg"),
        "Relative difference of χ^M and χ^m",
        "total wetting saturation s_w (–)",
        "(χ^M − χ^m)/χ^M (–)",
        Some((-0.4, 0.4)),
        &series,
    )?;
    push("pen_gap.svg", "(χ^M − χ^m)/χ^M against s_w for Fun+Pen (solid) and Fun (dashed), 95 % intervals over runs (cf. thesis figs. 7.14, 7.16).".into());
    // Figs. 7.11–7.12: σ̄^fun and σ̄^pen of Fun+Pen against p̄c.
    let mut series = Vec::new();
    for c in mech.iter().filter(|c| c.model == "fun+pen") {
        let n = c.sigma_fun.len();
        series.push(Series::line(
            format!("σ̄^fun, {}", label(c)),
            xy(&|k| c.pc_norm[k], &|k| c.sigma_fun[k].mean, n),
        ));
        let mut p = Series::line(
            format!("σ̄^pen, {}", label(c)),
            xy(&|k| c.pc_norm[k], &|k| c.sigma_pen[k].mean, n),
        );
        p.dashed = true;
        series.push(p);
    }
    let mut l = Series::line("slope 1", vec![(0.0, 0.0), (10.0, 10.0)]);
    l.dashed = true;
    series.push(l);
    figures::line_chart(
        &dir.join("pen_stress.svg"),
        "Capillary stresses of Fun+Pen (mean over runs)",
        "p̄c = pc·D̄/γ (–)",
        "σ̄_11 = σ_11·D̄/γ (–)",
        None,
        &series,
    )?;
    push("pen_stress.svg", "σ̄^fun_11 (first moment of the funicular forces, solid) and σ̄^pen_11 (eq. 7.8, dashed) of Fun+Pen against p̄c (cf. thesis figs. 7.11–7.12).".into());
    // Figs. 7.13/7.15: χ per model against s_w.
    for c in mech.iter().filter(|c| c.model != "fun") {
        let f = format!(
            "pen_chi_c{:03}_{}.svg",
            c.config_id,
            c.model.replace('+', "")
        );
        let mut a = Series::line(
            "χ^M (eq. 6.4)",
            c.bins
                .iter()
                .map(|b| (b.sw.mean, b.chi_macro.mean))
                .collect(),
        );
        a.err = Some(c.bins.iter().map(|b| b.chi_macro.ci95).collect());
        let mut b = Series::line(
            "χ^m (eq. 6.7)",
            c.bins
                .iter()
                .map(|b| (b.sw.mean, b.chi_micro.mean))
                .collect(),
        );
        b.err = Some(c.bins.iter().map(|b| b.chi_micro.ci95).collect());
        b.dashed = true;
        let mut series = vec![a, b];
        if let Some(fun) = find(s, c, "fun") {
            let mut fm = Series::line(
                "χ^m of Fun",
                fun.bins
                    .iter()
                    .map(|b| (b.sw.mean, b.chi_micro.mean))
                    .collect(),
            );
            fm.dashed = true;
            series.push(fm);
        }
        series.push(Series::line("χ = s_w", vec![(0.0, 0.0), (1.0, 1.0)]));
        figures::line_chart(
            &dir.join(&f),
            &format!("Bishop's χ, {}", label(c)),
            "total wetting saturation s_w (–)",
            "χ (–)",
            Some((-0.05, 1.5)),
            &series,
        )?;
        push(&f, format!("χ^M and χ^m of {} against its total s_w (bins of 0.05, 95 % intervals over {} runs), with Fun's χ^m and the χ = s_w line (cf. thesis figs. 7.13, 7.15), c{:03}.", c.model, c.n_runs, c.config_id));
    }
    Ok(figs)
}
