//! One run as a pure chain packing → network → events → observables, and the writing of its
//! tables (the `runs` part last: it marks the run as done).

use crate::drainage::{self, Cascade, DrainageSpec, Schedule, Side, Trapping};
use crate::network::{self, NetworkOptions, PoreClass, PoreNetwork, WallPlacement, WallThroat};
use crate::observe::{self, layers::LayerOptions, subdomains::Shape, subdomains::Subdomain};
use crate::packing::{self, info, Packing};
use crate::store::tables::Columns;
use crate::store::{Dataset, VERSION};
use crate::study::expand::kebab;
use crate::study::schema::{
    CascadeSpec, ScheduleSpec, SideSpec, SubdomainShape, TrappingSpec, WallThroatSpec, WallsSpec,
};
use crate::study::{Config, PackingSource, RunSpec, Study};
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

/// Produces the packing of a run.
pub fn packing_of(run: &RunSpec) -> Result<Packing, String> {
    match &run.config.packing {
        PackingSource::Generate(spec) => {
            packing::generate(spec, run.packing_seed).map_err(|e| e.to_string())
        }
        PackingSource::Files(_) => {
            let f = run
                .packing_file()
                .ok_or_else(|| format!("no packing file for sample {}", run.seed_index))?;
            packing::io::read(f).map_err(|e| e.to_string())
        }
    }
}

/// Network options of a configuration.
pub fn network_options(c: &Config) -> NetworkOptions {
    NetworkOptions {
        wall_throat: match c.wall_throat {
            WallThroatSpec::Inscribed => WallThroat::Inscribed,
            WallThroatSpec::Msp => WallThroat::Msp,
        },
        walls: match c.walls {
            WallsSpec::FileBox => WallPlacement::FileBox,
            WallsSpec::SphereBounds => WallPlacement::SphereBounds,
        },
        gamma: c.gamma,
        ..Default::default()
    }
}

