//! SVG figures (plotters, SVG backend). One function per figure kind; each reads summary
//! structs of `analysis` and writes one SVG. Axes carry units; pressures are the normalised
//! p̄c = pc·D̄/γ (thesis eq. 4.1, D̄ the number-mean diameter).

use crate::analysis::stages::{
    AlphaFit, ClusterStats, ConfigCurves, LayerProfile, MeanCurve, SigmaPoint, SubPoint,
};
use plotters::prelude::*;
use std::path::Path;

#[derive(Debug, thiserror::Error)]
#[error("figure {path}: {message}")]
pub struct FigureError {
    pub path: String,
    pub message: String,
}

type Res = Result<(), FigureError>;

const COLORS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

fn color(i: usize) -> RGBColor {
    COLORS[i % COLORS.len()]
}

fn ferr<E: std::fmt::Display>(path: &Path) -> impl Fn(E) -> FigureError + '_ {
    move |e| FigureError {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// A labelled polyline, optionally with ±σ error bars.
#[derive(Debug, Clone)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub err: Option<Vec<f64>>,
    /// Draw markers instead of a line.
    pub markers: bool,
    pub dashed: bool,
}

impl Series {
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            err: None,
            markers: false,
            dashed: false,
        }
    }
    pub fn markers(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            markers: true,
            ..Self::line(label, points)
        }
    }
}

fn range(series: &[Series], f: impl Fn(&(f64, f64)) -> f64, pad: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        for p in &s.points {
            let v = f(p);
            if v.is_finite() {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi <= lo {
        hi = lo + 1.0;
    }
    let d = (hi - lo) * pad;
    (lo - d, hi + d)
}

/// Draws series on a linear chart inside `area`.
#[allow(clippy::too_many_arguments)]
fn draw_linear<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    xdesc: &str,
    ydesc: &str,
    xr: (f64, f64),
    yr: (f64, f64),
    series: &[Series],
    path: &Path,
) -> Res
where
    DB::ErrorType: 'static,
{
    let e = ferr(path);
    let mut ch = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(&e)?;
    ch.configure_mesh()
        .x_desc(xdesc)
        .y_desc(ydesc)
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(&e)?;
    for (i, s) in series.iter().enumerate() {
        let c = color(i);
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        // Past the palette, lines repeat its colours dashed so that every series stays
        // distinguishable (e.g. 16 configurations of a size study).
        let dashed = s.dashed || (!s.markers && i >= COLORS.len());
        let anno = if s.markers {
            ch.draw_series(pts.iter().map(|p| Circle::new(*p, 2, c.mix(0.5).filled())))
                .map_err(&e)?
        } else if dashed {
            ch.draw_series(DashedLineSeries::new(pts.clone(), 6, 4, c.stroke_width(2)))
                .map_err(&e)?
        } else {
            ch.draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))
                .map_err(&e)?
        };
        if !s.label.is_empty() {
            let anno = anno.label(s.label.clone());
            if dashed {
                anno.legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (7, 0)], c.stroke_width(2))
                        + PathElement::new(vec![(11, 0), (18, 0)], c.stroke_width(2))
                });
            } else {
                anno.legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
                });
            }
        }
        if let Some(err) = &s.err {
            ch.draw_series(
                s.points
                    .iter()
                    .zip(err)
                    .filter(|(p, e)| p.1.is_finite() && e.is_finite())
                    .map(|(p, e)| {
                        ErrorBar::new_vertical(p.0, p.1 - e, p.1, p.1 + e, c.filled(), 4)
                    }),
            )
            .map_err(&e)?;
        }
    }
    if series.iter().any(|s| !s.label.is_empty()) {
        // Put the legend in the right-hand corner (upper or lower) holding fewer data points.
        let (xm, ym) = (0.5 * (xr.0 + xr.1), 0.5 * (yr.0 + yr.1));
        let count = |upper: bool| {
            series
                .iter()
                .flat_map(|s| &s.points)
                .filter(|p| p.0 > xm && (p.1 > ym) == upper)
                .count()
        };
        let pos = if count(true) <= count(false) {
            SeriesLabelPosition::UpperRight
        } else {
            SeriesLabelPosition::LowerRight
        };
        ch.configure_series_labels()
            .position(pos)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .draw()
            .map_err(&e)?;
    }
    Ok(())
}

