//! The mechanics part of a report (`[mechanics]` datasets; stage `analysis::mech`): figures
//! 6.1, 6.3, 6.4, 6.7–6.9 and 7.14/7.16-style gaps, the per-configuration table, χ by s_w, and
//! the thesis claims of `studies/references/<study>.toml` (`[[mechanics]]` rows) evaluated at
//! every sample size of the dataset.

use super::claim::{self, Claim, Domain, GapMeasure, Measured, Quantity};
use super::md::{figure_list, Table};
use super::{Context, Figure, ReportError};
use crate::analysis::mech::{MechConfig, Stat};
use crate::analysis::stages::Summary;
use crate::analysis::verdict::Verdict;
use crate::figures::{self, Series};
use crate::study::StableKey;
use serde::Deserialize;
use std::fmt::Write as _;
use std::path::Path;

/// What a mechanics claim (`[[mechanics]]` row, a `claim::Claim`) measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MechQuantity {
    /// Largest χ gap (`claim::worst_gap`: relative or absolute by the claim's `gap`) over the
    /// s_w bins in `at` (default 0.2) ≤ s_w ≤ `sw_max` (default 1).
    ChiGapMax,
    /// Saturated-loading χ^m (thesis §6.2: Terzaghi, χ = 1).
    SaturatedChi,
    /// |(χ^M − χ^m)/χ^M| of the saturated loading.
    SaturatedGap,
    /// Fraction of the s_w bins in [`at`, 0.95) where both χ^M and χ^m lie above s_w.
    ChiAboveSw,
    /// Smallest R² of the per-run linear fits of contact stress against strain (fig. 6.4).
    LinearR2,
    /// Hysteresis of the strain–stress path (mean over runs of `analysis::mech::hysteresis`:
    /// swelling branch against the shrinking branch at equal ε11, relative to the peak stress;
    /// figs. 6.4 "linear and reversible", 6.6 "irreversible").
    Reversibility,
    /// Swelling after the peak of the mean ε11: (max ε11 − final ε11)/max ε11 (figs. 4.8, 6.1:
    /// "the sample first shrinks, then swells").
    Swelling,
    /// Saturated χ^m of window `window` (k mean diameters left out; 0 = the box) under the
    /// claim's `walls` (`analysis::verdict`, issue 25).
    WindowSaturatedChi,
    /// Largest |1 − χ^m_k − (lever + lateral + rattlers + below)| over the windows k = 0–3 at
    /// saturation: the fluid-load budget's closure.
    BudgetResidual,
    /// The lever term φ_k·(1 − ℓ_k) of window `window` at saturation.
    WindowLever,
    /// The gap at N → ∞: over the s_w bins in [`at`, `sw_max`], the largest |intercept| +
    /// 95 % half-interval of the weighted fit of the bin's gap (`gap`: relative or absolute)
    /// against D̄/H, for window `window` and `walls`.
    GapLimitMax,
    /// Largest |χ^M − χ^m − χ^M_na| over the s_w bins from `at` (box; χ^M_na the non-affine
    /// part of χ^M by reciprocity).
    NonaffineResidualMax,
    /// Largest share of the contacts beyond the Coulomb limit or in tension at any step.
    ElasticViolations,
}

/// The wall-force mode a claim selects (default YADE's).
fn walls_of(cl: &Claim) -> &'static str {
    match cl.walls.unwrap_or_default() {
        crate::mechanics::WallForces::Yade => "yade",
        crate::mechanics::WallForces::Normal => "normal",
    }
}

