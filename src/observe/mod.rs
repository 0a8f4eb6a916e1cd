//! Observables of a drainage run from (network, events, schedule) (BENCHMARKS.md design record §6):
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

use crate::drainage::{DrainageError, Events, Side, StepLookup};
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
/// PerStep `at <= pc_k`, Continuous `at < pc_k` ([`Events::happened`]), by a
/// [`StepLookup`] (exact `partition_point`, O(1) per pore for evenly spaced schedules).
pub(crate) struct StepIndex<'a>(StepLookup<'a>);

impl<'a> StepIndex<'a> {
    pub fn new(events: &'a Events) -> Self {
        // The event has not happened at pc_k while pc_k < at (PerStep) / pc_k <= at
        // (Continuous).
        let inclusive = events.cascade == crate::drainage::Cascade::Continuous;
        Self(StepLookup::new(&events.schedule.pc, inclusive))
    }
    /// First step at which an event at `at` has happened.
    #[inline]
    pub fn step(&self, at: f64) -> u32 {
        self.0.count(at)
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
