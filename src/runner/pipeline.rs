//! One run as a chain of pure compute stages — packing → network (+ hygiene) → events →
//! observable tables — that return [`RunTables`], and ONE place that writes them,
//! [`write_run`] (the `runs` part last: it marks the run as done).
//!
//! The observable tables come from the producers of the table registry
//! (`runner::tables`): adding a table changes nothing here.

use crate::drainage::{self, DrainageSpec, Schedule};
use crate::mechanics::dem::DemState;
use crate::network::hygiene::Hygiene;
use crate::network::{self, NetworkOptions, PoreNetwork};
use crate::observe;
use crate::packing::{self, Packing};
use crate::store::schema::TableDef;
use crate::store::Dataset;
use crate::study::schema::{MechanicsSection, ScheduleSpec, WallThroatSpec, WallsSpec};
use crate::study::{Config, PackingSource, RunSpec, Study};
use arrow_array::RecordBatch;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use super::run_tables::{runs, runs_row, timings, timings_row};
use super::tables::RunData;
use super::{PackingStageError, RunError};

/// Stage timings of one run (seconds). Written to the `timings` table, not `runs`, so that
/// every other table is bit-identical between repeated runs.
#[derive(Debug, Clone, Copy, Default)]
pub struct Timings {
    pub packing: f64,
    pub network: f64,
    pub drainage: f64,
    pub observe: f64,
}

/// Produces the packing of a run and, when it has one, its DEM state (consolidated packings and
/// DEM state files: walls and contacts with their forces, for `[mechanics]`).
pub fn packing_of(
    run: &RunSpec,
    study: &Study,
) -> Result<(Packing, Option<DemState>), PackingStageError> {
    match &run.config.packing {
        PackingSource::Generate(spec) => match &run.config.consolidate {
            Some(c) => {
                let st = consolidated(spec, c, study.file.mechanics.as_ref(), run.packing_seed)?;
                Ok((crate::mechanics::oedometer::packing_of(&st), Some(st)))
            }
            None => Ok((packing::generate(spec, run.packing_seed)?, None)),
        },
        PackingSource::Files(_) => {
            let f = run
                .packing_file()
                .ok_or(PackingStageError::NoFile(run.seed_index))?;
            if crate::study::expand::is_state_file(f) {
                let st = crate::mechanics::dem::io::read(f)?;
                Ok((crate::mechanics::oedometer::packing_of(&st), Some(st)))
            } else {
                Ok((packing::io::read(f)?, None))
            }
        }
    }
}

/// Box porosity of the nominal spheres that sizes a consolidation box from `n` and the aspect
/// (and `n` from `box_mm`): 0.39, as the YADE fixtures (tests/fixtures/yade README).
pub const CONSOLIDATE_SIZING_POROSITY: f64 = 0.39;

/// A packing by DEM consolidation (mechanics::dem::consolidate, issue 13): YADE makeCloud in the
/// box, radius growth to the confining stress at the compaction friction (fixed or REFD), then
/// the final friction with servoed walls; the packing is the spheres inside the final walls.
/// With `box_mm`, n = round(V·(1 − 0.39)/v̄) with v̄ the PSD's mean sphere volume.
/// The material (E, ks/kn, density) is `[mechanics]`'s, or the consolidation defaults.
fn consolidated(
    spec: &packing::GenerateSpec,
    c: &crate::study::ConsolidateSpec,
    mech: Option<&MechanicsSection>,
    seed: u64,
) -> Result<DemState, PackingStageError> {
    use crate::mechanics::dem::consolidate::{
        self as cons, CloudSpec, ConsolidateParams, Protocol,
    };
    let (n, edges) = match spec.size {
        packing::SampleSize::Count(n) => (
            n,
            cons::box_for_count(&spec.psd, n, spec.aspect, CONSOLIDATE_SIZING_POROSITY),
        ),
        packing::SampleSize::Box(b) => {
            let v = b[0] * b[1] * b[2];
            let n = (v * (1.0 - CONSOLIDATE_SIZING_POROSITY) / spec.psd.mean_sphere_volume())
                .round() as usize;
            (n.max(1), b)
        }
    };
    let cloud = CloudSpec {
        psd: spec.psd.clone(),
        n,
        bbox: packing::Aabb::new([0.0; 3], edges),
        porosity: 0.65,
        max_try: 1000,
    };
    let material = mech.cloned().unwrap_or_default();
    let params = ConsolidateParams {
        young: material.young,
        ks_kn: material.ks_kn,
        // The consolidation spec's law and ν, else [mechanics]'s.
        law: c.contact_law.unwrap_or(material.contact_law),
        poisson: c.poisson.unwrap_or(material.poisson),
        density: material.density,
        stress: c.stress,
        friction_compaction_deg: c.friction_compaction,
        friction_deg: c.friction,
        protocol: if c.refd {
            Protocol::Refd(Default::default())
        } else {
            Protocol::Fixed
        },
        ..Default::default()
    };
    let r =
        cons::consolidate_cloud(&cloud, seed, &params).map_err(PackingStageError::Consolidation)?;
    Ok(r.state)
}

