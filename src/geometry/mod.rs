//! Geometry: exact (filtered) predicates and the 3-D regular (weighted Delaunay) triangulation
//! of the spheres plus the six walls (thesis §3.1, figs. 3.7–3.9).
//!
//! Vertex numbering (YADE's): 0–5 are the walls x_min, x_max, y_min, y_max, z_min, z_max;
//! sphere k of the packing is vertex 6 + k. Weights are r².
//!
//! **Walls** are YADE's six fictitious huge spheres (thesis fig. 3.7; YADE
//! `Network::addBoundingPlane`, see research/yade-2pfv.md §1.1): for wall k with inward normal n
//! along axis a, radius R_f = 50000·(y_max − y_min) (the same y-extent for all six walls, as in
//! YADE), weight fl(R_f²), centre = box mid-point along the two other axes and w − n_a·R_f along
//! axis a, so the sphere surface is the wall plane. With exact predicates this reproduces the
//! topology CGAL builds for YADE (up to the tie-breaking of exactly degenerate configurations,
//! see [`predicates`]). The positions are only combinatorial devices: the geometry of wall cells
//! must be computed with plane formulas (the `network` module does).
//!
//! **Algorithm** (`regular.rs`): Bowyer–Watson insertion under the power test, BRIO rounds
//! sorted along a Hilbert curve ([`sort`]), stochastic walk from the last created cell, flat
//! cell arrays with a free list. Predicates ([`predicates`]): certified semi-static f64 filter,
//! exact geogram fallback with simulation of simplicity keyed by the vertex ids; the counters
//! are returned in [`Triangulation::stats`]. Hidden spheres (empty power cell) are never
//! inserted, or are removed when a heavier neighbour empties their cell later.
//!
//! **Euler relation** (tested): cells ∪ wall_cells triangulate the wall octahedron, a 3-ball,
//! so V − E + F − C = 1 over them (V counting the 6 walls and the non-hidden spheres).
//!
//! **Duplicate centres** are not an error: the symbolic perturbation makes one of the two
//! hidden: the larger sphere wins; with equal radii the second one (larger vertex id) is listed
//! in `hidden`, whatever the insertion order (tests/triangulation.rs).

// Index loops over the 4 vertices / 3 axes read closer to the formulas they implement.
#![allow(clippy::needless_range_loop)]

pub mod predicates;
mod regular;
pub mod sort;

use crate::packing::Aabb;
pub use predicates::PredicateStats;

/// Marker for "no neighbour" (a hull facet) in [`Triangulation::neighbors`].
pub const NO_CELL: u32 = u32::MAX;
/// Number of wall vertices; sphere k is vertex `WALLS + k`.
pub const WALLS: u32 = 6;
/// YADE's `FAR`: wall-sphere radius / y-extent of the box.
pub const WALL_SPHERE_FACTOR: f64 = 50000.0;

/// The finite cells of the regular triangulation of spheres + walls.
///
/// Contract used by `network`: every cell lists 4 vertex ids, positively oriented
/// (orient3d(v0, v1, v2, v3) = det(v1 − v0, v2 − v0, v3 − v0) > 0 with wall vertices at their
/// fictitious positions [`wall_vertices`]);
/// `neighbors[c][i]` is the cell across the facet opposite vertex i (`NO_CELL` on the hull);
/// cells whose 4 vertices are all walls are omitted (their facets then have NO_CELL);
/// `hidden` lists the spheres whose power cell is empty (not vertices of any cell), as vertex
/// ids (6 + k), sorted.
#[derive(Debug, Clone, Default)]
pub struct Triangulation {
    pub cells: Vec<[u32; 4]>,
    pub neighbors: Vec<[u32; 4]>,
    pub hidden: Vec<u32>,
    /// The omitted all-wall cells (same orientation convention), for completeness checks
    /// (e.g. the Euler relation of the full triangulation).
    pub wall_cells: Vec<[u32; 4]>,
    /// Predicate counters of the build (filter success, exact fallbacks).
    pub stats: PredicateStats,
}

/// Geometry errors.
#[derive(Debug, thiserror::Error)]
pub enum GeometryError {
    #[error("triangulation failed: {0}")]
    Triangulation(String),
    #[error("invalid triangulation input: {0}")]
    Input(String),
}

/// The six fictitious wall vertices (position, weight) in wall order x_min, x_max, y_min,
/// y_max, z_min, z_max, computed exactly as YADE's `Network::addBoundingPlane` does in double
/// precision: R_f = 50000·(y_max − y_min), weight R_f·R_f.
pub fn wall_vertices(walls: &Aabb) -> [([f64; 3], f64); 6] {
    let rf = WALL_SPHERE_FACTOR * (walls.max[1] - walls.min[1]);
    let mid = [
        (walls.max[0] + walls.min[0]) * 0.5,
        (walls.max[1] + walls.min[1]) * 0.5,
        (walls.max[2] + walls.min[2]) * 0.5,
    ];
    let mut out = [([0.0; 3], rf * rf); 6];
    for (k, o) in out.iter_mut().enumerate() {
        let axis = k / 2;
        // Inward normal component: +1 on the min wall, −1 on the max wall.
        let (plane, n) = if k % 2 == 0 {
            (walls.min[axis], 1.0)
        } else {
            (walls.max[axis], -1.0)
        };
        let mut c = mid;
        c[axis] = plane - n * rf;
        o.0 = c;
    }
    out
}