/// Drainage spec of a configuration (D̄ = number-mean diameter of the packing).
pub fn drainage_spec(c: &Config, schedule: &ScheduleSpec, d_mean: f64) -> DrainageSpec {
    DrainageSpec {
        trapping: match c.trapping {
            TrappingSpec::With => Trapping::With,
            TrappingSpec::Without => Trapping::Without,
        },
        cascade: match c.cascade {
            CascadeSpec::PerStep => Cascade::PerStep,
            CascadeSpec::Continuous => Cascade::Continuous,
        },
        side: match c.side {
            SideSpec::Open => Side::Open,
            SideSpec::Closed => Side::Closed,
            SideSpec::ClosedThroats => Side::ClosedThroats,
        },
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

/// Runs a group of runs sharing one packing; one result per run. Networks are shared between
/// runs of the group with equal network options (e.g. open/closed side of one seed).
pub fn run_group(study: &Study, ds: &Dataset, group: &[RunSpec]) -> Vec<Result<(), String>> {
    let Some(first) = group.first() else {
        return Vec::new();
    };
    let t = Instant::now();
    let packing = match packing_of(first) {
        Ok(p) => p,
        Err(e) => return group.iter().map(|_| Err(format!("packing: {e}"))).collect(),
    };
    let t_packing = t.elapsed().as_secs_f64();
    let mut nets: Vec<(NetKey, Arc<PoreNetwork>)> = Vec::new();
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
            let net = match nets.iter().find(|(k, _)| *k == key) {
                Some((_, n)) => n.clone(),
                None => {
                    let t = Instant::now();
                    let n = Arc::new(
                        network::build(&packing, &network_options(c))
                            .map_err(|e| format!("network: {e}"))?,
                    );
                    timings.network = t.elapsed().as_secs_f64();
                    nets.push((key, n.clone()));
                    n
                }
            };
            execute(study, ds, run, &packing, &net, timings)
        })
        .collect()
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

fn execute(
    study: &Study,
    ds: &Dataset,
    run: &RunSpec,
    p: &Packing,
    net: &PoreNetwork,
    mut timings: Timings,
) -> Result<(), String> {
    let c = &run.config;
    let obs = &study.file.observe;
    let d_mean = p.mean_diameter();
    let spec = drainage_spec(c, &study.file.drainage.schedule, d_mean);
    let t = Instant::now();
    let events = drainage::solve(net, &spec).map_err(|e| format!("drainage: {e}"))?;
    timings.drainage = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let rid = &run.run_id;
    fn err(what: &'static str) -> impl Fn(String) -> String {
        move |e| format!("{what}: {e}")
    }
    let s = |e: &dyn std::fmt::Display| e.to_string();
    // curves
    let cv = observe::curve::curve(net, &events)
        .map_err(|e| s(&e))
        .map_err(err("curve"))?;
    let n = cv.step.len();
    let curves = Columns::new()
        .str_const("run_id", rid, n)
        .u32("step", cv.step.clone())
        .f64("pc", cv.pc.clone())
        .f64("pc_norm", cv.pc_norm.clone())
        .f64("sw", cv.sw.clone())
        .f64_or_null("sw_with_side", cv.sw_with_side.clone())
        .f64("depth_norm", cv.depth_norm.clone())
        .u32("n_invaded", cv.n_invaded.clone())
        .u32("n_trapped", cv.n_trapped.clone())
        .finish()
        .map_err(|e| format!("curves table: {e}"))?;
    let mut parts = vec![("curves", curves)];
    let box_y = (net.bbox.min[1], net.bbox.max[1] - net.bbox.min[1]);
    let at_steps = obs.at_steps.as_ref();
    let keep = |step: u32| at_steps.is_none_or(|v| v.contains(&(step as usize)));
    if obs.layers > 0 {
        let ly = observe::layers::layers(
            net,
            &events,
            &LayerOptions {
                n_layers: obs.layers as usize,
                include_side: false,
            },
        )
        .map_err(|e| s(&e))
        .map_err(err("layers"))?;
        let idx: Vec<usize> = (0..ly.step.len()).filter(|&i| keep(ly.step[i])).collect();
        let pick = |v: &Vec<f64>| idx.iter().map(|&i| v[i]).collect::<Vec<f64>>();
        let tab = Columns::new()
            .str_const("run_id", rid, idx.len())
            .u32("step", idx.iter().map(|&i| ly.step[i]).collect())
            .f64(
                "pc_norm",
                idx.iter()
                    .map(|&i| cv.pc_norm[ly.step[i] as usize])
                    .collect(),
            )
            .u32("layer", idx.iter().map(|&i| ly.layer[i]).collect())
            .f64("y_lo", pick(&ly.y_lo))
            .f64("y_hi", pick(&ly.y_hi))
            .f64(
                "y_lo_norm",
                idx.iter()
                    .map(|&i| (ly.y_lo[i] - box_y.0) / box_y.1)
                    .collect(),
            )
            .f64(
                "y_hi_norm",
                idx.iter()
                    .map(|&i| (ly.y_hi[i] - box_y.0) / box_y.1)
                    .collect(),
            )
            .f64_or_null("porosity", pick(&ly.porosity))
            .f64_or_null("sw", pick(&ly.sw))
            .u32("n_pores", idx.iter().map(|&i| ly.n_pores[i]).collect())
            .finish()
            .map_err(|e| format!("layers table: {e}"))?;
        parts.push(("layers", tab));
    }
    if let Some(sd) = &obs.subdomains {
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
        let st = observe::subdomains::subdomains(net, &events, &doms, true)
            .map_err(|e| s(&e))
            .map_err(err("subdomains"))?;
        // Spheres whose centre lies inside each subdomain (N_sub of thesis §5.3).
        let n_sph: Vec<u32> = doms
            .iter()
            .map(|d| {
                p.centers
                    .iter()
                    .filter(|x| match d.shape {
                        Shape::Cube { side } => {
                            (0..3).all(|a| (x[a] - d.center[a]).abs() < 0.5 * side)
                        }
                        Shape::Sphere { radius } => {
                            (0..3).map(|a| (x[a] - d.center[a]).powi(2)).sum::<f64>()
                                < radius * radius
                        }
                    })
                    .count() as u32
            })
            .collect();
        let idx: Vec<usize> = (0..st.step.len()).filter(|&i| keep(st.step[i])).collect();
        let dom = |i: usize| st.subdomain[i] as usize;
        let tab = Columns::new()
            .str_const("run_id", rid, idx.len())
            .u32("step", idx.iter().map(|&i| st.step[i]).collect())
            .f64(
                "pc_norm",
                idx.iter()
                    .map(|&i| cv.pc_norm[st.step[i] as usize])
                    .collect(),
            )
            .u32(
                "center_id",
                idx.iter().map(|&i| centre_ids[dom(i)]).collect(),
            )
            .f64("size", idx.iter().map(|&i| sizes_d[dom(i)]).collect())
            .f64("size_m", idx.iter().map(|&i| st.size[i]).collect())
            .f64("cx", idx.iter().map(|&i| st.center_x[i]).collect())
            .f64("cy", idx.iter().map(|&i| st.center_y[i]).collect())
            .f64("cz", idx.iter().map(|&i| st.center_z[i]).collect())
            .u32("n_spheres", idx.iter().map(|&i| n_sph[dom(i)]).collect())
            .u32("n_pores", idx.iter().map(|&i| st.n_pores[i]).collect())
            .f64_or_null("porosity", idx.iter().map(|&i| st.porosity[i]).collect())
            .f64_or_null("sw", idx.iter().map(|&i| st.sw[i]).collect())
            .finish()
            .map_err(|e| format!("subdomains table: {e}"))?;
        parts.push(("subdomains", tab));
    }
    let cl = observe::clusters::trapped_clusters(net, &events)
        .map_err(|e| s(&e))
        .map_err(err("clusters"))?;
    let counted: f64 = (0..net.n_pores())
        .filter(|&q| matches!(net.pore_class[q], PoreClass::Interior | PoreClass::Side))
        .map(|q| net.pore_volume[q])
        .sum();
    let nc = cl.cluster_id.len();
    let clusters = Columns::new()
        .str_const("run_id", rid, nc)
        .u32("cluster_id", cl.cluster_id.clone())
        .u32("n_pores", cl.n_pores.clone())
        .f64("volume", cl.volume.clone())
        .f64(
            "volume_fraction",
            cl.volume
                .iter()
                .map(|v| if counted > 0.0 { v / counted } else { 0.0 })
                .collect(),
        )
        .f64("trapped_at", cl.trapped_at.clone())
        .f64(
            "trapped_at_norm",
            cl.trapped_at.iter().map(|x| x * d_mean / c.gamma).collect(),
        )
        .f64("cx", cl.centroid_x.clone())
        .f64("cy", cl.centroid_y.clone())
        .f64("cz", cl.centroid_z.clone())
        .finish()
        .map_err(|e| format!("clusters table: {e}"))?;
    parts.push(("clusters", clusters));
    if obs.pores {
        let np = net.n_pores();
        let nl = obs.layers.max(1) as f64;
        let tab = Columns::new()
            .str_const("run_id", rid, np)
            .u32("pore_id", (0..np as u32).collect())
            .f64("x", net.pore_center.iter().map(|c| c[0]).collect())
            .f64("y", net.pore_center.iter().map(|c| c[1]).collect())
            .f64("z", net.pore_center.iter().map(|c| c[2]).collect())
            .f64("volume", net.pore_volume.clone())
            .str(
                "class",
                net.pore_class.iter().map(|c| format!("{c:?}")).collect(),
            )
            .u32(
                "layer",
                net.pore_center
                    .iter()
                    .map(|c| {
                        (((c[1] - box_y.0) / box_y.1 * nl)
                            .floor()
                            .clamp(0.0, nl - 1.0)) as u32
                    })
                    .collect(),
            )
            .f64_or_null("invaded_at", events.invaded_at.clone())
            .f64_or_null("trapped_at", events.trapped_at.clone())
            .finish()
            .map_err(|e| format!("pores table: {e}"))?;
        parts.push(("pores", tab));
    }
    for pcn in &obs.vtk_at {
        let mut buf = Vec::new();
        observe::vtk::write_vtk(&mut buf, net, &events, pcn * c.gamma / d_mean)
            .map_err(|e| format!("vtk: {e}"))?;
        let dir = ds.dir.join("vtk");
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        crate::store::write_atomic(&dir.join(format!("{rid}_pc{pcn}.vtk")), &buf)
            .map_err(|e| e.to_string())?;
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
    let inf = info::describe(p, 2.0);
    timings.observe = t.elapsed().as_secs_f64();
    for (table, batch) in &parts {
        ds.write_part(table, rid, batch)
            .map_err(|e| e.to_string())?;
    }
    let timing_batch = Columns::new()
        .str_const("run_id", rid, 1)
        .f64("packing_s", vec![timings.packing])
        .f64("network_s", vec![timings.network])
        .f64("drainage_s", vec![timings.drainage])
        .f64("observe_s", vec![timings.observe])
        .u32("threads", vec![rayon::current_num_threads() as u32])
        .finish()
        .map_err(|e| e.to_string())?;
    ds.write_part("timings", rid, &timing_batch)
        .map_err(|e| e.to_string())?;
    let size = p.bbox.size();
    let runs = Columns::new()
        .str_const("run_id", rid, 1)
        .str_const("study", study.name(), 1)
        .u32("config_id", vec![c.id as u32])
        .str_const("config_key", &c.key, 1)
        .str_const("family", &family(c), 1)
        .u64("seed_index", vec![run.seed_index])
        .u64("packing_seed", vec![run.packing_seed])
        .str_const("psd", &c.psd_label, 1)
        .str_const("n_target", &c.n_label, 1)
        .f64(
            "aspect",
            vec![if c.aspect > 0.0 {
                c.aspect
            } else {
                size[1] / size[0]
            }],
        )
        .str_const("porosity_target", &c.porosity_label, 1)
        .str_const("wall_throat", &kebab(&c.wall_throat), 1)
        .str_const("walls", &kebab(&c.walls), 1)
        .f64("gamma", vec![c.gamma])
        .str_const("trapping", &kebab(&c.trapping), 1)
        .str_const("side", &kebab(&c.side), 1)
        .str_const("cascade", &kebab(&c.cascade), 1)
        .u64("n_spheres", vec![p.len() as u64])
        .u64("n_pores", vec![net.n_pores() as u64])
        .u64("n_throats", vec![net.n_throats() as u64])
        .f64("box_x", vec![size[0]])
        .f64("box_y", vec![size[1]])
        .f64("box_z", vec![size[2]])
        .f64("porosity", vec![inf.box_porosity])
        .f64_or_null("core_porosity", vec![inf.core_porosity.unwrap_or(f64::NAN)])
        .f64("d_mean", vec![d_mean])
        .str_const("d_mean_kind", "number", 1)
        .f64("coordination", vec![inf.coordination])
        .f64("max_overlap", vec![inf.max_overlap])
        .str_const("version", VERSION, 1)
        .str_const("spec_hash", &study.spec_hash, 1)
        .finish()
        .map_err(|e| e.to_string())?;
    ds.write_part("runs", rid, &runs)
        .map_err(|e| e.to_string())?;
    Ok(())
}
