//! The registry of analysis stages ([`STAGES`]: name, input tables, function) that
//! [`run_all`] iterates, and the stages' Parquet outputs in `analysis/`. The stage functions
//! themselves are in [`super::stages`], [`super::mech`] and [`super::pendular`].
//!
//! Adding a stage: a function `fn(&StageInput, &mut Summary) -> Result<(), AnalysisError>`
//! (and its results' field in [`Summary`]) and one entry in [`STAGES`].

use super::load::{self, f64s};
use super::stages::{
    alpha_fits, bias_vs_n, clusters, layers, load_curves, mean_curves, sigma_vs_n, subsampling,
    Summary,
};
use super::{analysis_dir, AnalysisError, AnalysisOptions};
use crate::runner::tables::{
    bridges, capillary_stress, clusters as clusters_t, curves, layers as layers_t, mech_curves,
    mech_layers, mech_runs, mech_windows, runs, subdomains, timings,
};
use crate::store::schema::TableDef;
use polars::prelude::*;
use std::path::{Path, PathBuf};

fn frame(cols: Vec<Column>) -> Result<DataFrame, AnalysisError> {
    Ok(DataFrame::new_infer_height(cols)?)
}

/// An analysis stage: its name, the dataset tables it reads (a stage whose inputs have no
/// parts gives empty results, except `curves`, which every dataset has) and its function,
/// which reads the dataset and the results of the stages before it (in [`Summary`]), adds
/// its results to the summary and writes its `analysis/*.parquet`.
pub struct Stage {
    pub name: &'static str,
    pub inputs: &'static [&'static TableDef],
    pub run: fn(&StageInput, &mut Summary) -> Result<(), AnalysisError>,
}

/// What every stage reads: the dataset folder, the `[analysis]` options, the output folder.
pub struct StageInput<'a> {
    pub dataset: &'a Path,
    pub opts: &'a AnalysisOptions,
    pub out_dir: PathBuf,
}

/// Every analysis stage, in order (a stage may use the results of those before it).
pub const STAGES: [Stage; 11] = [
    Stage {
        name: "curves",
        inputs: &[&curves::TABLE, &runs::TABLE],
        run: stage_curves,
    },
    Stage {
        name: "mean-curves",
        inputs: &[&curves::TABLE, &runs::TABLE],
        run: stage_mean_curves,
    },
    Stage {
        name: "sigma-vs-n",
        inputs: &[&curves::TABLE, &runs::TABLE],
        run: stage_sigma_vs_n,
    },
    Stage {
        name: "bias-vs-n",
        inputs: &[&curves::TABLE, &runs::TABLE],
        run: stage_bias_vs_n,
    },
    Stage {
        name: "layers",
        inputs: &[&layers_t::TABLE, &runs::TABLE],
        run: stage_layers,
    },
    Stage {
        name: "subsampling",
        inputs: &[&subdomains::TABLE, &runs::TABLE],
        run: stage_subsampling,
    },
    Stage {
        name: "clusters",
        inputs: &[&clusters_t::TABLE, &runs::TABLE],
        run: stage_clusters,
    },
    Stage {
        name: "bishop",
        inputs: &[
            &mech_curves::TABLE,
            &mech_layers::TABLE,
            &mech_runs::TABLE,
            &timings::TABLE,
            &runs::TABLE,
        ],
        run: stage_bishop,
    },
    Stage {
        name: "chi-verdict",
        inputs: &[
            &mech_windows::TABLE,
            &mech_curves::TABLE,
            &mech_runs::TABLE,
            &runs::TABLE,
        ],
        run: stage_verdict,
    },
    Stage {
        name: "pendular",
        inputs: &[&bridges::TABLE, &capillary_stress::TABLE, &runs::TABLE],
        run: stage_pendular,
    },
    Stage {
        name: "runs",
        inputs: &[&runs::TABLE, &timings::TABLE],
        run: stage_runs,
    },
];

/// Runs every stage of [`STAGES`] in order and writes `analysis/*.parquet`.
pub fn run_all(dataset: &Path, opts: &AnalysisOptions) -> Result<Summary, AnalysisError> {
    let input = StageInput {
        dataset,
        opts,
        out_dir: analysis_dir(dataset),
    };
    let mut summary = Summary::default();
    for stage in &STAGES {
        (stage.run)(&input, &mut summary)?;
    }
    Ok(summary)
}

