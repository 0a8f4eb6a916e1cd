//! Fixed-pattern sparse stiffness of a contact network for the quasi-static solver
//! (dem.md §15.3): K = Σ_l G_lᵀ·D_l·G_l over *links* (real contacts and candidate pairs), with
//! 6 DOF per sphere and one DOF for a stress-controlled wall.
//!
//! The sparsity pattern (lower triangle, CSC) is built once from the link list, candidates
//! included, so that opening, slip and new contacts change values only: the symbolic Cholesky
//! (fill-reducing ordering, elimination tree, supernodes) is reused and only the numeric
//! factorisation is redone (dem.md §15.3 step 4).
//!
//! Per link (body 1 → body 2, unit normal n, torque arms a_i = r_i − δ/2, dem.md §4 item 6):
//! Δ = u2 − u1 + a1·n×θ1 + a2·n×θ2 = G·q is the relative displacement of the contact point
//! and the force increment on body 2 is −D·Δ; generalized forces of a force F2 on body 2 are
//! Gᵀ·F2 (virtual work), so the contact torques are a_i·F2×n as in the explicit solver.
//! Blocked DOFs (YADE `blockedDOFs`) get zero G columns and a unit-scale diagonal, so their
//! increment is 0.
//!
//! Fill-reducing orderings ([`FactorOrdering`]): faer's AMD, or a geometric nested dissection
//! of the sphere centres ([`nested_dissection_with`]). Measured on REFD states (BENCHMARKS.md
//! "Quasi-static at 40k (session 7)"): with minimum-vertex-cover separators on the best of
//! the three axes and leaves of 16 spheres, nnz(L) at 10k is 0.90× AMD's and the 40k
//! factorisation takes 29 s (AMD: ≈ 200 s, dem.md §14.4); the plain variant (lower-side
//! separator on the longest axis, leaves of 64, the one the active set uses) gives 1.34× AMD's
//! fill at 10k. [`Factor::solve_many`] solves a block of right-hand sides in one pass.

use super::state::{Spheres, N_WALLS};
use super::{DemError, V3};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymbolicCholesky,
    SymmetricOrdering,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};
use nalgebra::{Matrix3, SMatrix};

/// Relative diagonal shift regularising zero modes (rattlers, spins; decision D6).
pub const SHIFT: f64 = 1e-10;

/// 3×13 contact kinematics: columns u1, θ1, u2, θ2, wall.
pub type GMat = SMatrix<f64, 3, 13>;

/// Frozen geometry of one link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Link {
    pub id1: u32,
    pub id2: u32,
    pub normal: V3,
    pub arm1: f64,
    pub arm2: f64,
}

/// DOF numbering: sphere k owns DOFs 6·block[k] .. 6·block[k] + 5 (translations then
/// rotations); the stress wall (if any) is DOF 6·n.
#[derive(Debug, Clone)]
pub struct DofMap {
    pub block: Vec<u32>,
    pub wall: Option<usize>,
    pub blocked: Vec<u8>,
}

impl DofMap {
    /// Spheres in the order `order` (order[b] = sphere at block b; identity if `None`).
    pub fn new(sp: &Spheres, wall: Option<usize>, order: Option<&[usize]>) -> Self {
        let n = sp.len();
        let mut block = vec![0u32; n];
        match order {
            Some(o) => {
                for (b, &k) in o.iter().enumerate() {
                    block[k] = b as u32;
                }
            }
            None => {
                for (k, b) in block.iter_mut().enumerate() {
                    *b = k as u32;
                }
            }
        }
        DofMap {
            block,
            wall,
            blocked: sp.blocked.clone(),
        }
    }
    pub fn n_spheres(&self) -> usize {
        self.block.len()
    }
    pub fn ndof(&self) -> usize {
        6 * self.block.len() + usize::from(self.wall.is_some())
    }
    /// First DOF of sphere k.
    pub fn dof(&self, k: usize) -> usize {
        6 * self.block[k] as usize
    }
    pub fn wall_dof(&self) -> usize {
        6 * self.block.len()
    }
    /// Whether DOF j (0..6) of sphere k is blocked.
    pub fn is_blocked(&self, k: usize, j: usize) -> bool {
        self.blocked[k] & (1 << j) != 0
    }
}

/// Skew matrix [n]× with [n]×·θ = n × θ.
fn skew(n: &V3) -> Matrix3<f64> {
    Matrix3::new(0.0, -n.z, n.y, n.z, 0.0, -n.x, -n.y, n.x, 0.0)
}

