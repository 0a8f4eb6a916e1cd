//! `porestudy oedometer` end to end: YADE state → `dem import` → coupled run with the CSV, the
//! per-layer CSV and the Parquet tables (mech_curves, mech_layers) — and the errors.
use porestudy::store;
use std::path::Path;
use std::process::Command;

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/yade-mech");

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_porestudy"))
}

#[test]
fn oedometer_writes_csv_layers_and_parquet() {
    let t = tempfile::tempdir().unwrap();
    let state = t.path().join("oed.state");
    let out = bin()
        .args(["dem", "import", "--packing"])
        .arg(Path::new(DIR).join("oed_N1000_s1_trap_packing.txt"))
        .arg("--contacts")
        .arg(Path::new(DIR).join("oed_N1000_s1_trap_contacts.csv"))
        .arg("-o")
        .arg(&state)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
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
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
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
