//! The χ-verdict part of a report (datasets with `mech_windows`; stage `analysis::verdict`,
//! issue 25): saturated χ per estimator against Terzaghi's 1 with its shortfall split into the
//! budget's parts, the gap at N → ∞ per s_w bin, the non-affine part of χ^M, the modulus three
//! ways and the elastic-regime counts; figures of the gap against D̄/H with the fits, χ against
//! s_w per estimator, and the budget. The thresholds that judge these numbers are claims of
//! `studies/references/<study>.toml` (`report::mech`'s table).

use super::md::{figure_list, Table};
use super::mech::pm;
use super::{Context, Figure, ReportError};
use crate::analysis::mech::Stat;
use crate::analysis::stages::Summary;
use crate::analysis::verdict::{GapFit, Verdict, WindowVerdict};
use crate::figures::{self, Series};
use std::fmt::Write as _;
use std::path::Path;

/// Heading of the section (also the name its figures are registered under).
pub const SECTION: &str = "chi-verdict";

fn label(w: &WindowVerdict) -> String {
    format!("N = {:.0}, k = {}, {} walls", w.n, w.k, w.walls)
}

fn fit_cell(f: Option<&GapFit>) -> String {
    match f {
        Some(f) if f.intercept.is_finite() => {
            let chi2 = if f.chi2_dof.is_finite() {
                format!(", χ²/dof {:.1}", f.chi2_dof)
            } else {
                String::new()
            };
            format!(
                "{:+.4} ± {:.4} ({} sizes{chi2})",
                f.intercept, f.ci95, f.sizes
            )
        }
        _ => "–".into(),
    }
}

fn stat4(s: &Stat) -> String {
    if !s.mean.is_finite() {
        "–".into()
    } else if s.ci95.is_finite() {
        format!("{:.4} ± {:.4}", s.mean, s.ci95)
    } else {
        format!("{:.4}", s.mean)
    }
}