/// Our value of a χ-verdict claim on configuration `c` (`analysis::verdict`).
fn measure_verdict(v: &Verdict, c: &MechConfig, cl: &Claim, q: MechQuantity) -> (f64, String) {
    let walls = walls_of(cl);
    let k = cl.window.unwrap_or(0);
    let window = |k: u32| {
        v.windows
            .iter()
            .find(|w| w.config_id == c.config_id && w.walls == walls && w.k == k)
    };
    let bx = v.boxes.iter().find(|b| b.config_id == c.config_id);
    let none = || (f64::NAN, "no window data".to_string());
    match q {
        MechQuantity::WindowSaturatedChi => window(k).map_or_else(none, |w| {
            (
                w.sat_chi_micro.mean,
                format!(
                    "χ^m_{k} {} (χ^M_{k} {})",
                    pm(&w.sat_chi_micro),
                    pm(&w.sat_chi_macro)
                ),
            )
        }),
        MechQuantity::WindowLever => window(k).map_or_else(none, |w| {
            (w.sat_lever.mean, format!("lever_{k} {}", pm(&w.sat_lever)))
        }),
        MechQuantity::BudgetResidual => {
            let r: Vec<(u32, f64)> = (0..4)
                .filter_map(|k| window(k).map(|w| (k, w.sat_residual.mean)))
                .collect();
            if r.is_empty() {
                return none();
            }
            let worst = r.iter().map(|x| x.1.abs()).fold(0.0, f64::max);
            let text = r
                .iter()
                .map(|(k, x)| format!("k{k} {x:+.4}"))
                .collect::<Vec<_>>()
                .join(", ");
            (worst, text)
        }
        MechQuantity::NonaffineResidualMax => bx.map_or_else(none, |b| {
            let lo = cl.at.unwrap_or(0.0);
            let bins: Vec<_> = b
                .nonaffine
                .iter()
                .filter(|x| x.sw_lo >= lo - 1e-12)
                .collect();
            let worst = bins
                .iter()
                .map(|x| x.residual.mean.abs())
                .fold(f64::NAN, f64::max);
            (
                worst,
                format!("largest {worst:.4} over {} bins", bins.len()),
            )
        }),
        MechQuantity::ElasticViolations => bx.map_or_else(none, |b| {
            (
                b.elastic_violations,
                format!("{:.2} % of the contacts", 100.0 * b.elastic_violations),
            )
        }),
        _ => none(),
    }
}

/// The N → ∞ value of a `gap_limit_max` claim (one per study: the fit over its sizes).
fn gap_limit(v: &Verdict, cl: &Claim) -> Option<Measured> {
    let (walls, k) = (walls_of(cl), cl.window.unwrap_or(0));
    let relative = cl.gap.unwrap_or(GapMeasure::Relative) == GapMeasure::Relative;
    let (lo, hi) = (cl.at.unwrap_or(0.2), cl.sw_max.unwrap_or(1.0));
    let trap = cl.protocol.trapping.key();
    let fits: Vec<_> = v
        .fits
        .iter()
        .filter(|f| {
            f.walls == walls
                && f.k == k
                && f.relative == relative
                && f.trapping == trap
                && f.sw_lo >= lo - 1e-12
                && f.sw_hi <= hi + 1e-12
                && f.intercept.is_finite()
        })
        .collect();
    if v.windows.is_empty() {
        return None;
    }
    let worst = fits
        .iter()
        .max_by(|a, b| (a.intercept.abs() + a.ci95).total_cmp(&(b.intercept.abs() + b.ci95)))?;
    Some(Measured {
        config_id: 0,
        n: f64::INFINITY,
        trapping: trap.into(),
        value: worst.intercept.abs() + worst.ci95,
        text: format!(
            "worst bin s_w {:.2}–{:.2}: {:+.4} ± {:.4} ({} sizes, χ²/dof {:.2})",
            worst.sw_lo, worst.sw_hi, worst.intercept, worst.ci95, worst.sizes, worst.chi2_dof
        ),
    })
}

pub(crate) fn pm(s: &Stat) -> String {
    if !s.mean.is_finite() {
        "–".into()
    } else if s.ci95.is_finite() {
        format!("{:.3} ± {:.3}", s.mean, s.ci95)
    } else {
        format!("{:.3}", s.mean)
    }
}

