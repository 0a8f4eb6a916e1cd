//! `porestudy oedometer` end to end: YADE state → `dem import` → coupled run with the CSV, the
//! per-layer CSV and the Parquet tables (mech_curves, mech_layers) — and the errors.
use porestudy::store;
use std::path::Path;
use std::process::Command;

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/yade-mech");

/// Fails with the command's stderr unless it succeeded.
fn assert_ok(out: &std::process::Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_porestudy"))
}

#[test]
fn oedometer_writes_csv_layers_and_parquet() {
    let t = tempfile::tempdir().unwrap();
    imported_state(t.path());
    let state = t.path().join("oed.state");
    let pq = t.path().join("pq");
    std::fs::create_dir(&pq).unwrap();
    let out = bin()
        .arg("oedometer")
        .arg(&state)
        .args(["--gamma", "10", "--script-schedule", "-o"])
        .arg(t.path().join("c.csv"))
        .arg("--layers")
        .arg(t.path().join("l.csv"))
        .arg("--parquet")
        .arg(&pq)
        .output()
        .unwrap();
    assert_ok(&out);
    // The default solver (auto) runs this loose state explicitly: 23 of its 1000 spheres are
    // loaded chain spheres (one or two contacts), above the 1 % limit (oedometer docs).
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("auto chose explicit: 23 loaded chain spheres"),
        "{err}"
    );
    let csv = std::fs::read_to_string(t.path().join("c.csv")).unwrap();
    assert_eq!(csv.lines().count(), 151);
    assert!(csv.starts_with("step,pc,pc_norm,sw,eps11,"));
    let solver_col = csv
        .lines()
        .next()
        .unwrap()
        .split(',')
        .position(|h| h == "solver")
        .unwrap();
    assert!(csv
        .lines()
        .skip(1)
        .all(|l| l.split(',').nth(solver_col) == Some("explicit")));
    let layers = std::fs::read_to_string(t.path().join("l.csv")).unwrap();
    assert_eq!(layers.lines().count(), 1 + 150 * 10);
    let rows = |name: &str| -> (usize, Vec<String>) {
        let b = store::read_parquet(&pq.join(name)).unwrap();
        let cols = b[0]
            .schema()
            .fields()
            .iter()
            .map(|f| f.name().clone())
            .collect();
        (b.iter().map(|x| x.num_rows()).sum(), cols)
    };
    let (n, cols) = rows("mech_curves.parquet");
    assert_eq!(n, 150);
    for c in [
        "run_id",
        "eps11",
        "sigma_c_yy",
        "chi_macro",
        "chi_micro",
        "solver",
        "e_oed",
    ] {
        assert!(cols.iter().any(|x| x == c), "{c} missing: {cols:?}");
    }
    let (n, cols) = rows("mech_layers.parquet");
    assert_eq!(n, 1500);
    assert!(cols.iter().any(|x| x == "chi_pc_local"));
    // No temporary file is left behind.
    for e in std::fs::read_dir(&pq).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.ends_with(".tmp"), "left {name}");
    }
}

#[test]
fn oedometer_errors_name_the_input() {
    let t = tempfile::tempdir().unwrap();
    let missing = t.path().join("nope.state");
    let out = bin().arg("oedometer").arg(&missing).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("nope.state"), "{err}");
    let out = bin()
        .arg("oedometer")
        .arg(&missing)
        .arg("--gamma=-1")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--gamma -1"), "{err}");
}

/// Imports the loose YADE fixture state into `dir/oed.state` and returns its text.
fn imported_state(dir: &Path) -> String {
    let state = dir.join("oed.state");
    let out = bin()
        .args(["dem", "import", "--packing"])
        .arg(Path::new(DIR).join("oed_N1000_s1_trap_packing.txt"))
        .arg("--contacts")
        .arg(Path::new(DIR).join("oed_N1000_s1_trap_contacts.csv"))
        .arg("-o")
        .arg(&state)
        .output()
        .unwrap();
    assert_ok(&out);
    std::fs::read_to_string(&state).unwrap()
}

