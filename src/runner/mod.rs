//! Executes the runs of a study on a rayon pool: sharding, resume, progress, timings.
//!
//! Runs that share a packing (same packing parameters and seed, e.g. the open- and closed-side
//! runs of one seed) form a group: the group generates (or reads) its packing once and builds
//! one network per network configuration. Groups run in parallel; every output depends only on
//! the run's spec, never on the order, the shard or the thread count.

mod error;
pub mod force_tables;
pub mod mech_tables;
pub mod observe_tables;
pub mod pendular_tables;
pub mod pipeline;
mod progress;
pub mod run_tables;
pub mod slurm;
pub mod tables;

use crate::store::{Dataset, StoreError};
use crate::study::{expand, RunSpec, Study, StudyError};
use rayon::prelude::*;
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Instant;

pub use error::{PackingStageError, RunError};
pub use progress::ProgressMode;

#[derive(Debug, thiserror::Error)]
pub enum RunnerError {
    #[error(transparent)]
    Study(#[from] StudyError),
    #[error(transparent)]
    Store(#[from] StoreError),
    #[error("thread pool: {0}")]
    Pool(String),
    #[error("invalid shard {0}: use i/n with 0 ≤ i < n, e.g. --shard 0/4")]
    Shard(String),
    /// Runs failed (the first by run id is named). Its error is not this error's source: a
    /// failed run is a runtime failure (exit code 1) whatever its cause.
    #[error("{failed} of {total} runs failed; first: run {run_id}: {first}")]
    RunsFailed {
        failed: usize,
        total: usize,
        run_id: String,
        first: Box<RunError>,
    },
}

/// Options of `porestudy run`.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Dataset root; the study writes to `<out>/<study name>/`.
    pub out: PathBuf,
    /// Worker threads (0 = all cores).
    pub jobs: usize,
    /// Run only the i-th of n slices.
    pub shard: Option<(usize, usize)>,
    /// Move an existing dataset of a different spec aside (see [`crate::store::aside_path`])
    /// instead of refusing it.
    pub force: bool,
    pub progress: ProgressMode,
    /// Run only the seed indices below this bound (a partial dataset of the same spec, which a
    /// later run without the bound completes).
    pub max_seeds: Option<u64>,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            out: PathBuf::from("data"),
            jobs: 0,
            shard: None,
            force: false,
            progress: ProgressMode::Auto,
            max_seeds: None,
        }
    }
}

/// Parses `i/n`.
pub fn parse_shard(s: &str) -> Result<(usize, usize), RunnerError> {
    let bad = || RunnerError::Shard(s.to_string());
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if n == 0 || i >= n {
        return Err(bad());
    }
    Ok((i, n))
}

/// What a study run did.
#[derive(Debug, Clone)]
pub struct RunReport {
    pub dataset: Dataset,
    pub total: usize,
    pub skipped: usize,
    pub executed: usize,
    pub seconds: f64,
}

/// Runs (the selected shard of) a study, skipping runs already done.
pub fn run_study(study: &Study, opts: &RunOptions) -> Result<RunReport, RunnerError> {
    let t0 = Instant::now();
    let mut runs = expand::runs(study)?;
    if let Some(k) = opts.max_seeds {
        runs.retain(|r| r.seed_index < k);
    }
    if let Some((i, n)) = opts.shard {
        runs = expand::shard(&runs, i, n);
    }
    let ds = Dataset::open(
        &opts.out,
        study.name(),
        &study.spec_hash,
        &study.sim_spec,
        opts.force,
    )?;
    let done = ds.done_runs()?;
    let total = runs.len();
    let pending: Vec<RunSpec> = runs
        .into_iter()
        .filter(|r| !done.contains(&r.run_id))
        .collect();
    let skipped = total - pending.len();
    // Groups of adjacent runs sharing a packing.
    let mut groups: Vec<Vec<RunSpec>> = Vec::new();
    for r in pending {
        match groups.last_mut() {
            Some(g)
                if g[0].packing_seed == r.packing_seed
                    && g[0].seed_index == r.seed_index
                    && g[0].config.packing_key == r.config.packing_key =>
            {
                g.push(r)
            }
            _ => groups.push(vec![r]),
        }
    }
    let executed: usize = groups.iter().map(Vec::len).sum();
    let progress = progress::Progress::new(opts.progress, executed, skipped);
    let failures: Mutex<Vec<(String, RunError)>> = Mutex::new(Vec::new());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.jobs)
        .build()
        .map_err(|e| RunnerError::Pool(e.to_string()))?;
    pool.install(|| {
        groups.par_iter().for_each(|g| {
            let results = pipeline::run_group(study, &ds, g);
            for (run, res) in g.iter().zip(results) {
                match res {
                    Ok(()) => progress.inc(&run.run_id),
                    Err(e) => {
                        progress.fail(&run.run_id, &e.to_string());
                        if let Ok(mut f) = failures.lock() {
                            f.push((run.run_id.clone(), e));
                        }
                    }
                }
            }
        })
    });
    progress.finish();
    let mut failures = failures.into_inner().unwrap_or_default();
    // Run ids are unique: the first by id.
    failures.sort_by(|a, b| a.0.cmp(&b.0));
    let failed = failures.len();
    if let Some((run_id, first)) = failures.into_iter().next() {
        return Err(RunnerError::RunsFailed {
            failed,
            total: executed,
            run_id,
            first: Box::new(first),
        });
    }
    Ok(RunReport {
        dataset: ds,
        total,
        skipped,
        executed,
        seconds: t0.elapsed().as_secs_f64(),
    })
}
