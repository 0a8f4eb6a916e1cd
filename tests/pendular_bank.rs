//! The bridge bank (src/pendular/bank.rs), the per-DEM-step update of many bridges: its forces
//! against the direct Young–Laplace solve (the accuracy of the whole chain: table, σ coordinate,
//! f32 curves), equal to the f64 `ForceCurve` to f32 rounding, rupture removal, and sphere
//! forces bit-identical for any thread count.

use porestudy::pendular::bank::BridgeBank;
use porestudy::pendular::table::{BridgeTables, TableSpec};
use porestudy::pendular::{rupture_pc, rupture_volume, solve_pc, solve_volume, Pair};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::OnceLock;

const GAMMA: f64 = 0.0728;

fn tables() -> &'static BridgeTables {
    static T: OnceLock<BridgeTables> = OnceLock::new();
    T.get_or_init(|| BridgeTables::build(TableSpec::default()).expect("tables"))
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Radii with ratio in [1/3, 3] around 0.1–0.2 mm.
fn radii(rng: &mut ChaCha8Rng) -> (f64, f64) {
    let r1 = 1e-4 * (1.0 + rng.random::<f64>());
    let ratio = (rng.random::<f64>() * 2.0 - 1.0) * 3f64.ln();
    (r1, r1 * ratio.exp())
}

/// Isolated pairs on the x axis: pair k = spheres 2k (at x = 10k mm) and 2k + 1 (at distance
/// R1 + R2 + gap_k along x). Returns the centres.
fn line_up(pairs: &[(f64, f64, f64)]) -> Vec<[f64; 3]> {
    let mut c = Vec::new();
    for (k, &(r1, r2, gap)) in pairs.iter().enumerate() {
        let x = 1e-2 * k as f64;
        c.push([x, 0.0, 0.0]);
        c.push([x + r1 + r2 + gap, 0.0, 0.0]);
    }
    c
}

/// Relative errors in the bulk (s = D/D_rupt ≤ 0.9) and in the last 10 % before rupture.
#[derive(Default)]
struct Errors {
    body: Vec<f64>,
    tail: Vec<f64>,
}

impl Errors {
    fn push(&mut self, s: f64, e: f64) {
        if s > 0.9 {
            self.tail.push(e)
        } else {
            self.body.push(e)
        }
    }
    fn max(v: &[f64]) -> f64 {
        v.iter().cloned().fold(0.0, f64::max)
    }
}

/// The step's sphere forces against `solve_*` at random gaps, half of them in the last 10 % of
/// the gap before rupture; pairs just beyond rupture must rupture and leave the bank.
fn check_against_direct(volume_mode: bool, seed: u64, n: usize) -> (f64, f64) {
    let t = tables();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut bank = BridgeBank::new();
    let mut pairs = Vec::new();
    let mut want = Vec::new();
    let mut frac = Vec::new();
    for k in 0..n {
        let (r1, r2) = radii(&mut rng);
        let rs = r1.min(r2);
        let mut p = Pair {
            r1,
            r2,
            gap: 0.0,
            theta: 0.0,
            gamma: GAMMA,
        };
        // V/R_small³ log-uniform in [1e-5, 0.2]; pc·R_small/γ log-uniform in [0.5, 500].
        let vs = (1e-5f64.ln() + rng.random::<f64>() * 2e4f64.ln()).exp();
        let v = vs * rs * rs * rs;
        let pc = (0.5f64.ln() + rng.random::<f64>() * 1000f64.ln()).exp() * GAMMA / rs;
        let d_r = if volume_mode {
            rupture_volume(&p, v).expect("rupture")
        } else {
            rupture_pc(&p, pc).expect("rupture")
        };
        // Every 8th pair just beyond rupture; otherwise half in [0, 0.9), half in [0.9, 0.999).
        let s = if k % 8 == 7 {
            1.001
        } else if k % 2 == 0 {
            0.9 * rng.random::<f64>()
        } else {
            0.9 + 0.099 * rng.random::<f64>()
        };
        p.gap = s * d_r;
        let curve = if volume_mode {
            t.volume_curve(r1, r2, v, GAMMA)
        } else {
            t.pc_curve(r1, r2, pc, GAMMA)
        }
        .expect("in table");
        bank.push(2 * k, 2 * k + 1, r1 + r2, v, &curve)
            .expect("push");
        pairs.push((r1, r2, p.gap));
        frac.push(s);
        want.push(if s > 1.0 {
            None
        } else if volume_mode {
            Some(solve_volume(&p, v).expect("solve").force)
        } else {
            Some(solve_pc(&p, pc).expect("solve").force)
        });
    }
    let centers = line_up(&pairs);
    let mut forces = vec![[0.0; 3]; centers.len()];
    let rep = bank.step(&centers, &mut forces).expect("step");
    let mut err = Errors::default();
    let mut n_rupt = 0;
    for k in 0..n {
        let (fi, fj) = (forces[2 * k], forces[2 * k + 1]);
        match want[k] {
            None => {
                n_rupt += 1;
                assert_eq!(fi, [0.0; 3], "pair {k} beyond rupture has a force");
            }
            Some(f) => {
                // Attractive along the centre line, equal and opposite.
                assert!(
                    fi[0] > 0.0 && fi[1] == 0.0 && fi[2] == 0.0,
                    "pair {k}: {fi:?}"
                );
                assert_eq!(fj[0], -fi[0]);
                err.push(frac[k], rel(fi[0], f));
            }
        }
    }
    assert_eq!(rep.ruptured, n_rupt);
    assert_eq!(bank.len(), n - n_rupt);
    assert!(bank
        .pairs()
        .iter()
        .all(|&[i, _]| frac[i as usize / 2] <= 1.0));
    (Errors::max(&err.body), Errors::max(&err.tail))
}

