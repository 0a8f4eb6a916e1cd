//! One run as a pure chain packing → network → events → observables, and the writing of its
//! tables (the `runs` part last: it marks the run as done).

use crate::packing::{self, info, Packing};
use crate::store::tables::Columns;
use crate::store::{Dataset, VERSION};
use crate::study::{PackingSource, RunSpec, Study};
use std::time::Instant;

/// Stage timings of one run (seconds). Written to the `timings` table, not `runs`, so that
/// every other table is bit-identical between repeated runs.
#[derive(Debug, Clone, Copy, Default)]
pub struct Timings {
    pub packing: f64,
    pub network: f64,
    pub drainage: f64,
    pub observe: f64,
    pub write: f64,
}

/// Produces the packing of a run.
pub fn packing_of(run: &RunSpec) -> Result<Packing, String> {
    match &run.config.packing {
        PackingSource::Generate(spec) => packing::generate(spec, run.packing_seed).map_err(|e| e.to_string()),
        PackingSource::Files(_) => {
            let f = run.packing_file().ok_or_else(|| format!("no packing file for sample {}", run.seed_index))?;
            packing::io::read(f).map_err(|e| e.to_string())
        }
    }
}

/// Runs a group of runs sharing one packing; one result per run.
pub fn run_group(study: &Study, ds: &Dataset, group: &[RunSpec]) -> Vec<Result<(), String>> {
    let Some(first) = group.first() else {
        return Vec::new();
    };
    let t = Instant::now();
    let packing = match packing_of(first) {
        Ok(p) => p,
        Err(e) => return group.iter().map(|_| Err(e.clone())).collect(),
    };
    let t_packing = t.elapsed().as_secs_f64();
    group
        .iter()
        .enumerate()
        .map(|(i, run)| {
            let timings = Timings { packing: if i == 0 { t_packing } else { 0.0 }, ..Default::default() };
            execute(study, ds, run, &packing, timings)
        })
        .collect()
}

fn execute(study: &Study, ds: &Dataset, run: &RunSpec, p: &Packing, mut timings: Timings) -> Result<(), String> {
    let t = Instant::now();
    let inf = info::describe(p, 2.0);
    timings.observe += t.elapsed().as_secs_f64();
    let t = Instant::now();
    let timing_batch = Columns::new()
        .str_const("run_id", &run.run_id, 1)
        .f64("packing_s", vec![timings.packing])
        .f64("network_s", vec![timings.network])
        .f64("drainage_s", vec![timings.drainage])
        .f64("observe_s", vec![timings.observe])
        .u32("threads", vec![rayon::current_num_threads() as u32])
        .finish()
        .map_err(|e| e.to_string())?;
    ds.write_part("timings", &run.run_id, &timing_batch).map_err(|e| e.to_string())?;
    let _ = t;
    let c = &run.config;
    let size = p.bbox.size();
    let runs = Columns::new()
        .str_const("run_id", &run.run_id, 1)
        .str_const("study", study.name(), 1)
        .u32("config_id", vec![c.id as u32])
        .u64("seed_index", vec![run.seed_index])
        .u64("packing_seed", vec![run.packing_seed])
        .str_const("psd", &c.psd_label, 1)
        .str_const("n_target", &c.n_label, 1)
        .f64("aspect", vec![c.aspect])
        .str_const("porosity_target", &c.porosity_label, 1)
        .str_const("wall_throat", &crate::study::expand::kebab(&c.wall_throat), 1)
        .str_const("walls", &crate::study::expand::kebab(&c.walls), 1)
        .f64("gamma", vec![c.gamma])
        .str_const("trapping", &crate::study::expand::kebab(&c.trapping), 1)
        .str_const("side", &crate::study::expand::kebab(&c.side), 1)
        .str_const("cascade", &crate::study::expand::kebab(&c.cascade), 1)
        .u64("n_spheres", vec![p.len() as u64])
        .f64("box_x", vec![size[0]])
        .f64("box_y", vec![size[1]])
        .f64("box_z", vec![size[2]])
        .f64("porosity", vec![inf.box_porosity])
        .f64("core_porosity", vec![inf.core_porosity.unwrap_or(inf.box_porosity)])
        .f64("d_mean", vec![inf.d_mean])
        .str_const("d_mean_kind", "number", 1)
        .f64("coordination", vec![inf.coordination])
        .str_const("version", VERSION, 1)
        .str_const("spec_hash", &study.spec_hash, 1)
        .finish()
        .map_err(|e| e.to_string())?;
    ds.write_part("runs", &run.run_id, &runs).map_err(|e| e.to_string())?;
    Ok(())
}
