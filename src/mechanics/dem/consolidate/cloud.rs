//! A loose random cloud of non-overlapping spheres in a box: YADE `SpherePack::makeCloud`
//! with `psdSizes`, `psdCumm`, `distributeMass=True` and `num` given (pkg/dem/SpherePack.cpp,
//! read through the code index; dem.md §13.1):
//!
//! 1. If fewer than `num` spheres of the nominal PSD fit in V·(1 − porosity) (count of the
//!    continuous number distribution, YADE's `psdCumm2`), every diameter is scaled down by
//!    (N_fit/num)^(1/3) (YADE `appliedPsdScaling`); otherwise the PSD is kept.
//! 2. Radii are deterministic, in decreasing order: sphere i takes the number-CDF quantile
//!    (num − i + 0.5)/(num + 1).
//! 3. Each sphere is placed at c = min + r + (L − 2r)·U per axis (U uniform in [0, 1)), retried
//!    up to `max_try` times until it overlaps no earlier sphere ((r_i + r_j)² ≥ |c_i − c_j|²
//!    counts as overlap). When a sphere cannot be placed, everything restarts with
//!    porosity ← porosity + (1 − porosity)/10 (YADE's retry).
//!
//! Differences from YADE: the random numbers are ChaCha8 from the seed (YADE: boost
//! minstd_rand), and overlap checks use a cell grid instead of all earlier spheres (same
//! result). Sphere k of the cloud is the k-th largest (YADE body 6 + k).

use super::super::DemError;
use crate::packing::{sphere_volume, Aabb, Packing, Psd};
use rand::Rng;

/// Settings of the cloud.
#[derive(Debug, Clone, PartialEq)]
pub struct CloudSpec {
    pub psd: Psd,
    pub n: usize,
    pub bbox: Aabb,
    /// makeCloud `porosity` (Python default 0.65): the nominal spheres must fit in
    /// V·(1 − porosity), else the PSD is scaled down.
    pub porosity: f64,
    /// makeCloud `maxTry` (1000).
    pub max_try: usize,
}

/// Box edges (m) of a sample of `n` spheres of `psd` with box porosity `sizing_porosity` at
/// their nominal sizes, H = aspect·L along y, L along x and z: L³·aspect = n·v̄/(1 − φ), v̄
/// the mean sphere volume of the number distribution. This is how the YADE fixture packings
/// were sized (`sizing_porosity` 0.39 for the 1000-sphere cube of tests/fixtures/yade:
/// 1002 nominal spheres fit its 7.124 mm cube).
pub fn box_for_count(psd: &Psd, n: usize, aspect: f64, sizing_porosity: f64) -> [f64; 3] {
    let v = n as f64 * psd.mean_sphere_volume() / (1.0 - sizing_porosity);
    let l = (v / aspect).cbrt();
    [l, aspect * l, l]
}

/// The glass-bead PSD exactly as the thesis script and the YADE fixtures give it to makeCloud:
/// `psdSizes=[.599,.6,.849,.85,1.0,1.4]` mm, `psdCumm=[0,.35,.35,.70,.70,1]` (dem.md §13.1;
/// tests/fixtures/yade/README.md). It differs from [`Psd::glass_beads`] (point masses at
/// exactly 0.6 and 0.85 mm): YADE's 35 % fractions are spread over 1 µm-wide ramps
/// (0.599–0.6, 0.849–0.85 mm), so its spheres are up to 1 µm smaller and 0.2 % more of them
/// fit a given volume (1590.26 against 1586.88 in the thesis script's 10³ box at porosity
/// 0.65). YADE cannot take a point mass at all (its psdCumm2 divides by the segment width).
pub fn yade_psd() -> Psd {
    let mm = 1e-3;
    Psd {
        name: "yade-glass-beads".into(),
        sizes: vec![
            0.599 * mm,
            0.6 * mm,
            0.849 * mm,
            0.85 * mm,
            1.0 * mm,
            1.4 * mm,
        ],
        cumm: vec![0.0, 0.35, 0.35, 0.70, 0.70, 1.0],
    }
}

/// Number of nominal spheres of `psd` whose total volume is V·(1 − porosity): YADE's
/// `psdCumm2` total (SpherePack.cpp, dem.md §13.1),
/// Σ_i 3V(1 − φ)/π · ΔP_i/ΔD_i · (D_{i−1}⁻² − D_i⁻²), which is the integral of the number
/// density V(1 − φ)·(dP/dD)/(π D³/6) and therefore equals V(1 − φ)/v̄, v̄ the mean sphere
/// volume of the number distribution (this form also takes point masses, the limit ΔD → 0).
pub fn nominal_fit(psd: &Psd, volume: f64, porosity: f64) -> f64 {
    volume * (1.0 - porosity) / psd.mean_sphere_volume()
}