/// A single linear chart.
pub fn line_chart(
    path: &Path,
    title: &str,
    xdesc: &str,
    ydesc: &str,
    yr: Option<(f64, f64)>,
    series: &[Series],
) -> Res {
    let e = ferr(path);
    let root = SVGBackend::new(path, (760, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(&e)?;
    let xr = range(series, |p| p.0, 0.02);
    let yr = yr.unwrap_or_else(|| range(series, |p| p.1, 0.05));
    draw_linear(&root, title, xdesc, ydesc, xr, yr, series, path)?;
    root.present().map_err(&e)
}

const PC_DESC: &str = "normalised capillary pressure p̄c = pc·D̄/γ (–)";
const SW_DESC: &str = "wetting saturation s_w (–)";

/// Fig. 4.9: every (p̄c, s_w) point of all seeds of a configuration, with the mean curve.
pub fn scatter_with_mean(path: &Path, title: &str, c: &ConfigCurves, m: &MeanCurve) -> Res {
    let pts: Vec<(f64, f64)> =
        c.sw.iter()
            .flat_map(|s| c.pc_norm.iter().copied().zip(s.iter().copied()))
            .collect();
    let series = vec![
        Series::markers(format!("{} seeds", c.sw.len()), pts),
        Series::line(
            "mean",
            m.pc_norm
                .iter()
                .copied()
                .zip(m.sw_mean.iter().copied())
                .collect(),
        ),
    ];
    line_chart(path, title, PC_DESC, SW_DESC, Some((-0.02, 1.02)), &series)
}

/// Figs. 5.1–5.2: mean curves by N (top) with the across-seed σ(s_w) beneath (bottom).
pub fn mean_curves_by_n(path: &Path, title: &str, curves: &[(&ConfigCurves, &MeanCurve)]) -> Res {
    let e = ferr(path);
    let root = SVGBackend::new(path, (760, 780)).into_drawing_area();
    root.fill(&WHITE).map_err(&e)?;
    let (top, bottom) = root.split_vertically(470);
    let mut s_top = Vec::new();
    let mut s_bot = Vec::new();
    for (c, m) in curves {
        s_top.push(Series::line(
            format!("N = {:.0}", c.n),
            m.pc_norm
                .iter()
                .copied()
                .zip(m.sw_mean.iter().copied())
                .collect(),
        ));
        s_bot.push(Series::line(
            format!("N = {:.0}", c.n),
            m.pc_norm
                .iter()
                .copied()
                .zip(m.sw_std.iter().copied())
                .collect(),
        ));
    }
    let xr = range(&s_top, |p| p.0, 0.02);
    draw_linear(
        &top,
        title,
        PC_DESC,
        "mean s_w (–)",
        xr,
        (-0.02, 1.02),
        &s_top,
        path,
    )?;
    let yr = range(&s_bot, |p| p.1, 0.05);
    draw_linear(
        &bottom,
        "",
        PC_DESC,
        "σ(s_w) across seeds (–)",
        xr,
        (0.0, yr.1.max(1e-3)),
        &s_bot,
        path,
    )?;
    root.present().map_err(&e)
}

/// Fig. 5.3: log–log σ(s_w) against ∛N for each target, with the fitted α/√N lines.
pub fn sigma_vs_n(path: &Path, title: &str, pts: &[SigmaPoint], fits: &[AlphaFit]) -> Res {
    let e = ferr(path);
    let root = SVGBackend::new(path, (760, 540)).into_drawing_area();
    root.fill(&WHITE).map_err(&e)?;
    let xs: Vec<f64> = pts
        .iter()
        .map(|p| p.n.cbrt())
        .filter(|x| *x > 0.0)
        .collect();
    let ys: Vec<f64> = pts.iter().map(|p| p.sigma).filter(|y| *y > 0.0).collect();
    let (x0, x1) = (
        xs.iter().cloned().fold(f64::INFINITY, f64::min) / 1.3,
        xs.iter().cloned().fold(0.0, f64::max) * 1.3,
    );
    let (y0, y1) = (
        ys.iter().cloned().fold(f64::INFINITY, f64::min) / 2.0,
        ys.iter().cloned().fold(0.0, f64::max) * 2.0,
    );
    let (x0, x1) = if x0.is_finite() && x1 > x0 {
        (x0, x1)
    } else {
        (1.0, 100.0)
    };
    let (y0, y1) = if y0.is_finite() && y1 > y0 {
        (y0, y1)
    } else {
        (1e-3, 1.0)
    };
    let mut ch = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(65)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(&e)?;
    ch.configure_mesh()
        .x_desc("∛N (N = number of spheres)")
        .y_desc("σ(s_w) across seeds (–)")
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(&e)?;
    let mut keys: Vec<(String, String)> = pts
        .iter()
        .map(|p| (p.family.clone(), p.target.clone()))
        .collect();
    keys.sort();
    keys.dedup();
    for (i, (fam, tgt)) in keys.iter().enumerate() {
        let c = color(i);
        let label = format!("{} {}", short_family(fam), tgt);
        let series: Vec<(f64, f64)> = pts
            .iter()
            .filter(|p| &p.family == fam && &p.target == tgt && p.sigma > 0.0)
            .map(|p| (p.n.cbrt(), p.sigma))
            .collect();
        ch.draw_series(series.iter().map(|p| Circle::new(*p, 4, c.filled())))
            .map_err(&e)?
            .label(label)
            .legend(move |(x, y)| Circle::new((x + 8, y), 4, c.filled()));
        if let Some(f) = fits.iter().find(|f| &f.family == fam && &f.target == tgt) {
            if f.alpha.is_finite() {
                let line: Vec<(f64, f64)> = (0..=20)
                    .map(|k| x0 * (x1 / x0).powf(k as f64 / 20.0))
                    .map(|x| (x, f.alpha / x.powf(1.5)))
                    .collect();
                ch.draw_series(LineSeries::new(line, c.stroke_width(1)))
                    .map_err(&e)?
                    .label(if f.b.is_finite() {
                        format!(
                            "α = {:.3} [{:.3}, {:.3}]; free fit N^b: b = {:.2}",
                            f.alpha, f.lo, f.hi, f.b
                        )
                    } else {
                        format!("α = {:.3} [{:.3}, {:.3}]", f.alpha, f.lo, f.hi)
                    })
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(1))
                    });
            }
        }
    }
    ch.configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(&e)?;
    root.present().map_err(&e)
}