/// Stage `chi-verdict` (`analysis::verdict`): the window estimators per configuration and the
/// gap's N → ∞ fits, written as `chi_windows.parquet` and `chi_gap_fits.parquet`.
fn stage_verdict(i: &StageInput, s: &mut Summary) -> Result<(), AnalysisError> {
    let v = super::verdict::verdict(i.dataset)?;
    if !v.windows.is_empty() {
        let w = &v.windows;
        let stat = |name: &str, f: &dyn Fn(&super::verdict::WindowVerdict) -> f64| {
            Column::new(name.into(), w.iter().map(f).collect::<Vec<_>>())
        };
        let mut df = frame(vec![
            Column::new(
                "config_id".into(),
                w.iter().map(|x| x.config_id).collect::<Vec<_>>(),
            ),
            Column::new(
                "walls".into(),
                w.iter().map(|x| x.walls.clone()).collect::<Vec<_>>(),
            ),
            Column::new("k".into(), w.iter().map(|x| x.k).collect::<Vec<_>>()),
            stat("n", &|x| x.n),
            stat("d_over_h", &|x| x.d_over_h),
            stat("sat_chi_macro", &|x| x.sat_chi_macro.mean),
            stat("sat_chi_micro", &|x| x.sat_chi_micro.mean),
            stat("sat_chi_micro_ci95", &|x| x.sat_chi_micro.ci95),
            stat("sat_lever", &|x| x.sat_lever.mean),
            stat("sat_residual", &|x| x.sat_residual.mean),
        ])?;
        load::write(&mut df, &i.out_dir.join("chi_windows.parquet"))?;
        let f = &v.fits;
        let mut df = frame(vec![
            Column::new(
                "walls".into(),
                f.iter().map(|x| x.walls.clone()).collect::<Vec<_>>(),
            ),
            Column::new("k".into(), f.iter().map(|x| x.k).collect::<Vec<_>>()),
            Column::new(
                "relative".into(),
                f.iter().map(|x| x.relative).collect::<Vec<_>>(),
            ),
            Column::new(
                "sw_lo".into(),
                f.iter().map(|x| x.sw_lo).collect::<Vec<_>>(),
            ),
            Column::new(
                "sizes".into(),
                f.iter().map(|x| x.sizes as u64).collect::<Vec<_>>(),
            ),
            Column::new(
                "intercept".into(),
                f.iter().map(|x| x.intercept).collect::<Vec<_>>(),
            ),
            Column::new("ci95".into(), f.iter().map(|x| x.ci95).collect::<Vec<_>>()),
            Column::new(
                "slope".into(),
                f.iter().map(|x| x.slope).collect::<Vec<_>>(),
            ),
            Column::new(
                "chi2_dof".into(),
                f.iter().map(|x| x.chi2_dof).collect::<Vec<_>>(),
            ),
        ])?;
        load::write(&mut df, &i.out_dir.join("chi_gap_fits.parquet"))?;
    }
    s.verdict = v;
    Ok(())
}

/// Stage `curves`: the per-run curves of every configuration.
fn stage_curves(i: &StageInput, s: &mut Summary) -> Result<(), AnalysisError> {
    s.configs = load_curves(i.dataset)?;
    Ok(())
}

fn stage_mean_curves(i: &StageInput, s: &mut Summary) -> Result<(), AnalysisError> {
    let (mean, mut mean_df) = mean_curves(i.dataset)?;
    load::write(&mut mean_df, &i.out_dir.join("mean_curves.parquet"))?;
    s.mean = mean;
    Ok(())
}