/// The χ-verdict section (empty without window data).
pub fn section(ctx: &Context, figs: &[Figure]) -> String {
    let v = &ctx.summary.verdict;
    let mut m = String::new();
    if v.windows.is_empty() {
        return m;
    }
    let _ = writeln!(
        m,
        "## The χ verdict: boundary-free estimators, load budget, N → ∞\n"
    );
    let _ = writeln!(
        m,
        "Window k leaves out k mean diameters D̄ (number mean) at the top and at the bottom \
         (k = 0: the box). Its σ^c_11 is eq. 6.5–6.6 over the spheres whose centres lie in it \
         (their power-cell volumes), its ε11 minus the least-squares slope of u_y against y over \
         its spheres with contacts, its modulus E_k = −Δσ^c_k/ε_k under the same +1 % top-stress \
         probe; χ^M_k = E_k·ε_k/pc (eq. 6.4), χ^m_k = −Δσ^c_k/pc (eq. 6.7). The budget splits \
         the shortfall 1 − χ^m_k at saturation into the lever of the load entering the window \
         (φ_k·(1 − ℓ_k), ℓ_k the lever arm over the window's height), the vertical fluid force \
         the model gives the lateral walls, the rattlers' loads and the loads below the window \
         (mechanics::oedometer::windows). \"yade\" walls take their contour share of each \
         facet's interfacial force along the facet normal (YADE 2023.02a); \"normal\" walls \
         take its normal part only and hand the rest to the facet's grains (a flat frictionless \
         wall). Intervals: 95 % Student t over runs. The N → ∞ limit of a bin is the intercept \
         of a weighted least-squares line of the per-size mean gap against D̄/H (weights \
         1/se², variances taken as known: ±1.96·σ_a; χ²/dof beside it — ≫ 1 means the line \
         does not describe the sizes and the interval is too narrow).\n"
    );
    // (a) saturated χ per estimator with its budget.
    let _ = writeln!(
        m,
        "### (a) Saturated χ against Terzaghi's 1, and its shortfall\n"
    );
    let mut t = Table::new(&[
        "config",
        "N",
        "D̄/H",
        "walls",
        "k",
        "runs",
        "χ^M_k",
        "χ^m_k",
        "χ^M_k (E_sat)",
        "1 − χ^m_k",
        "lever",
        "φ_k",
        "budget residual",
    ]);
    for w in &v.windows {
        t.row([
            format!("c{:03}", w.config_id),
            format!("{:.0}", w.n),
            format!("{:.4}", w.d_over_h),
            w.walls.clone(),
            w.k.to_string(),
            w.n_runs.to_string(),
            stat4(&w.sat_chi_macro),
            stat4(&w.sat_chi_micro),
            stat4(&w.sat_chi_macro_sat),
            format!("{:.4}", 1.0 - w.sat_chi_micro.mean),
            stat4(&w.sat_lever),
            stat4(&w.sat_phi),
            format!("{:+.4}", w.sat_residual.mean),
        ]);
    }
    m += &t.finish();
    let _ = writeln!(
        m,
        "\nχ^M_k (E_sat) uses the saturated-branch modulus and is 1 on that branch by \
         construction (a check of the fit, not a result). The budget residual is an equilibrium \
         identity of the decomposition (exact to the solve's precision in quasi-static mode): a \
         check of the split, not a finding; the findings are the parts — the lever (the load \
         enters through the spheres at the top reservoir, its centroid at the load depth below \
         the top wall, so the box loses ≈ depth·D̄/H), the lateral walls' share (YADE's walls \
         only) and the rattlers' (0 here: the quasi-static solver seats their loads).\n"
    );
    let mut t = Table::new(&[
        "config",
        "N",
        "lateral walls' share",
        "rattlers' share",
        "load depth (D̄)",
        "E_unload/E",
        "E_sat/E",
        "saturated χ^M (E_unload)",
        "largest share of contacts over Coulomb or in tension",
    ]);
    for b in &v.boxes {
        t.row([
            format!("c{:03}", b.config_id),
            format!("{:.0}", b.n),
            stat4(&b.sat_lateral),
            stat4(&b.sat_rattlers),
            pm(&b.sat_depth),
            stat4(&b.e_unload_ratio),
            stat4(&b.e_sat_ratio),
            stat4(&b.sat_chi_macro_unload),
            format!("{:.3} %", 100.0 * b.elastic_violations),
        ]);
    }
    m += &t.finish();
    let _ = writeln!(
        m,
        "\nBox, YADE's walls (the first wall-force mode). Under the quasi-static solver the \
         response is linear, so the unloading probe's modulus equals the loading probe's by \
         construction; it can differ only under a path-following solver.\n"
    );
    // (b) the gap at N → ∞.
    let _ = writeln!(m, "### (b) The gap χ^M − χ^m at N → ∞, per s_w bin\n");
    let mut t = Table::new(&[
        "s_w bin",
        "k = 0, yade: abs",
        "k = 0, yade: rel",
        "k = 2, yade: abs",
        "k = 2, normal: abs",
        "k = 2, normal: rel",
    ]);
    let fit = |walls: &str, k: u32, rel: bool, lo: f64| {
        v.fits.iter().find(|f| {
            f.walls == walls && f.k == k && f.relative == rel && (f.sw_lo - lo).abs() < 1e-9
        })
    };
    let mut los: Vec<f64> = v.fits.iter().map(|f| f.sw_lo).collect();
    los.sort_by(f64::total_cmp);
    los.dedup();
    for lo in los.iter().rev() {
        t.row([
            format!("{:.2}–{:.2}", lo, lo + crate::analysis::mech::SW_BIN),
            fit_cell(fit("yade", 0, false, *lo)),
            fit_cell(fit("yade", 0, true, *lo)),
            fit_cell(fit("yade", 2, false, *lo)),
            fit_cell(fit("normal", 2, false, *lo)),
            fit_cell(fit("normal", 2, true, *lo)),
        ]);
    }
    m += &t.finish();
    let _ = writeln!(
        m,
        "\nThe 40,000- and 80,000-sphere points are missing (their consolidation is not yet fast \
         enough: issue 26), so the fits rest on the sizes listed; with two sizes the line passes \
         through both points and the interval comes from their errors alone.\n"
    );
    // (c) the non-affine part.
    let _ = writeln!(
        m,
        "### (c) How much of the gap the non-affine part of χ^M explains\n"
    );
    let mut t = Table::new(&[
        "config",
        "N",
        "s_w bin",
        "χ^M − χ^m",
        "χ^M_na (reciprocity)",
        "χ^M − χ^m − χ^M_na",
    ]);
    if let Some(b) = v.boxes.iter().max_by(|a, b| a.n.total_cmp(&b.n)) {
        for x in b.nonaffine.iter().rev() {
            t.row([
                format!("c{:03}", b.config_id),
                format!("{:.0}", b.n),
                format!(
                    "{:.2}–{:.2}",
                    x.sw_lo,
                    x.sw_lo + crate::analysis::mech::SW_BIN
                ),
                stat4(&x.gap_abs),
                stat4(&x.nonaffine),
                stat4(&x.residual),
            ]);
        }
    }
    m += &t.finish();
    // Where the non-affine part sits: per layer, every N.
    let nl = v
        .boxes
        .iter()
        .map(|b| b.layers_saturated.len())
        .max()
        .unwrap_or(0);
    if nl > 0 {
        let _ = writeln!(m, "\nThe non-affine part of χ^M by layer (0 = bottom; the layers add up to χ^M_na), at saturation and for 0.4 ≤ s_w < 0.6:\n");
        let mut head = vec!["layer".to_string()];
        for b in &v.boxes {
            head.push(format!("N = {:.0}, saturated", b.n));
            head.push(format!("N = {:.0}, s_w 0.4–0.6", b.n));
        }
        let hr: Vec<&str> = head.iter().map(|h| h.as_str()).collect();
        let mut t = Table::new(&hr);
        for i in (0..nl).rev() {
            let mut row = vec![i.to_string()];
            for b in &v.boxes {
                row.push(b.layers_saturated.get(i).map_or("–".into(), stat4));
                row.push(b.layers_mid.get(i).map_or("–".into(), stat4));
            }
            t.row(row);
        }
        m += &t.finish();
    }
    let _ = writeln!(
        m,
        "\nχ^M by reciprocity (Betti on the frozen network: the step's loads · the probe's \
         displacement field) equals the solver's χ^M to 1e-6 (tests/chi_windows.rs); its affine \
         part is the loads' first moment about the bottom, the fluid part of σ^c; the rest, \
         χ^M_na, is the non-affine response. What is left of the gap beside it is the affine \
         part's difference from χ^m (wall contact points against wall planes).\n"
    );
    m += &figure_list(figs);
    m
}

