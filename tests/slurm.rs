//! Scale-out: a study run as a Slurm job array on a local single-node cluster
//! (../shared/tools/slurm-local.sh) gives the same dataset as one process.
//! Skipped, with the reason printed, only when Slurm cannot be started here.
mod common;
use common::contents;
use std::path::PathBuf;
use std::process::Command;

#[test]
fn slurm_job_array_matches_single_process() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let script = root.join("../shared/tools/slurm-local.sh");
    if !script.exists() {
        eprintln!("SKIPPED slurm test: {} not found", script.display());
        return;
    }
    let started = Command::new("bash").arg(&script).arg("start").output();
    match &started {
        Ok(o) if o.status.success() => {}
        Ok(o) => {
            eprintln!(
                "SKIPPED slurm test: local Slurm did not start: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            return;
        }
        Err(e) => {
            eprintln!("SKIPPED slurm test: cannot run {}: {e}", script.display());
            return;
        }
    }
    let result = std::panic::catch_unwind(|| {
        let tmp = tempfile::tempdir().unwrap();
        let fixtures = root.join("../shared/fixtures/yade").canonicalize().unwrap();
        let study = tmp.path().join("arr.toml");
        std::fs::write(
            &study,
            format!(
                "name = \"arr\"\n[packing]\nfiles = [\"{0}/packing_N400.txt\", \"{0}/packing_N1000.txt\", \"{0}/packing_N1000_f0.txt\"]\n[drainage]\nside = [\"open\", \"closed\"]\n",
                fixtures.display()
            ),
        )
        .unwrap();
        let exe = env!("CARGO_BIN_EXE_porestudy");
        let (a, b) = (tmp.path().join("array"), tmp.path().join("single"));
        let out = Command::new(exe)
            .args([
                "slurm",
                study.to_str().unwrap(),
                "--tasks",
                "3",
                "--submit",
                "--out",
                a.to_str().unwrap(),
            ])
            .current_dir(tmp.path())
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout).to_string();
        assert!(
            out.status.success(),
            "porestudy slurm failed: {stdout}{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let id = stdout
            .lines()
            .find_map(|l| l.strip_prefix("submitted job array "))
            .and_then(|r| r.split_whitespace().next())
            .unwrap()
            .to_string();
        let w = Command::new("bash")
            .arg(&script)
            .args(["wait", &id, "300"])
            .output()
            .unwrap();
        assert!(
            w.status.success(),
            "array {id} failed: {}",
            String::from_utf8_lossy(&w.stderr)
        );
        let single = Command::new(exe)
            .args([
                "run",
                study.to_str().unwrap(),
                "--out",
                b.to_str().unwrap(),
                "--progress",
                "quiet",
            ])
            .output()
            .unwrap();
        assert!(
            single.status.success(),
            "{}",
            String::from_utf8_lossy(&single.stderr)
        );
        let (ca, cb) = (contents(&a.join("arr")), contents(&b.join("arr")));
        assert_eq!(
            ca.keys().filter(|k| k.starts_with("runs/")).count(),
            6,
            "{:?}",
            ca.keys()
        );
        assert_eq!(
            ca, cb,
            "job-array dataset differs from the single-process one"
        );
    });
    let _ = Command::new("bash").arg(&script).arg("stop").output();
    if let Err(e) = result {
        std::panic::resume_unwind(e);
    }
}