/// Stage `sigma-vs-n`: σ(s_w) per configuration and target, and the α fits (eq. 5.1).
fn stage_sigma_vs_n(i: &StageInput, s: &mut Summary) -> Result<(), AnalysisError> {
    let (opts, out_dir) = (i.opts, &i.out_dir);
    let sigma = sigma_vs_n(&s.configs, &s.mean, &opts.sigma_targets);
    let alpha = alpha_fits(&sigma, opts.fit_min_n, opts.bootstrap);
    let mut df = frame(vec![
        Column::new(
            "family".into(),
            sigma.iter().map(|s| s.family.clone()).collect::<Vec<_>>(),
        ),
        Column::new(
            "config_id".into(),
            sigma.iter().map(|s| s.config_id).collect::<Vec<_>>(),
        ),
        Column::new(
            "target".into(),
            sigma.iter().map(|s| s.target.clone()).collect::<Vec<_>>(),
        ),
        Column::new("n".into(), sigma.iter().map(|s| s.n).collect::<Vec<_>>()),
        Column::new(
            "pc_norm_at".into(),
            sigma.iter().map(|s| s.pc_norm_at).collect::<Vec<_>>(),
        ),
        Column::new(
            "sw_mean".into(),
            sigma.iter().map(|s| s.sw_mean).collect::<Vec<_>>(),
        ),
        Column::new(
            "sigma".into(),
            sigma.iter().map(|s| s.sigma).collect::<Vec<_>>(),
        ),
        Column::new(
            "n_seeds".into(),
            sigma.iter().map(|s| s.n_seeds as u64).collect::<Vec<_>>(),
        ),
    ])?;
    load::write(&mut df, &out_dir.join("sigma_vs_n.parquet"))?;
    let mut df = frame(vec![
        Column::new(
            "family".into(),
            alpha.iter().map(|a| a.family.clone()).collect::<Vec<_>>(),
        ),
        Column::new(
            "target".into(),
            alpha.iter().map(|a| a.target.clone()).collect::<Vec<_>>(),
        ),
        Column::new(
            "alpha".into(),
            alpha.iter().map(|a| a.alpha).collect::<Vec<_>>(),
        ),
        Column::new(
            "alpha_lo".into(),
            alpha.iter().map(|a| a.lo).collect::<Vec<_>>(),
        ),
        Column::new(
            "alpha_hi".into(),
            alpha.iter().map(|a| a.hi).collect::<Vec<_>>(),
        ),
        Column::new(
            "n_sizes".into(),
            alpha
                .iter()
                .map(|a| a.sizes.len() as u64)
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "exponent_b".into(),
            alpha.iter().map(|a| a.b).collect::<Vec<_>>(),
        ),
        Column::new(
            "exponent_b_lo".into(),
            alpha.iter().map(|a| a.b_lo).collect::<Vec<_>>(),
        ),
        Column::new(
            "exponent_b_hi".into(),
            alpha.iter().map(|a| a.b_hi).collect::<Vec<_>>(),
        ),
    ])?;
    load::write(&mut df, &out_dir.join("alpha_fits.parquet"))?;
    s.sigma = sigma;
    s.alpha = alpha;
    Ok(())
}

fn stage_bias_vs_n(i: &StageInput, s: &mut Summary) -> Result<(), AnalysisError> {
    let out_dir = &i.out_dir;
    let (bias, representative_n) = bias_vs_n(&s.configs, &s.sigma, i.opts.bias_threshold);
    let mut df = frame(vec![
        Column::new(
            "family".into(),
            bias.iter().map(|a| a.family.clone()).collect::<Vec<_>>(),
        ),
        Column::new(
            "target".into(),
            bias.iter().map(|a| a.target.clone()).collect::<Vec<_>>(),
        ),
        Column::new("n".into(), bias.iter().map(|a| a.n).collect::<Vec<_>>()),
        Column::new(
            "pc_norm_at".into(),
            bias.iter().map(|a| a.pc_norm_at).collect::<Vec<_>>(),
        ),
        Column::new(
            "bias".into(),
            bias.iter().map(|a| a.bias).collect::<Vec<_>>(),
        ),
        Column::new(
            "bias_ci95".into(),
            bias.iter().map(|a| a.ci95).collect::<Vec<_>>(),
        ),
    ])?;
    load::write(&mut df, &out_dir.join("bias_vs_n.parquet"))?;
    s.bias = bias;
    s.representative_n = representative_n;
    Ok(())
}

