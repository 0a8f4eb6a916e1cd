//! clap subcommands.
mod packing_cmd;

use anyhow::Result;
use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "porestudy", version, about = "Pore-scale two-phase drainage studies of sphere packings (2PFV model, Yuan 2016)")]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Generate or describe sphere packings.
    Packing {
        #[command(subcommand)]
        cmd: packing_cmd::PackingCmd,
    },
}

pub fn run() -> Result<()> {
    let cli = Cli::parse();
    match cli.cmd {
        Cmd::Packing { cmd } => packing_cmd::run(cmd),
    }
}