/// G of a link with the global DOF of each used column; returns (dofs, G, used columns).
/// Wall–sphere links use only sphere 2 (and the wall DOF if body 1 is the stress wall).
pub fn link_g(l: &Link, map: &DofMap) -> ([usize; 13], GMat, usize) {
    let mut g = GMat::zeros();
    let mut dofs = [0usize; 13];
    let sk = skew(&l.normal);
    let mut col = 0;
    let mut put = |k: usize, m: &Matrix3<f64>, rot: bool, g: &mut GMat| {
        let d0 = map.dof(k) + if rot { 3 } else { 0 };
        for j in 0..3 {
            if !map.is_blocked(k, j + if rot { 3 } else { 0 }) {
                for i in 0..3 {
                    g[(i, col + j)] = m[(i, j)];
                }
            }
            dofs[col + j] = d0 + j;
        }
        col += 3;
    };
    let k2 = l.id2 as usize - N_WALLS;
    put(k2, &Matrix3::identity(), false, &mut g);
    put(k2, &(sk * l.arm2), true, &mut g);
    if (l.id1 as usize) < N_WALLS {
        if Some(l.id1 as usize) == map.wall {
            let ax = l.id1 as usize / 2;
            g[(ax, col)] = -1.0;
            dofs[col] = map.wall_dof();
            col += 1;
        }
    } else {
        let k1 = l.id1 as usize - N_WALLS;
        put(k1, &(-Matrix3::identity()), false, &mut g);
        put(k1, &(sk * l.arm1), true, &mut g);
    }
    (dofs, g, col)
}

/// Lower-triangle CSC pattern of K over a link list, with the value position of every
/// (link, a, b) entry of the local matrices.
pub struct Pattern {
    pub ndof: usize,
    pub col_ptr: Vec<usize>,
    pub row_idx: Vec<usize>,
    /// For link l, `pos[off[l]..off[l+1]]` are the value indices of its lower entries in the
    /// loop order a = 0..nd, b = 0..nd with dofs[a] ≥ dofs[b].
    pos: Vec<u32>,
    off: Vec<usize>,
    /// Value index of the diagonal of every DOF.
    diag: Vec<usize>,
}

impl Pattern {
    pub fn new(links: &[Link], map: &DofMap) -> Self {
        let n = map.n_spheres();
        let ndof = map.ndof();
        let nb = n + usize::from(map.wall.is_some());
        // Block adjacency: lower neighbours (larger block index) of every block.
        let wall_block = n;
        let mut nbr: Vec<Vec<u32>> = vec![Vec::new(); nb];
        let block_of = |id: u32| -> Option<usize> {
            if (id as usize) < N_WALLS {
                (Some(id as usize) == map.wall).then_some(wall_block)
            } else {
                Some(map.block[id as usize - N_WALLS] as usize)
            }
        };
        for l in links {
            let b2 = block_of(l.id2).unwrap_or(0);
            if let Some(b1) = block_of(l.id1) {
                let (lo, hi) = if b1 < b2 { (b1, b2) } else { (b2, b1) };
                nbr[lo].push(hi as u32);
            }
        }
        for v in &mut nbr {
            v.sort_unstable();
            v.dedup();
        }
        let width = |b: usize| if b == wall_block { 1 } else { 6 };
        let first = |b: usize| 6 * b;
        let mut col_ptr = Vec::with_capacity(ndof + 1);
        let mut row_idx = Vec::new();
        col_ptr.push(0);
        let mut diag = vec![0usize; ndof];
        for (b, nb_b) in nbr.iter().enumerate() {
            for j in 0..width(b) {
                let c = first(b) + j;
                diag[c] = row_idx.len();
                for i in j..width(b) {
                    row_idx.push(first(b) + i);
                }
                for &o in nb_b {
                    let o = o as usize;
                    for i in 0..width(o) {
                        row_idx.push(first(o) + i);
                    }
                }
                col_ptr.push(row_idx.len());
            }
        }
        let mut pos = Vec::new();
        let mut off = Vec::with_capacity(links.len() + 1);
        off.push(0);
        for l in links {
            let (dofs, _, nd) = link_g(l, map);
            for a in 0..nd {
                for b in 0..nd {
                    let (r, c) = (dofs[a], dofs[b]);
                    if r >= c {
                        let s = &row_idx[col_ptr[c]..col_ptr[c + 1]];
                        let i = s.binary_search(&r).expect("entry in the block pattern");
                        pos.push((col_ptr[c] + i) as u32);
                    }
                }
            }
            off.push(pos.len());
        }
        Pattern {
            ndof,
            col_ptr,
            row_idx,
            pos,
            off,
            diag,
        }
    }

    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// Values of K = Σ_l G_lᵀ·D_l·G_l + diagonal: `shift[j]` added to DOF j (links in order:
    /// deterministic).
    pub fn assemble(
        &self,
        links: &[Link],
        d: &[Matrix3<f64>],
        map: &DofMap,
        shift: &[f64],
    ) -> Vec<f64> {
        let mut val = vec![0.0; self.nnz()];
        for (li, l) in links.iter().enumerate() {
            let dl = &d[li];
            if dl.iter().all(|&x| x == 0.0) {
                continue;
            }
            let (dofs, g, nd) = link_g(l, map);
            let k = g.transpose() * dl * g;
            let mut p = self.off[li];
            for a in 0..nd {
                for b in 0..nd {
                    if dofs[a] >= dofs[b] {
                        val[self.pos[p] as usize] += k[(a, b)];
                        p += 1;
                    }
                }
            }
        }
        for (j, &s) in shift.iter().enumerate() {
            val[self.diag[j]] += s;
        }
        val
    }

