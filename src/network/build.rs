//! Assembly of the [`PoreNetwork`] from a packing and its regular triangulation.

use super::cell::pore_geometry;
use super::facet::throat_geometry;
use super::walls::{vertex, Walls};
use super::{NetworkError, NetworkOptions, PoreClass, PoreNetwork, WallPlacement, NO_THROAT};
use crate::geometry::{Triangulation, NO_CELL, WALLS};
use crate::packing::{Aabb, Packing};
use rayon::prelude::*;

/// Local vertex lists of the facets (facet j is opposite vertex j; YADE `facetVertices`).
pub const FACET_VERTICES: [[usize; 3]; 4] = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]];

/// The wall planes for a packing: its file box, or the spheres' bounding box (YADE
/// `boundaryUseMaxMin`, yade-2pfv.md §1.1).
pub fn wall_box(packing: &Packing, placement: WallPlacement) -> Aabb {
    match placement {
        WallPlacement::FileBox => packing.bbox,
        WallPlacement::SphereBounds => packing.sphere_bounds(),
    }
}

/// Build the pore network of a packing: walls, regular triangulation, pore and throat
/// geometry, entry radii (thesis §3.1–3.2).
pub fn build(packing: &Packing, opts: &NetworkOptions) -> Result<PoreNetwork, NetworkError> {
    let bbox = wall_box(packing, opts.walls);
    check_input(&packing.centers, &packing.radii, &bbox, opts)?;
    // Inputs the model cannot represent are rejected, not silently altered (the triangulation
    // would hide the second of two identical spheres, or a sphere inside another).
    // The check runs beside the (serial) triangulation, which tolerates such input.
    let (bad, tri) = rayon::join(
        || crate::packing::io::find_unsupported_pair(packing),
        || crate::geometry::triangulate(&packing.centers, &packing.radii, &bbox),
    );
    if let Some((i, j, reason)) = bad {
        return Err(NetworkError::Packing(format!(
            "sphere {j} {reason} sphere {i}"
        )));
    }
    let tri = tri?;
    build_from_triangulation(&packing.centers, &packing.radii, &bbox, &tri, opts)
}

fn check_input(
    centers: &[[f64; 3]],
    radii: &[f64],
    bbox: &Aabb,
    opts: &NetworkOptions,
) -> Result<(), NetworkError> {
    if !bbox.is_valid() {
        return Err(NetworkError::Packing(format!("invalid wall box {bbox:?}")));
    }
    if centers.len() != radii.len() {
        return Err(NetworkError::Packing(format!(
            "{} centres but {} radii",
            centers.len(),
            radii.len()
        )));
    }
    if centers.len() > (u32::MAX - WALLS - 1) as usize {
        return Err(NetworkError::Packing("too many spheres".into()));
    }
    if let Some(k) = (0..radii.len()).find(|&k| {
        !(radii[k].is_finite() && radii[k] > 0.0 && centers[k].iter().all(|x| x.is_finite()))
    }) {
        return Err(NetworkError::Packing(format!(
            "sphere {k}: non-finite centre or non-positive radius"
        )));
    }
    if !(opts.gamma.is_finite() && opts.gamma >= 0.0) {
        return Err(NetworkError::Packing(format!(
            "invalid surface tension {}",
            opts.gamma
        )));
    }
    Ok(())
}

