//! Descriptive statistics of a packing: porosity of the box and of the core away from the walls,
//! size distribution by mass, overlaps, coordination.

use super::{grid, Aabb, Packing, Psd};
use std::f64::consts::PI;

/// Contacts are pairs with surface gap below this fraction of D̄ (number mean).
pub const CONTACT_TOLERANCE: f64 = 1e-3;

/// Summary of a packing.
#[derive(Debug, Clone)]
pub struct PackingInfo {
    pub n: usize,
    pub bbox: Aabb,
    /// Number-mean diameter D̄.
    pub d_mean: f64,
    pub d_min: f64,
    pub d_max: f64,
    /// Mass-weighted d10, d50, d90.
    pub d_mass_quantiles: [f64; 3],
    pub box_porosity: f64,
    /// Margin (in D̄) of the core region used for `core_porosity`.
    pub core_margin: f64,
    /// Porosity of the box shrunk by `core_margin`·D̄ on every side (exact sphere ∩ box volumes).
    pub core_porosity: Option<f64>,
    /// Largest overlap over all pairs, as a fraction of the smaller radius (0 if none).
    pub max_overlap: f64,
    /// Mean number of contacts per sphere (gap < CONTACT_TOLERANCE·D̄).
    pub coordination: f64,
    /// Mean coordination of the spheres with at least 4 contacts (rattlers excluded).
    pub coordination_non_rattlers: f64,
    pub rattler_fraction: f64,
}

/// Computes [`PackingInfo`], with the core region `margin`·D̄ inside the walls.
pub fn describe(p: &Packing, margin: f64) -> PackingInfo {
    let n = p.len();
    let d_mean = p.mean_diameter();
    let d_min = p.radii.iter().cloned().fold(f64::INFINITY, f64::min) * 2.0;
    let d_max = p.radii.iter().cloned().fold(0.0, f64::max) * 2.0;
    let mut contacts = vec![0u32; n];
    let mut max_overlap: f64 = 0.0;
    grid::for_pairs_within(
        &p.centers,
        &p.radii,
        CONTACT_TOLERANCE * d_mean,
        |i, j, gap| {
            contacts[i] += 1;
            contacts[j] += 1;
            if gap < 0.0 {
                max_overlap = max_overlap.max(-gap / p.radii[i].min(p.radii[j]));
            }
        },
    );
    let z_sum: u64 = contacts.iter().map(|&c| c as u64).sum();
    let non_r: Vec<u32> = contacts.iter().cloned().filter(|&c| c >= 4).collect();
    let core = core_box(&p.bbox, margin * d_mean);
    PackingInfo {
        n,
        bbox: p.bbox,
        d_mean,
        d_min,
        d_max,
        d_mass_quantiles: mass_quantiles(&p.radii, [0.1, 0.5, 0.9]),
        box_porosity: p.box_porosity(),
        core_margin: margin,
        core_porosity: core.map(|c| region_porosity(p, &c)),
        max_overlap,
        coordination: if n > 0 { z_sum as f64 / n as f64 } else { 0.0 },
        coordination_non_rattlers: if non_r.is_empty() {
            0.0
        } else {
            non_r.iter().map(|&c| c as f64).sum::<f64>() / non_r.len() as f64
        },
        rattler_fraction: if n > 0 {
            1.0 - non_r.len() as f64 / n as f64
        } else {
            0.0
        },
    }
}

/// The box shrunk by `m` on every side, if anything is left.
pub fn core_box(b: &Aabb, m: f64) -> Option<Aabb> {
    let c = Aabb::new(
        [b.min[0] + m, b.min[1] + m, b.min[2] + m],
        [b.max[0] - m, b.max[1] - m, b.max[2] - m],
    );
    c.is_valid().then_some(c)
}

/// Porosity of region `r`: 1 − Σ V(sphere ∩ r)/V(r), overlaps not subtracted.
pub fn region_porosity(p: &Packing, r: &Aabb) -> f64 {
    let solid: f64 = p
        .centers
        .iter()
        .zip(&p.radii)
        .map(|(c, &rad)| sphere_box_volume(c, rad, r))
        .sum();
    1.0 - solid / r.volume()
}

/// Mass-weighted diameter quantiles.
fn mass_quantiles(radii: &[f64], qs: [f64; 3]) -> [f64; 3] {
    let mut d: Vec<f64> = radii.iter().map(|r| 2.0 * r).collect();
    d.sort_by(f64::total_cmp);
    let tot: f64 = d.iter().map(|x| x * x * x).sum();
    let mut out = [0.0; 3];
    for (o, q) in out.iter_mut().zip(qs) {
        let mut acc = 0.0;
        *o = *d.last().unwrap_or(&0.0);
        for x in &d {
            acc += x * x * x;
            if acc >= q * tot {
                *o = *x;
                break;
            }
        }
    }
    out
}