/// Our value of a claim for one configuration, and its text.
fn measure(v: &Verdict, c: &MechConfig, cl: &Claim, q: MechQuantity) -> (f64, String) {
    let (at, hi) = (cl.at, cl.sw_max.unwrap_or(1.0));
    match q {
        MechQuantity::WindowSaturatedChi
        | MechQuantity::BudgetResidual
        | MechQuantity::WindowLever
        | MechQuantity::GapLimitMax
        | MechQuantity::NonaffineResidualMax
        | MechQuantity::ElasticViolations => measure_verdict(v, c, cl, q),
        MechQuantity::ChiGapMax => claim::worst_gap(
            &c.bins,
            c.n_runs,
            at.unwrap_or(0.2),
            hi,
            cl.gap.unwrap_or(GapMeasure::Relative),
        ),
        MechQuantity::SaturatedChi => (
            c.sat_chi_micro.mean,
            format!(
                "χ^m {} (χ^M {})",
                pm(&c.sat_chi_micro),
                pm(&c.sat_chi_macro)
            ),
        ),
        MechQuantity::SaturatedGap => (c.sat_gap.mean.abs(), pm(&c.sat_gap)),
        MechQuantity::ChiAboveSw => {
            let lo = at.unwrap_or(0.05);
            let bins: Vec<_> = c
                .bins
                .iter()
                .filter(|b| b.sw_lo >= lo - 1e-12 && b.sw_hi <= hi.min(0.95) + 1e-12)
                .collect();
            let above = bins
                .iter()
                .filter(|b| b.chi_macro.mean > b.sw.mean && b.chi_micro.mean > b.sw.mean)
                .count();
            if bins.is_empty() {
                (f64::NAN, "no bin".into())
            } else {
                (
                    above as f64 / bins.len() as f64,
                    format!("{above} of {} bins", bins.len()),
                )
            }
        }
        MechQuantity::Swelling => {
            let e: Vec<f64> = c.eps11.iter().map(|s| s.mean).collect();
            let (k, max) =
                e.iter()
                    .copied()
                    .enumerate()
                    .fold(
                        (0, f64::NEG_INFINITY),
                        |a, (k, v)| if v > a.1 { (k, v) } else { a },
                    );
            let last = e.last().copied().unwrap_or(f64::NAN);
            if max > 0.0 {
                let pk = c.pc_norm.get(k).copied().unwrap_or(f64::NAN);
                (
                    (max - last) / max,
                    format!(
                        "{:.3} (peak ε11 {:.3e} at p̄c {:.2}, final {:.3e})",
                        (max - last) / max,
                        max,
                        pk,
                        last
                    ),
                )
            } else {
                (f64::NAN, "no compression".into())
            }
        }
        // Under the quasi-static solver ε11 and Δσ^c are two linear responses of one frozen
        // network to one load, so linearity and reversibility hold by construction (issue 25,
        // Deliver 4): not evaluated there, only on runs of a solver that can fail them.
        MechQuantity::LinearR2 | MechQuantity::Reversibility if c.solver == "quasi-static" => (
            f64::NAN,
            "true by construction under the quasi-static solver (linear elastic on frozen \
             contacts): not evaluated"
                .into(),
        ),
        MechQuantity::LinearR2 => (c.r2_min, format!("min {:.4}, mean {}", c.r2_min, pm(&c.r2))),
        MechQuantity::Reversibility => (
            c.hysteresis.mean,
            format!(
                "{} (largest run {:.3})",
                pm(&c.hysteresis),
                c.hysteresis_max
            ),
        ),
    }
}

/// Heading of the section (also the name its figures are registered under).
pub const SECTION: &str = "mechanics";

