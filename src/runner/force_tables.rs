//! The fluid-force tables of a run (issue 12; thesis §3.3), written when `[observe] forces_at`
//! lists p̄c values:
//! * `grain_forces`: per body (6 walls, then the spheres) at each requested p̄c: position,
//!   radius, F = F^c + F^t*, F^c (pressure part) and F^t* (interfacial part), N;
//! * `force_sums`: per schedule step (incremental, [`crate::mechanics::step_summaries`]): net
//!   vertical force on the bottom (y_min) and top (y_max) walls, Σ F_y and Σ |F| over the
//!   spheres, N.
//!
//! Forces use p_n = 0 (YADE's driver) and the default fluid area (`FluidArea::Network`).

use super::RunError;
use crate::drainage::Events;
use crate::geometry::WALLS;
use crate::mechanics::{pore_pressures, step_summaries, ForceOptions, ForceVectors};
use crate::network::PoreNetwork;
use crate::packing::Packing;
use crate::store::schema::define_table;

define_table!(
    /// Fluid force on every body (6 walls, then the spheres) at each `[observe] forces_at`
    /// p̄c (issue 12; thesis §3.3, eqs. 3.11–3.19): F = F^c + F^t* in N, p_n = 0.
    grain_forces, "grain_forces", rows = |s| s.force_steps * (s.spheres + 6.0),
    {
        step: U32,
        pc_norm: F64,
        body_id: U32,
        /// "wall" or "sphere".
        kind: Utf8,
        x: F64,
        y: F64,
        z: F64,
        /// Sphere radius (0 for walls, whose position is the face centre).
        r: F64,
        fx: F64,
        fy: F64,
        fz: F64,
        /// Pressure part F^c (eq. 3.12).
        fcx: F64,
        fcy: F64,
        fcz: F64,
        /// Interfacial part F^t* (eqs. 3.16–3.18).
        ftx: F64,
        fty: F64,
        ftz: F64,
    }
);

define_table!(
    /// Per-step sums of the fluid forces (written with `grain_forces`): net vertical force on
    /// the bottom (y_min) and top (y_max) walls, Σ F_y and Σ |F| over the spheres (N).
    force_sums, "force_sums", rows = |s| s.steps * s.force_steps.min(1.0),
    {
        step: U32,
        pc: F64,
        pc_norm: F64,
        f_bottom_y: F64,
        f_top_y: F64,
        spheres_fy: F64,
        spheres_abs_sum: F64,
    }
);

/// Schedule step of each requested p̄c (must be a schedule value to 1e-9 relative).
pub(crate) fn force_steps(events: &Events, forces_at: &[f64]) -> Result<Vec<usize>, RunError> {
    forces_at
        .iter()
        .map(|&value| {
            crate::study::schema::schedule_step_of(&events.schedule.pc_norm, value)
                .map_err(|nearest| RunError::ForcesAt { value, nearest })
        })
        .collect()
}

/// Producer of the `grain_forces` and `force_sums` batches of a run (`[observe] forces_at`).
pub(crate) fn force_parts(d: &super::tables::RunData) -> Result<super::tables::Parts, RunError> {
    let forces_at = &d.study.file.observe.forces_at;
    if forces_at.is_empty() {
        return Ok(Vec::new());
    }
    force_tables(d.rid, d.packing, d.net, d.events, forces_at)
}

/// The `grain_forces` and `force_sums` batches of a run.
fn force_tables(
    rid: &str,
    p: &Packing,
    net: &PoreNetwork,
    events: &Events,
    forces_at: &[f64],
) -> Result<super::tables::Parts, RunError> {
    let steps = force_steps(events, forces_at)?;
    let fv = ForceVectors::new(net, &p.centers, &p.radii, ForceOptions::default())
        .map_err(RunError::Forces)?;
    let nb = fv.n_bodies();
    let b = &net.bbox;
    let mid = [0, 1, 2].map(|i| 0.5 * (b.min[i] + b.max[i]));
    let mut cols: [Vec<f64>; 13] = Default::default();
    let (mut step_c, mut body, mut kind) = (Vec::new(), Vec::new(), Vec::new());
    let mut pcn = Vec::new();
    for &k in &steps {
        let pr = pore_pressures(net, events, k, 0.0).map_err(RunError::Forces)?;
        let f = fv.evaluate(&pr).map_err(RunError::Forces)?;
        for v in 0..nb {
            let (pos, r) = if v < WALLS as usize {
                let mut c = mid;
                c[v / 2] = if v.is_multiple_of(2) {
                    b.min[v / 2]
                } else {
                    b.max[v / 2]
                };
                (c, 0.0)
            } else {
                (p.centers[v - WALLS as usize], p.radii[v - WALLS as usize])
            };
            let (t, fc, ft) = (f.total(v), f.pressure[v], f.interfacial[v]);
            let row = [
                pos[0], pos[1], pos[2], r, t[0], t[1], t[2], fc[0], fc[1], fc[2], ft[0], ft[1],
                ft[2],
            ];
            for (c, x) in cols.iter_mut().zip(row) {
                c.push(x);
            }
            step_c.push(k as u32);
            pcn.push(events.schedule.pc_norm[k]);
            body.push(v as u32);
            kind.push(if v < WALLS as usize { "wall" } else { "sphere" }.to_string());
        }
    }
    let [x, y, z, r, fx, fy, fz, fcx, fcy, fcz, ftx, fty, ftz] = cols;
    let grain = grain_forces::Columns {
        step: step_c,
        pc_norm: pcn,
        body_id: body,
        kind,
        x,
        y,
        z,
        r,
        fx,
        fy,
        fz,
        fcx,
        fcy,
        fcz,
        ftx,
        fty,
        ftz,
    }
    .batch(rid)
    .map_err(RunError::table(grain_forces::TABLE.name))?;
    let sums = step_summaries(&fv, net, events, 0.0).map_err(RunError::Forces)?;
    let sums = force_sums::Columns {
        step: sums.iter().map(|s| s.step as u32).collect(),
        pc: sums.iter().map(|s| s.pc).collect(),
        pc_norm: events.schedule.pc_norm.clone(),
        f_bottom_y: sums.iter().map(|s| s.wall[2][1]).collect(),
        f_top_y: sums.iter().map(|s| s.wall[3][1]).collect(),
        spheres_fy: sums.iter().map(|s| s.spheres_sum[1]).collect(),
        spheres_abs_sum: sums.iter().map(|s| s.spheres_abs_sum).collect(),
    }
    .batch(rid)
    .map_err(RunError::table(force_sums::TABLE.name))?;
    Ok(vec![
        (&grain_forces::TABLE, grain),
        (&force_sums::TABLE, sums),
    ])
}
