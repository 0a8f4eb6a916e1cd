//! Bridge solver against the independent Python shooting oracle (tests/fixtures/pendular, a copy
//! of the shared pendular oracle; R1 = 1, γ = 1, lengths in R1). Tolerances: 1e-6 relative
//! (the oracle's README; issue 15 asks 1e-4), and 1e-4 in the last 10 % before rupture (issue:
//! 1e-3). The only such rows are k = 10, the rupture point itself, where the state varies like
//! √(D_rupt − D): a 1e-10 difference in the two solvers' D_rupt moves it by ~1e-5. Rows at
//! k = 10.2 (D = 1.02·D_rupt) must give no bridge.

use porestudy::pendular::{rupture_pc, rupture_volume, solve_pc, solve_volume, BridgeError, Pair};
use std::collections::HashMap;

struct Table {
    cols: HashMap<String, usize>,
    rows: Vec<Vec<String>>,
}

impl Table {
    fn read(name: &str) -> Table {
        let path = format!(
            "{}/tests/fixtures/pendular/{name}",
            env!("CARGO_MANIFEST_DIR")
        );
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
        let mut lines = text.lines();
        let cols = lines
            .next()
            .expect("header")
            .split(',')
            .enumerate()
            .map(|(i, c)| (c.to_string(), i))
            .collect();
        let rows = lines
            .filter(|l| !l.trim().is_empty())
            .map(|l| l.split(',').map(str::to_string).collect())
            .collect();
        Table { cols, rows }
    }
    fn get(&self, row: &[String], col: &str) -> Option<f64> {
        let s = &row[self.cols[col]];
        (!s.is_empty()).then(|| s.parse().expect("number"))
    }
    fn f(&self, row: &[String], col: &str) -> f64 {
        self.get(row, col).unwrap_or_else(|| panic!("{col} blank"))
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

fn pair(r: f64, theta_deg: f64, gap: f64) -> Pair {
    Pair {
        r1: 1.0,
        r2: r,
        gap,
        theta: theta_deg.to_radians(),
        gamma: 1.0,
    }
}

#[derive(Default)]
struct Worst(HashMap<&'static str, (f64, String)>);
impl Worst {
    fn add(&mut self, what: &'static str, err: f64, tol: f64, ctx: &str) {
        assert!(
            err <= tol,
            "{what}: relative error {err:.3e} > {tol:e} at {ctx}"
        );
        let e = self.0.entry(what).or_insert((0.0, String::new()));
        if err > e.0 {
            *e = (err, ctx.to_string());
        }
    }
    fn print(&self, name: &str) {
        let mut v: Vec<_> = self.0.iter().collect();
        v.sort_by_key(|(k, _)| *k);
        for (k, (e, c)) in v {
            eprintln!("{name}: worst {k} {e:.2e} at {c}");
        }
    }
}

const TOL: f64 = 1e-6;
const TOL_NEAR_RUPTURE: f64 = 1e-4;

#[test]
fn pc_mode_matches_oracle() {
    let t = Table::read("pc_mode.csv");
    let mut w = Worst::default();
    let mut n = 0;
    for row in &t.rows {
        let (r, th, pc, k, d) = (
            t.f(row, "r"),
            t.f(row, "theta_deg"),
            t.f(row, "pc"),
            t.f(row, "k"),
            t.f(row, "D"),
        );
        let ctx = format!("r={r} θ={th} pc={pc} k={k}");
        let res = solve_pc(&pair(r, th, d), pc);
        if t.f(row, "exists") == 0.0 {
            assert!(
                matches!(res, Err(BridgeError::BeyondRupture { .. })),
                "{ctx}: expected no bridge, got {res:?}"
            );
            continue;
        }
        let b = res.unwrap_or_else(|e| panic!("{ctx}: {e}"));
        let near = k > 9.0;
        let tf = if near { TOL_NEAR_RUPTURE } else { TOL };
        w.add("V", rel(b.volume, t.f(row, "V")), tf, &ctx);
        w.add("F", rel(b.force, t.f(row, "F")), tf, &ctx);
        w.add(
            "D_rupture",
            rel(b.rupture_distance, t.f(row, "D_rupture")),
            TOL,
            &ctx,
        );
        w.add(
            "delta1",
            rel(b.delta1.to_degrees(), t.f(row, "delta1_deg")),
            tf,
            &ctx,
        );
        w.add(
            "delta2",
            rel(b.delta2.to_degrees(), t.f(row, "delta2_deg")),
            tf,
            &ctx,
        );
        w.add("area", rel(b.area, t.f(row, "area_lg")), tf, &ctx);
        if let Some(y) = t.get(row, "y_neck") {
            let ours = b.neck_radius.unwrap_or_else(|| panic!("{ctx}: no neck"));
            w.add("y_neck", rel(ours, y), tf, &ctx);
        }
        n += 1;
    }
    w.print("pc_mode");
    assert!(n > 150, "only {n} rows");
}

#[test]
fn volume_mode_matches_oracle() {
    let t = Table::read("volume_mode.csv");
    let mut w = Worst::default();
    let mut n = 0;
    for row in &t.rows {
        let (r, th, v, k, d) = (
            t.f(row, "r"),
            t.f(row, "theta_deg"),
            t.f(row, "V"),
            t.f(row, "k"),
            t.f(row, "D"),
        );
        let ctx = format!("r={r} θ={th} V={v} k={k}");
        let res = solve_volume(&pair(r, th, d), v);
        if t.f(row, "exists") == 0.0 {
            assert!(
                matches!(res, Err(BridgeError::BeyondRupture { .. })),
                "{ctx}: expected no bridge, got {res:?}"
            );
            continue;
        }
        let b = res.unwrap_or_else(|e| panic!("{ctx}: {e}"));
        let near = k > 9.0;
        let tf = if near { TOL_NEAR_RUPTURE } else { TOL };
        // pc crosses zero along large-volume branches: compare it relative to the contact scale.
        let pc_ref = t.f(row, "pc");
        let pc_err = (b.pc - pc_ref).abs() / pc_ref.abs().max(1.0);
        w.add("pc", pc_err, tf, &ctx);
        w.add("F", rel(b.force, t.f(row, "F")), tf, &ctx);
        w.add(
            "D_rupture",
            rel(b.rupture_distance, t.f(row, "D_rupture")),
            TOL,
            &ctx,
        );
        w.add(
            "delta1",
            rel(b.delta1.to_degrees(), t.f(row, "delta1_deg")),
            tf,
            &ctx,
        );
        w.add(
            "delta2",
            rel(b.delta2.to_degrees(), t.f(row, "delta2_deg")),
            tf,
            &ctx,
        );
        w.add("area", rel(b.area, t.f(row, "area_lg")), tf, &ctx);
        if let Some(y) = t.get(row, "y_neck") {
            let ours = b.neck_radius.unwrap_or_else(|| panic!("{ctx}: no neck"));
            w.add("y_neck", rel(ours, y), tf, &ctx);
        }
        n += 1;
    }
    w.print("volume_mode");
    assert!(n > 120, "only {n} rows");
}

#[test]
fn rupture_distances_match_oracle() {
    let t = Table::read("rupture.csv");
    let mut w = Worst::default();
    for row in &t.rows {
        let (r, x) = (t.f(row, "r"), t.f(row, "x"));
        let p = pair(r, 0.0, 0.0);
        let kind = &row[t.cols["kind"]];
        let ctx = format!("kind={kind} r={r} x={x}");
        if kind == "V" {
            let d = rupture_volume(&p, x).unwrap_or_else(|e| panic!("{ctx}: {e}"));
            w.add("D_rupt(V)", rel(d, t.f(row, "D_rupture")), TOL, &ctx);
            // The same bridge at contact: its pc.
            let b = solve_volume(&p, x).unwrap_or_else(|e| panic!("{ctx}: {e}"));
            w.add("pc at contact", rel(b.pc, t.f(row, "D0_pc")), TOL, &ctx);
            let d1 = t.f(row, "D0_delta1_deg");
            w.add(
                "delta1 at contact",
                rel(b.delta1.to_degrees(), d1),
                TOL,
                &ctx,
            );
        } else {
            let d = rupture_pc(&p, x).unwrap_or_else(|e| panic!("{ctx}: {e}"));
            w.add("D_rupt(pc)", rel(d, t.f(row, "D_rupture")), TOL, &ctx);
        }
    }
    w.print("rupture");
}
