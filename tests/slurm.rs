//! Scale-out: a study run as a Slurm job array on a local single-node cluster
//! (scripts/slurm-local.sh) gives the same dataset as one process.
//! When Slurm cannot be started here the test prints why and skips; under CI (`CI=true`) it
//! fails with that reason instead, so CI never passes without running the real cluster.
mod common;
use common::contents;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Under CI a missing component is a failure; elsewhere a printed skip.
fn cannot_run(reason: &str) {
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!("slurm test cannot run under CI=true: {reason}");
    }
    eprintln!("SKIPPED slurm test: {reason}");
}

/// A free TCP port p on 127.0.0.1 with p + 1 free too (slurmctld, slurmd).
fn free_port_pair() -> Option<u16> {
    (0..50).find_map(|_| {
        let a = std::net::TcpListener::bind("127.0.0.1:0").ok()?;
        let p = a.local_addr().ok()?.port();
        let _b = std::net::TcpListener::bind(("127.0.0.1", p.checked_add(1)?)).ok()?;
        Some(p)
    })
}

fn script_cmd(script: &Path, dir: &Path, port: u16) -> Command {
    let mut c = Command::new("bash");
    c.arg(script)
        .env("SLURM_LOCAL_DIR", dir)
        .env("SLURM_LOCAL_PORT", port.to_string());
    c
}

#[test]
fn slurm_job_array_matches_single_process() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let script = root.join("scripts/slurm-local.sh");
    let tmp = tempfile::tempdir().unwrap();
    let state = tmp.path().join("slurm-state");
    let Some(port) = free_port_pair() else {
        return cannot_run("no two adjacent free TCP ports on 127.0.0.1");
    };
    let started = script_cmd(&script, &state, port).arg("start").output();
    match &started {
        Ok(o) if o.status.success() => {}
        Ok(o) => {
            let _ = script_cmd(&script, &state, port).arg("stop").output();
            return cannot_run(&format!(
                "local Slurm did not start: {}",
                String::from_utf8_lossy(&o.stderr).trim()
            ));
        }
        Err(e) => return cannot_run(&format!("cannot run {}: {e}", script.display())),
    }
    let slurm_conf = state.join("slurm.conf");
    let result = std::panic::catch_unwind(|| {
        let fixtures = root.join("tests/fixtures/yade").canonicalize().unwrap();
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
            .env("SLURM_CONF", &slurm_conf)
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
        let w = script_cmd(&script, &state, port)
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
    let _ = script_cmd(&script, &state, port).arg("stop").output();
    if let Err(e) = result {
        std::panic::resume_unwind(e);
    }
}
