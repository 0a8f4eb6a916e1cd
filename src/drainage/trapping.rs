//! Trapping by the reverse-order disjoint-set method (Masson 2016; survey.md §4.1).
//!
//! Drainage only removes pores from the W phase, so "level" ℓ (a state of the drainage, ℓ = 0
//! the initial one) has W set S_ℓ = {p : add_level[p] ≥ ℓ}, shrinking with ℓ. Walking ℓ from
//! the top down, pores are *added* back and unioned with present neighbours; the W reservoir is
//! one extra node. The W component of p at level ℓ contains the reservoir for every ℓ up to
//! some highest level c(p) and never above it (components only grow downwards), so p is
//! trapped from level c(p)+1 on. When a component first joins the reservoir all its members
//! get c = ℓ by walking its member list; each pore is walked once: O(n α(n)).

use super::graph::Csr;

/// `add_level` of a pore that is never part of the W graph.
pub const ABSENT: u32 = u32::MAX;
/// `c(p)` of a pore whose W component never contains the reservoir.
pub const NEVER: u32 = u32::MAX;

struct Dsu {
    parent: Vec<u32>,
    rank: Vec<u8>,
    /// Per root: component contains the reservoir.
    linked: Vec<bool>,
    /// Member lists of unlinked components (singly linked, `u32::MAX` ends).
    next: Vec<u32>,
    tail: Vec<u32>,
}

impl Dsu {
    fn new(n: usize) -> Self {
        Self {
            parent: (0..n as u32).collect(),
            rank: vec![0; n],
            linked: vec![false; n],
            next: vec![u32::MAX; n],
            tail: (0..n as u32).collect(),
        }
    }
    fn find(&mut self, mut x: u32) -> u32 {
        while self.parent[x as usize] != x {
            let g = self.parent[self.parent[x as usize] as usize];
            self.parent[x as usize] = g; // path halving
            x = g;
        }
        x
    }
    /// Union at `level`; members of an unlinked component joining a linked one get `level`.
    fn union(&mut self, a: u32, b: u32, level: u32, conn: &mut [u32]) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra == rb {
            return;
        }
        let (la, lb) = (self.linked[ra as usize], self.linked[rb as usize]);
        if la != lb {
            let mut m = if la { rb } else { ra };
            // Walk the unlinked list (the head is its root's list start: the root itself is
            // always the head, see `merge_lists`).
            while m != u32::MAX {
                if (m as usize) < conn.len() {
                    conn[m as usize] = level;
                }
                m = self.next[m as usize];
            }
        }
        let (hi, lo) = if self.rank[ra as usize] >= self.rank[rb as usize] {
            (ra, rb)
        } else {
            (rb, ra)
        };
        if self.rank[hi as usize] == self.rank[lo as usize] {
            self.rank[hi as usize] += 1;
        }
        self.parent[lo as usize] = hi;
        if !la && !lb {
            // Concatenate lo's list after hi's (hi stays the head).
            let t = self.tail[hi as usize];
            self.next[t as usize] = lo;
            self.tail[hi as usize] = self.tail[lo as usize];
        }
        self.linked[hi as usize] = la || lb;
    }
}

/// W connectivity: the entries of `adj` between two `w_member` pores.
/// For every pore, the highest level at which its W component contains the reservoir
/// ([`NEVER`] if none; meaningless for [`ABSENT`] pores). Pores with `add_level` above `top`
/// are treated as present from `top`.
#[allow(clippy::needless_range_loop)] // several per-pore columns indexed together
pub fn last_connected_level<T: Copy>(
    adj: &Csr<T>,
    w_member: &[bool],
    add_level: &[u32],
    w_reservoir: &[bool],
    top: usize,
) -> Vec<u32> {
    let n = add_level.len();
    let res = n as u32; // the reservoir node
    let mut dsu = Dsu::new(n + 1);
    dsu.linked[n] = true;
    let mut conn = vec![NEVER; n];
    // Bucket pores by level (counting sort, ascending pore id inside a level).
    let lvl = |p: usize| (add_level[p] as usize).min(top);
    let mut start = vec![0usize; top + 2];
    for p in 0..n {
        if add_level[p] != ABSENT {
            start[lvl(p) + 1] += 1;
        }
    }
    for l in 0..=top {
        start[l + 1] += start[l];
    }
    let mut fill = start.clone();
    let mut by_level = vec![0u32; start[top + 1]];
    for p in 0..n {
        if add_level[p] != ABSENT {
            let l = lvl(p);
            by_level[fill[l]] = p as u32;
            fill[l] += 1;
        }
    }
    let mut present = vec![false; n];
    for l in (0..=top).rev() {
        for &p in &by_level[start[l]..start[l + 1]] {
            let pi = p as usize;
            present[pi] = true;
            if w_reservoir[pi] {
                dsu.union(p, res, l as u32, &mut conn);
            }
            for &(q, _) in adj.of(pi) {
                if present[q as usize] && w_member[q as usize] {
                    dsu.union(p, q, l as u32, &mut conn);
                }
            }
        }
    }
    conn
}
