//! Cached tables (src/pendular/table.rs) against the direct solver at random off-node queries:
//! the interpolation accuracy documented in ARCHITECTURE.md, rupture as an explicit test, and
//! bit-identical tables whatever the thread count.

use porestudy::pendular::table::{BridgeTables, Miss, TableSpec};
use porestudy::pendular::{solve_pc, solve_volume, Pair};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::OnceLock;

fn tables() -> &'static BridgeTables {
    static T: OnceLock<BridgeTables> = OnceLock::new();
    T.get_or_init(|| BridgeTables::build(TableSpec::default()).expect("tables"))
}

struct Stats(Vec<f64>);
impl Stats {
    fn max(&self) -> f64 {
        self.0.iter().cloned().fold(0.0, f64::max)
    }
    fn median(&self) -> f64 {
        let mut v = self.0.clone();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Random pair: radii with ratio in [1/3, 3], gap fraction s of the direct rupture distance.
fn random_pair(rng: &mut ChaCha8Rng) -> Pair {
    let r1 = 1e-4 * (1.0 + rng.random::<f64>());
    let ratio = (rng.random::<f64>() * 2.0 - 1.0) * 3f64.ln();
    Pair {
        r1,
        r2: r1 * ratio.exp(),
        gap: 0.0,
        theta: 0.0,
        gamma: 0.0728,
    }
}

#[test]
fn pc_table_matches_direct_solve() {
    let t = tables();
    let mut rng = ChaCha8Rng::seed_from_u64(15);
    let (mut ef, mut ev, mut ed) = (Stats(vec![]), Stats(vec![]), Stats(vec![]));
    for _ in 0..150 {
        let mut p = random_pair(&mut rng);
        // pc·R_small/γ log-uniform in [0.5, 500]
        let u = (0.5f64.ln() + rng.random::<f64>() * 1000f64.ln()).exp();
        let pc = u * p.gamma / p.r1.min(p.r2);
        let d_r = porestudy::pendular::rupture_pc(&p, pc).unwrap();
        p.gap = rng.random::<f64>() * 0.999 * d_r;
        let b = solve_pc(&p, pc).unwrap();
        let tb = t.pc(p.r1, p.r2, p.gap, pc, p.gamma).expect("in table");
        ef.0.push(rel(tb.force, b.force));
        ev.0.push(rel(tb.volume, b.volume));
        ed.0.push(rel(tb.rupture_distance, d_r));
        assert_eq!(
            t.pc(p.r1, p.r2, 1.001 * d_r, pc, p.gamma),
            Err(Miss::Ruptured)
        );
    }
    eprintln!(
        "pc table: F max {:.2e} median {:.2e}; V max {:.2e} median {:.2e}; D_rupt max {:.2e}",
        ef.max(),
        ef.median(),
        ev.max(),
        ev.median(),
        ed.max()
    );
    assert!(ef.max() < 2e-4 && ev.max() < 2e-4 && ed.max() < 1e-4);
}

#[test]
fn volume_table_matches_direct_solve() {
    let t = tables();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut ef, mut ep, mut ed) = (Stats(vec![]), Stats(vec![]), Stats(vec![]));
    for _ in 0..60 {
        let mut p = random_pair(&mut rng);
        let rs = p.r1.min(p.r2);
        // V/R_small³ log-uniform in [1e-5, 0.2]
        let vs = (1e-5f64.ln() + rng.random::<f64>() * 2e4f64.ln()).exp();
        let v = vs * rs * rs * rs;
        let d_r = porestudy::pendular::rupture_volume(&p, v).unwrap();
        p.gap = rng.random::<f64>() * 0.999 * d_r;
        let b = solve_volume(&p, v).unwrap();
        let tb = t.volume(p.r1, p.r2, p.gap, v, p.gamma).expect("in table");
        ef.0.push(rel(tb.force, b.force));
        // pc crosses 0 on large-volume branches: error relative to γ/R_small.
        ep.0.push((tb.pc - b.pc).abs() / (p.gamma / rs) / (1.0f64).max(b.pc.abs() * rs / p.gamma));
        if rel(tb.rupture_distance, d_r) > 1e-5 {
            let e = rel(tb.rupture_distance, d_r);
            eprintln!(
                "D_rupt(V) off {e:.2e} at R1 = {}, R2 = {}, V* = {vs}",
                p.r1, p.r2
            );
        }
        ed.0.push(rel(tb.rupture_distance, d_r));
        assert_eq!(
            t.volume(p.r1, p.r2, 1.001 * d_r, v, p.gamma),
            Err(Miss::Ruptured)
        );
    }
    eprintln!(
        "volume table: F max {:.2e} median {:.2e}; pc max {:.2e} median {:.2e}; D_rupt max {:.2e}",
        ef.max(),
        ef.median(),
        ep.max(),
        ep.median(),
        ed.max()
    );
    assert!(ef.max() < 5e-4 && ep.max() < 5e-4 && ed.max() < 1e-4);
}

#[test]
fn out_of_range_is_reported_not_guessed() {
    let t = tables();
    assert_eq!(t.pc(1.0, 4.0, 0.0, 1.0, 1.0), Err(Miss::OutOfRange));
    assert_eq!(t.volume(1.0, 1.0, 0.0, 1e-8, 1.0), Err(Miss::OutOfRange));
    assert_eq!(t.pc(1.0, 1.0, 0.0, 5000.0, 1.0), Err(Miss::OutOfRange));
}

#[test]
fn tables_do_not_depend_on_the_thread_count() {
    let spec = TableSpec {
        r_max: 2.0,
        n_r: 4,
        n_u: 5,
        u_max: 50.0,
        v_min: 1e-3,
        v_max: 1e-2,
        n_v: 4,
        n_tau: 5,
        ..TableSpec::default()
    };
    let build = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
            .install(|| BridgeTables::build(spec).unwrap())
    };
    let (a, b) = (build(1), build(2));
    for &(r2, g, x) in &[(1.3, 0.01, 7.0), (1.9, 0.05, 33.0)] {
        assert_eq!(a.pc(1.0, r2, g, x, 1.0), b.pc(1.0, r2, g, x, 1.0));
        assert_eq!(
            a.volume(1.0, r2, g, 4e-3, 1.0),
            b.volume(1.0, r2, g, 4e-3, 1.0)
        );
    }
}