/// Build the network from a given triangulation (vertex ids 0–5 walls, 6 + k sphere k).
pub fn build_from_triangulation(
    centers: &[[f64; 3]],
    radii: &[f64],
    bbox: &Aabb,
    tri: &Triangulation,
    opts: &NetworkOptions,
) -> Result<PoreNetwork, NetworkError> {
    check_input(centers, radii, bbox, opts)?;
    let n = centers.len();
    let nc = tri.cells.len();
    if tri.neighbors.len() != nc {
        return Err(NetworkError::Triangulation(format!(
            "{} cells but {} neighbour rows",
            nc,
            tri.neighbors.len()
        )));
    }
    if nc >= u32::MAX as usize {
        return Err(NetworkError::Triangulation("too many cells".into()));
    }
    let nv = n as u32 + WALLS;
    // The first bad cell (parallel search, deterministic: `find_first`).
    let bad_cell = |cell: &[u32; 4]| -> Option<&'static str> {
        if cell.iter().any(|&v| v >= nv) {
            Some("vertex id out of range")
        } else if (0..4).any(|i| (i + 1..4).any(|j| cell[i] == cell[j])) {
            Some("repeated vertex")
        } else if cell.iter().all(|&v| v < WALLS) {
            Some("only wall vertices")
        } else {
            None
        }
    };
    if let Some((c, why)) = tri
        .cells
        .par_iter()
        .enumerate()
        .filter_map(|(c, cell)| bad_cell(cell).map(|why| (c, why)))
        .find_first(|_| true)
    {
        return Err(NetworkError::Triangulation(format!(
            "cell {c}: {why} {:?}",
            tri.cells[c]
        )));
    }
    let walls = Walls::new(bbox);
    let resolve = |v: u32| vertex(v, centers, radii);
    let gamma = opts.gamma;

    // --- throats: one per facet shared by two cells, numbered from the lower cell id in
    // (cell, facet) order; parallel and independent of the thread count ---
    let (pore_throats, first) = throat_ids(&tri.cells, &tri.neighbors)?;
    let nt = first[nc] as usize;
    let mut throat_pores = vec![[0u32; 2]; nt];
    let mut throat_vertices = vec![[0u32; 3]; nt];
    // Cell blocks own contiguous throat ranges: fill them in parallel.
    const BLOCK: usize = 4096;
    let mut parts = Vec::with_capacity(nc / BLOCK + 1);
    let (mut tp, mut tv) = (throat_pores.as_mut_slice(), throat_vertices.as_mut_slice());
    for c0 in (0..nc).step_by(BLOCK) {
        let len = (first[(c0 + BLOCK).min(nc)] - first[c0]) as usize;
        let (a, ra) = tp.split_at_mut(len);
        let (b, rb) = tv.split_at_mut(len);
        parts.push((c0, a, b));
        (tp, tv) = (ra, rb);
    }
    parts.into_par_iter().for_each(|(c0, tp, tv)| {
        let mut k = 0;
        for c in c0..(c0 + BLOCK).min(nc) {
            for (&nb, fv) in tri.neighbors[c].iter().zip(&FACET_VERTICES) {
                if nb != NO_CELL && nb as usize > c {
                    tp[k] = [c as u32, nb];
                    tv[k] = fv.map(|i| tri.cells[c][i]);
                    k += 1;
                }
            }
        }
    });

    let mut net = PoreNetwork {
        bbox: *bbox,
        n_spheres: n,
        pore_vertices: tri.cells.clone(),
        pore_throats,
        throat_pores,
        gamma,
        d_mean: if n > 0 {
            2.0 * radii.iter().sum::<f64>() / n as f64
        } else {
            0.0
        },
        pore_class: vec![PoreClass::Interior; nc],
        pore_total_volume: vec![0.0; nc],
        pore_volume: vec![0.0; nc],
        pore_center: vec![[0.0; 3]; nc],
        pore_barycenter: vec![[0.0; 3]; nc],
        pore_walls: vec![0; nc],
        throat_walls: vec![0; nt],
        throat_area: vec![0.0; nt],
        throat_void_area: vec![0.0; nt],
        throat_sector_area: vec![[0.0; 3]; nt],
        throat_solid_length: vec![[0.0; 3]; nt],
        throat_entry_radius: vec![0.0; nt],
        throat_entry_pressure: vec![0.0; nt],
        throat_inscribed_radius: vec![0.0; nt],
        ..Default::default()
    };

    // --- pore and throat geometry straight into the columns (parallel, element-wise: the
    // result does not depend on the thread count), and the edges beside them ---
    let ((), edges) = rayon::join(
        || {
            (
                net.pore_class.par_iter_mut(),
                net.pore_total_volume.par_iter_mut(),
                net.pore_volume.par_iter_mut(),
                net.pore_center.par_iter_mut(),
                net.pore_barycenter.par_iter_mut(),
                net.pore_walls.par_iter_mut(),
                tri.cells.par_iter(),
            )
                .into_par_iter()
                .for_each(|(class, total, void, center, bary, wmask, cell)| {
                    let p = pore_geometry(&cell.map(resolve), &walls);
                    *class = classify(p.walls);
                    *total = p.total;
                    *void = p.total - p.solid;
                    *center = p.center;
                    *bary = p.barycenter;
                    *wmask = p.walls;
                });
            (
                net.throat_walls.par_iter_mut(),
                net.throat_area.par_iter_mut(),
                net.throat_void_area.par_iter_mut(),
                net.throat_sector_area.par_iter_mut(),
                net.throat_solid_length.par_iter_mut(),
                net.throat_entry_radius.par_iter_mut(),
                net.throat_entry_pressure.par_iter_mut(),
                net.throat_inscribed_radius.par_iter_mut(),
                throat_vertices.par_iter(),
            )
                .into_par_iter()
                .for_each(|(wmask, area, void, sector, solid, re, pe, rins, fv)| {
                    let t = throat_geometry(
                        &fv.map(resolve),
                        &walls,
                        opts.wall_throat,
                        opts.msp_solver,
                    );
                    *wmask = fv
                        .iter()
                        .filter(|&&v| v < WALLS)
                        .fold(0u8, |m, &v| m | (1 << v));
                    *area = t.area;
                    *void = t.area - t.sector.iter().sum::<f64>();
                    *sector = t.sector;
                    *solid = t.solid_length;
                    *re = t.entry_radius;
                    *pe = entry_pressure(gamma, t.entry_radius);
                    *rins = t.inscribed_radius;
                });
        },
        || edges(&tri.cells, nv as usize),
    );
    (net.edge_vertices, net.edge_pore_offsets, net.edge_pores) = edges;
    net.throat_vertices = throat_vertices;
    Ok(net)
}

