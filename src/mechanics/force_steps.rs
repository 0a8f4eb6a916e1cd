//! Forces at every step of a drainage curve, incrementally (issue 12, Deliver 3).
//!
//! Write each pore pressure as p_c = p_n + d_c with d_c = 0 (NW), −pc_k (W connected to the
//! reservoir) or −pc_trap (trapped; [`super::pressure`]). By linearity (eq. 3.19 in the form
//! F_v = Σ_c p_c·u(c, v)):
//!
//! F_v(k) = p_n·U_v − pc_k·G_v(k) + T_v(k),
//!
//! with U_v = Σ_c u(c, v) over all pores (fixed), G_v(k) = Σ u over the W-connected pores at step
//! k and T_v(k) = Σ (−pc_trap)·u over the trapped ones. Between steps only pores whose state
//! changes update G and T (4 vertex updates each), and each step costs one pass over the bodies
//! to combine the three vectors. Everything runs in a fixed order (pores ascending within a
//! step), so the result does not depend on the thread count; it differs from a full
//! [`super::ForceVectors::evaluate`] only by rounding (tests/forces.rs bounds it).

use super::{ForceError, ForceVectors};
use crate::drainage::Events;
use crate::network::PoreNetwork;
use crate::observe::StepIndex;

type V3 = [f64; 3];

/// Per-step sums of the forces (for the study tables).
#[derive(Debug, Clone, PartialEq)]
pub struct StepSummary {
    pub step: usize,
    pub pc: f64,
    /// Total force on each wall (walls 0–5: x_min, x_max, y_min, y_max, z_min, z_max), N.
    pub wall: [V3; 6],
    /// Σ F over the spheres, N.
    pub spheres_sum: V3,
    /// Σ |F| over the spheres, N.
    pub spheres_abs_sum: f64,
}

/// Call `f(step, forces)` for every schedule step with the total force of every body (vertex
/// id order), computed incrementally (module docs).
pub fn for_each_step(
    fv: &ForceVectors,
    network: &PoreNetwork,
    events: &Events,
    p_n: f64,
    mut f: impl FnMut(usize, &[V3]),
) -> Result<(), ForceError> {
    let n = fv.n_pores();
    if network.n_pores() != n || events.n_pores() != n || events.trapped_at.len() != n {
        return Err(ForceError::EventsMismatch {
            events: events.n_pores(),
            network: n,
        });
    }
    if !p_n.is_finite() {
        return Err(ForceError::NonFinite {
            name: "p_n",
            value: p_n,
        });
    }
    let pcs = &events.schedule.pc;
    let k_len = pcs.len();
    let idx = StepIndex::new(events);
    // first step of each transition; bucketed by step (counting sort, pores ascending)
    let si: Vec<u32> = events.invaded_at.iter().map(|&x| idx.step(x)).collect();
    let st: Vec<u32> = events.trapped_at.iter().map(|&x| idx.step(x)).collect();
    let mut off = vec![0u32; k_len + 2];
    for p in 0..n {
        if (st[p] as usize) < k_len && st[p] < si[p] {
            off[st[p] as usize + 1] += 1;
        }
        if (si[p] as usize) < k_len {
            off[si[p] as usize + 1] += 1;
        }
    }
    for k in 0..=k_len {
        off[k + 1] += off[k];
    }
    let mut fill = off.clone();
    let mut list = vec![0u32; off[k_len + 1] as usize];
    for p in 0..n {
        if (st[p] as usize) < k_len && st[p] < si[p] {
            list[fill[st[p] as usize] as usize] = p as u32;
            fill[st[p] as usize] += 1;
        }
        if (si[p] as usize) < k_len {
            list[fill[si[p] as usize] as usize] = p as u32;
            fill[si[p] as usize] += 1;
        }
    }
    let nb = fv.n_bodies();
    // all pores start W (connected); U = G at the start
    let mut g = vec![[0.0f64; 3]; nb];
    for c in 0..n {
        for (i, &v) in network.pore_vertices[c].iter().enumerate() {
            let u = fv.u(c, i);
            let a = &mut g[v as usize];
            a[0] += u[0];
            a[1] += u[1];
            a[2] += u[2];
        }
    }
    let u_all = g.clone();
    let mut t = vec![[0.0f64; 3]; nb];
    let mut out = vec![[0.0f64; 3]; nb];
    let scatter = |acc: &mut Vec<V3>, c: usize, s: f64| {
        for (i, &v) in network.pore_vertices[c].iter().enumerate() {
            let u = fv.u(c, i);
            let a = &mut acc[v as usize];
            a[0] += s * u[0];
            a[1] += s * u[1];
            a[2] += s * u[2];
        }
    };
    for (k, &pc) in pcs.iter().enumerate() {
        for &p in &list[off[k] as usize..off[k + 1] as usize] {
            let p = p as usize;
            let trapped_before = st[p] < si[p] && (st[p] as usize) < k;
            if si[p] as usize == k {
                // to NW: leaves the W set, or the trapped set
                if trapped_before {
                    scatter(&mut t, p, events.trapped_at[p]);
                } else {
                    scatter(&mut g, p, -1.0);
                }
            } else {
                // W → trapped at pc_trap
                scatter(&mut g, p, -1.0);
                scatter(&mut t, p, -events.trapped_at[p]);
            }
        }
        for (o, ((a, b), c)) in out.iter_mut().zip(u_all.iter().zip(&g).zip(&t)) {
            *o = [
                p_n * a[0] - pc * b[0] + c[0],
                p_n * a[1] - pc * b[1] + c[1],
                p_n * a[2] - pc * b[2] + c[2],
            ];
        }
        f(k, &out);
    }
    Ok(())
}

/// [`StepSummary`] of every schedule step (incremental, [`for_each_step`]).
pub fn step_summaries(
    fv: &ForceVectors,
    network: &PoreNetwork,
    events: &Events,
    p_n: f64,
) -> Result<Vec<StepSummary>, ForceError> {
    let mut out = Vec::with_capacity(events.schedule.len());
    for_each_step(fv, network, events, p_n, |k, f| {
        let mut sum = [0.0; 3];
        let mut abs = 0.0;
        for x in &f[6..] {
            sum[0] += x[0];
            sum[1] += x[1];
            sum[2] += x[2];
            abs += (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
        }
        out.push(StepSummary {
            step: k,
            pc: events.schedule.pc[k],
            wall: [f[0], f[1], f[2], f[3], f[4], f[5]],
            spheres_sum: sum,
            spheres_abs_sum: abs,
        });
    })?;
    Ok(out)
}
