//! Crash safety: a study of 200 runs is SIGKILLed at pseudo-random moments several times and
//! resumed; then every run is present exactly once, every Parquet file has a valid footer, no
//! temporary file is taken for a part, and the contents equal an uninterrupted run.
mod common;
use common::contents;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const STUDY: &str = r#"
name = "crash"
seeds = 100
[packing]
n = 60
porosity = 0.45
on_unreachable = "densest"
[drainage]
side = ["open", "closed"]
schedule = { pc_norm_max = 25, steps = 50 }
"#;

#[test]
fn sigkill_and_resume_loses_nothing() {
    let exe = env!("CARGO_BIN_EXE_porestudy");
    let tmp = tempfile::tempdir().unwrap();
    let study = tmp.path().join("crash.toml");
    std::fs::write(&study, STUDY).unwrap();
    let run = |out: &Path| {
        let mut c = Command::new(exe);
        c.args([
            "run",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--progress",
            "quiet",
            "--jobs",
            "2",
        ]);
        c
    };
    // Reference: uninterrupted.
    let reference = tmp.path().join("ref");
    let t0 = Instant::now();
    let st = run(&reference).status().unwrap();
    assert!(st.success());
    let full = t0.elapsed();
    // Interrupted: kill at moments spread over the run time, then resume to completion.
    let out = tmp.path().join("killed");
    let mut kills = 0;
    let mut x: u64 = 12345;
    for _ in 0..6 {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let frac = 0.05 + 0.6 * ((x >> 33) as f64 / (1u64 << 31) as f64);
        let mut child = run(&out)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(full.mul_f64(frac).max(Duration::from_millis(20)));
        if child.try_wait().unwrap().is_none() {
            child.kill().unwrap(); // SIGKILL
            kills += 1;
        }
        let _ = child.wait();
    }
    let st = run(&out).status().unwrap();
    assert!(st.success());
    let (a, b) = (
        contents(&reference.join("crash")),
        contents(&out.join("crash")),
    );
    let n_runs = a.keys().filter(|k| k.starts_with("runs/")).count();
    assert_eq!(n_runs, 200);
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (k, v) in &b {
        let batches = porestudy::store::read_parquet(&out.join("crash").join(k))
            .unwrap_or_else(|e| panic!("{k}: {e}"));
        if k.starts_with("runs/") {
            assert_eq!(
                batches.iter().map(|b| b.num_rows()).sum::<usize>(),
                1,
                "{k}"
            );
        }
        assert_eq!(v, &a[k], "{k} differs from the uninterrupted run");
    }
    eprintln!("crash test: {kills} kills, {n_runs} runs, 0 lost");
    assert!(
        kills >= 2,
        "the study finished too fast to be killed ({kills} kills)"
    );
}
