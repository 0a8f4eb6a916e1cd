//! Incremental regular (weighted Delaunay) triangulation: Bowyer–Watson cavities under the
//! filtered, symbolically perturbed power test (Bowyer 1981; Watson 1981; for weighted points
//! Edelsbrunner & Shah 1996), stochastic-walk point location from the last created cell
//! (Devillers, Pion & Teillaud 2002), BRIO/Hilbert insertion order ([`super::sort`]).
//!
//! Storage is flat: `cv[c]` the 4 vertex ids, `cn[c]` the 4 neighbours (facet i opposite
//! vertex i); dead cells go to a free list and are reused; all per-insertion buffers are reused.
//!
//! Correctness argument (why no cell is ever flat): the triangulation is always the regular
//! triangulation of the inserted points with symbolically perturbed heights. Its conflict region
//! for a new point p is star-shaped from p; if p were on the plane of a boundary facet f between
//! a conflicting cell T and a non-conflicting T', the lifted hyperplanes of T and T' would agree
//! above that plane (both contain the lift of f), so the perturbed tests would agree: a
//! contradiction. Hence every new cell (f, p) has orient > 0. Vertices of the cavity that are not
//! on its boundary lose their power cell (they become hidden).

use super::predicates::{PredicateStats, Predicates};
use super::sort::splitmix;
use super::{GeometryError, NO_CELL};

/// `OTHER_TWO[i][k]`: the two indices of {0, 1, 2, 3} other than i and k (i ≠ k).
const OTHER_TWO: [[[usize; 2]; 4]; 4] = {
    let mut t = [[[0usize; 2]; 4]; 4];
    let mut i = 0;
    while i < 4 {
        let mut k = 0;
        while k < 4 {
            let mut n = 0;
            let mut m = 0;
            while m < 4 {
                if m != i && m != k && n < 2 {
                    t[i][k][n] = m;
                    n += 1;
                }
                m += 1;
            }
            k += 1;
        }
        i += 1;
    }
    t
};

/// Marks a dead (free) cell in `cv`.
const DEAD: u32 = u32::MAX;

#[derive(Debug, Clone, Copy)]
struct BoundaryFacet {
    /// New cell's vertices (cavity cell with vertex `i` replaced by the new point).
    verts: [u32; 4],
    /// Index of the new point in `verts`.
    i: u8,
    /// Cell outside the cavity across this facet (NO_CELL on the hull)…
    out: u32,
    /// …and the index of the facet in `out`.
    out_j: u8,
}

/// The triangulation under construction.
pub(crate) struct Builder<'a> {
    pub pr: Predicates<'a>,
    pub cv: Vec<[u32; 4]>,
    pub cn: Vec<[u32; 4]>,
    /// Per cell: 2·stamp + (1 if in conflict) for the current insertion, to test each cell once.
    mark: Vec<u32>,
    free: Vec<u32>,
    stamp: u32,
    /// Per vertex: 2·stamp (in a cavity cell) or 2·stamp + 1 (on the cavity boundary).
    vmark: Vec<u32>,
    /// Vertices inserted and later removed (power cell emptied by a heavier neighbour).
    pub removed: Vec<u32>,
    hint: u32,
    rng: u64,
    stack: Vec<u32>,
    cavity: Vec<u32>,
    bnd: Vec<BoundaryFacet>,
    /// Open-addressing table (edge key, cell, facet) matching the new cells' facets through p.
    table: Vec<(u64, u32, u8)>,
    used: Vec<usize>,
    /// Walk steps, for statistics.
    pub walk_steps: u64,
}

