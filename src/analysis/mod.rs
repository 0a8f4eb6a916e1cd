//! Analysis stages over a study dataset (polars lazy scans; statistics with statrs). Each stage
//! writes `data/<study>/analysis/<stage>.parquet`, which the figures read.
//!
//! Stages: `mean-curves`, `sigma-vs-n`, `bias-vs-n`, `layers`, `depth` (in mean-curves),
//! `subsampling`, `clusters` (see the functions' docs).

pub mod load;
pub mod stages;
pub mod stats;

use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    #[error("polars: {0}")]
    Polars(#[from] polars::prelude::PolarsError),
    #[error("{0}")]
    Io(String),
    #[error("{0}")]
    Empty(String),
    #[error("analysis option {key} = {value}: {reason}")]
    Option {
        key: String,
        value: String,
        reason: String,
    },
}

/// What to compute (the study's `[analysis]` table; every key optional).
#[derive(Debug, Clone, PartialEq)]
pub struct AnalysisOptions {
    /// Mean saturations at which σ(s_w) and the bias are evaluated; `None` = residual (last step).
    pub sigma_targets: Vec<Option<f64>>,
    /// Sizes N ≥ this enter the α fit (thesis: the larger samples).
    pub fit_min_n: f64,
    /// Bias threshold for the "representative" size (thesis: 0.02): the smallest N from which
    /// on |bias| + its 95 % half-interval stays below it.
    pub bias_threshold: f64,
    /// p̄c values of the layer profiles.
    pub layers_at: Vec<f64>,
    /// Global mean saturations at which subdomain statistics are taken (thesis: 0.4, 0.2).
    pub subsampling_at: Vec<f64>,
    /// Bootstrap resamples for intervals.
    pub bootstrap: usize,
}

impl Default for AnalysisOptions {
    fn default() -> Self {
        Self {
            sigma_targets: vec![Some(0.4), Some(0.2), None],
            fit_min_n: 1000.0,
            bias_threshold: 0.02,
            layers_at: vec![6.0, 8.0, 10.0, 15.0, 25.0],
            subsampling_at: vec![0.4, 0.2],
            bootstrap: 1000,
        }
    }
}

impl AnalysisOptions {
    /// Reads the study's `[analysis]` table.
    pub fn from_table(t: Option<&toml::Table>) -> Result<Self, AnalysisError> {
        let mut o = Self::default();
        let Some(t) = t else {
            return Ok(o);
        };
        let bad = |k: &str, v: &toml::Value, r: &str| AnalysisError::Option {
            key: k.into(),
            value: v.to_string(),
            reason: r.into(),
        };
        let num = |v: &toml::Value| v.as_float().or(v.as_integer().map(|i| i as f64));
        let nums = |k: &str, v: &toml::Value| -> Result<Vec<f64>, AnalysisError> {
            v.as_array()
                .ok_or_else(|| bad(k, v, "expected a list of numbers"))?
                .iter()
                .map(|x| num(x).ok_or_else(|| bad(k, x, "expected a number")))
                .collect()
        };
        for (k, v) in t {
            match k.as_str() {
                "sigma_targets" => {
                    let arr = v.as_array().ok_or_else(|| bad(k, v, "expected a list like [0.4, \"residual\"]"))?;
                    o.sigma_targets = arr
                        .iter()
                        .map(|x| match (num(x), x.as_str()) {
                            (Some(f), _) if f > 0.0 && f < 1.0 => Ok(Some(f)),
                            (_, Some("residual")) => Ok(None),
                            _ => Err(bad(k, x, "each target is a saturation in (0, 1) or \"residual\"")),
                        })
                        .collect::<Result<_, _>>()?;
                }
                "fit_min_n" => o.fit_min_n = num(v).ok_or_else(|| bad(k, v, "expected a number"))?,
                "bias_threshold" => o.bias_threshold = num(v).ok_or_else(|| bad(k, v, "expected a number"))?,
                "layers_at" => o.layers_at = nums(k, v)?,
                "subsampling_at" => o.subsampling_at = nums(k, v)?,
                "bootstrap" => o.bootstrap = v.as_integer().filter(|b| (10..=100_000).contains(b)).ok_or_else(|| bad(k, v, "expected an integer in 10..=100000"))? as usize,
                _ => {
                    return Err(bad(
                        k,
                        v,
                        "unknown key; allowed: sigma_targets, fit_min_n, bias_threshold, layers_at, subsampling_at, bootstrap",
                    ))
                }
            }
        }
        Ok(o)
    }
}

/// Where the stage outputs of a dataset go.
pub fn analysis_dir(dataset: &Path) -> PathBuf {
    dataset.join("analysis")
}

/// Runs every stage whose input tables exist; returns the summary used by figures and report.
pub fn run_all(dataset: &Path, opts: &AnalysisOptions) -> Result<stages::Summary, AnalysisError> {
    stages::run_all(dataset, opts)
}
