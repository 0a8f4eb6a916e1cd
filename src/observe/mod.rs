//! Observables of a drainage run from (network, events, schedule) (ARCHITECTURE.md §6):
//! the saturation / penetration-depth curve ([`curve()`]), layer profiles ([`layers()`]),
//! subdomain statistics ([`subdomains()`]), trapped clusters ([`trapped_clusters`]) and a
//! legacy-VTK export of pore states ([`vtk::write_vtk`]). All tables are struct-of-arrays
//! (`Vec` columns) in a fixed, deterministic row order.
//!
//! Which pores count in a saturation (YADE `getSaturation(isSideBoundaryIncluded)`,
//! yade-2pfv.md §1.6, §5; thesis §3.2.2): reservoir pores never; side pores (any lateral wall
//! vertex) only when asked, and never in `Side::Closed` mode (inert). Saturations are W
//! saturations Σ V_W / Σ V with V = pore (void) volume. Positions are power centres.

pub mod clusters;
pub mod curve;
pub mod layers;
pub mod subdomains;
pub mod vtk;

pub use clusters::{trapped_clusters, TrappedClusters};
pub use curve::{curve, Curve};
pub use layers::{layers, LayerOptions, Layers};
pub use subdomains::{lattice_centers, subdomains, Shape, Subdomain, Subdomains};

use crate::drainage::{DrainageError, Events, Side};
use crate::network::{PoreClass, PoreNetwork};

/// Whether pore `p` counts in a saturation.
pub(crate) fn counted(
    network: &PoreNetwork,
    events: &Events,
    p: usize,
    include_side: bool,
) -> bool {
    match network.pore_class[p] {
        PoreClass::Interior => true,
        PoreClass::Side => include_side && events.side != Side::Closed,
        PoreClass::WReservoir | PoreClass::NwReservoir => false,
    }
}

pub(crate) fn check(network: &PoreNetwork, events: &Events) -> Result<(), DrainageError> {
    let n = network.n_pores();
    for len in [
        events.invaded_at.len(),
        events.trapped_at.len(),
        network.pore_class.len(),
        network.pore_volume.len(),
        network.pore_center.len(),
    ] {
        if len != n {
            return Err(DrainageError::EventsMismatch {
                events: len,
                network: n,
            });
        }
    }
    Ok(())
}

/// First schedule step at which an event recorded at `at` has happened (`len` if never):
/// PerStep `at <= pc_k`, Continuous `at < pc_k` ([`Events::happened`]). Built once per call
/// of an observable; [`StepIndex::step`] is the exact `partition_point` of the schedule, found
/// by a walk from a guess read off a uniform table over the schedule's range (O(1) per pore
/// for evenly spaced schedules instead of a binary search).
pub(crate) struct StepIndex<'a> {
    pc: &'a [f64],
    strict: bool,
    lo: f64,
    scale: f64,
    guess: Vec<u32>,
}

impl<'a> StepIndex<'a> {
    pub fn new(events: &'a Events) -> Self {
        let pc = &events.schedule.pc[..];
        let strict = events.cascade == crate::drainage::Cascade::Continuous;
        let (lo, hi) = match (pc.first(), pc.last()) {
            (Some(&a), Some(&b)) => (a, b),
            _ => (0.0, 0.0),
        };
        let cells = 2 * pc.len() + 1;
        let span = hi - lo;
        let scale = if span > 0.0 && span.is_finite() {
            cells as f64 / span
        } else {
            0.0
        };
        let mut idx = Self {
            pc,
            strict,
            lo,
            scale,
            guess: Vec::new(),
        };
        let mut guess = Vec::with_capacity(cells + 1);
        let mut i = 0usize;
        for c in 0..=cells {
            // Any guess is correct (the walk is exact); this one is the partition point of the
            // cell's lower edge.
            let edge = if scale > 0.0 {
                lo + c as f64 / scale
            } else {
                lo
            };
            while i < pc.len() && idx.before(pc[i], edge) {
                i += 1;
            }
            guess.push(i as u32);
        }
        idx.guess = guess;
        idx
    }
    /// Whether step value `x` comes before an event at `at` (the event has not happened).
    #[inline]
    fn before(&self, x: f64, at: f64) -> bool {
        if self.strict {
            x <= at
        } else {
            x < at
        }
    }
    /// [`first_step`] of an event at `at`.
    #[inline]
    pub fn step(&self, at: f64) -> u32 {
        let k = self.pc.len();
        if at.is_nan() || at == f64::NEG_INFINITY {
            return 0; // no schedule value precedes it
        }
        if at == f64::INFINITY {
            return k as u32; // every finite value precedes it
        }
        let f = (at - self.lo) * self.scale;
        let c = if f > 0.0 {
            (f as usize).min(self.guess.len() - 1)
        } else {
            0
        };
        let mut i = self.guess[c] as usize;
        while i > 0 && !self.before(self.pc[i - 1], at) {
            i -= 1;
        }
        while i < k && self.before(self.pc[i], at) {
            i += 1;
        }
        i as u32
    }
}

/// Per schedule step, the number of members whose event has happened and the total weight of
/// those whose event has **not** happened (so a fully drained set has exactly 0): a histogram
/// over first steps (members added in pore order, so sums are deterministic), then prefix /
/// suffix sums over steps. O(m + K).
pub(crate) struct StepSums {
    count: Vec<usize>,
    /// Histogram, then (after [`StepSums::finish`]) `rest[k]` = weight of the members whose
    /// event has not happened at step k.
    rest: Vec<f64>,
    total: f64,
}

impl StepSums {
    /// Empty sums over a schedule of `k` steps.
    pub fn new(k: usize) -> Self {
        Self {
            count: vec![0; k + 1],
            rest: vec![0.0; k + 1],
            total: 0.0,
        }
    }
    /// Add a member whose event happens first at step `s` (`k` = never), of weight `w`.
    #[inline]
    pub fn add(&mut self, s: u32, w: f64) {
        self.count[s as usize] += 1;
        self.rest[s as usize] += w;
        self.total += w;
    }
    /// Turn the histograms into prefix counts / suffix weights.
    pub fn finish(mut self) -> Self {
        let k = self.count.len() - 1;
        for i in 1..=k {
            self.count[i] += self.count[i - 1];
        }
        let sum = std::mem::take(&mut self.rest);
        let mut rest = vec![0.0f64; k + 1];
        for i in (0..k).rev() {
            rest[i] = rest[i + 1] + sum[i + 1];
        }
        self.rest = rest;
        self
    }
    /// (count of happened, weight of not happened) at schedule step `k`.
    pub fn at(&self, k: usize) -> (usize, f64) {
        (self.count[k], self.rest[k])
    }
    pub fn total(&self) -> f64 {
        self.total
    }
}

/// Suffix sums of a weight histogram over steps `0..=k` (`hist[s]` = weight of the members
/// first happening at step s): `rest[i]` = Σ_{s > i} hist[s], the same recurrence as
/// [`StepSums::finish`].
pub(crate) fn suffix_rest(hist: &[f64]) -> Vec<f64> {
    let k = hist.len() - 1;
    let mut rest = vec![0.0f64; k + 1];
    for i in (0..k).rev() {
        rest[i] = rest[i + 1] + hist[i + 1];
    }
    rest
}

/// W saturation of a pore set from its total volume and W volume (NaN if empty).
pub(crate) fn saturation(total: f64, w: f64) -> f64 {
    if total > 0.0 {
        w / total
    } else {
        f64::NAN
    }
}