/// A vertex triple in ascending order (three compare-exchanges).
#[inline]
fn sort3([a, b, c]: [u32; 3]) -> [u32; 3] {
    let (a, b) = (a.min(b), a.max(b));
    let (b, c) = (b.min(c), b.max(c));
    let (a, b) = (a.min(b), a.max(b));
    [a, b, c]
}

/// `pore_throats` of every cell and the first throat id owned by each cell (plus the total
/// at the end): the throat id of each facet (`NO_THROAT` on the hull).
/// Throat ids count the facets (c, j) whose neighbour is a higher cell, in (c, j) order; the
/// lower cell of a pair owns the id and the higher one finds it through its mirror facet.
/// Checks that neighbours are mutual, distinct and share the facet's three vertices.
fn throat_ids(
    cells: &[[u32; 4]],
    neighbors: &[[u32; 4]],
) -> Result<(Vec<[u32; 4]>, Vec<u32>), NetworkError> {
    let nc = cells.len();
    let owned = |c: usize, j: usize| {
        let nb = neighbors[c][j];
        nb != NO_CELL && nb as usize > c
    };
    // Throats owned per cell, then the exclusive prefix sum (serial, O(cells)).
    let mut first: Vec<u32> = neighbors
        .par_iter()
        .enumerate()
        .map(|(c, _)| (0..4).filter(|&j| owned(c, j)).count() as u32)
        .collect();
    let mut acc = 0u32;
    for f in first.iter_mut() {
        let k = *f;
        *f = acc;
        acc += k;
    }
    first.push(acc);
    let id = |c: usize, j: usize| first[c] + (0..j).filter(|&i| owned(c, i)).count() as u32;
    (0..nc)
        .into_par_iter()
        .map(|c| {
            let mut out = [NO_THROAT; 4];
            for j in 0..4 {
                let nb = neighbors[c][j];
                if nb == NO_CELL {
                    continue;
                }
                let nbu = nb as usize;
                if nbu >= nc || nbu == c || (0..j).any(|i| neighbors[c][i] == nb) {
                    return Err(NetworkError::Triangulation(format!(
                        "cell {c}: bad neighbour {nb}"
                    )));
                }
                let m = (0..4)
                    .find(|&m| neighbors[nbu][m] == c as u32)
                    .ok_or_else(|| {
                        NetworkError::Triangulation(format!(
                            "cells {c} and {nb} are not mutual neighbours"
                        ))
                    })?;
                if nbu > c {
                    let a = sort3(FACET_VERTICES[j].map(|i| cells[c][i]));
                    let b = sort3(FACET_VERTICES[m].map(|i| cells[nbu][i]));
                    if a != b {
                        return Err(NetworkError::Triangulation(format!(
                            "cells {c} and {nb} do not share facet {a:?}"
                        )));
                    }
                    out[j] = id(c, j);
                } else {
                    out[j] = id(nbu, m);
                }
            }
            Ok(out)
        })
        .collect::<Result<Vec<_>, _>>()
        .map(|ids| (ids, first))
}