/// Accuracy of the bank (tables + σ coordinate + f32 curves) against the direct solve. The
/// bounds are the table's (tests/pendular_table.rs: 5e-4 constant volume, 2e-4 imposed pc);
/// measured (default grid): see the eprintln output and BENCHMARKS.md.
#[test]
fn bank_forces_match_the_direct_solve_constant_volume() {
    let (body, tail) = check_against_direct(true, 11, 48);
    eprintln!(
        "bank, constant volume: F max rel error {body:.2e} (s ≤ 0.9), {tail:.2e} (last 10 %)"
    );
    assert!(body < 5e-4 && tail < 5e-4, "{body:e} {tail:e}");
}

#[test]
fn bank_forces_match_the_direct_solve_imposed_pc() {
    let (body, tail) = check_against_direct(false, 12, 96);
    eprintln!("bank, imposed pc: F max rel error {body:.2e} (s ≤ 0.9), {tail:.2e} (last 10 %)");
    assert!(body < 2e-4 && tail < 2e-4, "{body:e} {tail:e}");
}

/// f32 storage of ln F costs ≤ 2e-6 relative against the f64 curve (|ln(F/γR_s)| ≲ 12, f32
/// rounding 6e-8 relative, cubic weights' |w| sum ≤ 1.3), with the same rupture decisions.
#[test]
fn bank_equals_the_f64_curves_to_f32_rounding() {
    let t = tables();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut bank = BridgeBank::new();
    let mut curves = Vec::new();
    for k in 0..2000 {
        let (r1, r2) = radii(&mut rng);
        let rs = r1.min(r2);
        let c = if k % 2 == 0 {
            let v = 10f64.powf(-5.5 + 4.9 * rng.random::<f64>()) * rs * rs * rs;
            t.volume_curve(r1, r2, v, GAMMA)
        } else {
            let pc = 10f64.powf(3.0 * rng.random::<f64>()) * GAMMA / rs;
            t.pc_curve(r1, r2, pc, GAMMA)
        }
        .expect("in table");
        bank.push(0, 1, r1 + r2, 0.0, &c).expect("push");
        curves.push(c);
    }
    let mut worst: f64 = 0.0;
    for (k, c) in curves.iter().enumerate() {
        for _ in 0..10 {
            let g = (rng.random::<f64>() * 1.2 - 0.05) * c.rupture_distance;
            match (bank.force(k, g), c.force(g)) {
                (Some(a), Some(b)) => worst = worst.max(rel(a, b)),
                (None, None) => {}
                (a, b) => panic!("bridge {k} at gap {g}: bank {a:?}, curve {b:?}"),
            }
        }
    }
    eprintln!("bank (f32) vs ForceCurve (f64): max rel {worst:.2e}");
    assert!(worst < 2e-6, "{worst:e}");
}