/// A compact label of a family key (side and trapping).
pub fn short_family(fam: &str) -> String {
    let get = |k: &str| {
        fam.split(';')
            .find_map(|kv| kv.strip_prefix(&format!("{k}=")))
            .unwrap_or("?")
            .to_string()
    };
    format!("{}-side {}-trap", get("side"), get("trapping"))
}

/// Figs. 5.4–5.6: subdomain porosity (or saturation) of every centre against the subdomain
/// size (left), and σ against ∛N_sub with α/√N_sub (right, log–log).
pub fn subsampling(path: &Path, title: &str, pts: &[SubPoint], saturation: bool) -> Res {
    let e = ferr(path);
    let root = SVGBackend::new(path, (1100, 480)).into_drawing_area();
    root.fill(&WHITE).map_err(&e)?;
    let (left, right) = root.split_horizontally(560);
    let what = if saturation {
        "subdomain s_w (–)"
    } else {
        "subdomain porosity (–)"
    };
    let mut sc = Vec::new();
    let mut ats: Vec<f64> = pts.iter().map(|p| p.at_sw).collect();
    ats.sort_by(f64::total_cmp);
    ats.dedup();
    for a in &ats {
        let v: Vec<(f64, f64)> = pts
            .iter()
            .filter(|p| p.at_sw == *a)
            .flat_map(|p| {
                let vals = if saturation {
                    &p.sw_values
                } else {
                    &p.phi_values
                };
                vals.iter().map(move |v| (p.size, *v))
            })
            .collect();
        sc.push(Series::markers(format!("global s_w ≈ {a}"), v));
        if !saturation {
            break;
        }
    }
    let xr = range(&sc, |p| p.0, 0.05);
    let yr = range(&sc, |p| p.1, 0.05);
    draw_linear(&left, title, "subdomain size (D̄)", what, xr, yr, &sc, path)?;
    let mut sg = Vec::new();
    for a in &ats {
        let v: Vec<(f64, f64)> = pts
            .iter()
            .filter(|p| p.at_sw == *a && p.n_spheres > 0.0)
            .map(|p| {
                (
                    p.n_spheres.cbrt(),
                    if saturation { p.sw_std } else { p.phi_std },
                )
            })
            .collect();
        sg.push(Series {
            markers: false,
            ..Series::line(format!("s_w ≈ {a}"), v)
        });
        if !saturation {
            break;
        }
    }
    let xr = range(&sg, |p| p.0, 0.05);
    let yr = range(&sg, |p| p.1, 0.05);
    draw_linear(
        &right,
        "σ against subdomain size",
        "∛N_sub (spheres in subdomain)",
        &format!("σ of {what}"),
        xr,
        (0.0, yr.1),
        &sg,
        path,
    )?;
    root.present().map_err(&e)
}