    pub fn symbolic(&self) -> SymbolicSparseColMatRef<'_, usize> {
        SymbolicSparseColMatRef::new_checked(
            self.ndof,
            self.ndof,
            &self.col_ptr,
            None,
            &self.row_idx,
        )
    }
}

/// Fill-reducing ordering of the Cholesky factor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FactorOrdering {
    /// faer's approximate minimum degree on the scalar pattern.
    #[default]
    Amd,
    /// Geometric nested dissection of the spheres (recursive bisection of the sphere centres
    /// at the median; [`nested_dissection`] for the active set, [`nested_dissection_with`]
    /// with its [`NdParams`] for the oedometer's quasi-static factor), expanded to DOFs.
    NestedDissection,
}

/// Sparse LLᵀ of K with a reusable symbolic part (faer 0.24 supernodal/simplicial Cholesky).
pub struct Factor {
    symbolic: SymbolicCholesky<usize>,
    l: Vec<f64>,
    par: Par,
}

fn faer_err(what: &str, ndof: usize, e: impl std::fmt::Debug) -> DemError {
    DemError::Invalid {
        field: "quasi_static.K".into(),
        value: format!("{ndof} DOF"),
        reason: format!("{what}: {e:?}"),
    }
}

impl Factor {
    /// Symbolic analysis of the pattern with ordering `perm` (forward permutation of DOFs; AMD
    /// if `None`).
    pub fn analyse(pattern: &Pattern, perm: Option<&[usize]>, par: Par) -> Result<Self, DemError> {
        Self::analyse_symbolic(pattern.symbolic(), perm, par)
    }

    /// Symbolic analysis of any lower-triangle CSC pattern `sym` (as [`Factor::analyse`]).
    pub fn analyse_symbolic(
        sym: SymbolicSparseColMatRef<'_, usize>,
        perm: Option<&[usize]>,
        par: Par,
    ) -> Result<Self, DemError> {
        let n = sym.nrows();
        let symbolic = match perm {
            None => factorize_symbolic_cholesky(
                sym,
                Side::Lower,
                SymmetricOrdering::Amd,
                CholeskySymbolicParams::default(),
            ),
            Some(fwd) => {
                let mut inv = vec![0usize; n];
                for (i, &p) in fwd.iter().enumerate() {
                    inv[p] = i;
                }
                let pr = faer::perm::PermRef::new_checked(fwd, &inv, n);
                factorize_symbolic_cholesky(
                    sym,
                    Side::Lower,
                    SymmetricOrdering::Custom(pr),
                    CholeskySymbolicParams::default(),
                )
            }
        }
        .map_err(|e| faer_err("symbolic Cholesky failed", n, e))?;
        Ok(Factor {
            symbolic,
            l: Vec::new(),
            par,
        })
    }

    /// Number of stored entries of L.
    pub fn len_l(&self) -> usize {
        self.symbolic.len_val()
    }