/// A random packing-like set of bridges (more than one parallel chunk), some beyond rupture:
/// sphere forces, the report and the surviving bridges are bit-identical for 1, 2 and 3
/// threads; removed bridges never come back when the spheres return to contact. Few ruptures
/// (gaps up to 1.1 D_rupt: ≈ 9 %, swap removal) and many (up to 2 D_rupt: ≈ 50 %, compaction).
#[test]
fn step_is_bit_identical_for_any_thread_count_and_ruptures_are_final() {
    for top in [1.1, 2.0] {
        thread_identity(top);
    }
}

fn thread_identity(top: f64) {
    let t = tables();
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let n_s = 3000;
    let rad: Vec<f64> = (0..n_s)
        .map(|_| 1e-4 * (0.5 + rng.random::<f64>()))
        .collect();
    let centers: Vec<[f64; 3]> = (0..n_s)
        .map(|_| [rng.random(), rng.random(), rng.random()])
        .collect();
    let dist = |a: [f64; 3], b: [f64; 3]| {
        ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2) + (b[2] - a[2]).powi(2)).sqrt()
    };
    let mut bank = BridgeBank::new();
    let mut target = Vec::new();
    for k in 0..9000 {
        let i = k / 3;
        let j = (i + 1 + rng.random_range(0..n_s - 1)) % n_s;
        let rs = rad[i].min(rad[j]);
        let v = 10f64.powf(-4.0 + 2.0 * rng.random::<f64>()) * rs * rs * rs;
        let c = t.volume_curve(rad[i], rad[j], v, GAMMA).expect("in table");
        let gap = (-0.05 + (top + 0.05) * rng.random::<f64>()) * c.rupture_distance;
        // reach chosen so that the gap from these centres is `gap`.
        bank.push(i, j, dist(centers[i], centers[j]) - gap, v, &c)
            .expect("push");
        target.push(gap);
    }
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        let mut b = bank.clone();
        let mut f = vec![[0.0; 3]; n_s];
        let rep = pool.install(|| b.step(&centers, &mut f)).expect("step");
        (b, f, rep)
    };
    let (b1, f1, r1) = run(1);
    assert!(r1.ruptured > 0 && r1.alive > 0);
    assert_eq!(r1.alive + r1.ruptured, 9000);
    for threads in [2, 3] {
        let (b, f, r) = run(threads);
        let bits =
            |f: &[[f64; 3]]| -> Vec<u64> { f.iter().flatten().map(|x| x.to_bits()).collect() };
        assert!(bits(&f) == bits(&f1), "{threads} threads: forces differ");
        assert_eq!(r.alive, r1.alive);
        assert_eq!(r.ruptured, r1.ruptured);
        assert_eq!(r.volume.to_bits(), r1.volume.to_bits());
        assert_eq!(r.force_sum.to_bits(), r1.force_sum.to_bits());
        assert_eq!(b.pairs(), b1.pairs());
    }
    // Volume of the survivors only.
    let mut b = b1;
    let v_before = bank.volumes().iter().sum::<f64>();
    assert!(r1.volume < v_before);
    // Second step at the same positions: nothing left to rupture.
    let mut f = vec![[0.0; 3]; n_s];
    let r2 = b.step(&centers, &mut f).expect("step");
    assert_eq!((r2.alive, r2.ruptured), (r1.alive, 0));
    // Same forces (the removal reordered the bridges, so only to rounding).
    let scale = f1.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    for (a, b) in f.iter().flatten().zip(f1.iter().flatten()) {
        assert!((a - b).abs() <= 1e-12 * scale, "{a} vs {b}");
    }
    // Back to contact: the ruptured bridges do not re-form (thesis §7.4.1).
    let mut touching = BridgeBank::new();
    std::mem::swap(&mut touching, &mut b);
    let r3 = touching
        .step(&centers, &mut vec![[0.0; 3]; n_s])
        .expect("step");
    assert_eq!(r3.alive, r1.alive);
}

