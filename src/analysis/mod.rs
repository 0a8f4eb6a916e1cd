//! Analysis stages over a study dataset (polars lazy scans; statistics with statrs). Each stage
//! writes `data/<study>/analysis/<stage>.parquet`, which the figures read.
//!
//! Stages (registered in [`registry::STAGES`]): `curves`, `mean-curves` (also `depth`),
//! `sigma-vs-n`, `bias-vs-n`, `layers`, `subsampling`, `clusters` (see the functions' docs),
//! `bishop` for `[mechanics]` datasets ([`mech`]: χ^M, χ^m, strain, local χ), `pendular`
//! ([`pendular`]), `chi-verdict` ([`verdict`]: boundary-free estimators, load budget, N → ∞) and
//! `runs`.

pub mod load;
pub mod mech;
pub mod pendular;
pub mod registry;
pub mod stages;
pub mod stats;
pub mod verdict;

use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    #[error("polars: {0}")]
    Polars(#[from] polars::prelude::PolarsError),
    #[error("{0}")]
    Io(String),
    #[error("{0}")]
    Empty(String),
}

/// What to compute: the study's `[analysis]` table, parsed and validated with the study.
pub use crate::study::schema::AnalysisOptions;

/// Where the stage outputs of a dataset go.
pub fn analysis_dir(dataset: &Path) -> PathBuf {
    dataset.join("analysis")
}

/// Runs every stage of the registry ([`registry::STAGES`]); returns the summary used by
/// figures and report.
pub fn run_all(dataset: &Path, opts: &AnalysisOptions) -> Result<stages::Summary, AnalysisError> {
    registry::run_all(dataset, opts)
}
