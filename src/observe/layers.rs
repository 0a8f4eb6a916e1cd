//! Layer profiles along the drainage axis y (thesis §5.4, fig. 5.9: 10 layers, ID-1 at the W
//! reservoir): per layer its porosity and, per step, its W saturation.

use super::{check, counted, saturation, StepIndex, StepSums};
use crate::drainage::{DrainageError, Events};
use crate::network::PoreNetwork;

/// Layer options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LayerOptions {
    /// Number of equal layers between the y walls (thesis: 10).
    pub n_layers: usize,
    /// Count side pores too (YADE `getWindowsSaturation(i, True)`).
    pub include_side: bool,
}

impl Default for LayerOptions {
    fn default() -> Self {
        Self {
            n_layers: 10,
            include_side: false,
        }
    }
}

/// Long table: one row per (step, layer), step-major.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Layers {
    pub step: Vec<u32>,
    /// 0 = bottom layer (W reservoir side; the thesis' ID-1).
    pub layer: Vec<u32>,
    pub y_lo: Vec<f64>,
    pub y_hi: Vec<f64>,
    /// Σ void / Σ total volume of the counted pores of the layer (constant over steps).
    pub porosity: Vec<f64>,
    pub sw: Vec<f64>,
    /// Number of counted pores in the layer.
    pub n_pores: Vec<u32>,
}

/// Layer table. A pore belongs to layer i when its power centre satisfies
/// y_lo < c_y < y_hi strictly (YADE `initializeCellWindowsID`, yade-2pfv.md §5; centres exactly
/// on a layer boundary belong to none).
pub fn layers(
    network: &PoreNetwork,
    events: &Events,
    opts: &LayerOptions,
) -> Result<Layers, DrainageError> {
    check(network, events)?;
    if opts.n_layers == 0 {
        return Err(DrainageError::Invalid("n_layers must be ≥ 1".into()));
    }
    if network.pore_total_volume.len() != network.n_pores() {
        return Err(DrainageError::ColumnLength {
            column: "pore_total_volume",
            len: network.pore_total_volume.len(),
            expected: network.n_pores(),
        });
    }
    let y0 = network.bbox.min[1];
    let dy = (network.bbox.max[1] - y0) / opts.n_layers as f64;
    // One pass over the pores (ascending id: fixed summation order per layer).
    let k_max = events.schedule.pc.len();
    let idx = StepIndex::new(events);
    let mut prefixes: Vec<StepSums> = (0..opts.n_layers).map(|_| StepSums::new(k_max)).collect();
    let mut n_members = vec![0u32; opts.n_layers];
    // Σ void, Σ total per layer (from −0.0, as `Iterator::sum`).
    let mut void = vec![-0.0f64; opts.n_layers];
    let mut total = vec![-0.0f64; opts.n_layers];
    for p in 0..network.n_pores() {
        if !counted(network, events, p, opts.include_side) {
            continue;
        }
        let y = network.pore_center[p][1];
        // i = floor(f) for f ∈ [0, n) (the same test as on floor(f); NaN fails it); the
        // truncating conversion is that floor without a libm call.
        let f = (y - y0) / dy;
        if !(f >= 0.0 && f < opts.n_layers as f64) {
            continue;
        }
        let i = f as usize;
        let (lo, hi) = (y0 + i as f64 * dy, y0 + (i + 1) as f64 * dy);
        if lo < y && y < hi {
            let v = network.pore_volume[p];
            prefixes[i].add(idx.step(events.invaded_at[p]), v);
            n_members[i] += 1;
            void[i] += v;
            total[i] += network.pore_total_volume[p];
        }
    }
    let prefixes: Vec<StepSums> = prefixes.into_iter().map(StepSums::finish).collect();
    let porosity: Vec<f64> = (0..opts.n_layers)
        .map(|i| {
            if total[i] > 0.0 {
                void[i] / total[i]
            } else {
                f64::NAN
            }
        })
        .collect();
    let mut out = Layers::default();
    for k in 0..events.schedule.pc.len() {
        for (i, pre) in prefixes.iter().enumerate() {
            out.step.push(k as u32);
            out.layer.push(i as u32);
            out.y_lo.push(y0 + i as f64 * dy);
            out.y_hi.push(y0 + (i + 1) as f64 * dy);
            out.porosity.push(porosity[i]);
            let (_, v) = pre.at(k);
            out.sw.push(saturation(pre.total(), v));
            out.n_pores.push(n_members[i]);
        }
    }
    Ok(out)
}