/// Triangulation edges (a < b) with their incident cells, sorted by (a, b, cell): a counting
/// sort on a, then a small sort per bucket. O(cells) and deterministic.
fn edges(cells: &[[u32; 4]], nv: usize) -> (Vec<[u32; 2]>, Vec<u32>, Vec<u32>) {
    let mut start = vec![0u32; nv + 1];
    for cell in cells {
        for i in 0..4 {
            for j in i + 1..4 {
                start[cell[i].min(cell[j]) as usize + 1] += 1;
            }
        }
    }
    for a in 0..nv {
        start[a + 1] += start[a];
    }
    let mut fill = start.clone();
    // Entry (b, cell) packed as b·2³² + cell, so that a bucket sorts by (b, cell) as u64s.
    let mut ent = vec![0u64; 6 * cells.len()];
    for (c, cell) in cells.iter().enumerate() {
        for i in 0..4 {
            for j in i + 1..4 {
                let (a, b) = (cell[i].min(cell[j]), cell[i].max(cell[j]));
                let k = &mut fill[a as usize];
                ent[*k as usize] = ((b as u64) << 32) | c as u64;
                *k += 1;
            }
        }
    }
    // Sort the buckets in parallel (disjoint slices; the result is order-independent).
    let mut buckets = Vec::with_capacity(nv);
    let mut rest = ent.as_mut_slice();
    for a in 0..nv {
        let (bucket, tail) = rest.split_at_mut((start[a + 1] - start[a]) as usize);
        buckets.push(bucket);
        rest = tail;
    }
    buckets.par_iter_mut().for_each(|b| b.sort_unstable());
    let mut edge_vertices = Vec::with_capacity(ent.len() / 4);
    let mut offsets = Vec::with_capacity(ent.len() / 4);
    offsets.push(0u32);
    let mut pores = Vec::with_capacity(ent.len());
    for a in 0..nv {
        let bucket = &ent[start[a] as usize..start[a + 1] as usize];
        let mut prev = u32::MAX;
        for &x in bucket {
            let (b, c) = ((x >> 32) as u32, x as u32);
            if b != prev {
                if prev != u32::MAX {
                    offsets.push(pores.len() as u32);
                }
                edge_vertices.push([a as u32, b]);
                prev = b;
            }
            pores.push(c);
        }
        if !bucket.is_empty() {
            offsets.push(pores.len() as u32);
        }
    }
    (edge_vertices, offsets, pores)
}

/// p_e = γ / r_e (thesis eq. 3.4; no factor 2, θ = 0); +∞ for a closed throat (r_e = 0).
pub fn entry_pressure(gamma: f64, r: f64) -> f64 {
    if r > 0.0 {
        gamma / r
    } else {
        f64::INFINITY
    }
}

/// Pore class from the wall bitmask (thesis §3.2.2 boundary conditions; YADE
/// `boundingCells[2|3]`). A cell touching both y walls (only in a sample one grain thick) is
/// put in the NW reservoir: YADE's `initializeReservoirs` assigns `boundingCells[3]` last.
pub fn classify(walls: u8) -> PoreClass {
    if walls & (1 << 3) != 0 {
        PoreClass::NwReservoir
    } else if walls & (1 << 2) != 0 {
        PoreClass::WReservoir
    } else if walls != 0 {
        PoreClass::Side
    } else {
        PoreClass::Interior
    }
}
