//! `porestudy run`, `porestudy study [check]`, `porestudy slurm`.
use anyhow::{Context, Result};
use clap::{Args, Subcommand, ValueEnum};
use porestudy::runner::{self, ProgressMode, RunOptions};
use porestudy::study::StableKey;
use porestudy::study::{expand, Study};
use std::path::PathBuf;

#[derive(Args, Clone)]
pub struct RunArgs {
    /// Study file (default: the embedded quickstart study).
    pub study: Option<PathBuf>,
    /// Dataset root: writes <OUT>/<study name>/<table>/part-*.parquet.
    #[arg(long, default_value = "data")]
    pub out: PathBuf,
    /// Worker threads (0 = all cores).
    #[arg(short, long, default_value_t = 0)]
    pub jobs: usize,
    /// Run only the i-th of n deterministic slices, e.g. 0/4.
    #[arg(long)]
    pub shard: Option<String>,
    /// If <OUT>/<study> holds a dataset of a different study specification (spec hash), move
    /// it aside to <OUT>/<study>.old-<UTC time> (nothing is deleted) and start a new dataset.
    /// Without it such a dataset is refused (exit code 3).
    #[arg(long)]
    pub force: bool,
    #[arg(long, value_enum, default_value_t = Progress::Auto)]
    pub progress: Progress,
    /// Only run seed indices below K (a partial dataset; rerun without it to complete).
    #[arg(long)]
    pub max_seeds: Option<u64>,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum Progress {
    Auto,
    Plain,
    Quiet,
}

#[derive(Subcommand)]
pub enum StudyCmd {
    /// Validate a study file and print its expansion (configurations, runs, time and disk estimate).
    Check { file: PathBuf },
}

pub fn load(path: Option<&PathBuf>) -> Result<Study> {
    Ok(match path {
        Some(p) => Study::load(p)?,
        None => Study::quickstart()?,
    })
}

pub fn run(a: &RunArgs) -> Result<()> {
    let study = load(a.study.as_ref())?;
    let opts = RunOptions {
        out: a.out.clone(),
        jobs: a.jobs,
        shard: a.shard.as_deref().map(runner::parse_shard).transpose()?,
        force: a.force,
        max_seeds: a.max_seeds,
        progress: match a.progress {
            Progress::Auto => ProgressMode::Auto,
            Progress::Plain => ProgressMode::Plain,
            Progress::Quiet => ProgressMode::Quiet,
        },
    };
    let rep = runner::run_study(&study, &opts)
        .with_context(|| format!("running study {}", study.name()))?;
    if let Some(old) = &rep.dataset.moved_aside {
        println!(
            "--force: moved the previous dataset (a different study specification) to {}",
            old.display()
        );
    }
    println!(
        "study {}: {} runs ({} done before, {} executed) in {:.1} s → {}",
        study.name(),
        rep.total,
        rep.skipped,
        rep.executed,
        rep.seconds,
        rep.dataset.dir.display()
    );
    Ok(())
}

/// Rough cost model (this machine, one core): seconds per sphere of each stage. The Parquet
/// size comes from the table registry (`runner::tables::estimate_bytes`).
const SECONDS_PER_SPHERE: f64 = 4e-4;
/// DEM consolidation (BENCHMARKS.md "Consolidation", one thread): REFD ≈ 10 ms per sphere
/// (408 spheres 3.5–4.3 s, 1000 spheres 10–28 s), fixed friction ≈ 3 ms.
const SECONDS_PER_SPHERE_REFD: f64 = 1e-2;
const SECONDS_PER_SPHERE_FIXED: f64 = 3e-3;

pub fn check(file: &std::path::Path) -> Result<()> {
    // Loading runs every check a run would make on its inputs (schema, packing specs, PSD and
    // packing files, observe and [analysis] options); errors name file, line, key and value.
    let study = Study::load(file)?;
    let cfgs = expand::configs(&study, "")?;
    let runs = expand::runs(&study)?;
    println!(
        "study      {} — {}",
        study.name(),
        study.file.title.as_deref().unwrap_or("")
    );
    println!(
        "spec hash  {} (covers everything but title and [analysis])",
        study.spec_hash
    );
    println!("configurations {}:", cfgs.len());
    for c in &cfgs {
        println!(
            "  c{:03}  psd={} n={} aspect={} porosity={} wall_throat={} walls={} trapping={} side={} cascade={}",
            c.id,
            c.psd_label,
            c.n_label,
            c.aspect,
            c.porosity_label,
            c.wall_throat.key(),
            c.walls.key(),
            c.trapping.key(),
            c.side.key(),
            c.cascade.key()
        );
    }
    let mut spheres = 0.0;
    let mut bytes = 0.0;
    let mut dem_seconds = 0.0;
    for r in &runs {
        let n = match &r.config.packing {
            porestudy::study::PackingSource::Generate(g) => match g.size {
                porestudy::packing::SampleSize::Count(n) => n as f64,
                porestudy::packing::SampleSize::Box(b) => {
                    b[0] * b[1] * b[2] * 0.63 / g.psd.mean_sphere_volume()
                }
            },
            porestudy::study::PackingSource::Files(_) => 1000.0,
        };
        spheres += n;
        bytes +=
            porestudy::runner::tables::estimate_bytes(&porestudy::runner::tables::shape(&study, n));
        dem_seconds += match r.config.consolidate {
            Some(c) if c.refd => n * SECONDS_PER_SPHERE_REFD,
            Some(_) => n * SECONDS_PER_SPHERE_FIXED,
            None => 0.0,
        };
    }
    println!(
        "runs       {} ({} configurations × {} samples)",
        runs.len(),
        cfgs.len(),
        runs.len() / cfgs.len().max(1)
    );
    println!(
        "estimate   ≈ {:.0} CPU-s ({:.0} s on 2 cores), ≈ {:.1} MB of Parquet (rough; measure with a first shard)",
        spheres * SECONDS_PER_SPHERE + dem_seconds,
        (spheres * SECONDS_PER_SPHERE + dem_seconds) / 2.0,
        bytes / 1e6
    );
    Ok(())
}

#[derive(Args)]
pub struct SlurmArgs {
    /// Study file.
    pub study: PathBuf,
    /// Number of array tasks (shards).
    #[arg(long)]
    pub tasks: usize,
    /// Wall-time limit per task, e.g. 02:00:00.
    #[arg(long)]
    pub time: Option<String>,
    /// CPUs (threads) per task.
    #[arg(long, default_value_t = 1)]
    pub cpus: usize,
    #[arg(long)]
    pub partition: Option<String>,
    /// Run at most K tasks at once.
    #[arg(long)]
    pub throttle: Option<usize>,
    /// Dataset root shared by all tasks (must be on a shared filesystem).
    #[arg(long, default_value = "data")]
    pub out: PathBuf,
    /// Script path (default: <out>/<study>/slurm/array.sh).
    #[arg(long)]
    pub script: Option<PathBuf>,
    /// Submit with sbatch and print the job id.
    #[arg(long)]
    pub submit: bool,
}

pub fn slurm(a: &SlurmArgs) -> Result<()> {
    use porestudy::runner::slurm::{self, SlurmOptions};
    if a.tasks < 1 {
        return Err(super::UsageError("--tasks must be at least 1".into()).into());
    }
    let study = Study::load(&a.study)?;
    let out = slurm::absolute(&a.out);
    let exe = std::env::current_exe().context("locating the porestudy executable")?;
    let cwd = std::env::current_dir()?;
    let opts = SlurmOptions {
        tasks: a.tasks,
        time: a.time.clone(),
        cpus: a.cpus,
        partition: a.partition.clone(),
        throttle: a.throttle,
    };
    let text = slurm::script(
        &exe,
        &slurm::absolute(&a.study),
        &out,
        &cwd,
        study.name(),
        &opts,
    );
    let log_dir = out.join(study.name()).join("slurm");
    std::fs::create_dir_all(&log_dir).with_context(|| format!("creating {}", log_dir.display()))?;
    let path = a.script.clone().unwrap_or_else(|| log_dir.join("array.sh"));
    porestudy::store::write_atomic(&path, text.as_bytes())?;
    println!("wrote {}", path.display());
    if a.submit {
        let id = slurm::submit(&path)?;
        println!("submitted job array {id} ({} tasks)", a.tasks);
    }
    Ok(())
}

#[derive(Args)]
pub struct AnalyzeArgs {
    /// Study file (default: the embedded quickstart study).
    pub study: Option<PathBuf>,
    /// Dataset root (reads <OUT>/<study name>/).
    #[arg(long, default_value = "data")]
    pub out: PathBuf,
    /// Reports root (writes <REPORTS>/<study name>/report.md).
    #[arg(long, default_value = "reports")]
    pub reports: PathBuf,
}

/// Analyses an existing dataset and writes the report; returns the report path.
#[cfg(feature = "analysis")]
pub fn analyze(study: &Study, out: &std::path::Path, reports: &std::path::Path) -> Result<PathBuf> {
    let ds = out.join(study.name());
    if !ds.join(porestudy::store::MANIFEST).exists() {
        return Err(super::InputError(format!(
            "no dataset at {} — run the study first (porestudy run)",
            ds.display()
        ))
        .into());
    }
    let path = porestudy::report::build(study, &ds, reports)
        .with_context(|| format!("analysing {}", ds.display()))?;
    Ok(path)
}

#[cfg(not(feature = "analysis"))]
pub fn analyze(
    _study: &Study,
    _out: &std::path::Path,
    _reports: &std::path::Path,
) -> Result<PathBuf> {
    anyhow::bail!("this porestudy was built without the `analysis` feature (polars); rebuild with default features")
}

pub fn analyze_cmd(a: &AnalyzeArgs) -> Result<()> {
    let study = load(a.study.as_ref())?;
    let p = analyze(&study, &a.out, &a.reports)?;
    println!("report: {}", p.display());
    Ok(())
}

/// `porestudy study [FILE]`: run, then analyse.
pub fn study_cmd(a: &RunArgs) -> Result<()> {
    run(a)?;
    let study = load(a.study.as_ref())?;
    let p = analyze(&study, &a.out, std::path::Path::new("reports"))?;
    println!("report: {}", p.display());
    Ok(())
}