/// Network options of a configuration.
pub fn network_options(c: &Config) -> NetworkOptions {
    NetworkOptions {
        wall_throat: c.wall_throat,
        walls: c.walls,
        gamma: c.gamma,
        ..Default::default()
    }
}

/// Drainage spec of a configuration (D̄ = number-mean diameter of the packing).
pub fn drainage_spec(c: &Config, schedule: &ScheduleSpec, d_mean: f64) -> DrainageSpec {
    DrainageSpec {
        trapping: c.trapping,
        cascade: c.cascade,
        side: c.side,
        schedule: match schedule {
            ScheduleSpec::Uniform { pc_norm_max, steps } => Schedule::Normalised {
                max: *pc_norm_max,
                steps: *steps,
            },
            // p̄c → pc = p̄c·γ/D̄ (thesis eq. 4.1).
            ScheduleSpec::PcNorm(v) => {
                Schedule::Pascal(v.iter().map(|x| x * c.gamma / d_mean).collect())
            }
            ScheduleSpec::Pc(v) => Schedule::Pascal(v.clone()),
        },
        gamma: c.gamma,
        d_mean,
        pore_body_pressure: None,
    }
}

type NetKey = (WallThroatSpec, WallsSpec, u64);

/// Everything one run produces, computed by the stages and written by [`write_run`].
pub struct RunTables {
    /// Observable tables, in write order.
    pub parts: Vec<(&'static TableDef, RecordBatch)>,
    /// Extra files (VTK snapshots), as paths relative to the dataset folder.
    pub files: Vec<(PathBuf, Vec<u8>)>,
    /// The `timings` row (wall clock; not bit-identical between runs).
    pub timings: RecordBatch,
    /// The `runs` row, written last.
    pub runs: RecordBatch,
}

/// Runs a group of runs sharing one packing; one result per run. Networks are shared between
/// runs of the group with equal network options (e.g. open/closed side of one seed).
pub fn run_group(study: &Study, ds: &Dataset, group: &[RunSpec]) -> Vec<Result<(), RunError>> {
    let Some(first) = group.first() else {
        return Vec::new();
    };
    let t = Instant::now();
    let (packing, state) = match packing_of(first, study) {
        Ok(p) => p,
        Err(e) => {
            let e = Arc::new(e);
            return group
                .iter()
                .map(|_| Err(RunError::Packing(e.clone())))
                .collect();
        }
    };
    let t_packing = t.elapsed().as_secs_f64();
    let mut nets: Vec<(NetKey, Arc<PoreNetwork>, Hygiene)> = Vec::new();
    group
        .iter()
        .enumerate()
        .map(|(i, run)| {
            let mut timings = Timings {
                packing: if i == 0 { t_packing } else { 0.0 },
                ..Default::default()
            };
            let c = &run.config;
            let key: NetKey = (c.wall_throat, c.walls, c.gamma.to_bits());
            let (net, hygiene) = match nets.iter().find(|(k, _, _)| *k == key) {
                Some((_, n, h)) => (n.clone(), *h),
                None => {
                    let t = Instant::now();
                    let (n, h) = network_stage(&packing, run)?;
                    let n = Arc::new(n);
                    timings.network = t.elapsed().as_secs_f64();
                    nets.push((key, n.clone(), h));
                    (n, h)
                }
            };
            let tables = compute(
                study,
                run,
                &packing,
                state.as_ref(),
                &net,
                &hygiene,
                timings,
            )?;
            write_run(ds, &run.run_id, &tables)
        })
        .collect()
}

/// Where a run's packing comes from, for error messages: the file, or the generator seed.
pub(crate) fn source_name(run: &RunSpec) -> String {
    match run.packing_file() {
        Some(f) => f.display().to_string(),
        None => format!(
            "the generated packing of {} (packing seed {})",
            run.run_id, run.packing_seed
        ),
    }
}

/// Network stage: the network of the run's configuration, its invariants (O(n),
/// `network::validate`) and its geometry hygiene (`network::hygiene`: hidden spheres, wall
/// crossings, void volumes). Errors name the packing file (or generator seed).
pub fn network_stage(packing: &Packing, run: &RunSpec) -> Result<(PoreNetwork, Hygiene), RunError> {
    network::build_checked(packing, &network_options(&run.config)).map_err(|source| {
        RunError::Network {
            packing: source_name(run),
            source,
        }
    })
}

/// Family key: the configuration key without the sample size (configurations of one family
/// differ only by N, the axis of the σ–N analysis).
pub fn family(c: &Config) -> String {
    c.key
        .split(';')
        .filter(|kv| !kv.starts_with("n="))
        .collect::<Vec<_>>()
        .join(";")
}

/// Drainage and observable stages of one run: every table it writes (pure; no I/O). The
/// observable tables come from the producers of the registry (`runner::tables::PRODUCERS`).
#[allow(clippy::too_many_arguments)]
pub fn compute(
    study: &Study,
    run: &RunSpec,
    p: &Packing,
    state: Option<&DemState>,
    net: &PoreNetwork,
    hyg: &Hygiene,
    mut timings: Timings,
) -> Result<RunTables, RunError> {
    let c = &run.config;
    let obs = &study.file.observe;
    let rid = &run.run_id;
    let d_mean = p.mean_diameter();
    let spec = drainage_spec(c, &study.file.drainage.schedule, d_mean);
    let t = Instant::now();
    let events = drainage::solve(net, &spec).map_err(RunError::Drainage)?;
    timings.drainage = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let curve = observe::curve::curve(net, &events).map_err(|source| RunError::Observe {
        stage: "curve",
        source,
    })?;
    let data = RunData {
        study,
        run,
        rid,
        packing: p,
        state,
        net,
        hygiene: hyg,
        events: &events,
        curve: &curve,
        d_mean,
    };
    let mut parts = Vec::new();
    for producer in &super::tables::PRODUCERS {
        parts.extend((producer.build)(&data)?);
    }
    let mut files = Vec::new();
    for pcn in &obs.vtk_at {
        let mut buf = Vec::new();
        observe::vtk::write_vtk(&mut buf, net, &events, pcn * c.gamma / d_mean)
            .map_err(RunError::Vtk)?;
        files.push((PathBuf::from("vtk").join(format!("{rid}_pc{pcn}.vtk")), buf));
    }
    let runs = runs_row(study, run, p, net, hyg, d_mean)?;
    timings.observe = t.elapsed().as_secs_f64();
    Ok(RunTables {
        parts,
        files,
        timings: timings_row(rid, &timings)?,
        runs,
    })
}

/// The one place that writes a run: extra files, observable tables, timings, and the `runs`
/// part last (a run is done when its `runs` part exists).
pub fn write_run(ds: &Dataset, rid: &str, t: &RunTables) -> Result<(), RunError> {
    for (rel, bytes) in &t.files {
        let path = ds.dir.join(rel);
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|source| RunError::Io {
                path: dir.display().to_string(),
                source,
            })?;
        }
        crate::store::write_atomic(&path, bytes)?;
    }
    for (table, batch) in &t.parts {
        ds.write_part(table.name, rid, batch)?;
    }
    ds.write_part(timings::TABLE.name, rid, &t.timings)?;
    ds.write_part(runs::TABLE.name, rid, &t.runs)?;
    Ok(())
}
