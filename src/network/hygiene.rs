//! Geometry hygiene of a run (BENCHMARKS.md design record §4, "Hygiene"): cheap O(n) checks of a packing and
//! its network that the runner applies to every run and records in the `runs` table.
//!
//! * **Hidden spheres**: spheres with an empty power cell are not vertices of any pore (the
//!   regular triangulation drops them, `Triangulation::hidden`); counted, not an error.
//! * **Wall crossings**: a sphere crosses a wall when it passes the wall plane by more than
//!   [`CROSSING_EPS`]·r (rounding of spheres touching a wall is not a crossing). Up to
//!   [`MAX_WALL_PENETRATION`]·r (5 % of r) is accepted and counted: consolidated DEM states
//!   press into their walls (YADE's oedometer state in `tests/fixtures/yade-mech` by up to
//!   ≈ 2.5 % of r); beyond that it is an input error.
//! * **Void volumes**: a pore's void volume (tetrahedron minus the sphere sectors, thesis §3.2)
//!   turns negative (a) when strongly overlapping spheres count the same solid twice — an
//!   error, never a volume used in a saturation — or (b) in flat cells ("slivers"): the sector
//!   of a sphere whose centre is closer than r to the opposite face reaches outside the cell.
//!   Case (b) happens in legitimate packings: measured 6 of 200 runs at N = 60, porosity 0.55;
//!   1 of 4 at N = 1000, porosity 0.5; 6 of the 1600 rev-size runs (3 `densest` packings of
//!   20,000–40,000 spheres, max overlap ≤ 0.5 % of r; −4e-13 … −2.5e-12 m³) and 1 of 100
//!   REFD-consolidated culligan packings. [`clamp_slivers`] sets the void of a negative pore to
//!   0 when no pair of its spheres overlaps by more than [`SLIVER_MAX_OVERLAP`] of the smaller
//!   radius (a sliver: its true void is ≥ 0 and tiny) and counts it; with a larger overlap the
//!   negative void stays and [`check`] rejects it. Clamping adds |v| to the pore space (≈ 1e-7
//!   of it here), so pore + solid = box holds to that. The smallest void volume recorded in the
//!   `runs` table is the raw one, before clamping (negative when a sliver was clamped), so a
//!   clamp is never silent. An exact sector–cell intersection is not implemented.

pub use crate::packing::io::MAX_WALL_PENETRATION;
use crate::packing::{Aabb, Packing};

use super::{NetworkError, PoreNetwork};

/// A negative pore whose spheres overlap pairwise by at most this fraction of the smaller
/// radius is a sliver and is clamped to zero void ([`clamp_slivers`]).
pub const SLIVER_MAX_OVERLAP: f64 = 0.05;

/// Sets the void volume of sliver pores (negative void, no pair of its spheres overlapping by
/// more than [`SLIVER_MAX_OVERLAP`]·r_min) to 0; returns how many were clamped. Other negative
/// pores are left for [`check`] to reject.
pub fn clamp_slivers(packing: &Packing, net: &mut PoreNetwork) -> Clamped {
    let mut n = 0;
    let mut raw_min = f64::INFINITY;
    for p in 0..net.pore_volume.len() {
        raw_min = raw_min.min(net.pore_volume[p]);
        if net.pore_volume[p] >= 0.0 {
            continue;
        }
        let spheres: Vec<usize> = net.pore_vertices[p]
            .iter()
            .filter_map(|&v| (v as usize).checked_sub(6))
            .filter(|&k| k < packing.radii.len())
            .collect();
        let mut worst: f64 = 0.0;
        for (a, &i) in spheres.iter().enumerate() {
            for &j in &spheres[a + 1..] {
                let (ci, cj) = (packing.centers[i], packing.centers[j]);
                let d =
                    ((ci[0] - cj[0]).powi(2) + (ci[1] - cj[1]).powi(2) + (ci[2] - cj[2]).powi(2))
                        .sqrt();
                let overlap = packing.radii[i] + packing.radii[j] - d;
                worst = worst.max(overlap / packing.radii[i].min(packing.radii[j]));
            }
        }
        if worst <= SLIVER_MAX_OVERLAP {
            net.pore_volume[p] = 0.0;
            n += 1;
        }
    }
    Clamped {
        n_clamped: n,
        raw_min_void_volume: raw_min,
    }
}

/// What [`clamp_slivers`] did: how many pores it clamped and the smallest void volume before
/// clamping (recorded as the `runs` column `min_void_volume`, so a clamp is never silent).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clamped {
    pub n_clamped: u64,
    pub raw_min_void_volume: f64,
}

/// Crossings up to this fraction of r are rounding, not crossings.
pub const CROSSING_EPS: f64 = 1e-9;