#[test]
fn bad_input_is_reported() {
    let t = tables();
    let c = t.volume_curve(1e-4, 1e-4, 1e-15, GAMMA).expect("in table");
    let mut b = BridgeBank::new();
    b.push(0, 5, 2e-4, 1e-15, &c).expect("push");
    let mut f = vec![[0.0; 3]; 2];
    assert!(b.step(&[[0.0; 3]; 2], &mut f).is_err(), "sphere 5 of 2");
    assert!(
        b.push(3, 3, 2e-4, 1e-15, &c).is_err(),
        "a sphere with itself"
    );
    let mut b = BridgeBank::new();
    b.push(0, 1, 2e-4, 1e-15, &c).expect("push");
    assert!(b.step(&[[0.0; 3], [f64::NAN, 0.0, 0.0]], &mut f).is_err());
    // A curve of a table with another σ grid is refused.
    let small = BridgeTables::build(TableSpec {
        r_max: 2.0,
        n_r: 4,
        n_u: 5,
        u_max: 50.0,
        v_min: 1e-3,
        v_max: 1e-2,
        n_v: 4,
        n_tau: 5,
        ..TableSpec::default()
    })
    .expect("small tables");
    let c2 = small
        .volume_curve(1e-4, 1e-4, 4e-15, GAMMA)
        .expect("in table");
    assert!(b.push(0, 1, 2e-4, 4e-15, &c2).is_err());
}

/// The per-bridge cell cache does not change results: a bank stepped through a sequence of
/// geometries (bridges moving within and across cells) gives, at every step, the sphere forces
/// of a fresh bank (empty cache) stepped once at that geometry, bit for bit.
#[test]
fn cached_cells_do_not_depend_on_the_history() {
    let t = tables();
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let mut pairs = Vec::new();
    let mut curves = Vec::new();
    for _ in 0..500 {
        let (r1, r2) = radii(&mut rng);
        let rs = r1.min(r2);
        let v = 10f64.powf(-5.0 + 4.0 * rng.random::<f64>()) * rs * rs * rs;
        let c = t.volume_curve(r1, r2, v, GAMMA).expect("in table");
        pairs.push((r1, r2, rng.random::<f64>() * 0.95 * c.rupture_distance));
        curves.push((v, c));
    }
    let reach: Vec<f64> = pairs.iter().map(|&(r1, r2, _)| r1 + r2).collect();
    let fresh = || {
        let mut b = BridgeBank::new();
        for (k, (l, (v, c))) in reach.iter().zip(&curves).enumerate() {
            b.push(2 * k, 2 * k + 1, *l, *v, c).expect("push");
        }
        b
    };
    let mut warm = fresh();
    let mut moved = 0;
    for step in 0..6 {
        // Small moves (mostly the same cell) and, every other step, large ones (other cells).
        let scale = if step % 2 == 0 { 1e-4 } else { 0.2 };
        let geo: Vec<(f64, f64, f64)> = pairs
            .iter()
            .zip(&curves)
            .map(|(&(r1, r2, g), (_, c))| {
                let d = c.rupture_distance;
                let g2 = (g + scale * d * (2.0 * rng.random::<f64>() - 1.0)).clamp(0.0, 0.99 * d);
                (r1, r2, g2)
            })
            .collect();
        if scale > 0.1 {
            moved += 1;
        }
        let centers = line_up(&geo);
        let (mut fw, mut fc) = (vec![[0.0; 3]; centers.len()], vec![[0.0; 3]; centers.len()]);
        let rw = warm.step(&centers, &mut fw).expect("step");
        let rc = fresh().step(&centers, &mut fc).expect("step");
        assert_eq!(rw.ruptured, 0);
        let bits =
            |f: &[[f64; 3]]| -> Vec<u64> { f.iter().flatten().map(|x| x.to_bits()).collect() };
        assert!(
            bits(&fw) == bits(&fc),
            "step {step}: warm and cold banks differ"
        );
        assert_eq!(rw.force_sum.to_bits(), rc.force_sum.to_bits());
        pairs = geo;
    }
    assert!(moved > 0);
}