/// ∫ sqrt(ρ² − x²) dx = (x·s + ρ² asin(x/ρ))/2, for |x| ≤ ρ.
fn half_chord_integral(x: f64, rho: f64) -> f64 {
    let x = x.clamp(-rho, rho);
    let s = (rho * rho - x * x).max(0.0).sqrt();
    0.5 * (x * s + rho * rho * (x / rho).clamp(-1.0, 1.0).asin())
}

/// Exact area of the disk of radius ρ at the origin ∩ rectangle [x0,x1]×[y0,y1].
fn disk_rect_area(rho: f64, x0: f64, x1: f64, y0: f64, y1: f64) -> f64 {
    if rho <= 0.0 || x1 <= x0 || y1 <= y0 {
        return 0.0;
    }
    let (a, b) = (x0.max(-rho), x1.min(rho));
    if b <= a {
        return 0.0;
    }
    // Break points where the circle y = ±s(x) crosses y0 or y1.
    let mut xs = vec![a, b];
    for y in [y0, y1] {
        if y.abs() < rho {
            let t = (rho * rho - y * y).sqrt();
            for x in [-t, t] {
                if x > a && x < b {
                    xs.push(x);
                }
            }
        }
    }
    xs.sort_by(f64::total_cmp);
    let mut area = 0.0;
    for w in xs.windows(2) {
        let (u, v) = (w[0], w[1]);
        if v <= u {
            continue;
        }
        let m = 0.5 * (u + v);
        let s = (rho * rho - m * m).max(0.0).sqrt();
        let f = |x: f64| half_chord_integral(x, rho);
        let int_s = f(v) - f(u);
        // upper = min(y1, s), lower = max(y0, −s), integrand = upper − lower if positive.
        let (up_is_s, lo_is_s) = (s < y1, -s > y0);
        let upper = if up_is_s { s } else { y1 };
        let lower = if lo_is_s { -s } else { y0 };
        if upper <= lower {
            continue;
        }
        let len = v - u;
        area += match (up_is_s, lo_is_s) {
            (true, true) => 2.0 * int_s,
            (true, false) => int_s - y0 * len,
            (false, true) => y1 * len + int_s,
            (false, false) => (y1 - y0) * len,
        };
    }
    area
}

/// Volume of sphere (c, r) ∩ box: z-slices of exact disk ∩ rectangle areas, composite
/// Gauss–Legendre (8 panels × 8 nodes; relative error < 1e-7 in the tests).
pub fn sphere_box_volume(c: &[f64; 3], r: f64, b: &Aabb) -> f64 {
    let inside = (0..3).all(|k| c[k] - r >= b.min[k] && c[k] + r <= b.max[k]);
    if inside {
        return 4.0 / 3.0 * PI * r * r * r;
    }
    if (0..3).any(|k| c[k] + r <= b.min[k] || c[k] - r >= b.max[k]) {
        return 0.0;
    }
    let (z0, z1) = ((c[2] - r).max(b.min[2]), (c[2] + r).min(b.max[2]));
    const GL_X: [f64; 4] = [
        0.183_434_642_495_649_8,
        0.525_532_409_916_329,
        0.796_666_477_413_626_7,
        0.960_289_856_497_536_3,
    ];
    const GL_W: [f64; 4] = [
        0.362_683_783_378_362,
        0.313_706_645_877_887_3,
        0.222_381_034_453_374_5,
        0.101_228_536_290_376_3,
    ];
    let panels = 8;
    let h = (z1 - z0) / panels as f64;
    let mut vol = 0.0;
    for p in 0..panels {
        let mid = z0 + (p as f64 + 0.5) * h;
        for (x, w) in GL_X.iter().zip(GL_W) {
            for z in [mid - 0.5 * h * x, mid + 0.5 * h * x] {
                let dz = z - c[2];
                let rho = (r * r - dz * dz).max(0.0).sqrt();
                let a = disk_rect_area(
                    rho,
                    b.min[0] - c[0],
                    b.max[0] - c[0],
                    b.min[1] - c[1],
                    b.max[1] - c[1],
                );
                vol += 0.5 * h * w * a;
            }
        }
    }
    vol
}

/// Mass fractions of a packing against a target PSD: (segment label, target, actual).
pub fn psd_comparison(p: &Packing, psd: &Psd) -> Vec<(String, f64, f64)> {
    let d: Vec<f64> = p.radii.iter().map(|r| 2.0 * r).collect();
    psd.mass_fractions(&d)
        .into_iter()
        .map(|(s, t, a)| {
            let label = if s.d_hi > s.d_lo {
                format!("{:.3}–{:.3} mm", s.d_lo * 1e3, s.d_hi * 1e3)
            } else {
                format!("{:.3} mm", s.d_lo * 1e3)
            };
            (label, t, a)
        })
        .collect()
}

