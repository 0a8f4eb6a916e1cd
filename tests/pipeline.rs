//! Study → runs → Parquet dataset: determinism across threads and shards, resume, refusal of a
//! changed spec.
mod common;
use common::contents;
use porestudy::runner::{self, ProgressMode, RunOptions};
use porestudy::store;
use porestudy::study::Study;
use std::path::{Path, PathBuf};

fn study(extra: &str) -> Study {
    let text = format!(
        "name = \"pipe\"\n[packing]\nfiles = [\"tests/fixtures/yade/packing_N400.txt\", \"tests/fixtures/yade/packing_N1000.txt\"]\n[drainage]\nside = [\"open\", \"closed\"]\n{extra}"
    );
    Study::parse(&text, "pipe.toml", Path::new(env!("CARGO_MANIFEST_DIR"))).unwrap()
}

fn opts(out: &Path, jobs: usize, shard: Option<(usize, usize)>) -> RunOptions {
    RunOptions {
        out: out.to_path_buf(),
        jobs,
        shard,
        force: false,
        progress: ProgressMode::Quiet,
        max_seeds: None,
    }
}

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

#[test]
fn threads_and_shards_give_identical_datasets() {
    // Every table: curves, layers, subdomains, clusters, pores, runs (timings excluded).
    let s =
        study("[observe]\npores = true\nsubdomains = { grid = [2, 2, 2], sizes_dmean = [2, 4] }\n");
    let (a, b, c) = (tmp(), tmp(), tmp());
    runner::run_study(&s, &opts(a.path(), 1, None)).unwrap();
    runner::run_study(&s, &opts(b.path(), 2, None)).unwrap();
    for i in 0..3 {
        runner::run_study(&s, &opts(c.path(), 1, Some((i, 3)))).unwrap();
    }
    for d in [&a, &b, &c] {
        let left = common::temporaries(&d.path().join("pipe"));
        assert!(left.is_empty(), "temporary files left: {left:?}");
    }
    let (ca, cb, cc) = (
        contents(&a.path().join("pipe")),
        contents(&b.path().join("pipe")),
        contents(&c.path().join("pipe")),
    );
    assert_eq!(ca.keys().filter(|k| k.starts_with("runs/")).count(), 4);
    for t in ["curves", "layers", "subdomains", "clusters", "pores"] {
        assert_eq!(
            ca.keys()
                .filter(|k| k.starts_with(&format!("{t}/")))
                .count(),
            4,
            "{t}"
        );
    }
    assert_eq!(ca, cb, "1 vs 2 threads");
    assert_eq!(ca, cc, "1 vs 3 shards");
    // Every part has a valid footer and one row in runs.
    for k in ca.keys().filter(|k| k.starts_with("runs/")) {
        let batches = store::read_parquet(&a.path().join("pipe").join(k)).unwrap();
        assert_eq!(batches.iter().map(|b| b.num_rows()).sum::<usize>(), 1);
    }
}

#[test]
fn rerun_skips_done_runs_and_changed_spec_is_refused() {
    let s = study("");
    let d = tmp();
    let r1 = runner::run_study(&s, &opts(d.path(), 2, None)).unwrap();
    assert_eq!((r1.executed, r1.skipped), (4, 0));
    // Lose one run (as if killed before its runs part was renamed).
    let runs_dir: PathBuf = d.path().join("pipe/runs");
    let victim = std::fs::read_dir(&runs_dir)
        .unwrap()
        .flatten()
        .next()
        .unwrap()
        .path();
    std::fs::remove_file(&victim).unwrap();
    let r2 = runner::run_study(&s, &opts(d.path(), 2, None)).unwrap();
    assert_eq!((r2.executed, r2.skipped), (1, 3));
    assert!(victim.exists());
    let s2 = study("[observe]\nlayers = 5\n");
    let e = runner::run_study(&s2, &opts(d.path(), 1, None))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("different study specification") && e.contains("--force"),
        "{e}"
    );
    let mut o = opts(d.path(), 1, None);
    o.force = true;
    let r3 = runner::run_study(&s2, &o).unwrap();
    assert_eq!(r3.executed, 4);
}