/// The section's figures: the gap against D̄/H per bin with the fits, χ against s_w per
/// estimator at the largest N, and the saturated budget by window.
pub fn render(s: &Summary, dir: &Path) -> Result<Vec<Figure>, ReportError> {
    let v: &Verdict = &s.verdict;
    let mut figs = Vec::new();
    if v.windows.is_empty() {
        return Ok(figs);
    }
    // Gap against D̄/H, box and window 2, YADE's walls, a few bins, with the fitted lines.
    let mut series = Vec::new();
    for (k, walls) in [(0u32, "yade"), (2, "yade"), (2, "normal")] {
        for lo in [0.3, 0.5, 0.7, 0.95] {
            let pts: Vec<(f64, f64)> = v
                .windows
                .iter()
                .filter(|w| w.k == k && w.walls == walls)
                .filter_map(|w| {
                    w.bins
                        .iter()
                        .find(|b| (b.sw_lo - lo).abs() < 1e-9)
                        .map(|b| (w.d_over_h, b.gap_abs.mean))
                })
                .collect();
            if pts.is_empty() {
                continue;
            }
            let mut mk =
                Series::markers(format!("k {k} {walls}, s_w {lo:.2}–{:.2}", lo + 0.05), pts);
            mk.dashed = walls == "normal";
            series.push(mk);
            if let Some(f) = v.fits.iter().find(|f| {
                f.walls == walls && f.k == k && !f.relative && (f.sw_lo - lo).abs() < 1e-9
            }) {
                if f.intercept.is_finite() {
                    let xmax = v.windows.iter().map(|w| w.d_over_h).fold(0.0, f64::max);
                    let mut l = Series::line(
                        "",
                        vec![(0.0, f.intercept), (xmax, f.intercept + f.slope * xmax)],
                    );
                    l.dashed = true;
                    series.push(l);
                }
            }
        }
    }
    figures::line_chart(
        &dir.join("verdict_gap_vs_h.svg"),
        "χ^M − χ^m against D̄/H per s_w bin, with the weighted fits (N → ∞ at D̄/H = 0)",
        "D̄/H (–)",
        "χ^M − χ^m (–)",
        None,
        &series,
    )?;
    figs.push(Figure {
        file: "verdict_gap_vs_h.svg".into(),
        caption: "The gap against D̄/H per s_w bin (markers: configuration means; dashed: the weighted least-squares lines, whose intercepts are table (b)'s limits).".into(),
    });
    // χ against s_w per estimator at the largest N (cf. thesis fig. 6.3).
    let nmax = v.windows.iter().map(|w| w.n).fold(0.0, f64::max);
    let mut series = Vec::new();
    for w in v
        .windows
        .iter()
        .filter(|w| w.n == nmax && (w.k == 0 || w.k == 2))
    {
        let mut a = Series::line(
            format!("χ^M, {}", label(w)),
            w.bins
                .iter()
                .map(|b| (b.sw.mean, b.chi_macro.mean))
                .collect(),
        );
        a.err = Some(w.bins.iter().map(|b| b.chi_macro.ci95).collect());
        let mut b = Series::line(
            format!("χ^m, {}", label(w)),
            w.bins
                .iter()
                .map(|b| (b.sw.mean, b.chi_micro.mean))
                .collect(),
        );
        b.dashed = true;
        series.push(a);
        series.push(b);
    }
    series.push(Series::line("χ = s_w", vec![(0.0, 0.0), (1.0, 1.0)]));
    figures::line_chart(
        &dir.join("verdict_chi.svg"),
        &format!("Bishop's χ per estimator, N = {nmax:.0}"),
        "wetting saturation s_w (–)",
        "χ (–)",
        Some((-0.05, 1.1)),
        &series,
    )?;
    figs.push(Figure {
        file: "verdict_chi.svg".into(),
        caption: format!("χ^M and χ^m against s_w for the box (k = 0) and the window k = 2, both wall-force modes, N = {nmax:.0} (cf. thesis fig. 6.3)."),
    });
    // Saturated budget by window at every N: 1 − χ^m_k and its lever.
    let mut series = Vec::new();
    for walls in ["yade", "normal"] {
        let mut ns: Vec<f64> = v.windows.iter().map(|w| w.n).collect();
        ns.sort_by(f64::total_cmp);
        ns.dedup();
        for n in ns {
            let ws: Vec<&WindowVerdict> = v
                .windows
                .iter()
                .filter(|w| w.walls == walls && w.n == n)
                .collect();
            let mut a = Series::line(
                format!("1 − χ^m_k, N = {n:.0}, {walls}"),
                ws.iter()
                    .map(|w| (f64::from(w.k), 1.0 - w.sat_chi_micro.mean))
                    .collect(),
            );
            a.dashed = walls == "normal";
            series.push(a);
            let mut l = Series::markers(
                format!("lever, N = {n:.0}, {walls}"),
                ws.iter()
                    .map(|w| (f64::from(w.k), w.sat_lever.mean))
                    .collect(),
            );
            l.dashed = walls == "normal";
            series.push(l);
        }
    }
    figures::line_chart(
        &dir.join("verdict_budget.svg"),
        "Saturated shortfall 1 − χ^m_k and its lever term by window",
        "window k (mean diameters left out at top and bottom)",
        "share of Terzaghi's load (–)",
        None,
        &series,
    )?;
    figs.push(Figure {
        file: "verdict_budget.svg".into(),
        caption: "The saturated shortfall from Terzaghi's 1 by window and its lever term, YADE's walls (solid) and normal-only walls (dashed); the rest of the shortfall is the lateral walls' and rattlers' shares (table (a)).".into(),
    });
    Ok(figs)
}
