//! Trapped W clusters (thesis fig. 4.5: each disconnected cluster keeps the local capillary
//! pressure at which it was cut off). Trapped pores never change afterwards, so one table
//! describes every step: a cluster exists for pc ≥ (PerStep) or > (Continuous) its
//! `trapped_at`.

use super::check;
use crate::drainage::{DrainageError, Events, Side};
use crate::network::{PoreClass, PoreNetwork};

/// One row per cluster, numbered by their smallest pore id.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TrappedClusters {
    pub cluster_id: Vec<u32>,
    pub n_pores: Vec<u32>,
    /// Σ pore (void) volume of the cluster's pores, side pores included.
    pub volume: Vec<f64>,
    /// Local capillary pressure (Pa) = the cluster's trapping pressure.
    pub trapped_at: Vec<f64>,
    /// Volume-weighted mean power centre (plain mean if the volume is not positive).
    pub centroid_x: Vec<f64>,
    pub centroid_y: Vec<f64>,
    pub centroid_z: Vec<f64>,
    /// Cluster of each pore (`u32::MAX` if not trapped).
    pub pore_cluster: Vec<u32>,
}

/// Connected components of the trapped pores over the throats that carry W connectivity in
/// the events' side mode (all throats, except those of inert side pores in `Side::Closed`).
#[allow(clippy::needless_range_loop)] // several per-pore columns indexed together
pub fn trapped_clusters(
    network: &PoreNetwork,
    events: &Events,
) -> Result<TrappedClusters, DrainageError> {
    check(network, events)?;
    let n = network.n_pores();
    let trapped = |p: usize| events.trapped_at[p] < f64::INFINITY;
    // Trapped and carrying W connectivity (not inert): one flag per pore, one branch per throat.
    let closed = events.side == Side::Closed;
    let joins: Vec<bool> = events
        .trapped_at
        .iter()
        .zip(&network.pore_class)
        .map(|(&t, &c)| t < f64::INFINITY && !(closed && c == PoreClass::Side))
        .collect();
    let mut parent: Vec<u32> = (0..n as u32).collect();
    fn find(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            let g = parent[parent[x as usize] as usize];
            parent[x as usize] = g;
            x = g;
        }
        x
    }
    for &[a, b] in &network.throat_pores {
        let (ai, bi) = (a as usize, b as usize);
        if ai >= n || bi >= n {
            return Err(DrainageError::ThroatPore {
                throat: 0,
                pore: a.max(b),
                n_pores: n,
            });
        }
        if joins[ai] & joins[bi] {
            let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
            if ra != rb {
                // Smaller id as root: cluster numbering by smallest pore id.
                let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
                parent[hi as usize] = lo;
            }
        }
    }
    let mut out = TrappedClusters {
        pore_cluster: vec![u32::MAX; n],
        ..Default::default()
    };
    let mut acc: Vec<[f64; 4]> = Vec::new(); // Σ v·x, Σ v·y, Σ v·z, Σ x (for the fallback)
    let mut plain: Vec<[f64; 3]> = Vec::new();
    for p in 0..n {
        if !trapped(p) {
            continue;
        }
        let r = find(&mut parent, p as u32) as usize;
        let id = if r == p {
            let id = out.cluster_id.len() as u32;
            out.cluster_id.push(id);
            out.n_pores.push(0);
            out.volume.push(0.0);
            out.trapped_at.push(events.trapped_at[p]);
            acc.push([0.0; 4]);
            plain.push([0.0; 3]);
            id
        } else {
            out.pore_cluster[r]
        };
        out.pore_cluster[p] = id;
        let i = id as usize;
        let v = network.pore_volume[p];
        let c = network.pore_center[p];
        out.n_pores[i] += 1;
        out.volume[i] += v;
        for d in 0..3 {
            acc[i][d] += v * c[d];
            plain[i][d] += c[d];
        }
    }
    for i in 0..out.cluster_id.len() {
        let (v, m) = (out.volume[i], out.n_pores[i] as f64);
        let c: [f64; 3] = if v > 0.0 {
            [acc[i][0] / v, acc[i][1] / v, acc[i][2] / v]
        } else {
            [plain[i][0] / m, plain[i][1] / m, plain[i][2] / m]
        };
        out.centroid_x.push(c[0]);
        out.centroid_y.push(c[1]);
        out.centroid_z.push(c[2]);
    }
    Ok(out)
}