impl std::fmt::Display for PackingInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = self.bbox.size();
        writeln!(f, "spheres              {}", self.n)?;
        writeln!(
            f,
            "box                  {:.4} × {:.4} × {:.4} mm (x × y × z), from ({:.4}, {:.4}, {:.4}) mm",
            s[0] * 1e3,
            s[1] * 1e3,
            s[2] * 1e3,
            self.bbox.min[0] * 1e3,
            self.bbox.min[1] * 1e3,
            self.bbox.min[2] * 1e3
        )?;
        writeln!(
            f,
            "diameter             mean (number) {:.4} mm, min {:.4}, max {:.4}; by mass d10 {:.4}, d50 {:.4}, d90 {:.4} mm",
            self.d_mean * 1e3,
            self.d_min * 1e3,
            self.d_max * 1e3,
            self.d_mass_quantiles[0] * 1e3,
            self.d_mass_quantiles[1] * 1e3,
            self.d_mass_quantiles[2] * 1e3
        )?;
        writeln!(f, "box porosity         {:.4}", self.box_porosity)?;
        match self.core_porosity {
            Some(c) => writeln!(
                f,
                "core porosity        {:.4} (farther than {} D̄ from every wall)",
                c, self.core_margin
            )?,
            None => writeln!(
                f,
                "core porosity        n/a (box smaller than 2×{} D̄)",
                self.core_margin
            )?,
        }
        writeln!(
            f,
            "max overlap          {:.4} % of the smaller radius",
            self.max_overlap * 100.0
        )?;
        write!(
            f,
            "coordination         {:.3} mean ({:.3} without rattlers; rattlers {:.1} %; contact = gap < {} D̄)",
            self.coordination,
            self.coordination_non_rattlers,
            self.rattler_fraction * 100.0,
            CONTACT_TOLERANCE
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit() -> Aabb {
        Aabb::new([0.0; 3], [1.0; 3])
    }

    #[test]
    fn disk_rect_area_limits() {
        let r = 0.7;
        assert!((disk_rect_area(r, -1.0, 1.0, -1.0, 1.0) - PI * r * r).abs() < 1e-14);
        assert!((disk_rect_area(r, 0.0, 1.0, -1.0, 1.0) - 0.5 * PI * r * r).abs() < 1e-14);
        assert!((disk_rect_area(r, 0.0, 1.0, 0.0, 1.0) - 0.25 * PI * r * r).abs() < 1e-14);
        // Small square well inside the disk.
        assert!((disk_rect_area(r, -0.1, 0.2, 0.0, 0.3) - 0.09).abs() < 1e-15);
    }

    #[test]
    fn sphere_box_volume_matches_caps() {
        let r = 0.3;
        let full = 4.0 / 3.0 * PI * r * r * r;
        assert_eq!(sphere_box_volume(&[0.5; 3], r, &unit()), full);
        // Half sphere on a face.
        let v = sphere_box_volume(&[0.5, 0.0, 0.5], r, &unit());
        assert!((v / (0.5 * full) - 1.0).abs() < 1e-7, "{v}");
        // Cap of height h: π h² (3r − h)/3.
        let h = 0.1;
        let v = sphere_box_volume(&[0.5, 0.5, 1.0 + r - h], r, &unit());
        let cap = PI * h * h * (3.0 * r - h) / 3.0;
        assert!((v / cap - 1.0).abs() < 1e-6, "{v} vs {cap}");
        // Corner: one eighth.
        let v = sphere_box_volume(&[0.0, 0.0, 0.0], r, &unit());
        assert!((v / (full / 8.0) - 1.0).abs() < 1e-7, "{v}");
        let v = sphere_box_volume(&[1.0, 0.0, 0.5], r, &unit());
        assert!((v / (full / 4.0) - 1.0).abs() < 1e-7, "{v}");
    }

    #[test]
    fn cubic_lattice_core_porosity() {
        // Simple cubic lattice of touching spheres: porosity 1 − π/6 in any box of whole cells.
        let (m, d) = (8usize, 1.0);
        let mut centers = Vec::new();
        for i in 0..m {
            for j in 0..m {
                for k in 0..m {
                    centers.push([
                        (i as f64 + 0.5) * d,
                        (j as f64 + 0.5) * d,
                        (k as f64 + 0.5) * d,
                    ]);
                }
            }
        }
        let n = centers.len();
        let p = Packing {
            bbox: Aabb::new([0.0; 3], [m as f64 * d; 3]),
            centers,
            radii: vec![0.5 * d; n],
        };
        let info = describe(&p, 2.0);
        let want = 1.0 - PI / 6.0;
        assert!((info.box_porosity - want).abs() < 1e-12);
        assert!(
            (info.core_porosity.unwrap() - want).abs() < 1e-7,
            "{:?}",
            info.core_porosity
        );
        // Interior spheres have 6 contacts; corners 3.
        assert!(info.coordination > 4.0 && info.coordination < 6.0);
        assert_eq!(info.max_overlap, 0.0);
    }
}
