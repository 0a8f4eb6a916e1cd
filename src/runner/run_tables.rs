//! The per-run bookkeeping tables: `runs` (identity, configuration, packing and network
//! summary, geometry hygiene; written last, it marks the run as done) and `timings`.

use super::pipeline::{family, Timings};
use super::RunError;
use crate::network::hygiene::Hygiene;
use crate::network::PoreNetwork;
use crate::packing::{info, Packing};
use crate::store::schema::define_table;
use crate::store::VERSION;
use crate::study::{RunSpec, StableKey, Study};
use arrow_array::RecordBatch;

define_table!(
    /// One row per finished run: identity, configuration, packing and network summary, geometry
    /// hygiene. Written last: a run is done when its `runs` part exists.
    runs, "runs", rows = |_| 1.0,
    {
        study: Utf8,
        config_id: U32,
        config_key: Utf8,
        /// The configuration key without the sample size (the σ–N axis).
        family: Utf8,
        seed_index: U64,
        packing_seed: U64,
        psd: Utf8,
        n_target: Utf8,
        aspect: F64,
        porosity_target: Utf8,
        wall_throat: Utf8,
        walls: Utf8,
        gamma: F64,
        trapping: Utf8,
        side: Utf8,
        cascade: Utf8,
        n_spheres: U64,
        n_pores: U64,
        n_throats: U64,
        box_x: F64,
        box_y: F64,
        box_z: F64,
        porosity: F64,
        core_porosity: F64OrNull,
        d_mean: F64,
        d_mean_kind: Utf8,
        coordination: F64,
        max_overlap: F64,
        /// Spheres with an empty power cell (no pore's vertex).
        n_hidden: U64,
        /// Spheres crossing a wall plane (by ≤ 5 % of r; more is an input error).
        n_wall_crossing: U64,
        /// Largest wall crossing, as a fraction of the sphere's radius.
        max_wall_crossing: F64,
        /// Smallest pore void volume (m³) before sliver clamping: negative when a sliver pore
        /// was clamped to zero void (network::hygiene); other negative voids are an error.
        min_void_volume: F64OrNull,
        version: Utf8,
        spec_hash: Utf8,
    }
);

define_table!(
    /// Stage wall-clock times (s); the only table that differs between repeated runs.
    timings, "timings", rows = |_| 1.0,
    {
        packing_s: F64,
        network_s: F64,
        drainage_s: F64,
        /// Observables and, with `[mechanics]`, the coupled oedometer run.
        observe_s: F64,
        threads: U32,
    }
);

pub(crate) fn timings_row(rid: &str, tm: &Timings) -> Result<RecordBatch, RunError> {
    timings::Columns {
        packing_s: vec![tm.packing],
        network_s: vec![tm.network],
        drainage_s: vec![tm.drainage],
        observe_s: vec![tm.observe],
        threads: vec![rayon::current_num_threads() as u32],
    }
    .batch(rid)
    .map_err(RunError::table(timings::TABLE.name))
}

pub(crate) fn runs_row(
    study: &Study,
    run: &RunSpec,
    p: &Packing,
    net: &PoreNetwork,
    hyg: &Hygiene,
    d_mean: f64,
) -> Result<RecordBatch, RunError> {
    let c = &run.config;
    let inf = info::describe(p, 2.0);
    let size = p.bbox.size();
    let one = |s: &str| vec![s.to_string()];
    runs::Columns {
        study: one(study.name()),
        config_id: vec![c.id as u32],
        config_key: one(&c.key),
        family: one(&family(c)),
        seed_index: vec![run.seed_index],
        packing_seed: vec![run.packing_seed],
        psd: one(&c.psd_label),
        n_target: one(&c.n_label),
        aspect: vec![if c.aspect > 0.0 {
            c.aspect
        } else {
            size[1] / size[0]
        }],
        porosity_target: one(&c.porosity_label),
        wall_throat: one(c.wall_throat.key()),
        walls: one(c.walls.key()),
        gamma: vec![c.gamma],
        trapping: one(c.trapping.key()),
        side: one(c.side.key()),
        cascade: one(c.cascade.key()),
        n_spheres: vec![p.len() as u64],
        n_pores: vec![net.n_pores() as u64],
        n_throats: vec![net.n_throats() as u64],
        box_x: vec![size[0]],
        box_y: vec![size[1]],
        box_z: vec![size[2]],
        porosity: vec![inf.box_porosity],
        core_porosity: vec![inf.core_porosity.unwrap_or(f64::NAN)],
        d_mean: vec![d_mean],
        d_mean_kind: one("number"),
        coordination: vec![inf.coordination],
        max_overlap: vec![inf.max_overlap],
        n_hidden: vec![hyg.n_hidden],
        n_wall_crossing: vec![hyg.n_wall_crossing],
        max_wall_crossing: vec![hyg.max_wall_crossing],
        min_void_volume: vec![hyg.min_void_volume],
        version: one(VERSION),
        spec_hash: one(&study.spec_hash),
    }
    .batch(&run.run_id)
    .map_err(RunError::table(runs::TABLE.name))
}
