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
    if let Some((i, j, reason)) = crate::packing::io::find_unsupported_pair(packing) {
        return Err(NetworkError::Packing(format!(
            "sphere {j} {reason} sphere {i}"
        )));
    }
    let tri = crate::geometry::triangulate(&packing.centers, &packing.radii, &bbox)?;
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
    for (c, cell) in tri.cells.iter().enumerate() {
        if cell.iter().any(|&v| v >= nv) {
            return Err(NetworkError::Triangulation(format!(
                "cell {c}: vertex id out of range {cell:?}"
            )));
        }
        if (0..4).any(|i| (i + 1..4).any(|j| cell[i] == cell[j])) {
            return Err(NetworkError::Triangulation(format!(
                "cell {c}: repeated vertex {cell:?}"
            )));
        }
        if cell.iter().all(|&v| v < WALLS) {
            return Err(NetworkError::Triangulation(format!(
                "cell {c}: only wall vertices"
            )));
        }
    }
    let walls = Walls::new(bbox);
    let resolve = |v: u32| vertex(v, centers, radii);

    // --- pores (parallel, order-preserving: bit-identical for any thread count) ---
    let pores: Vec<_> = tri
        .cells
        .par_iter()
        .map(|cell| {
            let v = [
                resolve(cell[0]),
                resolve(cell[1]),
                resolve(cell[2]),
                resolve(cell[3]),
            ];
            pore_geometry(&v, &walls)
        })
        .collect();

    // --- throats: one per facet shared by two cells, created from the lower cell id ---
    let mut pore_throats = vec![[NO_THROAT; 4]; nc];
    let mut throat_pores: Vec<[u32; 2]> = Vec::with_capacity(2 * nc + 16);
    let mut throat_vertices: Vec<[u32; 3]> = Vec::with_capacity(2 * nc + 16);
    for c in 0..nc {
        for j in 0..4 {
            let nb = tri.neighbors[c][j];
            if nb == NO_CELL {
                continue;
            }
            let nbu = nb as usize;
            if nbu >= nc || nbu == c {
                return Err(NetworkError::Triangulation(format!(
                    "cell {c}: bad neighbour {nb}"
                )));
            }
            if nbu < c {
                continue; // created from the other side
            }
            let m = (0..4)
                .find(|&m| tri.neighbors[nbu][m] == c as u32)
                .ok_or_else(|| {
                    NetworkError::Triangulation(format!(
                        "cells {c} and {nb} are not mutual neighbours"
                    ))
                })?;
            let fv = FACET_VERTICES[j].map(|i| tri.cells[c][i]);
            let mut a = fv;
            let mut b = FACET_VERTICES[m].map(|i| tri.cells[nbu][i]);
            a.sort_unstable();
            b.sort_unstable();
            if a != b {
                return Err(NetworkError::Triangulation(format!(
                    "cells {c} and {nb} do not share facet {fv:?}"
                )));
            }
            let t = throat_pores.len() as u32;
            if pore_throats[nbu][m] != NO_THROAT {
                return Err(NetworkError::Triangulation(format!(
                    "cell {nb}: facet {m} shared twice"
                )));
            }
            pore_throats[c][j] = t;
            pore_throats[nbu][m] = t;
            throat_pores.push([c as u32, nb]);
            throat_vertices.push(fv);
        }
    }
    let throats: Vec<_> = throat_vertices
        .par_iter()
        .map(|fv| {
            let v = [resolve(fv[0]), resolve(fv[1]), resolve(fv[2])];
            throat_geometry(&v, &walls, opts.wall_throat, opts.msp_solver)
        })
        .collect();

    // --- edges (sphere pairs incl. walls) with their incident pores, CSR ---
    let (edge_vertices, edge_pore_offsets, edge_pores) = edges(&tri.cells, nv as usize);

    let gamma = opts.gamma;
    let nt = throats.len();
    let mut net = PoreNetwork {
        bbox: *bbox,
        n_spheres: n,
        pore_vertices: tri.cells.clone(),
        pore_throats,
        throat_pores,
        edge_vertices,
        edge_pore_offsets,
        edge_pores,
        gamma,
        d_mean: if n > 0 {
            2.0 * radii.iter().sum::<f64>() / n as f64
        } else {
            0.0
        },
        pore_class: Vec::with_capacity(nc),
        pore_total_volume: Vec::with_capacity(nc),
        pore_volume: Vec::with_capacity(nc),
        pore_center: Vec::with_capacity(nc),
        pore_barycenter: Vec::with_capacity(nc),
        pore_walls: Vec::with_capacity(nc),
        throat_walls: Vec::with_capacity(nt),
        throat_area: Vec::with_capacity(nt),
        throat_void_area: Vec::with_capacity(nt),
        throat_sector_area: Vec::with_capacity(nt),
        throat_solid_length: Vec::with_capacity(nt),
        throat_entry_radius: Vec::with_capacity(nt),
        throat_entry_pressure: Vec::with_capacity(nt),
        throat_inscribed_radius: Vec::with_capacity(nt),
        throat_vertices: Vec::new(),
    };
    // One pass per table (struct-of-arrays columns).
    for p in &pores {
        net.pore_class.push(classify(p.walls));
        net.pore_total_volume.push(p.total);
        net.pore_volume.push(p.total - p.solid);
        net.pore_center.push(p.center);
        net.pore_barycenter.push(p.barycenter);
        net.pore_walls.push(p.walls);
    }
    for (t, fv) in throats.iter().zip(&throat_vertices) {
        net.throat_walls.push(
            fv.iter()
                .filter(|&&v| v < WALLS)
                .fold(0u8, |m, &v| m | (1 << v)),
        );
        net.throat_area.push(t.area);
        net.throat_void_area
            .push(t.area - t.sector.iter().sum::<f64>());
        net.throat_sector_area.push(t.sector);
        net.throat_solid_length.push(t.solid_length);
        net.throat_entry_radius.push(t.entry_radius);
        net.throat_entry_pressure
            .push(entry_pressure(gamma, t.entry_radius));
        net.throat_inscribed_radius.push(t.inscribed_radius);
    }
    net.throat_vertices = throat_vertices;
    Ok(net)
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
    let mut ent = vec![(0u32, 0u32); 6 * cells.len()];
    for (c, cell) in cells.iter().enumerate() {
        for i in 0..4 {
            for j in i + 1..4 {
                let (a, b) = (cell[i].min(cell[j]), cell[i].max(cell[j]));
                let k = &mut fill[a as usize];
                ent[*k as usize] = (b, c as u32);
                *k += 1;
            }
        }
    }
    let mut edge_vertices = Vec::new();
    let mut offsets = vec![0u32];
    let mut pores = Vec::with_capacity(ent.len());
    for a in 0..nv {
        let bucket = &mut ent[start[a] as usize..start[a + 1] as usize];
        bucket.sort_unstable();
        for (i, &(b, c)) in bucket.iter().enumerate() {
            if i > 0 && bucket[i - 1].0 != b {
                offsets.push(pores.len() as u32);
            }
            if i == 0 || bucket[i - 1].0 != b {
                edge_vertices.push([a as u32, b]);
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
