//! Local effective-stress parameter per layer (thesis §6.4, eqs. 6.8–6.9, figs. 6.7–6.9):
//! for each step and layer along y, the local saturation s̲_w, the local contact stress change
//! Δσ̲^c_11 (from [`super::oedometer::MechStep::layer_dsig_yy`]), the local capillary pressure
//! p̲^c and χ̲ by eq. 6.8 (macroscopic pc) and eq. 6.9 (local pc).
//!
//! * s̲_w: [`crate::observe::layers`] (pore volume of the layer's interior pores, power centre
//!   strictly inside the layer; thesis §5.4).
//! * p̲^c: pore-volume-weighted mean over the layer's W pores of their own capillary pressure —
//!   the imposed pc for pores connected to the W reservoir, the pressure at which their cluster
//!   was cut off for trapped pores ([`crate::drainage::Events::trapped_at`]; thesis §6.4: "the
//!   micro-scale capillary pressure is localized … because of the entrapment of W-phase").
//!   Undefined (NaN) in a layer without W pores.
//! * χ̲ = −Δσ̲^c_11 / pc (eq. 6.8) and −Δσ̲^c_11 / p̲^c (eq. 6.9): compression positive,
//!   Δσ^net_11 = 0 as in the whole-sample χ (module [`super::oedometer`]).

use super::oedometer::{OedometerError, OedometerRun};
use crate::drainage::{Events, PoreState};
use crate::network::PoreNetwork;
use crate::observe::{self, LayerOptions};

/// Long table, one row per (step, layer), step-major.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LocalChi {
    pub step: Vec<u32>,
    pub layer: Vec<u32>,
    pub y_lo: Vec<f64>,
    pub y_hi: Vec<f64>,
    pub sw: Vec<f64>,
    pub pc: Vec<f64>,
    pub pc_local: Vec<f64>,
    pub dsig_c_yy: Vec<f64>,
    pub chi_pc: Vec<f64>,
    pub chi_pc_local: Vec<f64>,
}

/// The local χ table of a coupled run (same layers as the run: `run.layers`).
pub fn local_chi(
    network: &PoreNetwork,
    events: &Events,
    run: &OedometerRun,
) -> Result<LocalChi, OedometerError> {
    let grid = &run.layers;
    let lay = observe::layers(
        network,
        events,
        &LayerOptions {
            n_layers: grid.n,
            include_side: false,
        },
    )?;
    // Layer membership of the interior pores: the rule of observe::layers (strictly inside).
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); grid.n];
    for p in 0..network.n_pores() {
        if network.pore_class[p] != crate::network::PoreClass::Interior {
            continue;
        }
        let y = network.pore_center[p][1];
        let f = (y - grid.y0) / grid.dy;
        if !(f >= 0.0 && f < grid.n as f64) {
            continue;
        }
        let i = f as usize;
        let (lo, hi) = (
            grid.y0 + i as f64 * grid.dy,
            grid.y0 + (i + 1) as f64 * grid.dy,
        );
        if lo < y && y < hi {
            members[i].push(p);
        }
    }
    let mut out = LocalChi::default();
    for (k, m) in run.steps.iter().enumerate() {
        let pc = events.schedule.pc[k];
        for (i, pores) in members.iter().enumerate() {
            // Σ v·pc_p / Σ v over the W pores (fixed summation order: ascending pore id).
            let (mut num, mut den) = (0.0, 0.0);
            for &p in pores {
                let own = match events.state(p, pc) {
                    PoreState::Wet => pc,
                    PoreState::Trapped => events.trapped_at[p].min(pc),
                    PoreState::NonWet => continue,
                };
                let v = network.pore_volume[p];
                num += v * own;
                den += v;
            }
            let pc_local = if den > 0.0 { num / den } else { f64::NAN };
            let ds = m.layer_dsig_yy[i];
            let row = k * grid.n + i;
            out.step.push(k as u32);
            out.layer.push(i as u32);
            out.y_lo.push(grid.y0 + i as f64 * grid.dy);
            out.y_hi.push(grid.y0 + (i + 1) as f64 * grid.dy);
            out.sw.push(lay.sw[row]);
            out.pc.push(pc);
            out.pc_local.push(pc_local);
            out.dsig_c_yy.push(ds);
            // eqs. 6.8 and 6.9, compression positive
            out.chi_pc.push(-ds / pc);
            out.chi_pc_local.push(-ds / pc_local);
        }
    }
    Ok(out)
}