/// Figs. 5.11–5.12: mean layer saturation against height y/H at several p̄c.
pub fn layer_profiles(path: &Path, title: &str, profiles: &[&LayerProfile]) -> Res {
    let series: Vec<Series> = profiles
        .iter()
        .map(|p| Series {
            err: Some(p.sw_std.clone()),
            ..Series::line(
                format!("p̄c = {:.2}", p.pc_norm),
                p.sw_mean
                    .iter()
                    .copied()
                    .zip(p.y_mid.iter().copied())
                    .collect(),
            )
        })
        .map(|mut s| {
            // Error bars are vertical in plotters; profiles are drawn s_w (x) against y (y).
            s.err = None;
            s
        })
        .collect();
    line_chart(
        path,
        title,
        "layer wetting saturation s_w (–)",
        "height y/H (–)",
        Some((0.0, 1.0)),
        &series,
    )
}

/// Figs. 5.13–5.14: mean s_w (or D*) against p̄c, one curve per configuration label.
pub fn curves_by_label(
    path: &Path,
    title: &str,
    ydesc: &str,
    curves: &[(String, Vec<(f64, f64)>)],
) -> Res {
    let series: Vec<Series> = curves
        .iter()
        .map(|(l, p)| Series::line(l.clone(), p.clone()))
        .collect();
    line_chart(path, title, PC_DESC, ydesc, Some((-0.02, 1.02)), &series)
}

/// Trapped-cluster local capillary pressure histogram (cf. thesis fig. 4.5).
pub fn cluster_histogram(
    path: &Path,
    title: &str,
    stats: &[(String, &ClusterStats)],
    bins: usize,
) -> Res {
    let e = ferr(path);
    let root = SVGBackend::new(path, (760, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(&e)?;
    let all: Vec<f64> = stats
        .iter()
        .flat_map(|(_, s)| s.trapped_at_norm.iter().copied())
        .filter(|x| x.is_finite())
        .collect();
    let lo = all.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = all.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) = if lo.is_finite() && hi > lo {
        (lo, hi)
    } else {
        (0.0, 1.0)
    };
    let w = (hi - lo) / bins.max(1) as f64;
    let mut counts: Vec<Vec<f64>> = Vec::new();
    for (_, s) in stats {
        let mut c = vec![0.0; bins.max(1)];
        let tot = s.trapped_at_norm.len().max(1) as f64;
        for &x in &s.trapped_at_norm {
            let k = (((x - lo) / w).floor() as usize).min(bins.max(1) - 1);
            c[k] += 1.0 / tot;
        }
        counts.push(c);
    }
    let ymax = counts
        .iter()
        .flatten()
        .cloned()
        .fold(0.0, f64::max)
        .max(1e-3)
        * 1.1;
    let mut ch = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(lo..hi, 0.0..ymax)
        .map_err(&e)?;
    ch.configure_mesh()
        .x_desc("local capillary pressure at trapping p̄c (–)")
        .y_desc("fraction of trapped clusters (–)")
        .draw()
        .map_err(&e)?;
    let k = stats.len().max(1) as f64;
    for (i, ((label, _), c)) in stats.iter().zip(&counts).enumerate() {
        let col = color(i);
        ch.draw_series(c.iter().enumerate().map(|(b, &v)| {
            let x0 = lo + w * b as f64 + w * i as f64 / k;
            Rectangle::new([(x0, 0.0), (x0 + w / k, v)], col.mix(0.7).filled())
        }))
        .map_err(&e)?
        .label(label.clone())
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], col.filled()));
    }
    ch.configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(&e)?;
    root.present().map_err(&e)
}
