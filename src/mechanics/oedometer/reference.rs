//! The reference state of a run, computed once before the steps (as faer's symbolic step
//! before its numeric ones): h0, the box volume, σ^c_0 (thesis eqs. 6.5–6.6 summed over the
//! particles) and its layers. Every solver's records are measured against it.

use super::records::contact_layers;
use super::windows::Windows;
use super::Y;
use crate::mechanics::dem::stress::contact_moment;
use crate::mechanics::dem::{DemState, V3};
use crate::network::PoreNetwork;
use nalgebra::Matrix3;
use std::borrow::Cow;

/// The state the steps are measured against: the given state (quasi-static, active set) or the
/// state the explicit solver settled it to.
pub(super) struct Reference<'a> {
    pub(super) state: Cow<'a, DemState>,
    /// Wall gap along y (m) and box volume (m³) of the reference.
    pub(super) h0: f64,
    pub(super) volume: f64,
    /// Love–Weber σ^c of the reference over its box volume (Pa, tension positive).
    pub(super) sigma_c0: Matrix3<f64>,
    /// Its per-layer σ^c_11 (moments at the reference positions).
    pub(super) layers: Vec<f64>,
    /// Top-wall stress σ0 of the reference (Pa, tension positive): the servo's goal.
    pub(super) sigma0: f64,
    pub(super) grid: LayerGrid,
    /// The interior windows of the boundary-free estimators ([`super::windows`]).
    pub(super) windows: Windows,
}

impl<'a> Reference<'a> {
    /// `cells`: the power-cell volumes of the spheres ([`power_cells`]).
    pub(super) fn new(
        state: Cow<'a, DemState>,
        grid: LayerGrid,
        sigma0: f64,
        cells: &[f64],
    ) -> Self {
        let windows = Windows::new(&state, cells);
        let h0 = state.box_size()[Y];
        let volume = state.box_volume();
        let sigma_c0 = contact_moment(state.contacts.iter(), &state.spheres) / volume;
        let layers = contact_layers(&grid, &state, &state.spheres.pos);
        Reference {
            state,
            h0,
            volume,
            sigma_c0,
            layers,
            sigma0,
            grid,
            windows,
        }
    }
}

/// The power-cell volume of every sphere of `packing` (V_p of eq. 6.5; they tile the
/// network's box).
pub(super) fn power_cells(network: &PoreNetwork, packing: &crate::packing::Packing) -> Vec<f64> {
    crate::network::power_cells::power_cell_volumes(network, packing)
}

#[derive(Debug, Clone, PartialEq)]
pub struct LayerGrid {
    pub n: usize,
    pub y0: f64,
    pub dy: f64,
    /// V_σ* of each layer (eq. 6.5): Σ of the power-cell volumes of the spheres whose centre is
    /// in the layer (`network::power_cells`; the layers' volumes add up to the network box).
    pub volumes: Vec<f64>,
}

impl LayerGrid {
    /// `cells`: the power-cell volumes of `state`'s spheres ([`power_cells`]).
    pub(super) fn new(network: &PoreNetwork, state: &DemState, cells: &[f64], n: usize) -> Self {
        let y0 = network.bbox.min[Y];
        let dy = (network.bbox.max[Y] - y0) / n as f64;
        let mut g = LayerGrid {
            n,
            y0,
            dy,
            volumes: vec![0.0; n],
        };
        for (v, x) in cells.iter().zip(&state.spheres.pos) {
            let k = g.of(x.y);
            g.volumes[k] += v;
        }
        g
    }
    /// Layer of a height (clamped to the first and last layer).
    pub fn of(&self, y: f64) -> usize {
        let f = ((y - self.y0) / self.dy).floor();
        if f.is_nan() || f < 0.0 {
            0
        } else {
            (f as usize).min(self.n - 1)
        }
    }
    /// Σ per layer of per-sphere yy moments over the layer's power-cell volume (eq. 6.5–6.6:
    /// the volume-weighted mean of σ*_yy of the layer's spheres).
    pub(super) fn stress(&self, moment_yy: &[f64], pos: &[V3]) -> Vec<f64> {
        let mut out = vec![0.0; self.n];
        for (m, x) in moment_yy.iter().zip(pos) {
            out[self.of(x.y)] += m;
        }
        out.iter()
            .zip(&self.volumes)
            .map(|(m, v)| if *v > 0.0 { m / v } else { f64::NAN })
            .collect()
    }
}
