//! clap subcommands.
mod dem_cmd;
mod packing_cmd;
mod run_cmd;
mod sim_cmd;

use anyhow::Result;
use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "porestudy",
    version,
    about = "Pore-scale two-phase drainage studies of sphere packings (2PFV model, Yuan 2016)"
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
}

pub fn run() -> Result<()> {
    let cli = Cli::parse();
    match cli.cmd {
        Cmd::Dem { cmd } => dem_cmd::run(cmd),
        Cmd::Packing { cmd } => packing_cmd::run(cmd),
        Cmd::Run(a) => run_cmd::run(&a),
        Cmd::Network(a) => sim_cmd::network_cmd(&a),
        Cmd::Drain(a) => sim_cmd::drain_cmd(&a),
        Cmd::Study {
            cmd: Some(run_cmd::StudyCmd::Check { file }),
            ..
        } => run_cmd::check(&file),
        Cmd::Study { cmd: None, run } => run_cmd::study_cmd(&run),
        Cmd::Analyze(a) => run_cmd::analyze_cmd(&a),
        Cmd::Slurm(a) => run_cmd::slurm(&a),
    }
}