#[test]
fn dem_state_input_errors_exit_3_and_name_the_input() {
    let t = tempfile::tempdir().unwrap();
    let text = imported_state(t.path());
    // A top wall (wall 3, y_max) moved into the packing: named as such before any solve.
    let wall3 = text
        .lines()
        .find(|l| l.starts_with("wall 3 "))
        .expect("wall 3 line")
        .to_string();
    let cut = text.replacen(&wall3, "wall 3 5e0 0e0 fixed 0e0 0e0 0e0", 1);
    let f = t.path().join("cut.state");
    std::fs::write(&f, cut).unwrap();
    let out = bin().arg("oedometer").arg(&f).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{err}");
    assert!(err.contains("cut.state"), "{err}");
    assert!(err.contains("wall 3 (y_max)"), "{err}");
    assert!(err.contains("cuts the packing"), "{err}");
    assert!(!err.contains("blow-up"), "{err}");
    // A malformed sphere line: file and line named, exit 3.
    let mut lines: Vec<&str> = text.lines().collect();
    let k = lines
        .iter()
        .position(|l| l.starts_with("spheres "))
        .unwrap()
        + 3;
    lines[k] = "1.0 2.0 not-a-number";
    let f = t.path().join("bad.state");
    std::fs::write(&f, lines.join("\n")).unwrap();
    let out = bin().args(["dem", "modulus"]).arg(&f).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{err}");
    assert!(err.contains(&format!("bad.state:{}", k + 1)), "{err}");
    // A contacts CSV that does not parse, in a YADE import: exit 3, file and line named.
    let bad_csv = t.path().join("bad_contacts.csv");
    let csv =
        std::fs::read_to_string(Path::new(DIR).join("oed_N1000_s1_trap_contacts.csv")).unwrap();
    let mut rows: Vec<&str> = csv.lines().collect();
    rows[2] = "x,y,z";
    std::fs::write(&bad_csv, rows.join("\n")).unwrap();
    let out = bin()
        .args(["dem", "import", "--packing"])
        .arg(Path::new(DIR).join("oed_N1000_s1_trap_packing.txt"))
        .arg("--contacts")
        .arg(&bad_csv)
        .arg("-o")
        .arg(t.path().join("x.state"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{err}");
    assert!(err.contains("bad_contacts.csv:3"), "{err}");
}

/// One pipeline (issue 24): `porestudy oedometer STATE` and a one-run study of the same state
/// build their network through the same checked constructor and run the same protocol, so
/// the CLI's `mech_curves` equal the study's bit for bit in every physical column.
#[test]
fn oedometer_cli_equals_a_one_run_study_of_the_same_state() {
    let t = tempfile::tempdir().unwrap();
    imported_state(t.path());
    let pq = t.path().join("pq");
    std::fs::create_dir(&pq).unwrap();
    let out = bin()
        .arg("oedometer")
        .arg(t.path().join("oed.state"))
        .args([
            "--solver",
            "quasi-static",
            "--gamma",
            "10",
            "--walls",
            "sphere-bounds",
            "--pc-max",
            "16",
            "--steps",
            "40",
            "--n-layers",
            "5",
            "--parquet",
        ])
        .arg(&pq)
        .output()
        .unwrap();
    assert_ok(&out);
    let sdir = t.path().join("study");
    std::fs::create_dir(&sdir).unwrap();
    std::fs::rename(t.path().join("oed.state"), sdir.join("oed.state")).unwrap();
    let text = "name = \"one\"\n[packing]\nfiles = [\"oed.state\"]\n[network]\nwalls = \"sphere-bounds\"\ngamma = 10.0\n[drainage]\ntrapping = \"with\"\nschedule = { pc_norm_max = 16, steps = 40 }\n[observe]\nlayers = 0\n[mechanics]\nlayers = 5\nsolver = \"quasi-static\"\n";
    std::fs::write(sdir.join("one.toml"), text).unwrap();
    let out = bin()
        .arg("run")
        .arg(sdir.join("one.toml"))
        .arg("--out")
        .arg(t.path().join("data"))
        .args(["--progress", "quiet"])
        .output()
        .unwrap();
    assert_ok(&out);
    let part = std::fs::read_dir(t.path().join("data/one/mech_curves"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .find(|p| p.extension().is_some_and(|x| x == "parquet"))
        .expect("a mech_curves part");
    let study = &store::read_parquet(&part).unwrap()[0];
    let cli = &store::read_parquet(&pq.join("mech_curves.parquet")).unwrap()[0];
    assert_eq!(study.num_rows(), 41);
    assert_eq!(cli.num_rows(), study.num_rows());
    let f64s = |b: &arrow_array::RecordBatch, name: &str| -> Vec<u64> {
        let a = b
            .column_by_name(name)
            .unwrap_or_else(|| panic!("{name} missing"));
        let a = a
            .as_any()
            .downcast_ref::<arrow_array::Float64Array>()
            .unwrap_or_else(|| panic!("{name} is not f64"));
        a.values().iter().map(|v| v.to_bits()).collect()
    };
    for c in [
        "pc",
        "sw",
        "eps11",
        "sigma_c_yy",
        "chi_macro",
        "chi_micro",
        "e_oed",
    ] {
        assert_eq!(f64s(cli, c), f64s(study, c), "{c}");
    }
}
