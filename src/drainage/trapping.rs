//! Trapping by the reverse-order disjoint-set method (Masson 2016; survey.md §4.1).
//!
//! Drainage only removes pores from the W phase, so "level" ℓ (a state of the drainage, ℓ = 0
//! the initial one) has W set S_ℓ = {p : `add_level[p]` ≥ ℓ}, shrinking with ℓ. Walking ℓ from
//! the top down, the W throats present at ℓ (both pores in S_ℓ, i.e. from level
//! min(add_level) down) are unioned; the W reservoir is one extra node, joined by each
//! W-reservoir pore from its own level. The W component of p at level ℓ contains the reservoir
//! for every ℓ up to some highest level c(p) and never above it (components only grow
//! downwards), so p is trapped from level c(p)+1 on. When a component first joins the
//! reservoir all its members get c = ℓ by walking its member list; each pore is walked once:
//! O(n α(n) + t) after a counting sort of the throats by level. c(p) depends only on the
//! components at each level, not on the order of the unions inside a level.

/// `add_level` of a pore that is never part of the W graph.
pub const ABSENT: u32 = u32::MAX;
/// `c(p)` of a pore whose W component never contains the reservoir.
pub const NEVER: u32 = u32::MAX;

const LINKED: u8 = 0x80;

/// Disjoint-set forest whose components are "linked" (to a reservoir) or not, with the member
/// list of every unlinked component (circular, so that two lists splice in O(1)).
pub(crate) struct LinkForest {
    parent: Vec<u32>,
    /// Per root: rank (low 7 bits) and [`LINKED`].
    flags: Vec<u8>,
    /// Circular member lists of unlinked components.
    next: Vec<u32>,
    /// Bit per node: its component is linked (a bitset, small enough to stay in cache for the
    /// per-union check).
    joined: Vec<u64>,
}

impl LinkForest {
    pub fn new(n: usize) -> Self {
        Self {
            parent: (0..n as u32).collect(),
            flags: vec![0; n],
            next: (0..n as u32).collect(),
            joined: vec![0; n.div_ceil(64)],
        }
    }
    /// Whether `x`'s component is linked.
    #[inline]
    pub fn is_linked(&self, x: u32) -> bool {
        self.joined[x as usize / 64] >> (x % 64) & 1 != 0
    }
    #[inline]
    fn mark(&mut self, x: u32) {
        self.joined[x as usize / 64] |= 1 << (x % 64);
    }
    /// Mark singleton `x` as linked from the start.
    pub fn link(&mut self, x: u32) {
        self.flags[x as usize] |= LINKED;
        self.mark(x);
    }
    #[inline]
    fn find(&mut self, mut x: u32) -> u32 {
        loop {
            let p = self.parent[x as usize];
            if p == x {
                return x;
            }
            let g = self.parent[p as usize];
            self.parent[x as usize] = g; // path halving
            x = g;
        }
    }
    /// Union at `level`; members of an unlinked component joining a linked one get
    /// `out[m] = level`.
    #[inline]
    pub fn union(&mut self, a: u32, b: u32, level: u32, out: &mut [u32]) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra == rb {
            return;
        }
        let (fa, fb) = (self.flags[ra as usize], self.flags[rb as usize]);
        let (la, lb) = (fa & LINKED != 0, fb & LINKED != 0);
        if la != lb {
            let start = if la { rb } else { ra };
            let mut m = start;
            loop {
                if let Some(o) = out.get_mut(m as usize) {
                    *o = level;
                }
                self.mark(m);
                m = self.next[m as usize];
                if m == start {
                    break;
                }
            }
        } else if !la {
            // Both unlinked: splice the two circular lists.
            self.next.swap(ra as usize, rb as usize);
        }
        let (rank_a, rank_b) = (fa & !LINKED, fb & !LINKED);
        let (hi, lo, rank) = if rank_a >= rank_b {
            (ra, rb, rank_a + u8::from(rank_a == rank_b))
        } else {
            (rb, ra, rank_b)
        };
        self.parent[lo as usize] = hi;
        self.flags[hi as usize] = rank | if la || lb { LINKED } else { 0 };
    }
}

/// W connectivity: every throat between two pores of the W graph (`add_level` not
/// [`ABSENT`]). For every pore, the highest level at which its W component contains the
/// reservoir ([`NEVER`] if none; meaningless for [`ABSENT`] pores). Pores with `add_level`
/// above `top` are treated as present from `top`.
pub fn last_connected_level(
    throats: &[[u32; 2]],
    add_level: &[u32],
    w_reservoir: &[bool],
    top: usize,
) -> Vec<u32> {
    let n = add_level.len();
    let lvl = |p: u32| (add_level[p as usize] as usize).min(top);
    // Unions bucketed by level (counting sort; throat order, then reservoir links, inside a
    // level): a throat is present from min(level of its pores), a W-reservoir pore links to
    // the reservoir node n from its own level.
    let res = n as u32;
    let mut start = vec![0u32; top + 2];
    let mut level_of = Vec::with_capacity(throats.len());
    for &[a, b] in throats {
        let l = if a == b || add_level[a as usize] == ABSENT || add_level[b as usize] == ABSENT {
            u32::MAX
        } else {
            let l = lvl(a).min(lvl(b));
            start[l + 1] += 1;
            l as u32
        };
        level_of.push(l);
    }
    for p in 0..n {
        if w_reservoir[p] && add_level[p] != ABSENT {
            start[lvl(p as u32) + 1] += 1;
        }
    }
    for l in 0..=top {
        start[l + 1] += start[l];
    }
    let mut fill = start.clone();
    let mut unions = vec![[0u32; 2]; start[top + 1] as usize];
    for (&l, &ab) in level_of.iter().zip(throats) {
        if l != u32::MAX {
            unions[fill[l as usize] as usize] = ab;
            fill[l as usize] += 1;
        }
    }
    drop(level_of);
    for p in 0..n {
        if w_reservoir[p] && add_level[p] != ABSENT {
            let l = lvl(p as u32);
            unions[fill[l] as usize] = [p as u32, res];
            fill[l] += 1;
        }
    }
    let mut forest = LinkForest::new(n + 1);
    forest.link(res);
    let mut conn = vec![NEVER; n];
    for l in (0..=top).rev() {
        for &[a, b] in &unions[start[l] as usize..start[l + 1] as usize] {
            // Both already joined to the reservoir: nothing can change.
            if !(forest.is_linked(a) && forest.is_linked(b)) {
                forest.union(a, b, l as u32, &mut conn);
            }
        }
    }
    conn
}
