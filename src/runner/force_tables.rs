//! The fluid-force tables of a run (issue 12; thesis §3.3), written when `[observe] forces_at`
//! lists p̄c values:
//! * `grain_forces`: per body (6 walls, then the spheres) at each requested p̄c: position,
//!   radius, F = F^c + F^t*, F^c (pressure part) and F^t* (interfacial part), N;
//! * `force_sums`: per schedule step (incremental, [`crate::mechanics::step_summaries`]): net
//!   vertical force on the bottom (y_min) and top (y_max) walls, Σ F_y and Σ |F| over the
//!   spheres, N.
//!
//! Forces use p_n = 0 (YADE's driver) and the default fluid area (`FluidArea::Network`).

use crate::drainage::Events;
use crate::geometry::WALLS;
use crate::mechanics::{pore_pressures, step_summaries, ForceOptions, ForceVectors};
use crate::network::PoreNetwork;
use crate::packing::Packing;
use crate::store::schema::{self as tab, Batch, TableDef};
use arrow_array::RecordBatch;

/// Schedule step of each requested p̄c (must be a schedule value to 1e-9 relative).
pub(crate) fn force_steps(events: &Events, forces_at: &[f64]) -> Result<Vec<usize>, String> {
    forces_at
        .iter()
        .map(|&x| {
            crate::study::schema::schedule_step_of(&events.schedule.pc_norm, x).map_err(|near| {
                format!(
                    "[observe] forces_at: p̄c {x} is not a value of the schedule (nearest {near})"
                )
            })
        })
        .collect()
}

/// The `grain_forces` and `force_sums` batches of a run.
pub(crate) fn force_tables(
    rid: &str,
    p: &Packing,
    net: &PoreNetwork,
    events: &Events,
    forces_at: &[f64],
) -> Result<Vec<(&'static TableDef, RecordBatch)>, String> {
    let steps = force_steps(events, forces_at)?;
    let fv = ForceVectors::new(net, &p.centers, &p.radii, ForceOptions::default())
        .map_err(|e| format!("forces: {e}"))?;
    let nb = fv.n_bodies();
    let b = &net.bbox;
    let mid = [0, 1, 2].map(|i| 0.5 * (b.min[i] + b.max[i]));
    let mut cols: [Vec<f64>; 13] = Default::default();
    let (mut step_c, mut body, mut kind) = (Vec::new(), Vec::new(), Vec::new());
    let mut pcn = Vec::new();
    for &k in &steps {
        let pr = pore_pressures(net, events, k, 0.0).map_err(|e| format!("forces: {e}"))?;
        let f = fv.evaluate(&pr).map_err(|e| format!("forces: {e}"))?;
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
    let grain = {
        use tab::grain_forces as t;
        Batch::new(&t::TABLE)
            .set_str(t::RUN_ID, rid, body.len())
            .set(t::STEP, step_c)
            .set(t::PC_NORM, pcn)
            .set(t::BODY_ID, body)
            .set(t::KIND, kind)
            .set(t::X, x)
            .set(t::Y, y)
            .set(t::Z, z)
            .set(t::R, r)
            .set(t::FX, fx)
            .set(t::FY, fy)
            .set(t::FZ, fz)
            .set(t::FCX, fcx)
            .set(t::FCY, fcy)
            .set(t::FCZ, fcz)
            .set(t::FTX, ftx)
            .set(t::FTY, fty)
            .set(t::FTZ, ftz)
            .finish()
            .map_err(|e| format!("grain_forces table: {e}"))?
    };
    let sums = step_summaries(&fv, net, events, 0.0).map_err(|e| format!("forces: {e}"))?;
    let sums = {
        use tab::force_sums as t;
        Batch::new(&t::TABLE)
            .set_str(t::RUN_ID, rid, sums.len())
            .set(t::STEP, sums.iter().map(|s| s.step as u32).collect())
            .set(t::PC, sums.iter().map(|s| s.pc).collect())
            .set(t::PC_NORM, events.schedule.pc_norm.clone())
            .set(t::F_BOTTOM_Y, sums.iter().map(|s| s.wall[2][1]).collect())
            .set(t::F_TOP_Y, sums.iter().map(|s| s.wall[3][1]).collect())
            .set(
                t::SPHERES_FY,
                sums.iter().map(|s| s.spheres_sum[1]).collect(),
            )
            .set(
                t::SPHERES_ABS_SUM,
                sums.iter().map(|s| s.spheres_abs_sum).collect(),
            )
            .finish()
            .map_err(|e| format!("force_sums table: {e}"))?
    };
    Ok(vec![
        (&tab::grain_forces::TABLE, grain),
        (&tab::force_sums::TABLE, sums),
    ])
}