    /// Numeric factorisation of K (values on `pattern`).
    pub fn factor(&mut self, pattern: &Pattern, values: &[f64]) -> Result<(), DemError> {
        self.factor_matrix(SparseColMatRef::new(pattern.symbolic(), values))
    }

    /// Numeric factorisation of the lower triangle `a` (its pattern must be the analysed one).
    pub fn factor_matrix(&mut self, a: SparseColMatRef<'_, usize, f64>) -> Result<(), DemError> {
        let n = a.nrows();
        self.l.resize(self.symbolic.len_val(), 0.0);
        let req = self
            .symbolic
            .factorize_numeric_llt_scratch::<f64>(self.par, Default::default());
        let mut buf = MemBuffer::try_new(req).map_err(|e| faer_err("out of memory", n, e))?;
        self.symbolic
            .factorize_numeric_llt(
                &mut self.l,
                a,
                Side::Lower,
                LltRegularization::default(),
                self.par,
                MemStack::new(&mut buf),
                Default::default(),
            )
            .map_err(|e| faer_err("Cholesky failed (not positive definite)", n, e))?;
        Ok(())
    }

    /// Solves K·x = rhs in place.
    pub fn solve(&self, rhs: &mut [f64]) {
        let n = rhs.len();
        self.solve_many(MatMut::from_column_major_slice_mut(rhs, n, 1));
    }

    /// Solves K·X = B in place for all columns of `rhs` at once (one pass over L per
    /// supernode for the whole block: the triangular solves become matrix–matrix products).
    /// Each column equals its single-column solve up to rounding.
    pub fn solve_many(&self, rhs: MatMut<'_, f64>) {
        let req = self
            .symbolic
            .solve_in_place_scratch::<f64>(rhs.ncols(), self.par);
        let mut buf = MemBuffer::new(req);
        let llt = LltRef::new(&self.symbolic, &self.l);
        llt.solve_in_place_with_conj(Conj::No, rhs, self.par, MemStack::new(&mut buf));
    }
}

/// Morton (Z-order) sort of points in their bounding box, 21 bits per axis: the order of the
/// sphere blocks for locality of assembly and solves (dem.md §15.1).
pub fn morton_order(pos: &[V3]) -> Vec<usize> {
    if pos.is_empty() {
        return Vec::new();
    }
    let mut lo = pos[0];
    let mut hi = pos[0];
    for p in pos {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let ext = (hi - lo).max().max(1e-300);
    let spread = |mut v: u64| {
        v &= 0x1f_ffff;
        v = (v | v << 32) & 0x1f00000000ffff;
        v = (v | v << 16) & 0x1f0000ff0000ff;
        v = (v | v << 8) & 0x100f00f00f00f00f;
        v = (v | v << 4) & 0x10c30c30c30c30c3;
        (v | v << 2) & 0x1249249249249249
    };
    let scale = ((1u64 << 21) - 1) as f64 / ext;
    let mut keys: Vec<(u64, usize)> = pos
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let q = (p - lo) * scale;
            let code = spread(q.x as u64) | spread(q.y as u64) << 1 | spread(q.z as u64) << 2;
            (code, k)
        })
        .collect();
    keys.sort_unstable();
    keys.into_iter().map(|(_, k)| k).collect()
}

/// Parameters of [`nested_dissection_with`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NdParams {
    /// Sets of at most this many spheres are not split further (kept in Morton order).
    pub leaf: usize,
    /// Cut on the axis and side with the smallest separator (three axes, both one-sided
    /// separators) instead of the lower side of the longest axis.
    pub best_cut: bool,
    /// Separator = minimum vertex cover of the cut links (König's theorem on the bipartite
    /// graph of the links across the median plane; never larger than either one-sided
    /// separator).
    pub min_cover: bool,
}

impl Default for NdParams {
    fn default() -> Self {
        NdParams {
            leaf: 64,
            best_cut: false,
            min_cover: false,
        }
    }
}

/// Geometric nested dissection of the block graph (dem.md §14.5: nested dissection beats
/// minimum degree on 3D contact graphs): recursive bisection of the sphere centres at the
/// median of the longest axis; the separator is the set of spheres of the lower half linked to
/// the upper half; order = (lower part, upper part, separator), recursively, blocks below
/// `leaf` spheres kept in Morton order. Returns the elimination order of DOFs (forward
/// permutation: new index → old DOF), the wall DOF last.
pub fn nested_dissection(pos: &[V3], links: &[Link], map: &DofMap, leaf: usize) -> Vec<usize> {
    nested_dissection_with(
        pos,
        links,
        map,
        NdParams {
            leaf,
            ..Default::default()
        },
    )
}

