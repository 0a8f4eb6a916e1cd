//! clap subcommands.
mod bridge_cmd;
mod consolidate_cmd;
mod dem_cmd;
mod forces_cmd;
mod oedometer_cmd;
mod packing_cmd;
mod run_cmd;
mod sim_cmd;

use anyhow::Result;
use clap::{Parser, Subcommand};

/// Exit codes (also in `--help` and the README).
pub const EXIT_RUNTIME: u8 = 1;
pub const EXIT_USAGE: u8 = 2;
pub const EXIT_INPUT: u8 = 3;

const EXIT_CODES_HELP: &str = "Exit codes: 0 success; 1 runtime failure (a run, the analysis or \
writing output failed); 2 usage error (bad command line); 3 input error (invalid study, packing \
or PSD file, dataset of a different study specification, missing dataset or output folder).";

#[derive(Parser)]
#[command(
    name = "porestudy",
    version,
    about = "Pore-scale two-phase drainage studies of sphere packings (2PFV model, Yuan 2016)",
    after_help = EXIT_CODES_HELP
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// DEM states: import a YADE state, oedometric modulus (explicit and quasi-static).
    Dem {
        #[command(subcommand)]
        cmd: dem_cmd::DemCmd,
    },
    /// Generate or describe sphere packings.
    Packing {
        #[command(subcommand)]
        cmd: packing_cmd::PackingCmd,
    },
    /// Build the pore network of a packing; print its summary; optionally check it and write tables.
    Network(sim_cmd::NetworkArgs),
    /// Quasi-static primary drainage of one packing: the per-step curve as CSV.
    Drain(sim_cmd::DrainArgs),
    /// Fluid forces on every sphere and wall at one p̄c of a drainage (CSV, optional VTK).
    Forces(forces_cmd::ForcesArgs),
    /// Run a study (default: the embedded quickstart) into a Parquet dataset; resumes.
    Run(run_cmd::RunArgs),
    /// `study check FILE` validates; `study FILE` runs and analyses.
    #[command(args_conflicts_with_subcommands = true)]
    Study {
        #[command(subcommand)]
        cmd: Option<run_cmd::StudyCmd>,
        #[command(flatten)]
        run: run_cmd::RunArgs,
    },
    /// Analyse an existing dataset: stages, SVG figures and reports/<study>/report.md.
    Analyze(run_cmd::AnalyzeArgs),
    /// Write (and optionally submit) a Slurm job-array script running the study in shards.
    Slurm(run_cmd::SlurmArgs),
    /// One pendular liquid bridge between two spheres (Young–Laplace, thesis ch. 7), SI units.
    Bridge(bridge_cmd::BridgeArgs),
    /// Drainage of a consolidated DEM state under oedometer conditions (thesis §4.2, ch. 6):
    /// ε11, Love–Weber σ^c, χ^M and χ^m per step (CSV).
    Oedometer(oedometer_cmd::OedometerArgs),
}

pub fn run() -> Result<()> {
    let cli = Cli::parse();
    match cli.cmd {
        Cmd::Dem { cmd } => dem_cmd::run(cmd),
        Cmd::Packing { cmd } => packing_cmd::run(cmd),
        Cmd::Run(a) => run_cmd::run(&a),
        Cmd::Network(a) => sim_cmd::network_cmd(&a),
        Cmd::Drain(a) => sim_cmd::drain_cmd(&a),
        Cmd::Forces(a) => forces_cmd::forces_cmd(&a),
        Cmd::Study {
            cmd: Some(run_cmd::StudyCmd::Check { file }),
            ..
        } => run_cmd::check(&file),
        Cmd::Study { cmd: None, run } => run_cmd::study_cmd(&run),
        Cmd::Analyze(a) => run_cmd::analyze_cmd(&a),
        Cmd::Slurm(a) => run_cmd::slurm(&a),
        Cmd::Bridge(a) => bridge_cmd::run(&a),
        Cmd::Oedometer(a) => oedometer_cmd::run(&a),
    }
}

/// A bad command-line value found after parsing (exit code 2, like clap's own usage errors).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

/// Bad input found by the CLI itself, e.g. a missing dataset (exit code 3).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub String);

