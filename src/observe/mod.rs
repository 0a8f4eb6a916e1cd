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
/// PerStep `at <= pc_k`, Continuous `at < pc_k` ([`Events::happened`]).
#[inline]
pub(crate) fn first_step(events: &Events, at: f64) -> usize {
    let pc = &events.schedule.pc;
    match events.cascade {
        crate::drainage::Cascade::PerStep => pc.partition_point(|&x| x < at),
        crate::drainage::Cascade::Continuous => pc.partition_point(|&x| x <= at),
    }
}

/// [`first_step`] of every pore's event.
pub(crate) fn steps_of(events: &Events, at: &[f64]) -> Vec<u32> {
    at.iter().map(|&a| first_step(events, a) as u32).collect()
}

/// Per schedule step, the number of members whose event has happened and the total weight of
/// those whose event has **not** happened (so a fully drained set has exactly 0): a histogram
/// over first steps (members in the given order, so sums are deterministic), then prefix /
/// suffix sums over steps. O(m log K + K).
pub(crate) struct StepSums {
    count: Vec<usize>,
    /// `rest[k]` = weight of the members whose event has not happened at step k.
    rest: Vec<f64>,
    total: f64,
}

impl StepSums {
    /// `step_of[p]` = [`first_step`] of the member's event.
    pub fn new(
        events: &Events,
        members: &[u32],
        step_of: &[u32],
        w_of: impl Fn(usize) -> f64,
    ) -> Self {
        let k = events.schedule.pc.len();
        let mut count = vec![0usize; k + 1];
        let mut sum = vec![0.0f64; k + 1];
        let mut total = 0.0;
        for &p in members {
            let s = step_of[p as usize] as usize;
            let w = w_of(p as usize);
            count[s] += 1;
            sum[s] += w;
            total += w;
        }
        for i in 1..=k {
            count[i] += count[i - 1];
        }
        let mut rest = vec![0.0f64; k + 1];
        for i in (0..k).rev() {
            rest[i] = rest[i + 1] + sum[i + 1];
        }
        Self { count, rest, total }
    }
    /// (count of happened, weight of not happened) at schedule step `k`.
    pub fn at(&self, k: usize) -> (usize, f64) {
        (self.count[k], self.rest[k])
    }
    pub fn total(&self) -> f64 {
        self.total
    }
}

/// W saturation of a pore set from its total volume and W volume (NaN if empty).
pub(crate) fn saturation(total: f64, w: f64) -> f64 {
    if total > 0.0 {
        w / total
    } else {
        f64::NAN
    }
}
