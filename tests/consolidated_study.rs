//! A study whose packings come from DEM consolidation (`porosity = { consolidate = "refd" }`,
//! issue 13): the runner consolidates each seed's cloud, the dataset is bit-identical for one
//! and two threads, and the packing is REFD-dense (BENCHMARKS.md "Consolidation": 408 glass
//! beads in 5 × 6 × 5 mm reach box porosity 0.411 ± 0.003, YADE 0.411; the loose
//! frictionless-free jamming of `"densest"` is not what is checked here).
mod common;
use arrow_array::{Array, Float64Array, UInt64Array};
use common::contents;
use porestudy::runner;
use porestudy::store;
use porestudy::study::Study;
use std::path::Path;

fn study() -> Study {
    let text = "name = \"cons\"\nseeds = 1\n[packing]\nbox_mm = [5.0, 6.0, 5.0]\nporosity = [{ consolidate = \"refd\" }, { consolidate = \"fixed\" }]\n[drainage]\nschedule = { pc_norm_max = 20, steps = 40 }\n";
    Study::parse(text, "cons.toml", Path::new(env!("CARGO_MANIFEST_DIR"))).unwrap()
}

fn opts(out: &Path, jobs: usize) -> porestudy::runner::RunOptions {
    common::run_options(out, jobs)
}

fn col_f64(path: &Path, name: &str) -> f64 {
    let b = &store::read_parquet(path).unwrap()[0];
    let a = b.column_by_name(name).unwrap();
    a.as_any().downcast_ref::<Float64Array>().unwrap().value(0)
}

#[test]
fn consolidated_packings_in_a_study() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let s = study();
    runner::run_study(&s, &opts(a.path(), 1)).unwrap();
    runner::run_study(&s, &opts(b.path(), 2)).unwrap();
    let (ca, cb) = (
        contents(&a.path().join("cons")),
        contents(&b.path().join("cons")),
    );
    assert_eq!(ca.keys().filter(|k| k.starts_with("runs/")).count(), 2);
    assert_eq!(ca, cb, "1 vs 2 threads");
    // c000 = REFD, c001 = fixed 15°: REFD is denser for the same seed; REFD within the spread
    // of our 8-seed sweep around YADE's 0.411 (0.406–0.414), fixed 15° looser.
    let runs = a.path().join("cons").join("runs");
    for seed in 0..1 {
        let refd = runs.join(format!("part-c000-s{seed:04}.parquet"));
        let fixed = runs.join(format!("part-c001-s{seed:04}.parquet"));
        let (pr, pf) = (col_f64(&refd, "porosity"), col_f64(&fixed, "porosity"));
        assert!(pr + 0.01 < pf, "seed {seed}: REFD {pr} vs fixed {pf}");
        assert!((0.400..0.422).contains(&pr), "REFD porosity {pr}");
        assert!((0.42..0.48).contains(&pf), "fixed porosity {pf}");
        let (zr, zf) = (
            col_f64(&refd, "coordination"),
            col_f64(&fixed, "coordination"),
        );
        assert!(zr > zf, "REFD coordination {zr} vs fixed {zf}");
        let b = &store::read_parquet(&refd).unwrap()[0];
        let n = b
            .column_by_name("n_spheres")
            .unwrap()
            .as_any()
            .downcast_ref::<UInt64Array>()
            .unwrap()
            .value(0);
        // n = round(V·(1 − 0.39)/v̄) for the 150 mm³ box (the thesis's ≈ 400).
        eprintln!("n {n}, porosity REFD {pr} fixed {pf}, Z {zr} / {zf}");
        assert!((380..440).contains(&n), "n {n}");
    }
}