/// Builds the cloud (see the module docs). Errors name the field when nothing fits.
pub fn make_cloud<R: Rng>(spec: &CloudSpec, rng: &mut R) -> Result<Packing, DemError> {
    let bad = |field: &str, value: String, reason: &str| DemError::Invalid {
        field: format!("cloud.{field}"),
        value,
        reason: reason.into(),
    };
    if spec.n == 0 {
        return Err(bad("n", "0".into(), "needs at least one sphere"));
    }
    if !spec.bbox.is_valid() {
        return Err(bad(
            "box",
            format!("{:?}", spec.bbox),
            "edges must be finite and > 0",
        ));
    }
    if !(spec.porosity > 0.0 && spec.porosity < 1.0) {
        return Err(bad(
            "porosity",
            spec.porosity.to_string(),
            "must be in (0, 1)",
        ));
    }
    let mut porosity = spec.porosity;
    // Each retry raises the porosity by a tenth of the solid fraction; 60 retries leave
    // (0.9)^60 ≈ 0.2 % of it.
    for _ in 0..60 {
        let radii = cloud_radii(&spec.psd, spec.n, spec.bbox.volume(), porosity);
        if let Some(centers) = place(&radii, &spec.bbox, spec.max_try.max(1), rng) {
            return Ok(Packing {
                bbox: spec.bbox,
                centers,
                radii,
            });
        }
        porosity += (1.0 - porosity) / 10.0;
    }
    Err(bad(
        "n",
        spec.n.to_string(),
        "no non-overlapping cloud found even at porosity > 0.99",
    ))
}

/// Radii in decreasing order (YADE's deterministic quantiles), scaled down to fit.
pub fn cloud_radii(psd: &Psd, n: usize, volume: f64, porosity: f64) -> Vec<f64> {
    let fit = nominal_fit(psd, volume, porosity);
    let scale = if fit < n as f64 {
        (fit / n as f64).cbrt()
    } else {
        1.0
    };
    (0..n)
        .map(|i| {
            let u = (n as f64 - i as f64 + 0.5) / (n as f64 + 1.0);
            0.5 * scale * psd.number_quantile(u.clamp(0.0, 1.0))
        })
        .collect()
}

/// Random sequential addition; `None` when a sphere found no free spot in `max_try` tries.
fn place<R: Rng>(radii: &[f64], bbox: &Aabb, max_try: usize, rng: &mut R) -> Option<Vec<[f64; 3]>> {
    let rmax = radii.iter().cloned().fold(0.0, f64::max);
    let size = bbox.size();
    let cell = (2.0 * rmax).max(1e-300);
    let dims: [usize; 3] =
        std::array::from_fn(|k| ((size[k] / cell).floor() as usize).clamp(1, 1 << 10));
    let mut grid: Vec<Vec<u32>> = vec![Vec::new(); dims[0] * dims[1] * dims[2]];
    let coord = |c: &[f64; 3]| -> [usize; 3] {
        std::array::from_fn(|k| {
            let x = ((c[k] - bbox.min[k]) / size[k] * dims[k] as f64).floor();
            (x.max(0.0) as usize).min(dims[k] - 1)
        })
    };
    let mut centers: Vec<[f64; 3]> = Vec::with_capacity(radii.len());
    for (i, &r) in radii.iter().enumerate() {
        let mut placed = false;
        for _ in 0..max_try {
            let c: [f64; 3] = std::array::from_fn(|k| {
                bbox.min[k] + r + (size[k] - 2.0 * r) * rng.random::<f64>()
            });
            let g = coord(&c);
            let mut overlap = false;
            'cells: for dx in -1i64..=1 {
                for dy in -1i64..=1 {
                    for dz in -1i64..=1 {
                        let q = [g[0] as i64 + dx, g[1] as i64 + dy, g[2] as i64 + dz];
                        if (0..3).any(|k| q[k] < 0 || q[k] >= dims[k] as i64) {
                            continue;
                        }
                        let idx =
                            (q[0] as usize * dims[1] + q[1] as usize) * dims[2] + q[2] as usize;
                        for &j in &grid[idx] {
                            let cj = &centers[j as usize];
                            let d2 = (cj[0] - c[0]).powi(2)
                                + (cj[1] - c[1]).powi(2)
                                + (cj[2] - c[2]).powi(2);
                            let s = radii[j as usize] + r;
                            if s * s >= d2 {
                                overlap = true;
                                break 'cells;
                            }
                        }
                    }
                }
            }
            if !overlap {
                let idx = (g[0] * dims[1] + g[1]) * dims[2] + g[2];
                grid[idx].push(i as u32);
                centers.push(c);
                placed = true;
                break;
            }
        }
        if !placed {
            return None;
        }
    }
    Some(centers)
}

/// Solid fraction Σ 4/3 π r³ / V of radii in a box.
pub fn solid_fraction(radii: &[f64], bbox: &Aabb) -> f64 {
    radii.iter().map(|r| sphere_volume(*r)).sum::<f64>() / bbox.volume()
}
