//! The `porestudy` binary: `study check` fails on bad studies before any run, with file, key and
//! value; distinct exit codes for usage, input and runtime errors; output paths in missing
//! folders are reported once, by the user's path; `analyze` refuses a dataset of another spec;
//! `run --force` moves the old dataset aside.
use std::path::Path;
use std::process::{Command, Output};

fn porestudy(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_porestudy"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("running porestudy")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

const GOOD: &str =
    "name = \"t\"\nseeds = 1\n[packing]\nn = 100\nporosity = 0.45\non_unreachable = \"densest\"\n";

#[test]
fn study_check_rejects_bad_studies_with_input_exit_code() {
    let d = tempfile::tempdir().unwrap();
    let cases = [
        (GOOD.replace("0.45", "0.1"), "packing.porosity = 0.1"),
        (format!("{GOOD}aspect = 50\n"), "packing.aspect = 50"),
        (
            format!("{GOOD}[figures]\nformat = \"png\"\n"),
            "figures.format = \"png\"",
        ),
        (
            format!("{GOOD}[analysis]\nsigma_targets = [2]\n"),
            "sigma_targets",
        ),
    ];
    for (k, (text, needle)) in cases.iter().enumerate() {
        let f = d.path().join(format!("bad{k}.toml"));
        std::fs::write(&f, text).unwrap();
        let o = porestudy(d.path(), &["study", "check", f.to_str().unwrap()]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(3), "{text}\n{e}");
        assert!(e.contains(&format!("bad{k}.toml")), "{e}");
        assert!(e.contains(needle), "{text}\nlacks `{needle}`:\n{e}");
        // Nothing ran: no dataset folder.
        assert!(!d.path().join("data").exists());
    }
    let f = d.path().join("good.toml");
    std::fs::write(&f, GOOD).unwrap();
    let o = porestudy(d.path(), &["study", "check", f.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("spec hash"));
}

#[test]
fn exit_codes_distinguish_usage_input_and_runtime() {
    let d = tempfile::tempdir().unwrap();
    // Usage: unknown flag (clap) and a bad flag value.
    let o = porestudy(d.path(), &["run", "--no-such-flag"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let o = porestudy(d.path(), &["slurm", "x.toml", "--tasks", "0"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    // Input: a missing study file; a missing dataset.
    let o = porestudy(d.path(), &["study", "check", "missing.toml"]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let f = d.path().join("good.toml");
    std::fs::write(&f, GOOD).unwrap();
    if cfg!(feature = "analysis") {
        let o = porestudy(d.path(), &["analyze", "good.toml"]);
        assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
        assert!(stderr(&o).contains("no dataset at"), "{}", stderr(&o));
    }
    // Runtime: an unreachable porosity target fails the run, not the input checks.
    std::fs::write(
        &f,
        GOOD.replace("on_unreachable = \"densest\"", "on_unreachable = \"fail\"")
            .replace("0.45", "0.3"),
    )
    .unwrap();
    let o = porestudy(d.path(), &["run", "good.toml", "--progress", "quiet"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("not reachable"), "{}", stderr(&o));
    // The help documents the codes.
    let o = porestudy(d.path(), &["--help"]);
    let h = String::from_utf8_lossy(&o.stdout);
    assert!(
        h.contains("Exit codes") && h.contains("3 input error"),
        "{h}"
    );
}

#[test]
fn output_in_missing_folder_is_reported_once_by_its_path() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("p.txt");
    std::fs::write(
        &p,
        "# xmin=0 ymin=0 zmin=0 xmax=1 ymax=1 zmax=1 n=1\n0.5 0.5 0.5 0.3\n",
    )
    .unwrap();
    let o = porestudy(d.path(), &["drain", "p.txt", "-o", "nowhere/c.csv"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(3), "{e}");
    assert!(
        e.contains("nowhere/c.csv") && e.contains("does not exist"),
        "{e}"
    );
    assert!(!e.contains(".tmp"), "{e}");
    assert_eq!(e.matches("does not exist").count(), 1, "{e}");
    let o = porestudy(
        d.path(),
        &["packing", "generate", "-n", "50", "-o", "nowhere/p.txt"],
    );
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("nowhere/p.txt"), "{}", stderr(&o));
}

#[test]
fn changed_spec_is_refused_by_run_and_analyze_and_force_moves_aside() {
    let d = tempfile::tempdir().unwrap();
    let f = d.path().join("s.toml");
    std::fs::write(&f, GOOD).unwrap();
    let o = porestudy(d.path(), &["run", "s.toml", "--progress", "quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let manifest = std::fs::read_to_string(d.path().join("data/t/manifest.toml")).unwrap();
    assert!(manifest.contains("code_revision = \""), "{manifest}");
    // A title and [analysis] do not change the spec: the dataset stays usable.
    std::fs::write(
        &f,
        format!("title = \"T\"\n{GOOD}[analysis]\nbootstrap = 20\n"),
    )
    .unwrap();
    let o = porestudy(d.path(), &["run", "s.toml", "--progress", "quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    if cfg!(feature = "analysis") {
        let o = porestudy(d.path(), &["analyze", "s.toml"]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let r = std::fs::read_to_string(d.path().join("reports/t/report.md")).unwrap();
        assert!(r.contains("dataset spec hash `"), "{r}");
        assert!(r.contains("code revision"), "{r}");
    }
    // A simulation change is refused, naming both hashes and the folder; nothing is deleted.
    std::fs::write(&f, GOOD.replace("seeds = 1", "seeds = 2")).unwrap();
    if cfg!(feature = "analysis") {
        let o = porestudy(d.path(), &["analyze", "s.toml"]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(3), "{e}");
        assert!(
            e.contains("data/t") && e.contains("spec hash") && e.contains("Nothing was changed"),
            "{e}"
        );
    }
    let o = porestudy(d.path(), &["run", "s.toml", "--progress", "quiet"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(3), "{e}");
    assert!(e.contains("--force") && e.contains("nothing"), "{e}");
    assert!(d.path().join("data/t/runs").is_dir());
    let o = porestudy(
        d.path(),
        &["run", "s.toml", "--progress", "quiet", "--force"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let aside: Vec<_> = std::fs::read_dir(d.path().join("data"))
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("t.old-"))
        .collect();
    assert_eq!(aside.len(), 1, "{aside:?}");
    assert!(d
        .path()
        .join("data")
        .join(&aside[0])
        .join("runs/part-c000-s0000.parquet")
        .exists());
    assert!(String::from_utf8_lossy(&o.stdout).contains(&aside[0]));
}

/// `-o /dev/null`, `-o /dev/stdout` or a named pipe: an output path that exists and is not a
/// regular file is written in place, not replaced by a regular file (the temporary-file rename
/// of every other output would turn the device or pipe into a file).
#[cfg(unix)]
#[test]
fn output_to_a_pipe_is_written_in_place() {
    use std::os::unix::fs::FileTypeExt;
    let d = tempfile::tempdir().unwrap();
    let fifo = d.path().join("pipe");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let (tx, rx) = std::sync::mpsc::channel();
    let reader = fifo.clone();
    std::thread::spawn(move || {
        let _ = tx.send(std::fs::read_to_string(&reader).unwrap_or_default());
    });
    porestudy::store::write_atomic(&fifo, b"step,pc\n").unwrap();
    let got = rx
        .recv_timeout(std::time::Duration::from_secs(20))
        .expect("nothing reached the pipe's reader: the pipe was replaced");
    assert_eq!(got, "step,pc\n");
    assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
}
