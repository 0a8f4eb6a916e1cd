//! `porestudy packing consolidate`: DEM consolidation (mechanics::dem::consolidate).
use anyhow::{bail, Context, Result};
use clap::Args;
use porestudy::mechanics::dem::consolidate::{
    self, box_for_count, CloudSpec, ConsolidateParams, Consolidated, Protocol, Refd,
};
use porestudy::mechanics::dem::contact_law::ContactLaw;
use porestudy::mechanics::dem::{io as dem_io, InternalCompaction};
use porestudy::packing::{info, io, Aabb};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The options, boxed so that `PackingCmd` stays small (clippy::large_enum_variant).
#[derive(Args)]
pub struct ConsolidateArgs {
    #[command(flatten)]
    pub opts: Box<ConsolidateOpts>,
}

#[derive(Args)]
pub struct ConsolidateOpts {
    /// Start from this packing file (spheres kept, walls at its box) instead of a random cloud.
    pub input: Option<PathBuf>,
    /// Number of spheres of the random cloud.
    #[arg(short, long, conflicts_with = "input")]
    pub n: Option<usize>,
    /// Box aspect ratio H/L (H along y); the box holds the nominal spheres at --sizing-porosity.
    #[arg(long, conflicts_with_all = ["box_mm", "input"])]
    pub aspect: Option<f64>,
    /// Box edges in mm along x, y, z (e.g. 5,6,5).
    #[arg(long, value_delimiter = ',', conflicts_with = "input")]
    pub box_mm: Option<Vec<f64>>,
    /// Size distribution: `yade-glass-beads` (makeCloud's psdSizes of the thesis script and the
    /// YADE fixtures, 0.599–0.6/0.849–0.85/1.0–1.4 mm), another built-in name (glass-beads:
    /// point masses at 0.6 and 0.85 mm) or a CSV file `diameter_mm,cumulative_mass`.
    #[arg(long, default_value = "yade-glass-beads")]
    pub psd: String,
    /// Box porosity of the nominal spheres that sizes the box with --aspect (YADE fixtures: 0.39).
    #[arg(long, default_value_t = 0.39)]
    pub sizing_porosity: f64,
    /// makeCloud porosity: the nominal PSD is scaled down when it does not fit in V·(1 − this).
    #[arg(long, default_value_t = 0.65)]
    pub cloud_porosity: f64,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output DEM state (porestudy-dem-state 1).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Packing text output (default: the state path with extension .txt).
    #[arg(long)]
    pub packing_out: Option<PathBuf>,
    /// Per-check history CSV (stage, iter, friction, porosity, unbalanced, mean stress).
    #[arg(long)]
    pub history: Option<PathBuf>,
    /// Confining stress on every axis (Pa, compression).
    #[arg(long, default_value_t = 1e5)]
    pub stress: f64,
    /// Young's modulus of the contact law (Pa; thesis eq. 3.28).
    #[arg(long, default_value_t = 15e7)]
    pub young: f64,
    /// ks/kn ratio of the linear law (YADE "poisson" under FrictPhys; thesis eq. 3.29).
    #[arg(long, default_value_t = 0.4)]
    pub ks_kn: f64,
    /// Contact law: linear (thesis eqs. 3.28–3.30, YADE Cundall–Strack) or hertz-mindlin
    /// (YADE's MindlinPhys without damping); recorded in the state file.
    #[arg(long, default_value = "linear")]
    pub contact_law: ContactLaw,
    /// Poisson's ratio of the hertz-mindlin law (YADE "poisson" under MindlinPhys; default
    /// 0.4, the thesis card's value).
    #[arg(long)]
    pub poisson: Option<f64>,
    /// Sphere density (kg/m³).
    #[arg(long, default_value_t = 2600.0)]
    pub density: f64,
    /// Friction during radius growth (degrees).
    #[arg(long, default_value_t = 15.0)]
    pub friction_compaction: f64,
    /// Decrease the compaction friction stage by stage (REFD, thesis §4.2.3).
    #[arg(long)]
    pub refd: bool,
    /// REFD friction factor per stage.
    #[arg(long, default_value_t = 0.9)]
    pub refd_factor: f64,
    /// REFD iterations per stage.
    #[arg(long, default_value_t = 500)]
    pub refd_stage_iter: u64,
    /// REFD stops below this friction (degrees).
    #[arg(long, default_value_t = 0.05)]
    pub refd_min_friction: f64,
    /// REFD stops at or below this box porosity.
    #[arg(long, default_value_t = 0.34)]
    pub refd_target_porosity: f64,
    /// Final friction (degrees).
    #[arg(long, default_value_t = 30.0)]
    pub friction: f64,
    /// Wall friction (degrees).
    #[arg(long, default_value_t = 0.0)]
    pub wall_friction: f64,
    /// TriaxialStressController max_vel (m/s; the thesis script's 10).
    #[arg(long, default_value_t = 10.0)]
    pub max_vel: f64,
    /// Iteration cap of the growth.
    #[arg(long, default_value_t = 400_000)]
    pub max_iter_growth: u64,
    /// Iteration cap of the final relaxation.
    #[arg(long, default_value_t = 200_000)]
    pub max_iter_final: u64,
    /// Worker threads (0 = all cores); results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
}