impl<'a> Builder<'a> {
    /// Starts from the regular triangulation of the six wall vertices (ids 0–5: x_min, x_max,
    /// y_min, y_max, z_min, z_max), an octahedron split into 4 cells around one diagonal; the
    /// diagonal is the one whose split is regular under the perturbed power test.
    pub fn new(
        pts: &'a [[f64; 3]],
        h: &'a [f64],
        keys: &'a [u32],
        capacity: usize,
    ) -> Result<Self, GeometryError> {
        let mut b = Builder {
            pr: Predicates::with_keys(pts, h, keys),
            cv: Vec::with_capacity(capacity),
            cn: Vec::with_capacity(capacity),
            mark: Vec::with_capacity(capacity),
            free: Vec::new(),
            stamp: 0,
            vmark: vec![0; pts.len()],
            removed: Vec::new(),
            hint: 0,
            rng: 0x0123_4567_89AB_CDEF,
            stack: Vec::new(),
            cavity: Vec::new(),
            bnd: Vec::new(),
            table: vec![(0, 0, 0); 256],
            used: Vec::new(),
            walk_steps: 0,
        };
        // (diagonal, ring in cyclic order around it)
        let splits: [([u32; 2], [u32; 4]); 3] = [
            ([0, 1], [2, 4, 3, 5]),
            ([2, 3], [0, 4, 1, 5]),
            ([4, 5], [0, 2, 1, 3]),
        ];
        for (diag, ring) in splits {
            let mut cells = [[0u32; 4]; 4];
            for k in 0..4 {
                let mut t = [diag[0], diag[1], ring[k], ring[(k + 1) % 4]];
                match b.pr.orient(t[0], t[1], t[2], t[3]) {
                    0 => return Err(GeometryError::Triangulation("flat wall octahedron".into())),
                    s if s < 0 => t.swap(0, 1),
                    _ => {}
                }
                cells[k] = t;
            }
            // Internal facet between cells k and k+1 (they share diag + ring[k+1]); regular
            // when ring[k+2] (the far vertex of cell k+1) is not in conflict with cell k.
            let mut regular = true;
            for k in 0..4 {
                regular &= !b.pr.in_conflict(cells[k], ring[(k + 2) % 4])?;
            }
            if regular {
                for t in cells {
                    b.cv.push(t);
                    b.cn.push([NO_CELL; 4]);
                    b.mark.push(0);
                }
                b.link_by_facets();
                return Ok(b);
            }
        }
        Err(GeometryError::Triangulation(
            "no regular split of the wall octahedron (predicate inconsistency)".into(),
        ))
    }

    /// Neighbour links by brute-force facet matching (only for the initial cells).
    fn link_by_facets(&mut self) {
        let n = self.cv.len();
        for a in 0..n {
            for i in 0..4 {
                let fa = facet_key(self.cv[a], i);
                for bc in 0..n {
                    if bc == a {
                        continue;
                    }
                    for j in 0..4 {
                        if facet_key(self.cv[bc], j) == fa {
                            self.cn[a][i] = bc as u32;
                        }
                    }
                }
            }
        }
    }

    pub fn stats(&self) -> PredicateStats {
        PredicateStats {
            removed: self.removed.len() as u64,
            walk_steps: self.walk_steps,
            ..self.pr.stats
        }
    }

