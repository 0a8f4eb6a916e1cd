//! The per-step drainage curve: pc, p̄c, s_w, s_w with side pores, D* and counts.

use super::{check, counted, saturation, steps_of, StepSums};
use crate::drainage::{DrainageError, Events, Side};
use crate::network::{PoreClass, PoreNetwork};

/// One row per schedule step.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Curve {
    pub step: Vec<u32>,
    /// Imposed capillary pressure (Pa).
    pub pc: Vec<f64>,
    /// p̄c = pc·D̄/γ (thesis eq. 4.1).
    pub pc_norm: Vec<f64>,
    /// W saturation of the interior pores (YADE `getSaturation(False)`).
    pub sw: Vec<f64>,
    /// W saturation of interior + side pores (YADE `getSaturation(True)`); NaN in
    /// `Side::Closed` mode, where side pores are excluded by definition (thesis §3.2.2).
    pub sw_with_side: Vec<f64>,
    /// D* = D_p/H (thesis eq. 5.6): the y-extent of the NW pores (all connected to the NW
    /// reservoir in drainage, reservoir pores included), by power centre, over the box height
    /// (YADE `getInvadeDepth()`/H, yade-2pfv.md §5).
    pub depth_norm: Vec<f64>,
    /// Invaded pores, reservoirs excluded.
    pub n_invaded: Vec<u32>,
    /// Trapped pores.
    pub n_trapped: Vec<u32>,
}

/// The curve at every step of the events' schedule.
pub fn curve(network: &PoreNetwork, events: &Events) -> Result<Curve, DrainageError> {
    check(network, events)?;
    let n = network.n_pores();
    let vol = |p: usize| network.pore_volume[p];
    let interior: Vec<u32> = (0..n as u32)
        .filter(|&p| counted(network, events, p as usize, false))
        .collect();
    let with_side: Vec<u32> = (0..n as u32)
        .filter(|&p| counted(network, events, p as usize, true))
        .collect();
    let nw_res_or_invadable: Vec<u32> = (0..n as u32)
        .filter(|&p| events.invaded_at[p as usize] < f64::INFINITY)
        .collect();
    let non_res: Vec<u32> = (0..n as u32)
        .filter(|&p| {
            !matches!(
                network.pore_class[p as usize],
                PoreClass::WReservoir | PoreClass::NwReservoir
            )
        })
        .collect();
    let inv_step = steps_of(events, &events.invaded_at);
    let trap_step = steps_of(events, &events.trapped_at);
    let sw_in = StepSums::new(events, &interior, &inv_step, vol);
    let sw_side = StepSums::new(events, &with_side, &inv_step, vol);
    let invaded = StepSums::new(events, &non_res, &inv_step, |_| 1.0);
    let trapped = StepSums::new(events, &non_res, &trap_step, |_| 1.0);

    // Running min/max of the power-centre y over NW pores, by first step.
    let k_max = events.schedule.pc.len();
    let mut lo = vec![f64::INFINITY; k_max + 1];
    let mut hi = vec![f64::NEG_INFINITY; k_max + 1];
    for &p in &nw_res_or_invadable {
        let s = inv_step[p as usize] as usize;
        let y = network.pore_center[p as usize][1];
        lo[s] = lo[s].min(y);
        hi[s] = hi[s].max(y);
    }
    for i in 1..=k_max {
        lo[i] = lo[i].min(lo[i - 1]);
        hi[i] = hi[i].max(hi[i - 1]);
    }
    let height = network.bbox.max[1] - network.bbox.min[1];

    let sched = &events.schedule;
    let mut c = Curve::default();
    for (k, &pc) in sched.pc.iter().enumerate() {
        c.step.push(k as u32);
        c.pc.push(pc);
        c.pc_norm.push(sched.pc_norm[k]);
        let (_, v) = sw_in.at(k);
        c.sw.push(saturation(sw_in.total(), v));
        if events.side == Side::Closed {
            c.sw_with_side.push(f64::NAN);
        } else {
            let (_, v) = sw_side.at(k);
            c.sw_with_side.push(saturation(sw_side.total(), v));
        }
        c.depth_norm.push(if hi[k] >= lo[k] {
            (hi[k] - lo[k]) / height
        } else {
            0.0
        });
        c.n_invaded.push(invaded.at(k).0 as u32);
        c.n_trapped.push(trapped.at(k).0 as u32);
    }
    Ok(c)
}