/// [`nested_dissection`] with its parameters.
pub fn nested_dissection_with(
    pos: &[V3],
    links: &[Link],
    map: &DofMap,
    params: NdParams,
) -> Vec<usize> {
    let n = pos.len();
    let mut adj: Vec<Vec<u32>> = vec![Vec::new(); n];
    for l in links {
        if (l.id1 as usize) >= N_WALLS {
            let (a, b) = (l.id1 as usize - N_WALLS, l.id2 as usize - N_WALLS);
            adj[a].push(b as u32);
            adj[b].push(a as u32);
        }
    }
    let mut side = vec![0u8; n];
    let mut order = Vec::with_capacity(n);
    let mut set: Vec<usize> = morton_order(pos);
    let p = NdParams {
        leaf: params.leaf.max(8),
        ..params
    };
    nd_rec(pos, &adj, &mut set, p, &mut side, &mut order);
    let mut fwd = Vec::with_capacity(map.ndof());
    for k in order {
        let d = map.dof(k);
        fwd.extend(d..d + 6);
    }
    if map.wall.is_some() {
        fwd.push(map.wall_dof());
    }
    fwd
}

/// Separators of the median cut of `sorted` (sorted along the cut axis): the spheres of the
/// lower half linked to the upper half, those of the upper half linked to the lower half and
/// (if `cover`) a minimum vertex cover of the cut links, as (lower, upper, cover; the cover
/// empty without `cover`). `mark` is left zeroed.
fn cut_separators(
    adj: &[Vec<u32>],
    sorted: &[usize],
    mark: &mut [u8],
    cover: bool,
) -> (Vec<usize>, Vec<usize>, Vec<usize>) {
    let mid = sorted.len() / 2;
    // 1 = lower half, 2 = upper half (marks are reset before returning).
    for &k in &sorted[..mid] {
        mark[k] = 1;
    }
    for &k in &sorted[mid..] {
        mark[k] = 2;
    }
    let linked =
        |k: usize, other: u8, mark: &[u8]| adj[k].iter().any(|&o| mark[o as usize] == other);
    let lo: Vec<usize> = sorted[..mid]
        .iter()
        .copied()
        .filter(|&k| linked(k, 2, mark))
        .collect();
    let hi: Vec<usize> = sorted[mid..]
        .iter()
        .copied()
        .filter(|&k| linked(k, 1, mark))
        .collect();
    let cov = if cover {
        min_vertex_cover(adj, &lo, &hi, mark)
    } else {
        Vec::new()
    };
    for &k in sorted {
        mark[k] = 0;
    }
    (lo, hi, cov)
}

/// Minimum vertex cover of the links between `left` (marked 1) and `right` (marked 2):
/// maximum matching by augmenting paths (Kuhn), then König's construction — with Z the
/// vertices reachable from unmatched left vertices by alternating paths, the cover is
/// (left \ Z) ∪ (right ∩ Z). Returned in the order left then right.
fn min_vertex_cover(adj: &[Vec<u32>], left: &[usize], right: &[usize], mark: &[u8]) -> Vec<usize> {
    use std::collections::HashMap;
    let ridx: HashMap<usize, usize> = right.iter().enumerate().map(|(i, &k)| (k, i)).collect();
    // Cut links of every left vertex, as right indices.
    let nbr: Vec<Vec<usize>> = left
        .iter()
        .map(|&k| {
            adj[k]
                .iter()
                .filter(|&&o| mark[o as usize] == 2)
                .filter_map(|&o| ridx.get(&(o as usize)).copied())
                .collect()
        })
        .collect();
    const FREE: usize = usize::MAX;
    let mut match_l = vec![FREE; left.len()];
    let mut match_r = vec![FREE; right.len()];
    let mut seen = vec![0usize; right.len()];
    let mut stamp = 0;
    for u in 0..left.len() {
        stamp += 1;
        // Iterative DFS for an augmenting path from u: stack of (left vertex, next link).
        let mut stack: Vec<(usize, usize)> = vec![(u, 0)];
        let mut found = None;
        while let Some(&mut (v, ref mut i)) = stack.last_mut() {
            if *i >= nbr[v].len() {
                stack.pop();
                continue;
            }
            let r = nbr[v][*i];
            *i += 1;
            if seen[r] == stamp {
                continue;
            }
            seen[r] = stamp;
            if match_r[r] == FREE {
                found = Some(r);
                break;
            }
            stack.push((match_r[r], 0));
        }
        if let Some(mut r) = found {
            // Flip the path: every left vertex on the stack takes the right vertex it reached.
            while let Some((v, _)) = stack.pop() {
                let next = match_l[v];
                match_l[v] = r;
                match_r[r] = v;
                r = next;
            }
        }
    }
    // Z: alternating reachability from the unmatched left vertices.
    let mut zl = vec![false; left.len()];
    let mut zr = vec![false; right.len()];
    let mut queue: Vec<usize> = (0..left.len()).filter(|&u| match_l[u] == FREE).collect();
    for &u in &queue {
        zl[u] = true;
    }
    while let Some(u) = queue.pop() {
        for &r in &nbr[u] {
            if !zr[r] {
                zr[r] = true;
                let m = match_r[r];
                if m != FREE && !zl[m] {
                    zl[m] = true;
                    queue.push(m);
                }
            }
        }
    }
    let mut out: Vec<usize> = (0..left.len())
        .filter(|&u| !zl[u])
        .map(|u| left[u])
        .collect();
    out.extend((0..right.len()).filter(|&r| zr[r]).map(|r| right[r]));
    out
}

