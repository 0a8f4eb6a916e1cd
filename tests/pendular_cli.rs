//! `porestudy bridge` through the built binary: `name = value` lines in SI units, `--csv`, and
//! a non-zero exit with the reason when there is no bridge.

use porestudy::pendular::{solve_pc, solve_volume, Pair};
use std::collections::HashMap;
use std::process::Command;

fn run(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_porestudy"))
        .arg("bridge")
        .args(args)
        .output()
        .expect("run porestudy")
}

fn lines(out: &std::process::Output) -> HashMap<String, String> {
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.split_once(" = "))
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

// 0.1 mm and 0.2 mm spheres, 5 µm apart, water (γ = 0.0728 N/m default).
const R1: f64 = 1e-4;
const R2: f64 = 2e-4;
const GAP: f64 = 5e-6;
const GAMMA: f64 = 0.0728;

#[test]
fn given_pc_prints_the_library_solution_in_si_units() {
    let out = run(&[
        "--r1", "1e-4", "--r2", "2e-4", "--gap", "5e-6", "--pc", "2000",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let kv = lines(&out);
    let pair = Pair {
        r1: R1,
        r2: R2,
        gap: GAP,
        theta: 0.0,
        gamma: GAMMA,
    };
    let b = solve_pc(&pair, 2000.0).unwrap();
    let num = |k: &str| -> f64 { kv[k].parse().unwrap_or_else(|_| panic!("{k} = {}", kv[k])) };
    assert_eq!(kv["mode"], "pc");
    assert_eq!(num("force"), b.force);
    assert_eq!(num("volume"), b.volume);
    assert_eq!(num("pc"), 2000.0);
    assert_eq!(num("delta1"), b.delta1);
    assert_eq!(num("delta2"), b.delta2);
    assert_eq!(num("rupture_distance"), b.rupture_distance);
    assert_eq!(num("neck_radius"), b.neck_radius.unwrap());
    // SI magnitudes: F ~ 2πγR ~ 5e-5 N, V ≪ R³.
    assert!(b.force > 1e-5 && b.force < 1e-4, "{}", b.force);
    assert!(b.volume > 0.0 && b.volume < 1e-12, "{}", b.volume);
}

#[test]
fn given_volume_with_theta_and_csv() {
    let out = run(&[
        "--r1", "1e-4", "--r2", "2e-4", "--gap", "5e-6", "--volume", "1e-14", "--theta", "20",
        "--gamma", "0.05", "--csv",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let rows: Vec<&str> = text.lines().collect();
    assert_eq!(rows.len(), 2, "{text}");
    let head: Vec<&str> = rows[0].split(',').collect();
    let row: Vec<&str> = rows[1].split(',').collect();
    assert_eq!(head.len(), row.len());
    for k in [
        "force",
        "volume",
        "pc",
        "neck_radius",
        "delta1",
        "delta2",
        "rupture_distance",
    ] {
        assert!(head.contains(&k), "missing {k} in {head:?}");
    }
    let col = |k: &str| -> f64 {
        row[head.iter().position(|h| *h == k).unwrap()]
            .parse()
            .unwrap()
    };
    let pair = Pair {
        r1: R1,
        r2: R2,
        gap: GAP,
        theta: 20f64.to_radians(),
        gamma: 0.05,
    };
    let b = solve_volume(&pair, 1e-14).unwrap();
    assert_eq!(col("force"), b.force);
    assert_eq!(col("pc"), b.pc);
    assert_eq!(col("volume"), b.volume);
    assert!((b.volume - 1e-14).abs() < 1e-9 * 1e-14, "{}", b.volume);
}

#[test]
fn beyond_rupture_exits_non_zero_with_the_reason() {
    let out = run(&[
        "--r1", "1e-4", "--r2", "1e-4", "--gap", "5e-5", "--pc", "2000",
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("beyond the rupture distance"), "{err}");
    let out = run(&[
        "--r1", "1e-4", "--r2", "1e-4", "--gap", "5e-5", "--volume", "1e-15",
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("beyond the rupture distance"));
}

#[test]
fn bad_input_is_rejected_with_the_field() {
    let out = run(&["--r1", "0", "--r2", "1e-4", "--gap", "0", "--pc", "10"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("invalid r1 = 0"));
    // Both --pc and --volume: clap refuses.
    let out = run(&[
        "--r1", "1", "--r2", "1", "--gap", "0", "--pc", "1", "--volume", "1",
    ]);
    assert!(!out.status.success());
    let out = run(&["--r1", "1", "--r2", "1", "--gap", "0"]);
    assert!(!out.status.success());
}
