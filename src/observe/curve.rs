//! The per-step drainage curve: pc, p̄c, s_w, s_w with side pores, D* and counts.

use super::{check, saturation, StepIndex, StepSums};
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
    // One pass over the pores (ascending id, so every sum has a fixed order): W volume by
    // first invasion step over interior and interior + side pores, invaded / trapped counts of
    // non-reservoir pores, and the y-range of the NW pores by first step.
    let k_max = events.schedule.pc.len();
    let idx = StepIndex::new(events);
    let mut sw_in = StepSums::new(k_max);
    let mut sw_side = StepSums::new(k_max);
    let mut invaded = vec![0usize; k_max + 1];
    let mut trapped = vec![0usize; k_max + 1];
    let mut lo = vec![f64::INFINITY; k_max + 1];
    let mut hi = vec![f64::NEG_INFINITY; k_max + 1];
    let side_counted = events.side != Side::Closed;
    for (p, class) in network.pore_class.iter().enumerate() {
        let inv = events.invaded_at[p];
        let s = idx.step(inv);
        let v = network.pore_volume[p];
        match class {
            PoreClass::Interior => {
                sw_in.add(s, v);
                sw_side.add(s, v);
            }
            PoreClass::Side if side_counted => sw_side.add(s, v),
            _ => {}
        }
        if matches!(class, PoreClass::Interior | PoreClass::Side) {
            invaded[s as usize] += 1;
            trapped[idx.step(events.trapped_at[p]) as usize] += 1;
        }
        if inv < f64::INFINITY {
            let y = network.pore_center[p][1];
            let s = s as usize;
            lo[s] = lo[s].min(y);
            hi[s] = hi[s].max(y);
        }
    }
    let (sw_in, sw_side) = (sw_in.finish(), sw_side.finish());
    for i in 1..=k_max {
        invaded[i] += invaded[i - 1];
        trapped[i] += trapped[i - 1];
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
        c.n_invaded.push(invaded[k] as u32);
        c.n_trapped.push(trapped[k] as u32);
    }
    Ok(c)
}
