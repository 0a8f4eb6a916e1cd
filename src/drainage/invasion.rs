//! Bottleneck (minimax) invasion from the NW reservoir: Prim's algorithm, i.e. Dijkstra with
//! `max` instead of `+` (survey.md §4.1). The pop order is the pore-by-pore invasion-percolation
//! order (always the accessible throat of smallest p_e; ties by lowest pore id), and the running
//! maximum of the popped keys is each pore's bottleneck entry pressure: the smallest pc at which
//! a path of throats with p_e ≤ pc joins it to the NW reservoir. O((n + t) log t).

use super::graph::Csr;
use super::trapping::LinkForest;
use crate::network::PoreClass;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Invasion order and bottleneck pressures (no trapping).
#[derive(Debug, Clone, Default)]
pub struct Invasion {
    /// Invadable pores reachable from the NW reservoir, in invasion-percolation order.
    pub order: Vec<u32>,
    /// Bottleneck entry pressure per pore (+∞ if unreachable, −∞ for NW-reservoir pores).
    pub bottleneck: Vec<f64>,
}

#[derive(Clone, Copy, Debug)]
struct Key(f64, u32);

impl PartialEq for Key {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Key {}
impl PartialOrd for Key {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Key {
    // Reversed so that BinaryHeap (a max-heap) pops the smallest (p_e, pore).
    fn cmp(&self, other: &Self) -> Ordering {
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}

/// Prim from every NW-reservoir pore over `invade` (edges only lead into invadable pores).
/// `invade` keys are entry thresholds (+∞ = closed).
pub fn bottleneck_order(invade: &Csr<f64>, class: &[PoreClass], n: usize) -> Invasion {
    let mut bottleneck = vec![f64::INFINITY; n];
    let mut done = vec![false; n];
    let mut heap = BinaryHeap::new();
    for p in 0..n {
        if class[p] == PoreClass::NwReservoir {
            bottleneck[p] = f64::NEG_INFINITY;
            done[p] = true;
        }
    }
    for p in 0..n {
        if done[p] {
            for &(q, pe) in invade.of(p) {
                if !done[q as usize] && pe < f64::INFINITY {
                    heap.push(Key(pe, q));
                }
            }
        }
    }
    let mut order = Vec::new();
    let mut running = f64::NEG_INFINITY;
    while let Some(Key(pe, q)) = heap.pop() {
        let qi = q as usize;
        if done[qi] {
            continue;
        }
        done[qi] = true;
        running = running.max(pe);
        bottleneck[qi] = running;
        order.push(q);
        for &(r, pe_r) in invade.of(qi) {
            if !done[r as usize] && pe_r < f64::INFINITY {
                heap.push(Key(pe_r, r));
            }
        }
    }
    Invasion { order, bottleneck }
}

/// Per-step invasion (no trapping) by a bucket queue over the schedule (Dial's algorithm with
/// `max`): `invade` keys are throat steps s(t) = first k with pc_k > threshold (strict, as
/// YADE; `k_max` = closed). Since s is monotone, a pore's first invasion step is the minimax of
/// s over paths, i.e. s(bottleneck). O(n + t + K). Returns the step per pore (`k_max` = never;
/// 0 for NW-reservoir pores).
pub fn step_levels(invade: &Csr<u32>, class: &[PoreClass], k_max: usize) -> Vec<u32> {
    let n = class.len();
    let never = k_max as u32;
    let mut level = vec![never; n];
    let mut done = vec![false; n];
    let mut buckets: Vec<Vec<u32>> = vec![Vec::new(); k_max];
    for p in 0..n {
        if class[p] == PoreClass::NwReservoir {
            level[p] = 0;
            done[p] = true;
        }
    }
    let push_edges = |p: usize, cur: u32, buckets: &mut Vec<Vec<u32>>, done: &[bool]| {
        for &(q, s) in invade.of(p) {
            if s < never && !done[q as usize] {
                buckets[s.max(cur) as usize].push(q);
            }
        }
    };
    for p in 0..n {
        if done[p] {
            push_edges(p, 0, &mut buckets, &done);
        }
    }
    for k in 0..k_max {
        while let Some(q) = buckets[k].pop() {
            let qi = q as usize;
            if done[qi] {
                continue;
            }
            done[qi] = true;
            level[qi] = k as u32;
            push_edges(qi, k as u32, &mut buckets, &done);
        }
    }
    level
}

/// [`step_levels`] for symmetric keys (per-step cascade, no pore-body criterion), from the
/// throats grouped by step (`graph::step_edges`): Kruskal's algorithm in ascending
/// step with the NW reservoir pores linked from the start, so a pore's first invasion step is
/// the step of the union that joins it to the NW phase (the minimax path step, as the bucket
/// queue computes it). O(n α(n) + t) and sequential over the throats. Returns the step per
/// pore (`k_max` = never; 0 for NW-reservoir pores).
pub fn step_levels_by_edges(
    by_step: &[Vec<[u32; 2]>],
    class: &[PoreClass],
    k_max: usize,
) -> Vec<u32> {
    let n = class.len();
    let never = k_max as u32;
    let mut level = vec![never; n];
    let mut forest = LinkForest::new(n);
    for (p, c) in class.iter().enumerate() {
        if *c == PoreClass::NwReservoir {
            level[p] = 0;
            forest.link(p as u32);
        }
    }
    for (k, edges) in by_step.iter().enumerate() {
        for &[a, b] in edges {
            // Both already NW (linked components behave as one): nothing can change.
            if !(forest.is_linked(a) && forest.is_linked(b)) {
                forest.union(a, b, k as u32, &mut level);
            }
        }
    }
    level
}

#[cfg(test)]
mod tests {
    use super::super::graph::{self, Graphs, Roles};
    use super::super::{schedule::StepLookup, Side};
    use super::*;
    use crate::network::PoreNetwork;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Random graph: mixed pore classes and wall flags, multi-edges and self-loops, entry
    /// pressures with ties, NaN and +∞.
    fn random_network(rng: &mut ChaCha8Rng, n: usize, t: usize) -> PoreNetwork {
        let mut net = PoreNetwork::default();
        for _ in 0..n {
            let class = match rng.random_range(0..10) {
                0 => PoreClass::NwReservoir,
                1 => PoreClass::WReservoir,
                2 | 3 => PoreClass::Side,
                _ => PoreClass::Interior,
            };
            net.pore_class.push(class);
            net.pore_walls.push(if class == PoreClass::Interior {
                0
            } else {
                rng.random_range(1..64)
            });
            net.pore_volume.push(1.0);
            net.pore_center.push([0.0; 3]);
            net.pore_vertices.push([0; 4]);
        }
        for _ in 0..t {
            let (a, b) = (rng.random_range(0..n as u32), rng.random_range(0..n as u32));
            let pe = match rng.random_range(0..20) {
                0 => f64::NAN,
                1 => f64::INFINITY,
                2 => 5.0, // exactly a schedule value
                _ => rng.random_range(0.0..12.0_f64).round() * 0.5,
            };
            net.throat_pores.push([a, b]);
            net.throat_entry_pressure.push(pe);
        }
        net
    }

    /// The Kruskal path (symmetric keys) equals the bucket-queue invasion of the directed
    /// graph, pore for pore, in every side mode.
    #[test]
    fn kruskal_levels_equal_bucket_queue_levels() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let pc: Vec<f64> = (0..=10).map(|k| k as f64).collect();
        let step_of = StepLookup::new(&pc, true);
        let key = |x: f64| step_of.count(x);
        let k_max = pc.len();
        for case in 0..60 {
            let (n, t) = (rng.random_range(2..80), rng.random_range(0..200));
            let net = random_network(&mut rng, n, t);
            for side in [Side::Open, Side::Closed, Side::ClosedThroats] {
                let g: Graphs<u32> = Graphs::build(&net, side, None, k_max as u32, key).unwrap();
                let want = step_levels(&g.adj, &net.pore_class, k_max);
                let roles = Roles::new(&net, side);
                let by_step = graph::step_edges(&net, side, &roles, k_max as u32, key);
                let got = step_levels_by_edges(&by_step, &net.pore_class, k_max);
                assert_eq!(got, want, "case {case}, {side:?}");
            }
        }
    }
}
