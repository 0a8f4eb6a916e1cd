//! Power-cell (Laguerre-cell) volume of every sphere, from the regular triangulation: the
//! V_σ* of thesis eq. 6.5 (the particle's share of the sample for its average stress σ*).
//!
//! The power cell of sphere i is {x : |x − x_i|² − r_i² ≤ |x − x_j|² − r_j² ∀j}, clipped by the
//! six walls (the R → ∞ limit of YADE's wall spheres: the radical plane of a sphere and a wall
//! sphere tends to the wall plane, so inside the box the walls never win and the clipped cells
//! of the spheres tile the box). It is dual to the regular triangulation: its vertices are the
//! power centres of the pores incident to i (on the wall planes for wall pores), and its face
//! with neighbour j (a sphere, or a wall) is the convex polygon of the power centres of the
//! pores around edge (i, j), lying in their radical plane. By the divergence theorem with apex
//! x_i, V_i = Σ_j (1/3)·A_ij·d_ij, with A_ij the face area and d_ij the signed distance from x_i
//! to the face plane along i → j: d_ij = (L² + r_i² − r_j²)/(2L) for a sphere at distance L
//! (the radical plane), the height of x_i above the wall for a wall. d_ij < 0 when x_i lies
//! outside its own cell (a small sphere beside large ones), which the signed sum handles.
//! Hidden spheres (not vertices of the triangulation) have an empty cell: V = 0.

use super::vec3::{add, cross, dot, norm, scale, sub, V3};
use super::walls::Walls;
use super::PoreNetwork;
use crate::packing::Packing;