fn stage_layers(i: &StageInput, s: &mut Summary) -> Result<(), AnalysisError> {
    let out_dir = &i.out_dir;
    let layers = layers(i.dataset, &i.opts.layers_at)?;
    if !layers.is_empty() {
        let mut df = frame(vec![
            Column::new(
                "config_id".into(),
                layers
                    .iter()
                    .flat_map(|l| vec![l.config_id; l.y_mid.len()])
                    .collect::<Vec<_>>(),
            ),
            Column::new(
                "pc_norm".into(),
                layers
                    .iter()
                    .flat_map(|l| vec![l.pc_norm; l.y_mid.len()])
                    .collect::<Vec<_>>(),
            ),
            Column::new(
                "y_mid".into(),
                layers
                    .iter()
                    .flat_map(|l| l.y_mid.clone())
                    .collect::<Vec<_>>(),
            ),
            Column::new(
                "sw_mean".into(),
                layers
                    .iter()
                    .flat_map(|l| l.sw_mean.clone())
                    .collect::<Vec<_>>(),
            ),
            Column::new(
                "sw_std".into(),
                layers
                    .iter()
                    .flat_map(|l| l.sw_std.clone())
                    .collect::<Vec<_>>(),
            ),
        ])?;
        load::write(&mut df, &out_dir.join("layers.parquet"))?;
    }
    s.layers = layers;
    Ok(())
}

fn stage_subsampling(i: &StageInput, s: &mut Summary) -> Result<(), AnalysisError> {
    let out_dir = &i.out_dir;
    let (subsampling, sub_alpha) =
        subsampling(i.dataset, &s.mean, &i.opts.subsampling_at, i.opts.bootstrap)?;
    if !subsampling.is_empty() {
        let mut df = frame(vec![
            Column::new(
                "config_id".into(),
                subsampling.iter().map(|s| s.config_id).collect::<Vec<_>>(),
            ),
            Column::new(
                "at_sw".into(),
                subsampling.iter().map(|s| s.at_sw).collect::<Vec<_>>(),
            ),
            Column::new(
                "size".into(),
                subsampling.iter().map(|s| s.size).collect::<Vec<_>>(),
            ),
            Column::new(
                "n_spheres".into(),
                subsampling.iter().map(|s| s.n_spheres).collect::<Vec<_>>(),
            ),
            Column::new(
                "phi_mean".into(),
                subsampling.iter().map(|s| s.phi_mean).collect::<Vec<_>>(),
            ),
            Column::new(
                "phi_std".into(),
                subsampling.iter().map(|s| s.phi_std).collect::<Vec<_>>(),
            ),
            Column::new(
                "sw_mean".into(),
                subsampling.iter().map(|s| s.sw_mean).collect::<Vec<_>>(),
            ),
            Column::new(
                "sw_std".into(),
                subsampling.iter().map(|s| s.sw_std).collect::<Vec<_>>(),
            ),
        ])?;
        load::write(&mut df, &out_dir.join("subsampling.parquet"))?;
    }
    s.subsampling = subsampling;
    s.sub_alpha = sub_alpha;
    Ok(())
}

fn stage_clusters(i: &StageInput, s: &mut Summary) -> Result<(), AnalysisError> {
    let out_dir = &i.out_dir;
    let clusters = clusters(i.dataset)?;
    if !clusters.is_empty() {
        let mut df = frame(vec![
            Column::new(
                "config_id".into(),
                clusters
                    .iter()
                    .flat_map(|c| vec![c.config_id; c.n_pores.len()])
                    .collect::<Vec<_>>(),
            ),
            Column::new(
                "trapped_at_norm".into(),
                clusters
                    .iter()
                    .flat_map(|c| c.trapped_at_norm.clone())
                    .collect::<Vec<_>>(),
            ),
            Column::new(
                "n_pores".into(),
                clusters
                    .iter()
                    .flat_map(|c| c.n_pores.clone())
                    .collect::<Vec<_>>(),
            ),
        ])?;
        load::write(&mut df, &out_dir.join("clusters.parquet"))?;
    }
    s.clusters = clusters;
    Ok(())
}

/// Stage `bishop` (`[mechanics]` datasets; [`super::mech`]).
fn stage_bishop(i: &StageInput, s: &mut Summary) -> Result<(), AnalysisError> {
    s.mech = super::mech::mechanics(i.dataset)?;
    if !s.mech.is_empty() {
        write_mech(&s.mech, &i.out_dir)?;
    }
    Ok(())
}

/// Stage `pendular` (`[pendular]` datasets; [`super::pendular`]).
fn stage_pendular(i: &StageInput, s: &mut Summary) -> Result<(), AnalysisError> {
    s.pendular = super::pendular::pendular(i.dataset)?;
    Ok(())
}

