//! Analysis stages, figures and report on synthetic datasets with known answers.
#![cfg(feature = "analysis")]
use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray, UInt32Array, UInt64Array};
use porestudy::analysis::{self, AnalysisOptions};
use porestudy::runner::tables::{curves, runs};
use porestudy::store::Dataset;
use std::path::Path;
use std::sync::Arc;

/// A `runs` part with only the run keys that analysis joins on (`analysis::load::RUN_KEYS`):
/// the synthetic runs have no packing or network to describe.
fn run_keys(rid: &str, config_id: u32, n: u64) -> RecordBatch {
    let c = runs::COL;
    let s = |v: &str| Arc::new(StringArray::from(vec![v.to_string()])) as ArrayRef;
    RecordBatch::try_from_iter([
        (c.run_id.name, s(rid)),
        (
            c.config_id.name,
            Arc::new(UInt32Array::from(vec![config_id])) as ArrayRef,
        ),
        (c.family.name, s("side=open;trapping=with")),
        (c.n_target.name, s(&n.to_string())),
        (
            c.n_spheres.name,
            Arc::new(UInt64Array::from(vec![n])) as ArrayRef,
        ),
        (c.side.name, s("open")),
        (c.trapping.name, s("with")),
        (
            c.aspect.name,
            Arc::new(Float64Array::from(vec![1.0])) as ArrayRef,
        ),
        (
            c.d_mean.name,
            Arc::new(Float64Array::from(vec![7e-4])) as ArrayRef,
        ),
    ])
    .unwrap()
}

/// Standardised offsets: mean 0, sample standard deviation exactly 1.
fn z(n: usize) -> Vec<f64> {
    let raw: Vec<f64> = (0..n).map(|k| k as f64 - (n as f64 - 1.0) / 2.0).collect();
    let s = (raw.iter().map(|x| x * x).sum::<f64>() / (n as f64 - 1.0)).sqrt();
    raw.iter().map(|x| x / s).collect()
}

/// Base curve: s_w = 1 − 0.8·clamp((p̄c − 5)/10, 0, 1) (residual 0.2).
fn base(pc: f64) -> f64 {
    1.0 - 0.8 * ((pc - 5.0) / 10.0).clamp(0.0, 1.0)
}

const ALPHA: f64 = 1.5;
const SIZES: [u64; 3] = [1000, 4000, 16000];

fn synthetic(dir: &Path, seeds: usize, bias_of: impl Fn(u64) -> f64) {
    let ds = Dataset::open(dir, "syn", "h", "", false).unwrap();
    let zs = z(seeds);
    let steps = 101;
    for (ci, &n) in SIZES.iter().enumerate() {
        let sigma = ALPHA / (n as f64).sqrt();
        for (k, zk) in zs.iter().enumerate() {
            let rid = format!("c{ci:03}-s{k:04}");
            let pc: Vec<f64> = (0..steps)
                .map(|i| 25.0 * i as f64 / (steps - 1) as f64)
                .collect();
            let sw: Vec<f64> = pc
                .iter()
                .map(|&p| base(p) + bias_of(n) + sigma * zk)
                .collect();
            let curves = curves::Columns {
                step: (0..steps as u32).collect(),
                pc: pc.clone(),
                pc_norm: pc.clone(),
                sw: sw.clone(),
                sw_with_side: sw.clone(),
                depth_norm: pc.iter().map(|p| (p / 25.0).min(1.0)).collect(),
                n_invaded: vec![0; steps],
                n_trapped: vec![0; steps],
            }
            .batch(&rid)
            .unwrap();
            ds.write_part(curves::TABLE.name, &rid, &curves).unwrap();
            let runs = run_keys(&rid, ci as u32, n);
            ds.write_part(runs::TABLE.name, &rid, &runs).unwrap();
        }
    }
}