/// What the checks found (the `runs` columns `n_hidden`, `n_wall_crossing`,
/// `max_wall_crossing`, `min_void_volume`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hygiene {
    /// Spheres that are no pore's vertex (empty power cell).
    pub n_hidden: u64,
    /// Spheres crossing at least one wall plane by more than [`CROSSING_EPS`]·r.
    pub n_wall_crossing: u64,
    /// Largest crossing of any sphere, as a fraction of its radius (0 when none).
    pub max_wall_crossing: f64,
    /// Smallest pore void volume (m³; +∞ for a network without pores).
    pub min_void_volume: f64,
}

/// The worst wall crossing of a set of spheres: (count of crossing spheres, worst as
/// (sphere, wall index k as in ARCHITECTURE.md §3, fraction of r)).
pub fn wall_crossings(
    centers: &[[f64; 3]],
    radii: &[f64],
    walls: &Aabb,
) -> (u64, Option<(usize, usize, f64)>) {
    let mut n = 0;
    let mut worst: Option<(usize, usize, f64)> = None;
    for (k, (c, &r)) in centers.iter().zip(radii).enumerate() {
        let mut crossed = false;
        for (ax, &x) in c.iter().enumerate() {
            // wall 2·ax at min, 2·ax + 1 at max
            for (wall, pen) in [
                (2 * ax, walls.min[ax] - (x - r)),
                (2 * ax + 1, (x + r) - walls.max[ax]),
            ] {
                let frac = pen / r;
                if frac > CROSSING_EPS {
                    crossed = true;
                    if worst.is_none_or(|w| frac > w.2) {
                        worst = Some((k, wall, frac));
                    }
                }
            }
        }
        n += crossed as u64;
    }
    (n, worst)
}

/// Name of wall k (0 x_min, 1 x_max, 2 y_min, 3 y_max, 4 z_min, 5 z_max).
pub fn wall_name(k: usize) -> &'static str {
    ["x_min", "x_max", "y_min", "y_max", "z_min", "z_max"][k.min(5)]
}