/// A DEM error caused by its input (a state or contacts file that does not parse, a value out of
/// range, a wall that cuts the packing), not by the run.
fn dem_input(d: &porestudy::mechanics::dem::DemError) -> bool {
    use porestudy::mechanics::dem::DemError;
    matches!(d, DemError::Parse { .. } | DemError::Invalid { .. })
}

/// The exit code of an error: input errors are recognised by their type anywhere in the chain.
pub fn exit_code(e: &anyhow::Error) -> u8 {
    use porestudy::mechanics::dem::DemError;
    use porestudy::mechanics::oedometer::OedometerError;
    use porestudy::packing::PackingError;
    use porestudy::store::StoreError;
    for c in e.chain() {
        if c.is::<UsageError>() {
            return EXIT_USAGE;
        }
        if c.is::<InputError>() || c.is::<porestudy::study::StudyError>() {
            return EXIT_INPUT;
        }
        if let Some(d) = c.downcast_ref::<DemError>() {
            if dem_input(d) {
                return EXIT_INPUT;
            }
        }
        // `OedometerError::Dem` is transparent: the DEM error itself is not in the chain.
        if let Some(OedometerError::Dem(d)) = c.downcast_ref::<OedometerError>() {
            if dem_input(d) {
                return EXIT_INPUT;
            }
        }
        // A packing the network cannot be built on (a sphere through a wall, strongly
        // overlapping spheres) is bad input; a violated network invariant is our bug.
        if let Some(n) = c.downcast_ref::<porestudy::network::NetworkError>() {
            use porestudy::network::NetworkError;
            if matches!(
                n,
                NetworkError::Packing(_)
                    | NetworkError::WallCrossing { .. }
                    | NetworkError::NegativeVoidVolume { .. }
            ) {
                return EXIT_INPUT;
            }
        }
        if let Some(p) = c.downcast_ref::<PackingError>() {
            if matches!(
                p,
                PackingError::Parse { .. } | PackingError::Spec { .. } | PackingError::Psd { .. }
            ) {
                return EXIT_INPUT;
            }
        }
        if let Some(s) = c.downcast_ref::<StoreError>() {
            if matches!(
                s,
                StoreError::SpecChanged { .. }
                    | StoreError::Manifest { .. }
                    | StoreError::MissingFolder { .. }
            ) {
                return EXIT_INPUT;
            }
        }
        // `#[error(transparent)]` wrappers hide their inner error from the chain.
        if let Some(r) = c.downcast_ref::<porestudy::runner::RunnerError>() {
            use porestudy::runner::RunnerError;
            match r {
                RunnerError::Study(_) | RunnerError::Shard(_) => return EXIT_INPUT,
                RunnerError::Store(
                    StoreError::SpecChanged { .. }
                    | StoreError::Manifest { .. }
                    | StoreError::MissingFolder { .. },
                ) => return EXIT_INPUT,
                _ => {}
            }
        }
        #[cfg(feature = "analysis")]
        if let Some(r) = c.downcast_ref::<porestudy::report::ReportError>() {
            if let porestudy::report::ReportError::Store(StoreError::Manifest { .. }) = r {
                return EXIT_INPUT;
            }
            if matches!(
                r,
                porestudy::report::ReportError::SpecMismatch { .. }
                    | porestudy::report::ReportError::MixedParts { .. }
                    | porestudy::report::ReportError::References(_)
            ) {
                return EXIT_INPUT;
            }
        }
    }
    EXIT_RUNTIME
}

/// The error and its causes on one line, each cause once: a cause whose text the message
/// already contains (many errors print their source themselves) is not repeated.
pub fn error_text(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for c in e.chain() {
        let t = c.to_string();
        if out.contains(&t) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&t);
    }
    out
}

/// Fails early (before any work) when the folder of an output file does not exist.
pub fn check_output_folder(path: &std::path::Path) -> anyhow::Result<()> {
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => std::path::Path::new("."),
    };
    if !folder.is_dir() {
        return Err(InputError(format!(
            "cannot write {}: the folder {} does not exist (create it first)",
            path.display(),
            folder.display()
        ))
        .into());
    }
    Ok(())
}
