//! Absolute phase pressure of every pore at one step of a drainage (thesis §3.2.2, figs.
//! 4.5–4.6; yade-2pfv.md §3–§4).
//!
//! At step k the imposed pressures are p_n (NW reservoir) and p_w = p_n − pc_k (W reservoir):
//! * NW pores (invaded, or the NW-reservoir layer) have p_n;
//! * W pores connected to the W reservoir (and the W-reservoir layer) have p_w;
//! * a trapped W cluster keeps the W pressure it had when it was cut off, p_n − pc_trap with
//!   pc_trap its `trapped_at` (YADE stores `P_NW − pc` at trapping time);
//! * without trapping every W pore has p_w (no pore is ever trapped);
//! * `Side::Closed` inert side pores are never invaded nor trapped: they are W at p_w (the
//!   thesis "disregards" them; giving them the reservoir W pressure keeps a uniform W phase
//!   force-free).
//!
//! YADE's driver keeps p_n = 0 and lowers p_w (fixtures/yade-mech/README.md).

use super::ForceError;
use crate::drainage::{Events, PoreState};
use crate::network::PoreNetwork;

/// The pressure of a pore in `state` (module docs); `trapped_at` is used only when trapped.
#[inline]
pub fn state_pressure(state: PoreState, p_n: f64, pc: f64, trapped_at: f64) -> f64 {
    match state {
        PoreState::NonWet => p_n,
        PoreState::Wet => p_n - pc,
        PoreState::Trapped => p_n - trapped_at,
    }
}

/// Per-pore absolute pressure (Pa) at schedule step `step`, with NW pressure `p_n`.
pub fn pore_pressures(
    network: &PoreNetwork,
    events: &Events,
    step: usize,
    p_n: f64,
) -> Result<Vec<f64>, ForceError> {
    let n = network.n_pores();
    if events.n_pores() != n || events.trapped_at.len() != n {
        return Err(ForceError::EventsMismatch {
            events: events.n_pores(),
            network: n,
        });
    }
    let pc = *events
        .schedule
        .pc
        .get(step)
        .ok_or(ForceError::StepOutOfRange {
            step,
            len: events.schedule.len(),
        })?;
    if !p_n.is_finite() {
        return Err(ForceError::NonFinite {
            name: "p_n",
            value: p_n,
        });
    }
    Ok((0..n)
        .map(|p| state_pressure(events.state(p, pc), p_n, pc, events.trapped_at[p]))
        .collect())
}