#[test]
fn stages_recover_known_answers() {
    let tmp = tempfile::tempdir().unwrap();
    synthetic(tmp.path(), 20, |_| 0.0);
    let dsdir = tmp.path().join("syn");
    let s = analysis::run_all(
        &dsdir,
        &AnalysisOptions {
            bootstrap: 200,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(s.n_runs, 60);
    assert_eq!(s.mean.len(), 3);
    for m in &s.mean {
        let n = SIZES[m.config_id as usize] as f64;
        for (i, &p) in m.pc_norm.iter().enumerate() {
            assert!((m.sw_mean[i] - base(p)).abs() < 1e-12);
            assert!((m.sw_std[i] - ALPHA / n.sqrt()).abs() < 1e-12);
            assert_eq!(m.n_runs[i], 20);
            // t_{0.975,19} = 2.093024
            assert!((m.sw_ci95[i] - 2.093024054 * m.sw_std[i] / 20f64.sqrt()).abs() < 1e-8);
        }
    }
    // σ = α/√N exactly at every target → the fit recovers α, inside its interval.
    for a in &s.alpha {
        assert!((a.alpha - ALPHA).abs() < 1e-9, "{a:?}");
        assert!(a.lo <= ALPHA + 1e-9 && ALPHA - 1e-9 <= a.hi, "{a:?}");
        // The free log–log fit finds the exponent −½ of the synthetic law.
        assert!((a.b + 0.5).abs() < 1e-9, "{a:?}");
        assert!(a.b_lo <= -0.5 + 1e-9 && -0.5 - 1e-9 <= a.b_hi, "{a:?}");
    }
    assert_eq!(s.alpha.len(), 3); // sw=0.4, sw=0.2, residual
                                  // The mean curve hits 0.4 at p̄c = 5 + 10·0.6/0.8 = 12.5.
    let p = s.sigma.iter().find(|p| p.target == "sw=0.4").unwrap();
    assert!((p.pc_norm_at - 12.5).abs() < 1e-9);
    // No bias by construction.
    assert!(s.bias.iter().all(|b| b.bias.abs() < 1e-12));
    for f in ["mean_curves", "sigma_vs_n", "alpha_fits", "bias_vs_n"] {
        assert!(
            dsdir.join("analysis").join(format!("{f}.parquet")).exists(),
            "{f}"
        );
    }
}

#[test]
fn bias_and_representative_size() {
    // Bias 0.05 at N = 1000, 0.01 at 4000, 0 at 16000 (the reference); σ(s_w) = 1.5/√N.
    let bias_of = |n| match n {
        1000 => 0.05,
        4000 => 0.01,
        _ => 0.0,
    };
    let rep_with = |seeds: usize| {
        let tmp = tempfile::tempdir().unwrap();
        synthetic(tmp.path(), seeds, bias_of);
        let s = analysis::run_all(
            &tmp.path().join("syn"),
            &AnalysisOptions {
                bootstrap: 50,
                ..Default::default()
            },
        )
        .unwrap();
        let b: Vec<_> = s.bias.iter().filter(|b| b.target == "residual").collect();
        assert_eq!(b.len(), 3);
        assert!(
            (b[0].bias - 0.05).abs() < 1e-9
                && (b[1].bias - 0.01).abs() < 1e-9
                && b[2].bias.abs() < 1e-12
        );
        // ci95 = t₀.₉₇₅(Welch df)·√(σ²/n + σ_ref²/n) with the exact sample σ of the offsets
        let (s1, s2) = (1.5 / 4000f64.sqrt(), 1.5 / 16000f64.sqrt());
        let want = porestudy::analysis::stats::welch_ci95(s1, seeds, s2, seeds);
        let se = ((s1 * s1 + s2 * s2) / seeds as f64).sqrt();
        assert!(
            want > 1.96 * se,
            "Welch t interval wider than the normal one"
        );
        assert!((b[1].ci95 - want).abs() < 1e-9, "{} vs {}", b[1].ci95, want);
        s.representative_n
            .iter()
            .find(|r| r.1 == "residual")
            .unwrap()
            .2
    };
    // 100 seeds: at N = 4000, |bias| + ci95 = 0.01 + 0.0052 < 0.02 → representative.
    assert_eq!(rep_with(100), Some(4000.0));
    // 8 seeds: 0.01 + 0.0184 > 0.02 — the bias is not confidently below the threshold at any
    // size but the reference: not resolved.
    assert_eq!(rep_with(8), None);
}

#[test]
fn figures_and_report() {
    let tmp = tempfile::tempdir().unwrap();
    synthetic(tmp.path(), 6, |_| 0.0);
    let s = analysis::run_all(
        &tmp.path().join("syn"),
        &AnalysisOptions {
            bootstrap: 20,
            ..Default::default()
        },
    )
    .unwrap();
    let out = tmp.path().join("fig");
    std::fs::create_dir_all(&out).unwrap();
    let figs = porestudy::report::render_figures(&s, &out).unwrap();
    assert!(figs.len() >= 5, "{figs:?}");
    for f in &figs {
        let svg = std::fs::read_to_string(out.join(&f.file)).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{}",
            f.file
        );
        assert!(
            svg.contains("p̄c") || svg.contains("∛N") || svg.contains("y/H"),
            "{}: axis labels",
            f.file
        );
    }
    // Mean curves by N: 3 sizes → 3 lines in each of the two panels (+ 3 legend samples each).
    let svg = std::fs::read_to_string(out.join("mean_by_n_f0.svg")).unwrap();
    let series_lines = svg
        .lines()
        .filter(|l| l.contains("<polyline") && l.contains("stroke-width=\"2\""))
        .count();
    assert_eq!(series_lines, 12, "series count");
    for c in ["#1F77B4", "#D62728", "#2CA02C"] {
        assert_eq!(
            svg.lines()
                .filter(|l| l.contains("<polyline") && l.contains(c))
                .count(),
            4,
            "{c}"
        );
    }
    let prov = porestudy::report::Provenance {
        dataset_spec_hash: "0123456789abcdef".into(),
        data_revisions: vec![("abc".into(), 18)],
        analysis_revision: "abc".into(),
        date: "2026-01-01 00:00 UTC".into(),
    };
    let refs = porestudy::report::claim::parse(
        r#"
note = "test references"
[[reference]]
quantity = "alpha"
target = 0.4
value = 2.4
condition = "test"
source = "eq. 5.2"
[[reference]]
quantity = "residual_sw"
n = 4000
value = 0.18
condition = "test"
source = "§4.2.2"
[[reference]]
quantity = "residual_sw"
n = 1234
value = 0.18
condition = "test"
source = "§4.2.2"
[[reference]]
quantity = "residual_sw"
n = 4000
side = "closed"
value = 0.18
condition = "test"
source = "§4.2.2"
[[reference]]
quantity = "representative_n"
target = "residual"
threshold = 0.05
value = 20000
condition = "test"
source = "§5.2"
"#,
        "test",
    )
    .unwrap();
    let text = porestudy::report::markdown(
        &porestudy::study::Study::quickstart().unwrap(),
        &s,
        &figs,
        &prov,
        &refs,
    );
    for needle in [
        "eq. 5.2",
        "| α of σ(s_w) = α/√N at s_w = 0.4, open-side with-trap (fit over N = 1000, 4000, 16000",
        "ours − thesis",
        "exponent b of a free fit",
        "−0.5 inside the 95 % CI",
        "dataset spec hash `0123456789abcdef`",
        "test references",
        // N = 4000 is measured (mean residual 0.2 by construction) …
        "mean residual s_w (last step), N = 4000, open-side with-trap (c001, 6 seeds) | 0.18 |",
        // … N = 1234 and closed side are not.
        "not measured at N = 1234 (this study has N = 1000, 4000, 16000)",
        "not measured at N = 4000 (no closed-side with-trap configuration)",
        // Thresholds come from the study settings, not the thesis's.
        "smallest N with \\|bias\\| + 95 % CI < 0.02",
        "not comparable: the thesis's threshold is 0.05, this study's bias_threshold 0.02",
    ] {
        assert!(text.contains(needle), "report lacks {needle}:\n{text}");
    }
    assert!(!text.contains("0.000 ±"), "{text}");
}

#[test]
fn series_past_the_palette_are_dashed() {
    // 8 colours: the 9th and 10th curves reuse colours 1 and 2 and must be drawn dashed (many
    // short segments), the first 8 as one polyline each.
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("c.svg");
    let curves: Vec<(String, Vec<(f64, f64)>)> = (0..10)
        .map(|k| {
            let pts = (0..=50)
                .map(|i| (0.5 * i as f64, 1.0 - 0.01 * (i + 3 * k) as f64))
                .collect();
            (format!("curve {k}"), pts)
        })
        .collect();
    porestudy::figures::curves_by_label(&path, "t", "s_w (–)", &curves).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    let count = |c: &str| {
        svg.lines()
            .filter(|l| l.contains("<polyline") && l.contains(c) && l.contains("width=\"2\""))
            .count()
    };
    // colour 3 (#2CA02C): one solid line + its legend sample
    assert_eq!(count("#2CA02C"), 2);
    // colour 1 (#1F77B4): solid curve 0 + legend, dashed curve 8 (≥ 10 dashes) + 2 legend dashes
    assert!(count("#1F77B4") >= 14, "{}", count("#1F77B4"));
}