/// A per-bridge `ForceCurve` is the same interpolation contracted in advance: it must give the
/// full lookup's force (to rounding) and the same rupture decision.
#[test]
fn force_curves_equal_the_full_lookup() {
    let t = tables();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..300 {
        let p = random_pair(&mut rng);
        let rs = p.r1.min(p.r2);
        let v = 10f64.powf(-5.0 + 4.0 * rng.random::<f64>()) * rs * rs * rs;
        let pc = 10f64.powf(3.0 * rng.random::<f64>()) * p.gamma / rs;
        let cv = t.volume_curve(p.r1, p.r2, v, p.gamma).unwrap();
        let cp = t.pc_curve(p.r1, p.r2, pc, p.gamma).unwrap();
        let g = (rng.random::<f64>() * 1.2 - 0.05) * cv.rupture_distance;
        match (cv.force(g), t.volume(p.r1, p.r2, g, v, p.gamma)) {
            (Some(a), Ok(b)) => assert!(rel(a, b.force) < 1e-12, "{a} vs {}", b.force),
            (None, Err(Miss::Ruptured)) => {}
            (a, b) => panic!("volume curve {a:?} vs lookup {b:?} at gap {g}"),
        }
        let g = (rng.random::<f64>() * 1.2 - 0.05) * cp.rupture_distance;
        match (cp.force(g), t.pc(p.r1, p.r2, g, pc, p.gamma)) {
            (Some(a), Ok(b)) => assert!(rel(a, b.force) < 1e-12, "{a} vs {}", b.force),
            (None, Err(Miss::Ruptured)) => {}
            (a, b) => panic!("pc curve {a:?} vs lookup {b:?} at gap {g}"),
        }
    }
}
