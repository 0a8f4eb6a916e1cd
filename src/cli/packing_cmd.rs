//! `porestudy packing generate|info|consolidate`.
use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use porestudy::packing::{
    self, info, io, GenerateSpec, OnUnreachable, PorosityTarget, Psd, SampleSize,
};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Subcommand)]
pub enum PackingCmd {
    /// Generate a dense random packing and write it (YADE-style text, or CSV for *.csv).
    Generate(GenerateArgs),
    /// Describe a packing file: n, box, porosity (box and core), PSD by mass, overlaps, coordination.
    Info(InfoArgs),
    /// Consolidate under a confining stress with the DEM (YADE radius growth at fixed friction
    /// or REFD, then the final friction with six stress-servoed walls): from a random cloud
    /// (-n with --aspect or --box-mm) or from packing file IN. Writes the DEM state (-o) and,
    /// next to it, the packing text.
    Consolidate(super::consolidate_cmd::ConsolidateArgs),
}

#[derive(Args)]
pub struct GenerateArgs {
    /// Number of spheres.
    #[arg(short, long, default_value_t = 1000)]
    pub n: usize,
    /// Size distribution: a built-in name (glass-beads) or a CSV file `diameter_mm,cumulative_mass`.
    #[arg(long, default_value = "glass-beads")]
    pub psd: String,
    /// Box aspect ratio H/L (H along y).
    #[arg(long, default_value_t = 1.0)]
    pub aspect: f64,
    /// Target box porosity (default: densest reachable).
    #[arg(long, conflicts_with = "core_porosity")]
    pub porosity: Option<f64>,
    /// Target porosity of the core farther than --margin D̄ from every wall.
    #[arg(long)]
    pub core_porosity: Option<f64>,
    /// Core margin in number-mean diameters.
    #[arg(long, default_value_t = 2.0)]
    pub margin: f64,
    /// Produce the densest packing when the target is unreachable (default: fail).
    #[arg(long)]
    pub or_densest: bool,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output file.
    #[arg(short, long)]
    pub output: PathBuf,
}

#[derive(Args)]
pub struct InfoArgs {
    pub file: PathBuf,
    /// Compare the size distribution with this PSD (built-in name or CSV file).
    #[arg(long)]
    pub psd: Option<String>,
    /// Core margin in number-mean diameters.
    #[arg(long, default_value_t = 2.0)]
    pub margin: f64,
}

/// A built-in PSD name or a CSV path.
pub fn resolve_psd(s: &str) -> Result<Psd> {
    if let Some(p) = Psd::builtin(s) {
        return Ok(p);
    }
    let path = Path::new(s);
    if path.exists() {
        return Ok(Psd::from_csv(path)?);
    }
    bail!(
        "unknown PSD `{s}`: use a built-in name ({}) or a CSV file",
        Psd::BUILTIN.join(", ")
    )
}

pub fn run(cmd: PackingCmd) -> Result<()> {
    match cmd {
        PackingCmd::Generate(a) => {
            super::check_output_folder(&a.output)?;
            let porosity = match (a.porosity, a.core_porosity) {
                (Some(v), _) => PorosityTarget::Box(v),
                (None, Some(v)) => PorosityTarget::Core {
                    value: v,
                    margin: a.margin,
                },
                (None, None) => PorosityTarget::Densest,
            };
            let spec = GenerateSpec {
                psd: resolve_psd(&a.psd)?,
                size: SampleSize::Count(a.n),
                aspect: a.aspect,
                porosity,
                on_unreachable: if a.or_densest {
                    OnUnreachable::Densest
                } else {
                    OnUnreachable::Fail
                },
            };
            let t = Instant::now();
            let p = packing::generate(&spec, a.seed)?;
            let dt = t.elapsed().as_secs_f64();
            io::write(&p, &a.output).with_context(|| format!("writing {}", a.output.display()))?;
            println!(
                "generated {} spheres in {dt:.2} s → {}",
                p.len(),
                a.output.display()
            );
            print_info(&p, Some(&spec.psd), a.margin);
            Ok(())
        }
        PackingCmd::Consolidate(a) => super::consolidate_cmd::run(&a),
        PackingCmd::Info(a) => {
            let p = io::read(&a.file)?;
            let psd = a.psd.as_deref().map(resolve_psd).transpose()?;
            println!("file                 {}", a.file.display());
            print_info(&p, psd.as_ref(), a.margin);
            Ok(())
        }
    }
}

pub fn print_info(p: &packing::Packing, psd: Option<&Psd>, margin: f64) {
    println!("{}", info::describe(p, margin));
    if let Some(psd) = psd {
        println!("PSD by mass vs {}:", psd.name);
        for (label, target, got) in info::psd_comparison(p, psd) {
            println!(
                "  {label:>16}  target {:5.1} %  actual {:5.1} %",
                target * 100.0,
                got * 100.0
            );
        }
    }
}
