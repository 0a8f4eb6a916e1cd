//! Contact detection: a Verlet list of candidate pairs (surface gap < skin) built on the cell
//! grid of [`crate::packing::grid`]; it replaces YADE's InsertionSortCollider (dem.md §2.3,
//! §15.1) and gives the same contacts as long as no body moves more than skin/2 between
//! rebuilds.

use super::contact_law::wall_sphere_overlap;
use super::state::{Contact, Spheres, Wall, N_WALLS};
use super::V3;
use crate::packing::grid::Grid;
use rayon::prelude::*;

/// A candidate pair; `real` when it is a contact (YADE: real interaction), with its history.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pair {
    pub c: Contact,
    pub real: bool,
}

impl Pair {
    fn empty(id1: u32, id2: u32) -> Self {
        Pair {
            c: Contact {
                id1,
                id2,
                kn: 0.0,
                ks: 0.0,
                tan_phi: 0.0,
                normal: V3::zeros(),
                delta: 0.0,
                point: V3::zeros(),
                fn_: V3::zeros(),
                fs: V3::zeros(),
            },
            real: false,
        }
    }
}

/// Candidate keys (id1, id2), sorted: wall–sphere pairs then sphere–sphere pairs whose surface
/// gap is below `skin`.
pub fn candidate_keys(walls: &[Wall; N_WALLS], s: &Spheres, skin: f64) -> Vec<(u32, u32)> {
    let mut keys = Vec::new();
    for (w, wall) in walls.iter().enumerate() {
        for k in 0..s.len() {
            if -wall_sphere_overlap(wall, &s.pos[k], s.radius[k]) < skin {
                keys.push((w as u32, (k + N_WALLS) as u32));
            }
        }
    }
    if s.is_empty() {
        return keys;
    }
    let centers: Vec<[f64; 3]> = s.pos.iter().map(|p| [p.x, p.y, p.z]).collect();
    let rmax = s.radius.iter().cloned().fold(0.0, f64::max);
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for c in &centers {
        for k in 0..3 {
            lo[k] = lo[k].min(c[k]);
            hi[k] = hi[k].max(c[k]);
        }
    }
    let grid = Grid::new(&centers, lo, hi, (2.0 * rmax + skin).max(1e-300));
    // Sphere blocks in parallel, concatenated in block order: the keys stay sorted and do not
    // depend on the thread count. Gap < skin ⟺ |x_j − x_i|² < (r_i + r_j + skin)².
    const BLOCK: usize = 256;
    let n = centers.len();
    let blocks: Vec<Vec<(u32, u32)>> = (0..n.div_ceil(BLOCK))
        .into_par_iter()
        .map(|b| {
            let mut out = Vec::new();
            let mut near = Vec::new();
            let lo = b * BLOCK;
            for (i, ci) in centers
                .iter()
                .enumerate()
                .take((lo + BLOCK).min(n))
                .skip(lo)
            {
                near.clear();
                let (xi, ri) = (&s.pos[i], s.radius[i]);
                grid.for_near(ci, |j| {
                    if j > i {
                        let reach = ri + s.radius[j] + skin;
                        if (s.pos[j] - xi).norm_squared() < reach * reach {
                            near.push(j);
                        }
                    }
                });
                near.sort_unstable();
                out.extend(
                    near.iter()
                        .map(|&j| ((i + N_WALLS) as u32, (j + N_WALLS) as u32)),
                );
            }
            out
        })
        .collect();
    keys.reserve(blocks.iter().map(Vec::len).sum());
    for b in blocks {
        keys.extend(b);
    }
    keys
}

/// Merges the new candidate keys with the real contacts (kept even if not a candidate, so no
/// history is lost): the result is sorted by (id1, id2).
pub fn merge(keys: &[(u32, u32)], real: impl Iterator<Item = Contact>) -> Vec<Pair> {
    let mut out = Vec::with_capacity(keys.len());
    let mut real = real.peekable();
    let mut k = keys.iter().peekable();
    loop {
        match (k.peek(), real.peek()) {
            (None, None) => break,
            (Some(&&key), Some(c)) if key < (c.id1, c.id2) => {
                out.push(Pair::empty(key.0, key.1));
                k.next();
            }
            (Some(&&key), Some(c)) if key == (c.id1, c.id2) => {
                out.push(Pair { c: *c, real: true });
                k.next();
                real.next();
            }
            (_, Some(c)) => {
                out.push(Pair { c: *c, real: true });
                real.next();
            }
            (Some(&&key), None) => {
                out.push(Pair::empty(key.0, key.1));
                k.next();
            }
        }
    }
    out
}

/// Per-body adjacency in pair order (CSR): for body b, `list[start[b]..start[b+1]]` are the
/// pair indices that involve it. Summing in this order makes forces independent of threads.
pub fn adjacency(pairs: &[Pair], n_bodies: usize) -> (Vec<u32>, Vec<u32>) {
    let mut start = vec![0u32; n_bodies + 1];
    for p in pairs {
        start[p.c.id1 as usize + 1] += 1;
        start[p.c.id2 as usize + 1] += 1;
    }
    for b in 0..n_bodies {
        start[b + 1] += start[b];
    }
    let mut fill = start.clone();
    let mut list = vec![0u32; start[n_bodies] as usize];
    for (i, p) in pairs.iter().enumerate() {
        for id in [p.c.id1 as usize, p.c.id2 as usize] {
            list[fill[id] as usize] = i as u32;
            fill[id] += 1;
        }
    }
    (start, list)
}