/// Area of the convex polygon through `pts` (any order) lying in the plane of unit normal `n`.
fn convex_area(pts: &[V3], n: V3) -> f64 {
    if pts.len() < 3 {
        return 0.0;
    }
    let inv = 1.0 / pts.len() as f64;
    let c = scale(pts.iter().fold([0.0; 3], |a, p| add(a, *p)), inv);
    // In-plane frame (u, w) with u ⟂ n.
    let a = if n[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let u = {
        let t = cross(n, a);
        scale(t, 1.0 / norm(t))
    };
    let w = cross(n, u);
    let mut ang: Vec<(f64, [f64; 2])> = pts
        .iter()
        .map(|p| {
            let d = sub(*p, c);
            let (x, y) = (dot(d, u), dot(d, w));
            (y.atan2(x), [x, y])
        })
        .collect();
    ang.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut twice = 0.0;
    for k in 0..ang.len() {
        let (p, q) = (ang[k].1, ang[(k + 1) % ang.len()].1);
        twice += p[0] * q[1] - p[1] * q[0];
    }
    0.5 * twice.abs()
}

/// Power-cell volume of every sphere of `packing` (the packing of `net`), clipped by the
/// network's wall box; Σ V_i equals the box volume.
pub fn power_cell_volumes(net: &PoreNetwork, packing: &Packing) -> Vec<f64> {
    let walls = Walls::new(&net.bbox);
    let n = net.n_spheres;
    let mut vol = vec![0.0; n];
    let mut pts: Vec<V3> = Vec::new();
    for e in 0..net.n_edges() {
        let [a, b] = net.edge_vertices[e];
        let (a, b) = (a as usize, b as usize);
        if b < 6 {
            continue; // wall–wall edge: no sphere cell
        }
        pts.clear();
        pts.extend(
            net.edge_pores(e)
                .iter()
                .map(|&p| net.pore_center[p as usize]),
        );
        let i = b - 6;
        let xi = packing.centers[i];
        let ri = packing.radii[i];
        if a < 6 {
            // Face on wall a: d = height of x_i above the wall; normal along the wall axis.
            let mut nrm = [0.0; 3];
            nrm[Walls::axis(a)] = 1.0;
            let area = convex_area(&pts, nrm);
            vol[i] += area * walls.height(a, xi) / 3.0;
        } else {
            let j = a - 6;
            let (xj, rj) = (packing.centers[j], packing.radii[j]);
            let d = sub(xj, xi);
            let l = norm(d);
            if l == 0.0 {
                continue;
            }
            let nrm = scale(d, 1.0 / l);
            let area = convex_area(&pts, nrm);
            // Signed distances of the centres to their radical plane, along i → j and j → i.
            let di = (l * l + ri * ri - rj * rj) / (2.0 * l);
            let dj = l - di;
            vol[i] += area * di / 3.0;
            vol[j] += area * dj / 3.0;
        }
    }
    vol
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::network::{build, NetworkOptions};
    use crate::packing::{Aabb, Packing};

    fn net_of(p: &Packing) -> PoreNetwork {
        build(p, &NetworkOptions::default()).unwrap()
    }

    /// A simple cubic lattice of equal spheres, walls at half a spacing: every cell is a³.
    #[test]
    fn cubic_lattice_cells_are_cubes() {
        let a = 1.0;
        let m = 4;
        let mut centers = Vec::new();
        for i in 0..m {
            for j in 0..m {
                for k in 0..m {
                    centers.push([
                        (i as f64 + 0.5) * a,
                        (j as f64 + 0.5) * a,
                        (k as f64 + 0.5) * a,
                    ]);
                }
            }
        }
        let p = Packing {
            bbox: Aabb::new([0.0; 3], [m as f64 * a; 3]),
            radii: vec![0.45 * a; centers.len()],
            centers,
        };
        let v = power_cell_volumes(&net_of(&p), &p);
        for (k, x) in v.iter().enumerate() {
            assert!((x - a * a * a).abs() < 1e-12, "sphere {k}: {x}");
        }
    }

    /// Random polydisperse spheres: Σ V = box volume, and each V against a brute-force count
    /// of grid points by smallest power distance.
    #[test]
    fn random_spheres_tile_the_box_and_match_brute_force() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let (l, n) = (4.0, 60);
        let mut centers: Vec<[f64; 3]> = Vec::new();
        let mut radii: Vec<f64> = Vec::new();
        while centers.len() < n {
            let r = rng.random_range(0.15..0.45);
            let c = [
                rng.random_range(r..l - r),
                rng.random_range(r..l - r),
                rng.random_range(r..l - r),
            ];
            if centers
                .iter()
                .zip(&radii)
                .all(|(x, rx)| norm(sub(*x, c)) > r + rx)
            {
                centers.push(c);
                radii.push(r);
            }
        }
        let p = Packing {
            bbox: Aabb::new([0.0; 3], [l; 3]),
            centers,
            radii,
        };
        let net = net_of(&p);
        let v = power_cell_volumes(&net, &p);
        let total: f64 = v.iter().sum();
        assert!(
            (total - l * l * l).abs() < 1e-9 * l * l * l,
            "Σ V = {total}"
        );
        // Brute force: a 96³ grid of cell centres, each to its smallest power distance.
        let g = 96;
        let h = l / g as f64;
        let mut count = vec![0usize; n];
        for i in 0..g {
            for j in 0..g {
                for k in 0..g {
                    let x = [
                        (i as f64 + 0.5) * h,
                        (j as f64 + 0.5) * h,
                        (k as f64 + 0.5) * h,
                    ];
                    let best = (0..n)
                        .min_by(|&a, &b| {
                            let pa = dot(sub(x, p.centers[a]), sub(x, p.centers[a]))
                                - p.radii[a] * p.radii[a];
                            let pb = dot(sub(x, p.centers[b]), sub(x, p.centers[b]))
                                - p.radii[b] * p.radii[b];
                            pa.total_cmp(&pb)
                        })
                        .unwrap();
                    count[best] += 1;
                }
            }
        }
        let cell = h * h * h;
        let mut rel = 0.0;
        for k in 0..n {
            rel += ((count[k] as f64 * cell) - v[k]).abs() / v[k] / n as f64;
            let bf = count[k] as f64 * cell;
            // Grid error ~ surface·h/2: allow 3 % of the cell plus one layer of grid cells.
            let tol = 0.03 * v[k] + 2.0 * h * v[k].powf(2.0 / 3.0);
            assert!(
                (bf - v[k]).abs() < tol,
                "sphere {k}: power cell {} vs brute force {bf}",
                v[k]
            );
        }
        assert!(rel < 0.01, "mean relative difference {rel}");
    }
}
