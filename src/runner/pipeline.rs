//! One run as a chain of pure compute stages — packing → network (+ hygiene) → events →
//! observable tables — that return [`RunTables`], and ONE place that writes them,
//! [`write_run`] (the `runs` part last: it marks the run as done).
//!
//! Adding a table: define it in `store::schema`, write a stage `fn x_table(..) ->
//! Result<RecordBatch, String>` that fills a [`Batch`] of it, and push its result onto
//! `RunTables::parts` in [`compute`]; nothing else changes.

use crate::drainage::{self, DrainageSpec, Schedule};
use crate::mechanics::dem::DemState;
use crate::network::hygiene::{self, Hygiene};
use crate::network::{self, NetworkOptions, PoreClass, PoreNetwork};
use crate::observe::{self, layers::LayerOptions, subdomains::Shape, subdomains::Subdomain};
use crate::packing::{self, info, Packing};
use crate::store::schema::{self as tab, Batch, TableDef};
use crate::store::{Dataset, VERSION};
use crate::study::schema::{
    MechanicsSection, ScheduleSpec, SubdomainShape, WallThroatSpec, WallsSpec,
};
use crate::study::StableKey;
use crate::study::{Config, PackingSource, RunSpec, Study};
use arrow_array::RecordBatch;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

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
pub fn packing_of(run: &RunSpec, study: &Study) -> Result<(Packing, Option<DemState>), String> {
    match &run.config.packing {
        PackingSource::Generate(spec) => match &run.config.consolidate {
            Some(c) => {
                let st = consolidated(spec, c, study.file.mechanics.as_ref(), run.packing_seed)?;
                Ok((crate::mechanics::oedometer::packing_of(&st), Some(st)))
            }
            None => packing::generate(spec, run.packing_seed)
                .map(|p| (p, None))
                .map_err(|e| e.to_string()),
        },
        PackingSource::Files(_) => {
            let f = run
                .packing_file()
                .ok_or_else(|| format!("no packing file for sample {}", run.seed_index))?;
            if crate::study::expand::is_state_file(f) {
                let st = crate::mechanics::dem::io::read(f).map_err(|e| e.to_string())?;
                Ok((crate::mechanics::oedometer::packing_of(&st), Some(st)))
            } else {
                packing::io::read(f)
                    .map(|p| (p, None))
                    .map_err(|e| e.to_string())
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
) -> Result<DemState, String> {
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
    let r = cons::consolidate_cloud(&cloud, seed, &params)
        .map_err(|e| format!("consolidation: {e}"))?;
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
pub fn run_group(study: &Study, ds: &Dataset, group: &[RunSpec]) -> Vec<Result<(), String>> {
    let Some(first) = group.first() else {
        return Vec::new();
    };
    let t = Instant::now();
    let (packing, state) = match packing_of(first, study) {
        Ok(p) => p,
        Err(e) => return group.iter().map(|_| Err(format!("packing: {e}"))).collect(),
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
fn source_name(run: &RunSpec) -> String {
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
pub fn network_stage(packing: &Packing, run: &RunSpec) -> Result<(PoreNetwork, Hygiene), String> {
    let at = |e: network::NetworkError| format!("network of {}: {e}", source_name(run));
    let mut net = network::build(packing, &network_options(&run.config)).map_err(at)?;
    let h = checked(packing, &mut net).map_err(at)?;
    Ok((net, h))
}

/// The invariants and hygiene checks of a network (see [`network_stage`]); sliver pores are
/// clamped to zero void first (`hygiene::clamp_slivers`).
pub fn checked(packing: &Packing, net: &mut PoreNetwork) -> Result<Hygiene, network::NetworkError> {
    let clamped = hygiene::clamp_slivers(packing, net);
    let mut h = hygiene::check(packing, net)?;
    h.min_void_volume = h.min_void_volume.min(clamped.raw_min_void_volume);
    network::validate(net)?;
    Ok(h)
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

fn err(what: &'static str) -> impl Fn(String) -> String {
    move |e| format!("{what}: {e}")
}
fn s(e: &dyn std::fmt::Display) -> String {
    e.to_string()
}

/// Drainage and observable stages of one run: every table it writes (pure; no I/O).
#[allow(clippy::too_many_arguments)]
pub fn compute(
    study: &Study,
    run: &RunSpec,
    p: &Packing,
    state: Option<&DemState>,
    net: &PoreNetwork,
    hyg: &Hygiene,
    mut timings: Timings,
) -> Result<RunTables, String> {
    let c = &run.config;
    let obs = &study.file.observe;
    let rid = &run.run_id;
    let d_mean = p.mean_diameter();
    let spec = drainage_spec(c, &study.file.drainage.schedule, d_mean);
    let t = Instant::now();
    let events = drainage::solve(net, &spec).map_err(|e| format!("drainage: {e}"))?;
    timings.drainage = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let at_steps = obs.at_steps.as_ref();
    let keep = |step: u32| at_steps.is_none_or(|v| v.contains(&(step as usize)));
    let cv = observe::curve::curve(net, &events)
        .map_err(|e| s(&e))
        .map_err(err("curve"))?;
    let mut parts = vec![(&tab::curves::TABLE, curves_table(rid, &cv)?)];
    if obs.layers > 0 {
        let t = layers_table(rid, net, &events, obs.layers, &cv.pc_norm, &keep)?;
        parts.push((&tab::layers::TABLE, t));
    }
    if let Some(sd) = &obs.subdomains {
        let t = subdomains_table(rid, sd, p, net, &events, d_mean, &cv.pc_norm, &keep)?;
        parts.push((&tab::subdomains::TABLE, t));
    }
    parts.push((
        &tab::clusters::TABLE,
        clusters_table(rid, net, &events, d_mean, c.gamma)?,
    ));
    if obs.pores {
        parts.push((
            &tab::pores::TABLE,
            pores_table(rid, net, &events, obs.layers)?,
        ));
    }
    if !obs.forces_at.is_empty() {
        parts.extend(super::force_tables::force_tables(
            rid,
            p,
            net,
            &events,
            &obs.forces_at,
        )?);
    }
    let mut files = Vec::new();
    for pcn in &obs.vtk_at {
        let mut buf = Vec::new();
        observe::vtk::write_vtk(&mut buf, net, &events, pcn * c.gamma / d_mean)
            .map_err(|e| format!("vtk: {e}"))?;
        files.push((PathBuf::from("vtk").join(format!("{rid}_pc{pcn}.vtk")), buf));
    }
    let mut fun_run = None;
    if let Some(m) = &study.file.mechanics {
        // study::expand::validate guarantees a state; a missing one is a runner bug.
        let st =
            state.ok_or_else(|| format!("mechanics: {} has no DEM state", source_name(run)))?;
        let (tables, lr) = super::mech_tables::mech_tables(rid, st, net, &events, &cv.sw, m)?;
        parts.extend(tables);
        fun_run = Some((m, lr));
    }
    if fun_run.is_some() || study.file.pendular.is_some() {
        // The pendular saturations count side pores unless they are closed (thesis Listing
        // 7.1: getSaturation(True); pendular::cycle), unlike `curves.sw` (interior pores).
        let sw_fun = if events.side == drainage::Side::Closed {
            &cv.sw
        } else {
            &cv.sw_with_side
        };
        parts.extend(super::pendular_tables::pendular_tables(
            rid,
            p,
            state,
            net,
            &events,
            sw_fun,
            study.file.pendular.as_ref(),
            fun_run.as_ref().map(|(m, lr)| (*m, lr)),
        )?);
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
pub fn write_run(ds: &Dataset, rid: &str, t: &RunTables) -> Result<(), String> {
    for (rel, bytes) in &t.files {
        let path = ds.dir.join(rel);
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        }
        crate::store::write_atomic(&path, bytes).map_err(|e| e.to_string())?;
    }
    for (table, batch) in &t.parts {
        ds.write_part(table.name, rid, batch)
            .map_err(|e| e.to_string())?;
    }
    ds.write_part(tab::timings::TABLE.name, rid, &t.timings)
        .map_err(|e| e.to_string())?;
    ds.write_part(tab::runs::TABLE.name, rid, &t.runs)
        .map_err(|e| e.to_string())?;
    Ok(())
}

fn curves_table(rid: &str, cv: &observe::curve::Curve) -> Result<RecordBatch, String> {
    use tab::curves as t;
    Batch::new(&t::TABLE)
        .set_str(t::RUN_ID, rid, cv.step.len())
        .set(t::STEP, cv.step.clone())
        .set(t::PC, cv.pc.clone())
        .set(t::PC_NORM, cv.pc_norm.clone())
        .set(t::SW, cv.sw.clone())
        .set(t::SW_WITH_SIDE, cv.sw_with_side.clone())
        .set(t::DEPTH_NORM, cv.depth_norm.clone())
        .set(t::N_INVADED, cv.n_invaded.clone())
        .set(t::N_TRAPPED, cv.n_trapped.clone())
        .finish()
        .map_err(|e| format!("curves table: {e}"))
}

fn layers_table(
    rid: &str,
    net: &PoreNetwork,
    events: &drainage::Events,
    n_layers: u32,
    pc_norm: &[f64],
    keep: &dyn Fn(u32) -> bool,
) -> Result<RecordBatch, String> {
    use tab::layers as t;
    let box_y = (net.bbox.min[1], net.bbox.max[1] - net.bbox.min[1]);
    let ly = observe::layers::layers(
        net,
        events,
        &LayerOptions {
            n_layers: n_layers as usize,
            include_side: false,
        },
    )
    .map_err(|e| s(&e))
    .map_err(err("layers"))?;
    let idx: Vec<usize> = (0..ly.step.len()).filter(|&i| keep(ly.step[i])).collect();
    let pick = |v: &Vec<f64>| idx.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    Batch::new(&t::TABLE)
        .set_str(t::RUN_ID, rid, idx.len())
        .set(t::STEP, idx.iter().map(|&i| ly.step[i]).collect())
        .set(
            t::PC_NORM,
            idx.iter().map(|&i| pc_norm[ly.step[i] as usize]).collect(),
        )
        .set(t::LAYER, idx.iter().map(|&i| ly.layer[i]).collect())
        .set(t::Y_LO, pick(&ly.y_lo))
        .set(t::Y_HI, pick(&ly.y_hi))
        .set(
            t::Y_LO_NORM,
            idx.iter()
                .map(|&i| (ly.y_lo[i] - box_y.0) / box_y.1)
                .collect(),
        )
        .set(
            t::Y_HI_NORM,
            idx.iter()
                .map(|&i| (ly.y_hi[i] - box_y.0) / box_y.1)
                .collect(),
        )
        .set(t::POROSITY, pick(&ly.porosity))
        .set(t::SW, pick(&ly.sw))
        .set(t::N_PORES, idx.iter().map(|&i| ly.n_pores[i]).collect())
        .finish()
        .map_err(|e| format!("layers table: {e}"))
}

#[allow(clippy::too_many_arguments)]
fn subdomains_table(
    rid: &str,
    sd: &crate::study::schema::SubdomainSpec,
    p: &Packing,
    net: &PoreNetwork,
    events: &drainage::Events,
    d_mean: f64,
    pc_norm: &[f64],
    keep: &dyn Fn(u32) -> bool,
) -> Result<RecordBatch, String> {
    use tab::subdomains as t;
    let b = net.bbox;
    let mut doms = Vec::new();
    let mut centre_ids = Vec::new();
    let mut sizes_d = Vec::new();
    let mut cid = 0u32;
    for i in 0..sd.grid[0] {
        for j in 0..sd.grid[1] {
            for k in 0..sd.grid[2] {
                let f = |ax: usize, q: u32, g: u32| {
                    b.min[ax] + (q as f64 + 0.5) / g as f64 * (b.max[ax] - b.min[ax])
                };
                let center = [
                    f(0, i, sd.grid[0]),
                    f(1, j, sd.grid[1]),
                    f(2, k, sd.grid[2]),
                ];
                for sz in &sd.sizes_dmean {
                    let size = sz.0 * d_mean;
                    let shape = match sd.shape {
                        SubdomainShape::Cube => Shape::Cube { side: size },
                        SubdomainShape::Sphere => Shape::Sphere { radius: 0.5 * size },
                    };
                    doms.push(Subdomain { center, shape });
                    centre_ids.push(cid);
                    sizes_d.push(sz.0);
                }
                cid += 1;
            }
        }
    }
    let st = observe::subdomains::subdomains(net, events, &doms, true)
        .map_err(|e| s(&e))
        .map_err(err("subdomains"))?;
    // Spheres whose centre lies inside each subdomain (N_sub of thesis §5.3).
    let n_sph: Vec<u32> = doms
        .iter()
        .map(|d| {
            p.centers
                .iter()
                .filter(|x| match d.shape {
                    Shape::Cube { side } => (0..3).all(|a| (x[a] - d.center[a]).abs() < 0.5 * side),
                    Shape::Sphere { radius } => {
                        (0..3).map(|a| (x[a] - d.center[a]).powi(2)).sum::<f64>() < radius * radius
                    }
                })
                .count() as u32
        })
        .collect();
    let idx: Vec<usize> = (0..st.step.len()).filter(|&i| keep(st.step[i])).collect();
    let dom = |i: usize| st.subdomain[i] as usize;
    Batch::new(&t::TABLE)
        .set_str(t::RUN_ID, rid, idx.len())
        .set(t::STEP, idx.iter().map(|&i| st.step[i]).collect())
        .set(
            t::PC_NORM,
            idx.iter().map(|&i| pc_norm[st.step[i] as usize]).collect(),
        )
        .set(
            t::CENTER_ID,
            idx.iter().map(|&i| centre_ids[dom(i)]).collect(),
        )
        .set(t::SIZE, idx.iter().map(|&i| sizes_d[dom(i)]).collect())
        .set(t::SIZE_M, idx.iter().map(|&i| st.size[i]).collect())
        .set(t::CX, idx.iter().map(|&i| st.center_x[i]).collect())
        .set(t::CY, idx.iter().map(|&i| st.center_y[i]).collect())
        .set(t::CZ, idx.iter().map(|&i| st.center_z[i]).collect())
        .set(t::N_SPHERES, idx.iter().map(|&i| n_sph[dom(i)]).collect())
        .set(t::N_PORES, idx.iter().map(|&i| st.n_pores[i]).collect())
        .set(t::POROSITY, idx.iter().map(|&i| st.porosity[i]).collect())
        .set(t::SW, idx.iter().map(|&i| st.sw[i]).collect())
        .finish()
        .map_err(|e| format!("subdomains table: {e}"))
}

fn clusters_table(
    rid: &str,
    net: &PoreNetwork,
    events: &drainage::Events,
    d_mean: f64,
    gamma: f64,
) -> Result<RecordBatch, String> {
    use tab::clusters as t;
    let cl = observe::clusters::trapped_clusters(net, events)
        .map_err(|e| s(&e))
        .map_err(err("clusters"))?;
    let counted: f64 = (0..net.n_pores())
        .filter(|&q| matches!(net.pore_class[q], PoreClass::Interior | PoreClass::Side))
        .map(|q| net.pore_volume[q])
        .sum();
    Batch::new(&t::TABLE)
        .set_str(t::RUN_ID, rid, cl.cluster_id.len())
        .set(t::CLUSTER_ID, cl.cluster_id.clone())
        .set(t::N_PORES, cl.n_pores.clone())
        .set(t::VOLUME, cl.volume.clone())
        .set(
            t::VOLUME_FRACTION,
            cl.volume
                .iter()
                .map(|v| if counted > 0.0 { v / counted } else { 0.0 })
                .collect(),
        )
        .set(t::TRAPPED_AT, cl.trapped_at.clone())
        // p̄c = pc·D̄/γ (thesis eq. 4.1)
        .set(
            t::TRAPPED_AT_NORM,
            cl.trapped_at.iter().map(|x| x * d_mean / gamma).collect(),
        )
        .set(t::CX, cl.centroid_x.clone())
        .set(t::CY, cl.centroid_y.clone())
        .set(t::CZ, cl.centroid_z.clone())
        .finish()
        .map_err(|e| format!("clusters table: {e}"))
}

/// Stable text of a pore class in the `pores` table.
pub fn pore_class_name(c: PoreClass) -> &'static str {
    match c {
        PoreClass::Interior => "Interior",
        PoreClass::Side => "Side",
        PoreClass::WReservoir => "WReservoir",
        PoreClass::NwReservoir => "NwReservoir",
    }
}

fn pores_table(
    rid: &str,
    net: &PoreNetwork,
    events: &drainage::Events,
    n_layers: u32,
) -> Result<RecordBatch, String> {
    use tab::pores as t;
    let np = net.n_pores();
    let nl = n_layers.max(1) as f64;
    let box_y = (net.bbox.min[1], net.bbox.max[1] - net.bbox.min[1]);
    Batch::new(&t::TABLE)
        .set_str(t::RUN_ID, rid, np)
        .set(t::PORE_ID, (0..np as u32).collect())
        .set(t::X, net.pore_center.iter().map(|c| c[0]).collect())
        .set(t::Y, net.pore_center.iter().map(|c| c[1]).collect())
        .set(t::Z, net.pore_center.iter().map(|c| c[2]).collect())
        .set(t::VOLUME, net.pore_volume.clone())
        .set(
            t::CLASS,
            net.pore_class
                .iter()
                .map(|&c| pore_class_name(c).to_string())
                .collect(),
        )
        .set(
            t::LAYER,
            net.pore_center
                .iter()
                .map(|c| {
                    (((c[1] - box_y.0) / box_y.1 * nl)
                        .floor()
                        .clamp(0.0, nl - 1.0)) as u32
                })
                .collect(),
        )
        .set(t::INVADED_AT, events.invaded_at.clone())
        .set(t::TRAPPED_AT, events.trapped_at.clone())
        .finish()
        .map_err(|e| format!("pores table: {e}"))
}

fn timings_row(rid: &str, tm: &Timings) -> Result<RecordBatch, String> {
    use tab::timings as t;
    Batch::new(&t::TABLE)
        .set_str(t::RUN_ID, rid, 1)
        .set(t::PACKING_S, vec![tm.packing])
        .set(t::NETWORK_S, vec![tm.network])
        .set(t::DRAINAGE_S, vec![tm.drainage])
        .set(t::OBSERVE_S, vec![tm.observe])
        .set(t::THREADS, vec![rayon::current_num_threads() as u32])
        .finish()
        .map_err(|e| e.to_string())
}

fn runs_row(
    study: &Study,
    run: &RunSpec,
    p: &Packing,
    net: &PoreNetwork,
    hyg: &Hygiene,
    d_mean: f64,
) -> Result<RecordBatch, String> {
    use tab::runs as t;
    let c = &run.config;
    let inf = info::describe(p, 2.0);
    let size = p.bbox.size();
    Batch::new(&t::TABLE)
        .set_str(t::RUN_ID, &run.run_id, 1)
        .set_str(t::STUDY, study.name(), 1)
        .set(t::CONFIG_ID, vec![c.id as u32])
        .set_str(t::CONFIG_KEY, &c.key, 1)
        .set_str(t::FAMILY, &family(c), 1)
        .set(t::SEED_INDEX, vec![run.seed_index])
        .set(t::PACKING_SEED, vec![run.packing_seed])
        .set_str(t::PSD, &c.psd_label, 1)
        .set_str(t::N_TARGET, &c.n_label, 1)
        .set(
            t::ASPECT,
            vec![if c.aspect > 0.0 {
                c.aspect
            } else {
                size[1] / size[0]
            }],
        )
        .set_str(t::POROSITY_TARGET, &c.porosity_label, 1)
        .set_str(t::WALL_THROAT, c.wall_throat.key(), 1)
        .set_str(t::WALLS, c.walls.key(), 1)
        .set(t::GAMMA, vec![c.gamma])
        .set_str(t::TRAPPING, c.trapping.key(), 1)
        .set_str(t::SIDE, c.side.key(), 1)
        .set_str(t::CASCADE, c.cascade.key(), 1)
        .set(t::N_SPHERES, vec![p.len() as u64])
        .set(t::N_PORES, vec![net.n_pores() as u64])
        .set(t::N_THROATS, vec![net.n_throats() as u64])
        .set(t::BOX_X, vec![size[0]])
        .set(t::BOX_Y, vec![size[1]])
        .set(t::BOX_Z, vec![size[2]])
        .set(t::POROSITY, vec![inf.box_porosity])
        .set(
            t::CORE_POROSITY,
            vec![inf.core_porosity.unwrap_or(f64::NAN)],
        )
        .set(t::D_MEAN, vec![d_mean])
        .set_str(t::D_MEAN_KIND, "number", 1)
        .set(t::COORDINATION, vec![inf.coordination])
        .set(t::MAX_OVERLAP, vec![inf.max_overlap])
        .set(t::N_HIDDEN, vec![hyg.n_hidden])
        .set(t::N_WALL_CROSSING, vec![hyg.n_wall_crossing])
        .set(t::MAX_WALL_CROSSING, vec![hyg.max_wall_crossing])
        .set(t::MIN_VOID_VOLUME, vec![hyg.min_void_volume])
        .set_str(t::VERSION, VERSION, 1)
        .set_str(t::SPEC_HASH, &study.spec_hash, 1)
        .finish()
        .map_err(|e| e.to_string())
}
