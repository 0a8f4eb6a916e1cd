//! Datasets are readable by other tools: polars scans the part files of a study (lazy, over the
//! folder) and finds the expected row counts and schemas; no float column holds NaN or ±∞.
#![cfg(feature = "analysis")]
use polars::prelude::*;
use porestudy::runner::{self, ProgressMode, RunOptions};
use porestudy::study::Study;
use std::path::Path;

#[test]
fn polars_reads_every_table_with_expected_rows_and_no_nan() {
    let text = "name = \"pl\"\nseeds = 2\n[packing]\nn = 300\nporosity = 0.42\n[drainage]\nside = [\"open\", \"closed\"]\nschedule = { pc_norm_max = 25, steps = 40 }\n[observe]\nlayers = 5\npores = true\nsubdomains = { grid = [2, 2, 2], sizes_dmean = [2, 3] }\n";
    let study = Study::parse(text, "pl.toml", Path::new(".")).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let opts = RunOptions {
        out: tmp.path().to_path_buf(),
        jobs: 2,
        progress: ProgressMode::Quiet,
        ..Default::default()
    };
    runner::run_study(&study, &opts).unwrap();
    let dir = tmp.path().join("pl");
    let scan = |t: &str| {
        LazyFrame::scan_parquet(
            PlRefPath::new(format!("{}/{t}/part-*.parquet", dir.display())),
            ScanArgsParquet::default(),
        )
        .unwrap()
        .collect()
        .unwrap()
    };
    let runs = scan("runs");
    assert_eq!(runs.height(), 4);
    let curves = scan("curves");
    assert_eq!(curves.height(), 4 * 41);
    for c in [
        "run_id",
        "step",
        "pc",
        "pc_norm",
        "sw",
        "sw_with_side",
        "depth_norm",
        "n_invaded",
        "n_trapped",
    ] {
        assert!(curves.column(c).is_ok(), "curves lacks {c}");
    }
    assert_eq!(scan("layers").height(), 4 * 41 * 5);
    assert_eq!(scan("subdomains").height(), 4 * 41 * 8 * 2);
    let n_pores: u64 = runs
        .column("n_pores")
        .unwrap()
        .u64()
        .unwrap()
        .into_no_null_iter()
        .sum();
    assert_eq!(scan("pores").height() as u64, n_pores);
    for t in [
        "runs",
        "curves",
        "layers",
        "subdomains",
        "clusters",
        "pores",
        "timings",
    ] {
        let df = scan(t);
        for col in df.columns() {
            if let Ok(f) = col.f64() {
                assert!(
                    f.iter().flatten().all(|x| x.is_finite()),
                    "{t}.{}: NaN or ∞ written",
                    col.name()
                );
            }
        }
    }
    // sw_with_side is null (undefined) in closed-side runs, defined in open-side runs.
    let closed: Vec<String> = runs
        .column("run_id")
        .unwrap()
        .str()
        .unwrap()
        .iter()
        .flatten()
        .zip(runs.column("side").unwrap().str().unwrap().iter().flatten())
        .filter(|(_, s)| *s == "closed")
        .map(|(r, _)| r.to_string())
        .collect();
    let ids = curves.column("run_id").unwrap().str().unwrap();
    let sws = curves.column("sw_with_side").unwrap().f64().unwrap();
    for (id, v) in ids.iter().flatten().zip(sws.iter()) {
        assert_eq!(v.is_none(), closed.iter().any(|c| c == id));
    }
}