/// Stage `runs`: the number of finished runs and their total stage time.
fn stage_runs(i: &StageInput, s: &mut Summary) -> Result<(), AnalysisError> {
    let dataset = i.dataset;
    let runs = load::runs(dataset)?;
    let total_seconds = load::table(dataset, &timings::TABLE)?
        .map(|t| -> Result<f64, AnalysisError> {
            let c = timings::COL;
            let mut s = 0.0;
            for col in [c.packing_s, c.network_s, c.drainage_s, c.observe_s] {
                s += f64s(&t, col)?.iter().sum::<f64>();
            }
            Ok(s)
        })
        .transpose()?
        .unwrap_or(0.0);
    s.n_runs = runs.height();
    s.total_seconds = total_seconds;
    Ok(())
}

/// `analysis/mech_steps.parquet` (config × step: mean and 95 % half-interval over runs) and
/// `analysis/mech_bins.parquet` (config × s_w bin).
fn write_mech(mech: &[super::mech::MechConfig], out_dir: &Path) -> Result<(), AnalysisError> {
    use super::mech::Stat;
    let flat = |f: &dyn Fn(&super::mech::MechConfig) -> Vec<f64>| -> Vec<f64> {
        mech.iter().flat_map(f).collect()
    };
    let stat_cols = |name: &str, f: &dyn Fn(&super::mech::MechConfig) -> &Vec<Stat>| {
        vec![
            Column::new(
                name.into(),
                flat(&|c| f(c).iter().map(|s| s.mean).collect()),
            ),
            Column::new(
                format!("{name}_ci95").into(),
                flat(&|c| f(c).iter().map(|s| s.ci95).collect()),
            ),
        ]
    };
    let mut cols = vec![
        Column::new(
            "config_id".into(),
            mech.iter()
                .flat_map(|c| vec![c.config_id; c.pc_norm.len()])
                .collect::<Vec<_>>(),
        ),
        Column::new("pc_norm".into(), flat(&|c| c.pc_norm.clone())),
    ];
    cols.extend(stat_cols("sw", &|c| &c.sw));
    cols.extend(stat_cols("eps11", &|c| &c.eps11));
    cols.extend(stat_cols("dsig_c11", &|c| &c.dsig_c));
    cols.extend(stat_cols("chi_macro", &|c| &c.chi_macro));
    cols.extend(stat_cols("chi_micro", &|c| &c.chi_micro));
    load::write(&mut frame(cols)?, &out_dir.join("mech_steps.parquet"))?;
    let bflat = |f: &dyn Fn(&super::mech::ChiBin) -> f64| -> Vec<f64> {
        mech.iter().flat_map(|c| c.bins.iter().map(f)).collect()
    };
    let cols = vec![
        Column::new(
            "config_id".into(),
            mech.iter()
                .flat_map(|c| vec![c.config_id; c.bins.len()])
                .collect::<Vec<_>>(),
        ),
        Column::new("sw_lo".into(), bflat(&|b| b.sw_lo)),
        Column::new("sw_mean".into(), bflat(&|b| b.sw.mean)),
        Column::new("runs".into(), bflat(&|b| b.sw.n as f64)),
        Column::new("chi_macro".into(), bflat(&|b| b.chi_macro.mean)),
        Column::new("chi_macro_ci95".into(), bflat(&|b| b.chi_macro.ci95)),
        Column::new("chi_micro".into(), bflat(&|b| b.chi_micro.mean)),
        Column::new("chi_micro_ci95".into(), bflat(&|b| b.chi_micro.ci95)),
        Column::new("gap".into(), bflat(&|b| b.gap.mean)),
        Column::new("gap_ci95".into(), bflat(&|b| b.gap.ci95)),
        Column::new("above_sw".into(), bflat(&|b| b.above_sw.mean)),
        Column::new("above_sw_ci95".into(), bflat(&|b| b.above_sw.ci95)),
    ];
    load::write(&mut frame(cols)?, &out_dir.join("mech_bins.parquet"))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stages_have_unique_names_and_registered_inputs() {
        let tables = crate::runner::tables::all();
        for (i, s) in STAGES.iter().enumerate() {
            assert!(STAGES[..i].iter().all(|t| t.name != s.name), "{}", s.name);
            for t in s.inputs {
                assert!(
                    tables.iter().any(|u| u.name == t.name),
                    "stage {} reads {}, which is not registered",
                    s.name,
                    t.name
                );
            }
        }
    }
}