fn params(a: &ConsolidateOpts) -> Result<ConsolidateParams> {
    let d = ConsolidateParams::default();
    if a.poisson.is_some() && a.contact_law == ContactLaw::Linear {
        bail!("--poisson is the hertz-mindlin law's; the linear law takes --ks-kn");
    }
    Ok(ConsolidateParams {
        stress: a.stress,
        young: a.young,
        ks_kn: a.ks_kn,
        law: a.contact_law,
        poisson: a.poisson.unwrap_or(d.poisson),
        density: a.density,
        wall_friction_deg: a.wall_friction,
        friction_compaction_deg: a.friction_compaction,
        friction_deg: a.friction,
        protocol: if a.refd {
            Protocol::Refd(Refd {
                factor: a.refd_factor,
                stage_iter: a.refd_stage_iter,
                min_friction_deg: a.refd_min_friction,
                target_porosity: a.refd_target_porosity,
                ..Refd::default()
            })
        } else {
            Protocol::Fixed
        },
        explicit: porestudy::mechanics::dem::ExplicitParams {
            max_vel: a.max_vel,
            ..d.explicit
        },
        growth: InternalCompaction::default(),
        max_iter_growth: a.max_iter_growth,
        max_iter_final: a.max_iter_final,
        ..d
    })
}

/// The packing path next to the state: the state path with extension `.txt`.
fn packing_path(a: &ConsolidateOpts) -> Result<PathBuf> {
    if let Some(p) = &a.packing_out {
        return Ok(p.clone());
    }
    let p = a.output.with_extension("txt");
    if p == a.output {
        bail!(
            "the state output {} ends in .txt, which is where the packing text goes by \
             default: choose another name or give --packing-out",
            a.output.display()
        );
    }
    Ok(p)
}

pub fn run(args: &ConsolidateArgs) -> Result<()> {
    let a = &*args.opts;
    super::check_output_folder(&a.output)?;
    let pack_out = packing_path(a)?;
    super::check_output_folder(&pack_out)?;
    let prm = params(a)?;
    consolidate::validate(&prm)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads)
        .build()
        .context("building the thread pool")?;
    let t0 = Instant::now();
    let res: Consolidated = match &a.input {
        Some(path) => {
            let p = io::read(path)?;
            let st = consolidate::state_from_packing(&p, &prm)?;
            pool.install(|| consolidate::consolidate(st, &prm))?
        }
        None => {
            let Some(n) = a.n else {
                bail!("give either a packing file IN or -n N (with --aspect A or --box-mm X,Y,Z)");
            };
            let psd = if a.psd == "yade-glass-beads" {
                consolidate::yade_psd()
            } else {
                super::packing_cmd::resolve_psd(&a.psd)?
            };
            let edges = match (&a.box_mm, a.aspect) {
                (Some(b), _) => {
                    if b.len() != 3 || !b.iter().all(|x| x.is_finite() && *x > 0.0) {
                        bail!("--box-mm needs three positive edges X,Y,Z in mm, got {b:?}");
                    }
                    [b[0] * 1e-3, b[1] * 1e-3, b[2] * 1e-3]
                }
                (None, asp) => {
                    if !(a.sizing_porosity > 0.0 && a.sizing_porosity < 1.0) {
                        bail!("--sizing-porosity {} must be in (0, 1)", a.sizing_porosity);
                    }
                    let asp = asp.unwrap_or(1.0);
                    if !(asp.is_finite() && asp > 0.0) {
                        bail!("--aspect {asp} must be finite and > 0");
                    }
                    box_for_count(&psd, n, asp, a.sizing_porosity)
                }
            };
            let spec = CloudSpec {
                psd,
                n,
                bbox: Aabb::new([0.0; 3], edges),
                porosity: a.cloud_porosity,
                max_try: 1000,
            };
            pool.install(|| consolidate::consolidate_cloud(&spec, a.seed, &prm))?
        }
    };
    let wall_s = t0.elapsed().as_secs_f64();
    dem_io::write(&res.state, &a.output)?;
    let pk = consolidate::to_packing(&res.state);
    io::write(&pk, &pack_out).with_context(|| format!("writing {}", pack_out.display()))?;
    if let Some(h) = &a.history {
        write_history(&res, h)?;
    }
    print_summary(&res, wall_s, &a.output, &pack_out);
    Ok(())
}

