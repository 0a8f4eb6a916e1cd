//! The per-step drainage curve: pc, p̄c, s_w, s_w with side pores, D* and counts.

use super::{check, counted, saturation, EventPrefix};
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
    let sw_in = EventPrefix::new(&interior, &events.invaded_at, vol);
    let sw_side = EventPrefix::new(&with_side, &events.invaded_at, vol);
    let invaded = EventPrefix::new(&non_res, &events.invaded_at, |_| 1.0);
    let trapped = EventPrefix::new(&non_res, &events.trapped_at, |_| 1.0);

    // Running min/max of the power-centre y over NW pores in event order.
    let mut nw: Vec<(f64, u32)> = nw_res_or_invadable
        .iter()
        .map(|&p| (events.invaded_at[p as usize], p))
        .collect();
    nw.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let nw_at: Vec<f64> = nw.iter().map(|&(a, _)| a).collect();
    let mut lo = Vec::with_capacity(nw.len());
    let mut hi = Vec::with_capacity(nw.len());
    let (mut l, mut h) = (f64::INFINITY, f64::NEG_INFINITY);
    for &(_, p) in &nw {
        let y = network.pore_center[p as usize][1];
        l = l.min(y);
        h = h.max(y);
        lo.push(l);
        hi.push(h);
    }
    let height = network.bbox.max[1] - network.bbox.min[1];

    let sched = &events.schedule;
    let mut c = Curve::default();
    for (k, &pc) in sched.pc.iter().enumerate() {
        c.step.push(k as u32);
        c.pc.push(pc);
        c.pc_norm.push(sched.pc_norm[k]);
        let (_, v) = sw_in.at(events, pc);
        c.sw.push(saturation(sw_in.total(), v));
        if events.side == Side::Closed {
            c.sw_with_side.push(f64::NAN);
        } else {
            let (_, v) = sw_side.at(events, pc);
            c.sw_with_side.push(saturation(sw_side.total(), v));
        }
        let m = nw_at.partition_point(|&a| events.happened(a, pc));
        c.depth_norm.push(if m == 0 {
            0.0
        } else {
            (hi[m - 1] - lo[m - 1]) / height
        });
        c.n_invaded.push(invaded.count(events, pc) as u32);
        c.n_trapped.push(trapped.count(events, pc) as u32);
    }
    Ok(c)
}