/// The mechanics section of the report (empty without mechanics).
pub fn section(ctx: &Context, figs: &[Figure]) -> String {
    let s = ctx.summary;
    let mut m = String::new();
    if s.mech.is_empty() {
        return m;
    }
    let _ = writeln!(m, "## Mechanics: oedometer drainage and Bishop's χ\n");
    let _ = writeln!(
        m,
        "Each run drains its consolidated DEM state under oedometer conditions (lateral walls and \
         bottom fixed, top wall at the consolidation stress) with the fluid forces applied after \
         every step, one-way coupled on the frozen network (thesis §4.1.2). χ^M = (E·ε11 − \
         σ^net_11)/p^c (eq. 6.4) with the oedometric modulus E measured on the same state by a \
         1 % top-stress increment before drainage; χ^m = (σ^c_11 − σ^net_11)/p^c (eq. 6.7) with \
         σ^c the Love–Weber contact stress over the box volume (eqs. 6.5–6.6); σ^net_11 = 0 (p_n \
         = 0). Intervals are 95 % Student t over runs; a bin's value for one run is the mean of its \
         steps in the bin; relative gaps are per run, then averaged. Local stresses use the layers' \
         power-cell volumes (V_σ*, eq. 6.5; since revision 76ea783 — data of earlier revisions \
         used the slab volume). The largest gap of a claim \
         is taken over the bins that at least half of the runs reach (a rule set after seeing \
         the first data, where the worst bin held 3 of 19 runs).\n"
    );
    let claims = ctx.refs.of(Domain::Mechanics);
    if !claims.is_empty() {
        let _ = writeln!(m, "### Thesis claims, evaluated at every N of this study\n");
        let what = |cl: &Claim| {
            cl.consolidate
                .map(|k| format!("{} ", k.key()))
                .unwrap_or_default()
        };
        m += &claim::verdict_table(&claims, what, |cl| {
            let Quantity::Mechanics(q) = cl.quantity else {
                return Vec::new();
            };
            if q == MechQuantity::GapLimitMax {
                return gap_limit(&s.verdict, cl).into_iter().collect();
            }
            s.mech
                .iter()
                .filter(|c| {
                    c.trapping == cl.protocol.trapping.key()
                        && cl.consolidate.is_none_or(|k| k.matches_family(&c.family))
                })
                .map(|c| {
                    let (value, text) = measure(&s.verdict, c, cl, q);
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
    let _ = writeln!(m, "### Configurations (mechanics)\n");
    let mut t = Table::new(&[
        "config",
        "N",
        "trapping",
        "runs",
        "solver",
        "E_oed (MPa)",
        "box porosity",
        "Z",
        "Z_m",
        "rattlers",
        "saturated χ^M",
        "saturated χ^m",
        "saturated (χ^M − χ^m)/χ^M",
        "R² strain–stress (min)",
        "hysteresis (mean)",
        "steps unseated",
        "s per run: packing / network + drainage / observables + mechanics",
    ]);
    for c in &s.mech {
        let mpa = Stat {
            mean: c.e_oed.mean / 1e6,
            ci95: c.e_oed.ci95 / 1e6,
            n: c.e_oed.n,
        };
        let packing = if c.seconds[0].is_finite() {
            format!("{:.1}", c.seconds[0])
        } else {
            "(shared)".into()
        };
        t.row([
            format!("c{:03}", c.config_id),
            format!("{:.0}", c.n),
            c.trapping.clone(),
            c.n_runs.to_string(),
            c.solver.to_string(),
            pm(&mpa),
            pm(&c.porosity),
            pm(&c.z),
            pm(&c.z_mechanical),
            pm(&c.rattlers),
            pm(&c.sat_chi_macro),
            pm(&c.sat_chi_micro),
            pm(&c.sat_gap),
            format!("{:.4}", c.r2_min),
            pm(&c.hysteresis),
            c.steps_unseated.to_string(),
            format!("{packing} / {:.2} / {:.2}", c.seconds[1], c.seconds[2]),
        ]);
    }
    m += &t.finish();
    let _ = writeln!(m, "\n### χ by saturation\n");
    let _ = writeln!(
        m,
        "Bins of width {:.2} in s_w; runs = runs with a step in the bin.\n",
        crate::analysis::mech::SW_BIN
    );
    let mut t = Table::new(&[
        "config",
        "N",
        "trapping",
        "s_w bin",
        "runs",
        "s_w",
        "χ^M",
        "χ^m",
        "(χ^M − χ^m)/χ^M",
        "(χ^M − s_w)/χ^M",
    ]);
    for c in &s.mech {
        for b in c.bins.iter().rev() {
            t.row([
                format!("c{:03}", c.config_id),
                format!("{:.0}", c.n),
                c.trapping.clone(),
                format!("{:.2}–{:.2}", b.sw_lo, b.sw_hi),
                b.sw.n.to_string(),
                format!("{:.3}", b.sw.mean),
                pm(&b.chi_macro),
                pm(&b.chi_micro),
                pm(&b.gap),
                pm(&b.above_sw),
            ]);
        }
    }
    m += &t.finish();
    let _ = writeln!(m, "\n### Figures (mechanics)\n");
    m += &figure_list(figs);
    m
}

fn label(c: &MechConfig) -> String {
    format!("N = {:.0}, {}-trap", c.n, c.trapping)
}

/// The mechanics figures.
pub fn render(s: &Summary, dir: &Path) -> Result<Vec<Figure>, ReportError> {
    let mut figs = Vec::new();
    if s.mech.is_empty() {
        return Ok(figs);
    }
    let mut push = |file: &str, caption: String| {
        figs.push(Figure {
            file: file.into(),
            caption,
        })
    };
    // Fig. 6.1: ε11 against p̄c.
    let series: Vec<Series> = s
        .mech
        .iter()
        .map(|c| {
            // In 10⁻⁶ (the axis labels print few digits).
            let p = c
                .pc_norm
                .iter()
                .zip(&c.eps11)
                .map(|(x, y)| (*x, y.mean * 1e6));
            Series::line(label(c), p.collect())
        })
        .collect();
    figures::line_chart(
        &dir.join("mech_eps11.svg"),
        "One-dimensional strain during drainage (mean over runs)",
        "normalised capillary pressure p̄c = pc·D̄/γ (–)",
        "ε11 = −Δh/h0 (10⁻⁶, compression > 0)",
        None,
        &series,
    )?;
    push("mech_eps11.svg", "Mean ε11 against p̄c per configuration (cf. thesis figs. 4.8, 6.1: the sample shrinks, then swells after breakthrough).".into());
    // Fig. 6.3 per configuration: χ^M and χ^m against s_w, with χ = s_w.
    for c in &s.mech {
        let f = format!("mech_chi_c{:03}.svg", c.config_id);
        let bx = |g: &dyn Fn(&crate::analysis::mech::ChiBin) -> &Stat| -> Series {
            let mut se = Series::line("", c.bins.iter().map(|b| (b.sw.mean, g(b).mean)).collect());
            se.err = Some(c.bins.iter().map(|b| g(b).ci95).collect());
            se
        };
        let mut a = bx(&|b| &b.chi_macro);
        a.label = "χ^M (eq. 6.4)".into();
        let mut b = bx(&|b| &b.chi_micro);
        b.label = "χ^m (eq. 6.7)".into();
        b.dashed = true;
        let line = Series::line("χ = s_w", vec![(0.0, 0.0), (1.0, 1.0)]);
        figures::line_chart(
            &dir.join(&f),
            &format!("Bishop's χ, {}", label(c)),
            "wetting saturation s_w (–)",
            "χ (–)",
            Some((-0.05, 1.1)),
            &[a, b, line],
        )?;
        push(&f, format!("χ^M and χ^m against s_w (bins of {:.2}, 95 % intervals over {} runs) with the χ = s_w line (cf. thesis fig. 6.3), c{:03}.", crate::analysis::mech::SW_BIN, c.n_runs, c.config_id));
    }
    // Figs. 7.14/7.16: relative gaps against s_w.
    let mut series = Vec::new();
    for c in &s.mech {
        let mut g = Series::line(
            format!("(χ^M − χ^m)/χ^M, {}", label(c)),
            c.bins.iter().map(|b| (b.sw.mean, b.gap.mean)).collect(),
        );
        g.err = Some(c.bins.iter().map(|b| b.gap.ci95).collect());
        series.push(g);
    }
    for c in &s.mech {
        let mut g = Series::line(
            format!("(χ^M − s_w)/χ^M, {}", label(c)),
            c.bins
                .iter()
                .map(|b| (b.sw.mean, b.above_sw.mean))
                .collect(),
        );
        g.dashed = true;
        series.push(g);
    }
    figures::line_chart(
        &dir.join("mech_gap.svg"),
        "Relative differences of χ",
        "wetting saturation s_w (–)",
        "relative difference (–)",
        Some((-0.3, 1.0)),
        &series,
    )?;
    push("mech_gap.svg", "(χ^M − χ^m)/χ^M (solid, 95 % intervals) and (χ^M − s_w)/χ^M (dashed) against s_w (cf. thesis figs. 7.14, 7.16).".into());
    // Fig. 6.4: contact stress against strain.
    let series: Vec<Series> = s
        .mech
        .iter()
        .map(|c| {
            Series::line(
                label(c),
                c.eps11
                    .iter()
                    .zip(&c.dsig_c)
                    .map(|(e, d)| (e.mean * 1e6, d.mean / 1e3))
                    .collect(),
            )
        })
        .collect();
    figures::line_chart(
        &dir.join("mech_strain_stress.svg"),
        "Contact stress against strain (mean over runs)",
        "ε11 (10⁻⁶)",
        "−Δσ^c_11 (kPa)",
        None,
        &series,
    )?;
    push("mech_strain_stress.svg", "Change of the Love–Weber contact stress against ε11 along the drainage (cf. thesis fig. 6.4; the report's table gives the R² of the per-run linear fits).".into());
    // Fig. 7.11–7.12, funicular part: σ̄^fun_11 = σ^fun_11·D̄/γ (eq. 7.8) with σ^fun_11 the
    // contact-stress change the fluid forces cause, −Δσ^c_11 = χ^m·p^c (eq. 6.7, σ^net = 0),
    // so σ̄^fun_11 = χ^m·p̄c (slope 1 while Terzaghi holds).
    let series: Vec<Series> = s
        .mech
        .iter()
        .map(|c| {
            Series::line(
                label(c),
                c.pc_norm
                    .iter()
                    .zip(&c.chi_micro)
                    .map(|(p, x)| (*p, if *p > 0.0 { x.mean * p } else { 0.0 }))
                    .collect(),
            )
        })
        .chain(std::iter::once({
            let mut l = Series::line("slope 1 (χ = 1)", vec![(0.0, 0.0), (10.0, 10.0)]);
            l.dashed = true;
            l
        }))
        .collect();
    figures::line_chart(
        &dir.join("mech_sigma_fun.svg"),
        "Normalised funicular capillary stress (mean over runs)",
        "normalised capillary pressure p̄c = pc·D̄/γ (–)",
        "σ̄^fun_11 = χ^m·p̄c (–)",
        None,
        &series,
    )?;
    push("mech_sigma_fun.svg", "Normalised capillary stress of the funicular W (eq. 7.8: σ̄^fun_11 = σ^fun_11·D̄/γ with σ^fun_11 = −Δσ^c_11 = χ^m·p^c) against p̄c (cf. the Fun part of thesis figs. 7.11–7.12; bridges are not modelled here).".into());
    // Figs. 6.7–6.9: local χ against local s_w.
    for c in &s.mech {
        if c.local.is_empty() {
            continue;
        }
        let f = format!("mech_local_c{:03}.svg", c.config_id);
        let mut a = Series::line(
            "eq. 6.8 (imposed p^c)",
            c.local.iter().map(|b| (b.sw.mean, b.chi_pc.mean)).collect(),
        );
        a.err = Some(c.local.iter().map(|b| b.chi_pc.ci95).collect());
        let mut b = Series::line(
            "eq. 6.9 (local p^c)",
            c.local
                .iter()
                .map(|b| (b.sw.mean, b.chi_pc_local.mean))
                .collect(),
        );
        b.err = Some(c.local.iter().map(|b| b.chi_pc_local.ci95).collect());
        b.dashed = true;
        let line = Series::line("χ = s_w", vec![(0.0, 0.0), (1.0, 1.0)]);
        figures::line_chart(
            &dir.join(&f),
            &format!("Local χ of the layers, {}", label(c)),
            "local wetting saturation s_w of the layer (–)",
            "local χ (–)",
            None,
            &[a, b, line],
        )?;
        push(&f, format!("Local χ of the layers against their saturation, with the imposed p^c (eq. 6.8) and with the local p^c of trapped clusters (eq. 6.9); bins of {:.2}, 95 % intervals over runs (cf. thesis figs. 6.7–6.9), c{:03}.", crate::analysis::mech::SW_BIN, c.config_id));
    }
    // Saturated χ against N (approach to Terzaghi's 1).
    let mut traps: Vec<String> = s.mech.iter().map(|c| c.trapping.clone()).collect();
    traps.sort();
    traps.dedup();
    let mut series = Vec::new();
    for t in &traps {
        let mut cs: Vec<&MechConfig> = s.mech.iter().filter(|c| &c.trapping == t).collect();
        cs.sort_by(|a, b| a.n.total_cmp(&b.n));
        for (name, g) in [
            (
                "χ^M",
                &(|c: &MechConfig| c.sat_chi_macro) as &dyn Fn(&MechConfig) -> Stat,
            ),
            ("χ^m", &|c: &MechConfig| c.sat_chi_micro),
        ] {
            let mut se = Series::line(
                format!("saturated {name}, {t}-trap"),
                cs.iter().map(|c| (c.n.log10(), g(c).mean)).collect(),
            );
            se.err = Some(cs.iter().map(|c| g(c).ci95).collect());
            se.markers = cs.len() < 2;
            series.push(se);
        }
    }
    figures::line_chart(
        &dir.join("mech_saturated_chi.svg"),
        "Saturated loading: χ against sample size",
        "log10 N (–)",
        "χ before the first invasion (–)",
        None,
        &series,
    )?;
    push("mech_saturated_chi.svg", "χ^M and χ^m of the saturated loading (steps before the first invasion) against the sample size; Terzaghi's principle gives 1 (thesis §6.2).".into());
    Ok(figs)
}