fn write_history(res: &Consolidated, path: &Path) -> Result<()> {
    let mut s = String::from("stage,iter,friction_deg,porosity,unbalanced,mean_stress_pa\n");
    for r in &res.history {
        let _ = writeln!(
            s,
            "{},{},{:e},{:e},{:e},{:e}",
            r.stage.name(),
            r.iter,
            r.friction_deg,
            r.porosity,
            r.unbalanced,
            r.mean_stress
        );
    }
    std::fs::write(path, s).with_context(|| format!("writing {}", path.display()))
}

fn print_summary(res: &Consolidated, wall_s: f64, state: &Path, pack: &Path) {
    let c = &res.coordination;
    let size = res.state.box_size();
    println!("state                {}", state.display());
    println!("packing              {}", pack.display());
    println!("spheres              {}", c.spheres);
    println!(
        "box_mm               {:.6} {:.6} {:.6}",
        size.x * 1e3,
        size.y * 1e3,
        size.z * 1e3
    );
    println!("porosity             {:.5}", res.porosity);
    println!("porosity_compacted   {:.5}", res.porosity_compacted);
    // Core porosity: the box shrunk by k number-mean diameters on every side (the wall layers
    // are loose, tests/fixtures/yade/README.md).
    let pk = consolidate::to_packing(&res.state);
    let n = pk.radii.len().max(1) as f64;
    let dmean = 2.0 * pk.radii.iter().sum::<f64>() / n;
    for k in [1.0, 2.0] {
        // Only a core at least 2 D̄ wide says anything (a smaller one holds a sphere or two).
        match info::core_box(&pk.bbox, k * dmean) {
            Some(core) if core.size().iter().all(|&e| e >= 2.0 * dmean) => println!(
                "porosity_core_{k}d     {:.5}",
                info::region_porosity(&pk, &core)
            ),
            _ => println!("porosity_core_{k}d     n/a (core narrower than 2 mean diameters)"),
        }
    }
    println!("mean_diameter_mm     {:.6}", dmean * 1e3);
    println!(
        "contacts             {} sphere-sphere, {} sphere-wall",
        c.sphere_contacts, c.wall_contacts
    );
    println!("coordination_z       {:.4}", c.z);
    println!("coordination_walls   {:.4}", c.z_with_walls);
    println!("coordination_mech    {:.4}", c.z_mechanical);
    println!("rattler_fraction     {:.4}", c.rattler_fraction);
    println!(
        "iterations           {} (growth {}, refd {} in {} stages, final {})",
        res.iterations(),
        res.iterations_growth,
        res.iterations_refd,
        res.refd_stages,
        res.iterations_final
    );
    println!(
        "friction_deg         {} (compaction ended at {:.5})",
        res.state.sphere_mat.friction_deg, res.friction_compaction_end_deg
    );
    println!("mean_stress_pa       {:.6e}", res.mean_stress);
    println!(
        "wall_stress_pa       {}",
        res.wall_stress
            .iter()
            .map(|s| format!("{s:.5e}"))
            .collect::<Vec<_>>()
            .join(" ")
    );
    println!("unbalanced           {:.3e}", res.unbalanced);
    println!("dt_s                 {:.4e}", res.dt);
    println!("wall_time_s          {wall_s:.2}");
}