fn nd_rec(
    pos: &[V3],
    adj: &[Vec<u32>],
    set: &mut [usize],
    params: NdParams,
    mark: &mut [u8],
    out: &mut Vec<usize>,
) {
    if set.len() <= params.leaf {
        out.extend_from_slice(set);
        return;
    }
    let mut lo = pos[set[0]];
    let mut hi = lo;
    for &k in set.iter() {
        lo = lo.inf(&pos[k]);
        hi = hi.sup(&pos[k]);
    }
    let ext = hi - lo;
    let longest = if ext.x >= ext.y && ext.x >= ext.z {
        0
    } else if ext.y >= ext.z {
        1
    } else {
        2
    };
    let sort_on = |ax: usize, v: &mut [usize]| {
        v.sort_by(|&a, &b| pos[a][ax].total_cmp(&pos[b][ax]).then(a.cmp(&b)))
    };
    let mid = set.len() / 2;
    // Separator of the chosen cut; `set` left sorted along its axis.
    let pick = |(lo, hi, cov): (Vec<usize>, Vec<usize>, Vec<usize>)| {
        if params.min_cover {
            cov
        } else if params.best_cut && hi.len() < lo.len() {
            hi
        } else {
            lo
        }
    };
    let sep = if params.best_cut {
        let mut best: Option<(Vec<usize>, Vec<usize>)> = None;
        for ax in [longest, (longest + 1) % 3, (longest + 2) % 3] {
            let mut cand = set.to_vec();
            sort_on(ax, &mut cand);
            let s = pick(cut_separators(adj, &cand, mark, params.min_cover));
            if best.as_ref().is_none_or(|b| s.len() < b.0.len()) {
                best = Some((s, cand));
            }
        }
        let (s, cand) = best.expect("three candidate cuts");
        set.copy_from_slice(&cand);
        s
    } else {
        sort_on(longest, set);
        pick(cut_separators(adj, set, mark, params.min_cover))
    };
    for &k in &sep {
        mark[k] = 1;
    }
    let rest = |part: &[usize], mark: &[u8]| -> Vec<usize> {
        part.iter().copied().filter(|&k| mark[k] == 0).collect()
    };
    let mut a = rest(&set[..mid], mark);
    let mut b = rest(&set[mid..], mark);
    for &k in &sep {
        mark[k] = 0;
    }
    nd_rec(pos, adj, &mut a, params, mark, out);
    nd_rec(pos, adj, &mut b, params, mark, out);
    out.extend_from_slice(&sep);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Tiny deterministic generator (xorshift) for random bipartite graphs.
    fn xorshift(s: &mut u64) -> u64 {
        *s ^= *s << 13;
        *s ^= *s >> 7;
        *s ^= *s << 17;
        *s
    }

    /// König cover: covers every cut link and is as small as the smallest cover found by
    /// exhaustive search (random bipartite graphs of up to 6 + 6 vertices).
    #[test]
    fn min_vertex_cover_is_a_minimum_cover() {
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..200 {
            let nl = 1 + (xorshift(&mut seed) % 6) as usize;
            let nr = 1 + (xorshift(&mut seed) % 6) as usize;
            let n = nl + nr;
            let mut adj: Vec<Vec<u32>> = vec![Vec::new(); n];
            let mut edges = Vec::new();
            for a in 0..nl {
                for b in nl..n {
                    if xorshift(&mut seed).is_multiple_of(3) {
                        adj[a].push(b as u32);
                        adj[b].push(a as u32);
                        edges.push((a, b));
                    }
                }
            }
            let mark: Vec<u8> = (0..n).map(|k| if k < nl { 1 } else { 2 }).collect();
            let left: Vec<usize> = (0..nl).filter(|&k| !adj[k].is_empty()).collect();
            let right: Vec<usize> = (nl..n).filter(|&k| !adj[k].is_empty()).collect();
            let cover = min_vertex_cover(&adj, &left, &right, &mark);
            let inc: Vec<bool> = (0..n).map(|k| cover.contains(&k)).collect();
            assert!(
                edges.iter().all(|&(a, b)| inc[a] || inc[b]),
                "not a cover: {cover:?} of {edges:?}"
            );
            let best = (0u32..1 << n)
                .filter(|m| {
                    edges
                        .iter()
                        .all(|&(a, b)| m >> a & 1 == 1 || m >> b & 1 == 1)
                })
                .map(|m| m.count_ones() as usize)
                .min()
                .unwrap_or(0);
            assert_eq!(cover.len(), best, "cover {cover:?} of {edges:?}");
        }
    }

    /// Points on a 12×9×7 lattice linked to their lattice neighbours, the top layer to the
    /// stress wall: every nested-dissection variant is a permutation of the DOFs with the
    /// wall DOF last, and its Cholesky fill is below that of the natural (lexicographic) order.
    #[test]
    fn nested_dissection_is_a_permutation_and_reduces_fill() {
        let (nx, ny, nz) = (12usize, 9usize, 7usize);
        let mut sp = super::super::state::Spheres::default();
        let idx = |i: usize, j: usize, k: usize| (i * ny + j) * nz + k;
        for i in 0..nx {
            for j in 0..ny {
                for k in 0..nz {
                    sp.push(V3::new(i as f64, j as f64, k as f64), 0.5, 1.0);
                }
            }
        }
        let mut links = Vec::new();
        let link = |a: usize, b: usize| Link {
            id1: (a + N_WALLS) as u32,
            id2: (b + N_WALLS) as u32,
            normal: V3::x(),
            arm1: 0.5,
            arm2: 0.5,
        };
        for i in 0..nx {
            for j in 0..ny {
                for k in 0..nz {
                    let a = idx(i, j, k);
                    if i + 1 < nx {
                        links.push(link(a, idx(i + 1, j, k)));
                    }
                    if j + 1 < ny {
                        links.push(link(a, idx(i, j + 1, k)));
                    }
                    if k + 1 < nz {
                        links.push(link(a, idx(i, j, k + 1)));
                    }
                    if j + 1 == ny {
                        // the top layer touches the stress wall (3)
                        links.push(Link {
                            id1: 3,
                            ..link(0, a)
                        });
                    }
                }
            }
        }
        let map = DofMap::new(&sp, Some(3), None);
        let pattern = Pattern::new(&links, &map);
        let natural: Vec<usize> = (0..map.ndof()).collect();
        let l_nat = Factor::analyse(&pattern, Some(&natural), Par::Seq)
            .unwrap()
            .len_l();
        for (leaf, best_cut, min_cover) in [(8, false, false), (16, true, false), (16, true, true)]
        {
            let p = NdParams {
                leaf,
                best_cut,
                min_cover,
            };
            let fwd = nested_dissection_with(&sp.pos, &links, &map, p);
            let mut seen = vec![false; map.ndof()];
            for &d in &fwd {
                assert!(!seen[d], "{p:?}: DOF {d} twice");
                seen[d] = true;
            }
            assert!(seen.iter().all(|&s| s), "{p:?}: not all DOFs");
            assert_eq!(*fwd.last().unwrap(), map.wall_dof());
            let l_nd = Factor::analyse(&pattern, Some(&fwd), Par::Seq)
                .unwrap()
                .len_l();
            assert!(l_nd < l_nat, "{p:?}: nnz(L) {l_nd} vs natural {l_nat}");
        }
    }
}
