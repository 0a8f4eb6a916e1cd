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

/// Pores sorted by the time their event happens, with prefix sums of a weight, so the total
/// weight of the pores whose event has happened at any pc is one binary search away.
pub(crate) struct EventPrefix {
    at: Vec<f64>,
    /// `sum[i]` = weight of the first i pores in event order.
    sum: Vec<f64>,
}

impl EventPrefix {
    /// `members` with their event pressures `at_of` and weights `w_of`.
    pub fn new(members: &[u32], at_of: &[f64], w_of: impl Fn(usize) -> f64) -> Self {
        // Sort (pressure, pore) pairs: contiguous keys, ties by pore id (deterministic).
        let mut order: Vec<(f64, u32)> = members.iter().map(|&p| (at_of[p as usize], p)).collect();
        order.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let at = order.iter().map(|&(a, _)| a).collect();
        let mut sum = Vec::with_capacity(order.len() + 1);
        let mut s = 0.0;
        sum.push(0.0);
        for &(_, p) in &order {
            s += w_of(p as usize);
            sum.push(s);
        }
        Self { at, sum }
    }
    /// Number of pores whose event has happened at `pc`.
    pub fn count(&self, events: &Events, pc: f64) -> usize {
        self.at.partition_point(|&a| events.happened(a, pc))
    }
    /// (count, weight) of the happened pores.
    pub fn at(&self, events: &Events, pc: f64) -> (usize, f64) {
        let k = self.count(events, pc);
        (k, self.sum[k])
    }
    pub fn total(&self) -> f64 {
        self.sum.last().copied().unwrap_or(0.0)
    }
}

/// W saturation of a pore set from its total volume and invaded volume (NaN if empty).
pub(crate) fn saturation(total: f64, nw: f64) -> f64 {
    if total > 0.0 {
        (total - nw) / total
    } else {
        f64::NAN
    }
}