/// Regular triangulation of the spheres (weights r²) and the six wall spheres.
///
/// Errors: mismatched lengths, non-finite or negative input, an invalid box, a centre outside
/// the wall octahedron (far outside the box), or an internal inconsistency (never expected).
pub fn triangulate(
    centers: &[[f64; 3]],
    radii: &[f64],
    walls: &Aabb,
) -> Result<Triangulation, GeometryError> {
    validate(centers, radii, walls)?;
    let w = wall_vertices(walls);
    let nv = WALLS as usize + centers.len();
    // Internal numbering = insertion order (memory locality); `keys` maps back to the stable
    // vertex ids, which are also the SoS keys, so the result does not depend on the numbering.
    let hkeys = sort::hilbert_keys(centers);
    let order = sort::brio_order(&hkeys);
    let mut pts = Vec::with_capacity(nv);
    let mut h = Vec::with_capacity(nv);
    let mut keys = Vec::with_capacity(nv);
    for (k, (c, wt)) in w.iter().enumerate() {
        pts.push(*c);
        h.push(predicates::height(c, *wt));
        keys.push(k as u32);
    }
    for &k in &order {
        let (c, r) = (&centers[k as usize], radii[k as usize]);
        pts.push(*c);
        h.push(predicates::height(c, r * r));
        keys.push(k + WALLS);
    }
    let mut b = regular::Builder::new(&pts, &h, &keys, 8 * nv)?;
    let mut hidden = Vec::new();
    // The Hilbert ranks for the output order are sorted beside the (serial) insertion.
    let (inserted, ranks) = rayon::join(
        || -> Result<(), GeometryError> {
            for v in WALLS..nv as u32 {
                if !b.insert(v)? {
                    hidden.push(keys[v as usize]);
                }
            }
            Ok(())
        },
        || sort::hilbert_ranks(&hkeys),
    );
    inserted?;
    hidden.extend(b.removed.iter().map(|&v| keys[v as usize]));
    hidden.sort_unstable();
    // Compact (drop dead and all-wall cells) in a spatially coherent order: cells sorted by the
    // smallest Hilbert rank of their spheres (a stable counting sort over the cell slots), so
    // that pores and throats close in space are close in memory, which the network build and
    // the drainage traversals rely on for cache locality. Deterministic: depends only on the
    // input.
    let n = centers.len();
    let cell_rank = |t: &[u32; 4]| {
        t.iter()
            .filter(|&&v| v >= WALLS)
            .map(|&v| ranks[(v - WALLS) as usize])
            .min()
    };
    let mut start = vec![0u32; n + 1];
    let mut wall_cells = Vec::new();
    let mut slot_rank = vec![u32::MAX; b.cv.len()];
    for c in 0..b.cv.len() {
        if !b.alive(c) {
            continue;
        }
        let t = b.cv[c].map(|v| keys[v as usize]);
        match cell_rank(&t) {
            Some(r) => {
                slot_rank[c] = r;
                start[r as usize + 1] += 1;
            }
            None => wall_cells.push(t),
        }
    }
    for r in 0..n {
        start[r + 1] += start[r];
    }
    let n_cells = start[n] as usize;
    let mut map = vec![NO_CELL; b.cv.len()];
    let mut slots = vec![0u32; n_cells];
    for c in 0..b.cv.len() {
        let r = slot_rank[c];
        if r != u32::MAX {
            let k = &mut start[r as usize];
            map[c] = *k;
            slots[*k as usize] = c as u32;
            *k += 1;
        }
    }
    let cells: Vec<[u32; 4]> = slots
        .iter()
        .map(|&c| b.cv[c as usize].map(|v| keys[v as usize]))
        .collect();
    let neighbors: Vec<[u32; 4]> = slots
        .iter()
        .map(|&c| {
            b.cn[c as usize].map(|x| {
                if x == NO_CELL {
                    NO_CELL
                } else {
                    map[x as usize]
                }
            })
        })
        .collect();
    Ok(Triangulation {
        cells,
        neighbors,
        hidden,
        wall_cells,
        stats: b.stats(),
    })
}

fn validate(centers: &[[f64; 3]], radii: &[f64], walls: &Aabb) -> Result<(), GeometryError> {
    if centers.len() != radii.len() {
        return Err(GeometryError::Input(format!(
            "{} centres but {} radii",
            centers.len(),
            radii.len()
        )));
    }
    if centers.len() > (u32::MAX - WALLS - 1) as usize / 8 {
        return Err(GeometryError::Input(format!(
            "{} spheres exceed the u32 cell index range",
            centers.len()
        )));
    }
    if !walls.is_valid() {
        return Err(GeometryError::Input(format!("invalid wall box {walls:?}")));
    }
    let w = wall_vertices(walls);
    let mid = [
        (walls.max[0] + walls.min[0]) * 0.5,
        (walls.max[1] + walls.min[1]) * 0.5,
        (walls.max[2] + walls.min[2]) * 0.5,
    ];
    // Half-diagonals of the wall octahedron along x, y, z.
    let half = [w[1].0[0] - mid[0], w[3].0[1] - mid[1], w[5].0[2] - mid[2]];
    for (k, (c, r)) in centers.iter().zip(radii).enumerate() {
        if !(c.iter().all(|x| x.is_finite()) && r.is_finite() && *r >= 0.0) {
            return Err(GeometryError::Input(format!(
                "sphere {k}: non-finite centre or negative radius ({c:?}, {r})"
            )));
        }
        // Inside the octahedron Σ |x_a − mid_a| / half_a < 1, with a wide safety margin.
        let s: f64 = (0..3).map(|a| (c[a] - mid[a]).abs() / half[a]).sum();
        if s.is_nan() || s >= 0.5 {
            return Err(GeometryError::Input(format!(
                "sphere {k} at {c:?} is too far outside the wall box {walls:?}"
            )));
        }
    }
    Ok(())
}
