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
/// throats grouped by step ([`super::graph::step_edges`]): Kruskal's algorithm in ascending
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