    /// Finds a live cell containing the point of vertex p (on its closure), walking from the
    /// hint. The stochastic choice of the first facet avoids the cycles a deterministic
    /// visibility walk can enter in non-Delaunay triangulations.
    fn locate(&mut self, p: u32) -> Result<u32, GeometryError> {
        let pp = self.pr.pts[p as usize];
        let mut c = self.hint;
        let mut prev = NO_CELL;
        let limit = 64 + 8 * self.cv.len() as u64;
        let mut steps = 0u64;
        'walk: loop {
            steps += 1;
            if steps > limit {
                return Err(GeometryError::Triangulation(format!(
                    "point location of vertex {p} did not terminate"
                )));
            }
            let v = self.cv[c as usize];
            let start = (splitmix(&mut self.rng) & 3) as usize;
            for k in 0..4 {
                let i = (start + k) & 3;
                let n = self.cn[c as usize][i];
                if n == prev && prev != NO_CELL {
                    continue;
                }
                let pts = self.pr.pts;
                let mut q = [
                    &pts[v[0] as usize],
                    &pts[v[1] as usize],
                    &pts[v[2] as usize],
                    &pts[v[3] as usize],
                ];
                q[i] = &pp;
                if self.pr.orient_pts(q[0], q[1], q[2], q[3]) < 0 {
                    if n == NO_CELL {
                        return Err(GeometryError::Triangulation(format!(
                            "vertex {p} lies outside the wall octahedron"
                        )));
                    }
                    prev = c;
                    c = n;
                    continue 'walk;
                }
            }
            self.walk_steps += steps;
            return Ok(c);
        }
    }

    /// Inserts vertex p. Returns false when p is hidden (its power cell is empty).
    pub fn insert(&mut self, p: u32) -> Result<bool, GeometryError> {
        let c0 = self.locate(p)?;
        if !self.pr.in_conflict(self.cv[c0 as usize], p)? {
            return Ok(false);
        }
        self.stamp += 1;
        let yes = 2 * self.stamp + 1;
        let no = 2 * self.stamp;
        self.mark[c0 as usize] = yes;
        self.cavity.clear();
        self.bnd.clear();
        self.stack.clear();
        self.cavity.push(c0);
        self.stack.push(c0);
        while let Some(c) = self.stack.pop() {
            for i in 0..4 {
                let n = self.cn[c as usize][i];
                let in_cavity = if n == NO_CELL {
                    false
                } else {
                    let m = self.mark[n as usize];
                    if m == yes {
                        true
                    } else if m == no {
                        false
                    } else if self.pr.in_conflict(self.cv[n as usize], p)? {
                        self.mark[n as usize] = yes;
                        self.cavity.push(n);
                        self.stack.push(n);
                        true
                    } else {
                        self.mark[n as usize] = no;
                        false
                    }
                };
                if !in_cavity {
                    let mut verts = self.cv[c as usize];
                    verts[i] = p;
                    let out_j = if n == NO_CELL {
                        0
                    } else {
                        let nn = self.cn[n as usize];
                        match (0..4).position(|j| nn[j] == c) {
                            Some(j) => j as u8,
                            None => {
                                return Err(GeometryError::Triangulation(format!(
                                    "cells {c} and {n} are not mutual neighbours"
                                )))
                            }
                        }
                    };
                    self.bnd.push(BoundaryFacet {
                        verts,
                        i: i as u8,
                        out: n,
                        out_j,
                    });
                }
            }
        }
        // Vertices strictly inside the cavity lose their power cell.
        let (vin, von) = (2 * self.stamp, 2 * self.stamp + 1);
        for &c in &self.cavity {
            for v in self.cv[c as usize] {
                self.vmark[v as usize] = vin;
            }
        }
        for f in &self.bnd {
            for (k, &v) in f.verts.iter().enumerate() {
                if k != f.i as usize {
                    self.vmark[v as usize] = von;
                }
            }
        }
        for &c in &self.cavity {
            for v in self.cv[c as usize] {
                if self.vmark[v as usize] == vin {
                    self.vmark[v as usize] = von; // report once
                    self.removed.push(v);
                }
            }
        }
        // Free the cavity, create the new cells.
        for &c in &self.cavity {
            self.cv[c as usize] = [DEAD; 4];
            self.free.push(c);
        }
        let need = 4 * self.bnd.len();
        if self.table.len() < need {
            self.table = vec![(0, 0, 0); need.next_power_of_two()];
        }
        let bits = self.table.len().trailing_zeros();
        let mask = self.table.len() - 1;
        for fi in 0..self.bnd.len() {
            let f = self.bnd[fi];
            let id = match self.free.pop() {
                Some(id) => id,
                None => {
                    self.cv.push([DEAD; 4]);
                    self.cn.push([NO_CELL; 4]);
                    self.mark.push(0);
                    (self.cv.len() - 1) as u32
                }
            };
            let i = f.i as usize;
            self.cv[id as usize] = f.verts;
            self.mark[id as usize] = 0;
            let mut nb = [NO_CELL; 4];
            nb[i] = f.out;
            if f.out != NO_CELL {
                self.cn[f.out as usize][f.out_j as usize] = id;
            }
            for k in 0..4 {
                if k == i {
                    continue;
                }
                // Facet k contains p and the edge {verts[a], verts[b]}, a, b ∉ {i, k}.
                let [ia, ib] = OTHER_TWO[i][k];
                let (a, b) = (f.verts[ia], f.verts[ib]);
                let key = ((a.min(b) as u64) << 32) | (a.max(b) as u64) | (1u64 << 63);
                let mut slot = (key.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> (64 - bits)) as usize;
                loop {
                    let e = self.table[slot];
                    if e.0 == 0 {
                        self.table[slot] = (key, id, k as u8);
                        self.used.push(slot);
                        break;
                    }
                    if e.0 == key {
                        nb[k] = e.1;
                        self.cn[e.1 as usize][e.2 as usize] = id;
                        break;
                    }
                    slot = (slot + 1) & mask;
                }
            }
            self.cn[id as usize] = nb;
            self.hint = id;
        }
        for &s in &self.used {
            self.table[s] = (0, 0, 0);
        }
        self.used.clear();
        Ok(true)
    }

    /// True when the cell slot is alive.
    pub fn alive(&self, c: usize) -> bool {
        self.cv[c][0] != DEAD
    }
}

/// Sorted vertex triple of facet i of t.
fn facet_key(t: [u32; 4], i: usize) -> [u32; 3] {
    let mut f = [0u32; 3];
    let mut k = 0;
    for (m, &v) in t.iter().enumerate() {
        if m != i {
            f[k] = v;
            k += 1;
        }
    }
    f.sort_unstable();
    f
}
