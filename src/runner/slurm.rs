//! Slurm job arrays: task i of n runs shard i/n of the study into the shared dataset.
//! Only basic sbatch features are used (`--array`, `%A_%a`, `SLURM_ARRAY_TASK_ID`), which every
//! Slurm version in use supports.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Settings of the job-array script.
#[derive(Debug, Clone)]
pub struct SlurmOptions {
    pub tasks: usize,
    /// Wall-time limit per task (`--time`), e.g. `02:00:00`.
    pub time: Option<String>,
    /// Threads per task (`--cpus-per-task`, passed to `--jobs`).
    pub cpus: usize,
    pub partition: Option<String>,
    /// Maximum number of tasks running at once (`--array=0-N%K`).
    pub throttle: Option<usize>,
}

/// The sbatch script. `exe`, `study` and `out` should be absolute (the script `cd`s to `workdir`).
pub fn script(
    exe: &Path,
    study: &Path,
    out: &Path,
    workdir: &Path,
    name: &str,
    o: &SlurmOptions,
) -> String {
    let q = |p: &Path| shell_quote(&p.display().to_string());
    let log_dir = out.join(name).join("slurm");
    let mut s = String::from("#!/bin/bash\n");
    s += &format!("#SBATCH --job-name=porestudy-{name}\n");
    let throttle = o.throttle.map(|k| format!("%{k}")).unwrap_or_default();
    s += &format!(
        "#SBATCH --array=0-{}{throttle}\n",
        o.tasks.saturating_sub(1)
    );
    s += &format!("#SBATCH --cpus-per-task={}\n", o.cpus.max(1));
    if let Some(t) = &o.time {
        s += &format!("#SBATCH --time={t}\n");
    }
    if let Some(p) = &o.partition {
        s += &format!("#SBATCH --partition={p}\n");
    }
    s += &format!("#SBATCH --output={}/%A_%a.out\n", log_dir.display());
    s += "set -euo pipefail\n";
    s += &format!("cd {}\n", q(workdir));
    s += &format!(
        "exec {} run {} --out {} --shard \"${{SLURM_ARRAY_TASK_ID}}/{}\" --jobs {} --progress plain\n",
        q(exe),
        q(study),
        q(out),
        o.tasks,
        o.cpus.max(1)
    );
    s
}

fn shell_quote(s: &str) -> String {
    if s.chars()
        .all(|c| c.is_ascii_alphanumeric() || "/._-+=:,".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// Why `sbatch` did not submit a script.
#[derive(Debug, thiserror::Error)]
pub enum SlurmError {
    #[error("cannot run sbatch: {0} (is Slurm installed and on PATH?)")]
    Spawn(#[source] std::io::Error),
    /// `output`: its standard output then standard error.
    #[error("sbatch failed ({status}): {output}")]
    Failed {
        status: std::process::ExitStatus,
        output: String,
    },
    #[error("unexpected sbatch output: {stdout}")]
    Unexpected { stdout: String },
}

/// Submits a script with sbatch; returns the job id.
pub fn submit(script_path: &Path) -> Result<String, SlurmError> {
    let out = Command::new("sbatch")
        .arg(script_path)
        .output()
        .map_err(SlurmError::Spawn)?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() {
        return Err(SlurmError::Failed {
            status: out.status,
            output: format!("{stdout}{}", String::from_utf8_lossy(&out.stderr)),
        });
    }
    stdout
        .split_whitespace()
        .last()
        .filter(|id| id.chars().all(|c| c.is_ascii_digit()))
        .map(str::to_string)
        .ok_or_else(|| SlurmError::Unexpected {
            stdout: stdout.to_string(),
        })
}

/// Absolute form of a path (relative to the current directory).
pub fn absolute(p: &Path) -> PathBuf {
    std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())
}