/// Checks a packing and its network; errors on a wall crossing beyond
/// [`MAX_WALL_PENETRATION`]·r or a negative void volume, else returns the counts.
pub fn check(packing: &Packing, net: &PoreNetwork) -> Result<Hygiene, NetworkError> {
    let (n_wall_crossing, worst) = wall_crossings(&packing.centers, &packing.radii, &net.bbox);
    if let Some((sphere, wall, fraction)) = worst {
        if fraction > MAX_WALL_PENETRATION {
            return Err(NetworkError::WallCrossing {
                sphere,
                wall: wall_name(wall),
                fraction,
                limit: MAX_WALL_PENETRATION,
            });
        }
    }
    let mut min_void_volume = f64::INFINITY;
    for (p, &v) in net.pore_volume.iter().enumerate() {
        if v < 0.0 {
            return Err(NetworkError::NegativeVoidVolume {
                pore: p,
                volume: v,
                vertices: net.pore_vertices[p],
            });
        }
        min_void_volume = min_void_volume.min(v);
    }
    let mut seen = vec![false; net.n_spheres];
    for vs in &net.pore_vertices {
        for &v in vs {
            if let Some(s) = (v as usize).checked_sub(6).and_then(|k| seen.get_mut(k)) {
                *s = true;
            }
        }
    }
    let n_hidden = seen.iter().filter(|s| !**s).count() as u64;
    Ok(Hygiene {
        n_hidden,
        n_wall_crossing,
        max_wall_crossing: worst.map_or(0.0, |w| w.2),
        min_void_volume,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::network::{build, NetworkOptions};

    fn packing(centers: Vec<[f64; 3]>, radii: Vec<f64>, size: f64) -> Packing {
        Packing {
            bbox: Aabb::new([0.0; 3], [size; 3]),
            centers,
            radii,
        }
    }

    /// A cubic lattice of touching spheres: nothing hidden, nothing crossing, positive voids.
    #[test]
    fn lattice_is_clean() {
        let mut c = Vec::new();
        for i in 0..4 {
            for j in 0..4 {
                for k in 0..4 {
                    // slightly jittered so the triangulation is not degenerate
                    let jit = ((i * 16 + j * 4 + k) as f64 * 0.618).fract() * 0.01;
                    c.push([
                        0.5 + i as f64 + jit,
                        0.5 + j as f64 - jit,
                        0.5 + k as f64 + 0.5 * jit,
                    ]);
                }
            }
        }
        let r = vec![0.45; c.len()];
        let p = packing(c, r, 4.0);
        let net = build(&p, &NetworkOptions::default()).unwrap();
        let h = check(&p, &net).unwrap();
        assert_eq!(h.n_hidden, 0);
        assert_eq!(h.n_wall_crossing, 0);
        assert_eq!(h.max_wall_crossing, 0.0);
        assert!(h.min_void_volume > 0.0);
        let min = net
            .pore_volume
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min);
        assert_eq!(h.min_void_volume, min);
    }

    /// A small sphere between two large ones, all centres on one line: its power cell is
    /// empty (along the line it would win only for 2.982 < x < 2.929), so it is hidden and
    /// counted (not an error).
    #[test]
    fn hidden_sphere_is_counted() {
        let p = Packing {
            bbox: Aabb::new([0.0; 3], [6.0, 4.0, 4.0]),
            centers: vec![
                [2.0, 2.0, 2.0],
                [2.75, 2.0, 2.0],
                [3.9, 2.0, 2.0],
                [1.0, 1.0, 1.0],
                [5.0, 3.0, 3.0],
                [1.0, 3.0, 3.0],
            ],
            radii: vec![1.0, 0.3, 1.0, 0.5, 0.5, 0.4],
        };
        let net = build(&p, &NetworkOptions::default()).unwrap();
        let h = check(&p, &net).unwrap();
        assert_eq!(h.n_hidden, 1, "{h:?}");
        assert!(!net.pore_vertices.iter().flatten().any(|&v| v == 6 + 1));
    }

    /// Crossings: 2 % of r is accepted and counted, 10 % is an error naming sphere and wall.
    #[test]
    fn wall_crossing_limits() {
        let base = |pen: f64| {
            packing(
                vec![[1.0 - pen, 2.0, 2.0], [3.0, 2.0, 2.0], [2.0, 3.0, 2.5]],
                vec![1.0, 0.5, 0.5],
                4.0,
            )
        };
        let p = base(0.02);
        let (n, worst) = wall_crossings(&p.centers, &p.radii, &p.bbox);
        assert_eq!(n, 1);
        let (k, wall, frac) = worst.unwrap();
        assert_eq!((k, wall), (0, 0));
        assert!((frac - 0.02).abs() < 1e-12);
        let p = base(0.10);
        let net = build(&p, &NetworkOptions::default()).unwrap();
        let e = check(&p, &net).unwrap_err().to_string();
        assert!(
            e.contains("sphere 0") && e.contains("x_min") && e.contains("0.1"),
            "{e}"
        );
    }

    /// A negative pore of non-overlapping spheres (a sliver) is clamped to zero and counted;
    /// the other pores are untouched.
    #[test]
    fn slivers_are_clamped() {
        let mut c = Vec::new();
        for i in 0..3 {
            for j in 0..3 {
                for k in 0..3 {
                    let jit = 0.01 * ((i * 7 + j * 3 + k) % 5) as f64;
                    c.push([
                        1.0 + 2.0 * i as f64 + jit,
                        1.0 + 2.0 * j as f64,
                        1.0 + 2.0 * k as f64 - jit,
                    ]);
                }
            }
        }
        let n = c.len();
        let p = packing(c, vec![0.99; n], 6.0);
        let mut net = build(&p, &NetworkOptions::default()).unwrap();
        let before = net.pore_volume.clone();
        let q = (0..net.n_pores())
            .find(|&q| net.pore_vertices[q].iter().all(|&v| v >= 6))
            .unwrap();
        net.pore_volume[q] = -1e-15;
        let c = clamp_slivers(&p, &mut net);
        assert_eq!(c.n_clamped, 1);
        assert_eq!(c.raw_min_void_volume, -1e-15);
        assert_eq!(net.pore_volume[q], 0.0);
        for (k, (a, b)) in before.iter().zip(&net.pore_volume).enumerate() {
            if k != q {
                assert_eq!(a, b);
            }
        }
        assert!(check(&p, &net).is_ok());
    }

    /// Four strongly overlapping spheres on a regular tetrahedron of edge a, r = 0.9 a: the
    /// four sectors (4·Ω r³/3 ≈ 0.54 a³, Ω ≈ 0.551 sr) exceed the tetrahedron (a³/6√2 ≈
    /// 0.118 a³), so the central pore's void volume is negative: an error.
    #[test]
    fn negative_void_volume_is_an_error() {
        let a = 1.0;
        let s = a / 2f64.sqrt();
        let o = 5.0;
        let c = vec![
            [o + s / 2.0, o + s / 2.0, o + s / 2.0],
            [o + s / 2.0, o - s / 2.0, o - s / 2.0],
            [o - s / 2.0, o + s / 2.0, o - s / 2.0],
            [o - s / 2.0, o - s / 2.0, o + s / 2.0],
        ];
        let p = packing(c, vec![0.9 * a; 4], 10.0);
        let mut net = build(&p, &NetworkOptions::default()).unwrap();
        assert!(
            net.pore_volume.iter().any(|&v| v < 0.0),
            "the constructed case should have a negative void volume"
        );
        // overlaps of 80 % of r: not a sliver, nothing is clamped
        assert_eq!(clamp_slivers(&p, &mut net).n_clamped, 0);
        let e = check(&p, &net).unwrap_err();
        assert!(
            matches!(e, NetworkError::NegativeVoidVolume { volume, .. } if volume < 0.0),
            "{e}"
        );
        assert!(e.to_string().contains("negative void volume"), "{e}");
    }
}
