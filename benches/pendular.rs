//! Bridge update of a 40,000-sphere step (issue 15 Deliver 6): 120,000 bridges (≈ 3 per sphere
//! when drained). Per pair: the gap from the sphere centres, force, rupture test, and the force
//! added to both spheres along the centre line, from the cached tables (src/pendular/table.rs)
//! in both modes:
//! - "DEM step": per-bridge `ForceCurve`s (table contracted over ratio and V or pc once), and
//!   the `BridgeBank` (src/pendular/bank.rs: the same curves in f32, stored contiguously,
//!   blocked evaluation, ruptured bridges removed) on one and two rayon threads, each repeat
//!   on a fresh copy (cold cell caches, first-step ruptures);
//! - "DEM sequence": the bank after its first step, then steps on slowly moving spheres (the
//!   DEM case: bridges mostly stay in their cell);
//! - "full lookup": force, volume (pc table) or pc (volume table), filling angles and rupture
//!   distance by the 3-D cubic lookup, every pair;
//! - curve (re)build per pair (at creation, or when the reservoir pc changes);
//!
//! versus the direct Young–Laplace solve per pair (a sample). Times are the best wall time of
//! `REPEAT` runs and, because the bench machine is shared, also the mean CPU time over all
//! repeats (ns run time of /proc/…/schedstat: this thread, or all threads of the process for
//! the bank).
//!
//! Pairs: radii uniform in [0.5, 1.5]·R̄ (ratio ≤ 3), R̄ = 0.35 mm, γ = 0.0728 N/m, random
//! partners; reservoir p̄c = pc·D̄/γ = 10 (thesis §4.2 range); constant-volume bridges carry the
//! volume of the contact bridge at that pc; gaps uniform in [−0.05, 1.1]·D_rupt (some ruptured,
//! some overlapping). The gap is computed from random centres as |c_j − c_i| − ℓ_k, with ℓ_k
//! fixed so that it equals the chosen gap (the distance computation is part of the cost).
//!
//! Run: `cargo bench --no-default-features --bench pendular` (lookups on one thread, the bank
//! on pools of 1 and 2 threads; the table build uses all rayon threads).

use porestudy::pendular::bank::BridgeBank;
use porestudy::pendular::table::{BridgeTables, ForceCurve, TableSpec};
use porestudy::pendular::{solve_pc, solve_volume, Pair};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::time::Instant;

const GAMMA: f64 = 0.0728;
const R_MEAN: f64 = 3.5e-4;
const N_SPHERES: usize = 40_000;
const N_PAIRS: usize = 120_000;
const REPEAT: usize = 10;

struct Pairs {
    pos: Vec<[f64; 3]>,
    rad: Vec<f64>,
    ij: Vec<(usize, usize)>,
    vol: Vec<f64>,
    /// ℓ_k: |c_j − c_i| − target gap.
    offset: Vec<f64>,
    gap: Vec<f64>,
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2) + (b[2] - a[2]).powi(2)).sqrt()
}

fn setup(t: &BridgeTables, pc: f64) -> Pairs {
    let mut rng = ChaCha8Rng::seed_from_u64(40_000);
    let rad: Vec<f64> = (0..N_SPHERES)
        .map(|_| R_MEAN * (0.5 + rng.random::<f64>()))
        .collect();
    let pos: Vec<[f64; 3]> = (0..N_SPHERES)
        .map(|_| [rng.random(), rng.random(), rng.random()])
        .collect();
    let mut p = Pairs {
        pos,
        rad,
        ij: Vec::new(),
        vol: Vec::new(),
        offset: Vec::new(),
        gap: Vec::new(),
    };
    for k in 0..N_PAIRS {
        let i = (k / 3) % N_SPHERES;
        let j = (i + 1 + rng.random_range(0..N_SPHERES - 1)) % N_SPHERES;
        let (ri, rj) = (p.rad[i], p.rad[j]);
        let v = t.pc(ri, rj, 0.0, pc, GAMMA).expect("in table").volume;
        let d_r = t.rupture_volume(ri, rj, v).expect("in table");
        let gap = (-0.05 + 1.15 * rng.random::<f64>()) * d_r;
        p.ij.push((i, j));
        p.vol.push(v);
        p.offset.push(dist(p.pos[i], p.pos[j]) - gap);
        p.gap.push(gap);
    }
    p
}

/// CPU time of this thread (s): run time in ns from /proc/thread-self/schedstat (Linux; NaN
/// elsewhere).
fn thread_cpu() -> f64 {
    schedstat("/proc/thread-self/schedstat")
}

/// CPU time of the whole process (s): Σ over its threads of /proc/self/task/*/schedstat.
fn process_cpu() -> f64 {
    let Ok(dir) = std::fs::read_dir("/proc/self/task") else {
        return f64::NAN;
    };
    dir.filter_map(|e| e.ok())
        .map(|e| schedstat(&format!("{}/schedstat", e.path().display())))
        .sum()
}

fn schedstat(path: &str) -> f64 {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(f64::NAN, |ns| ns * 1e-9)
}

/// (best wall time, mean thread CPU time, last result).
fn best_of(mut f: impl FnMut() -> f64) -> (f64, f64, f64) {
    let mut best = f64::INFINITY;
    let mut out = 0.0;
    let c0 = thread_cpu();
    for _ in 0..REPEAT {
        let t = Instant::now();
        out = f();
        best = best.min(t.elapsed().as_secs_f64());
    }
    (best, (thread_cpu() - c0) / REPEAT as f64, out)
}

fn main() {
    let t0 = Instant::now();
    let c0 = process_cpu();
    let t = BridgeTables::build(TableSpec::default()).expect("tables");
    println!(
        "table build (θ = 0, r ≤ 3, default grid, {} threads): {:.1} s wall ({:.1} s CPU, all \
         threads)",
        rayon::current_num_threads(),
        t0.elapsed().as_secs_f64(),
        process_cpu() - c0
    );
    let pc = 10.0 * GAMMA / (2.0 * R_MEAN); // p̄c = 10
    let p = setup(&t, pc);
    let mut force = vec![[0.0f64; 3]; N_SPHERES];

    // Per-bridge curves (creation cost measured separately).
    for mode in ["volume", "pc"] {
        let mut curves: Vec<ForceCurve> = Vec::new();
        let (s_build, c_build, _) = best_of(|| {
            curves = (0..N_PAIRS)
                .map(|k| {
                    let (i, j) = p.ij[k];
                    if mode == "volume" {
                        t.volume_curve(p.rad[i], p.rad[j], p.vol[k], GAMMA)
                    } else {
                        t.pc_curve(p.rad[i], p.rad[j], pc, GAMMA)
                    }
                    .expect("in table")
                })
                .collect();
            curves.len() as f64
        });
        let (s_step, c_step, alive) = best_of(|| {
            for f in force.iter_mut() {
                *f = [0.0; 3];
            }
            let mut alive = 0usize;
            for (k, c) in curves.iter().enumerate() {
                let (i, j) = p.ij[k];
                let (a, b) = (p.pos[i], p.pos[j]);
                let d = dist(a, b);
                let gap = d - p.offset[k];
                if let Some(f) = c.force(gap) {
                    alive += 1;
                    let s = f / d;
                    for x in 0..3 {
                        let fx = s * (b[x] - a[x]);
                        force[i][x] += fx;
                        force[j][x] -= fx;
                    }
                }
            }
            black_box(&force);
            alive as f64
        });
        println!(
            "DEM step, {mode:>6} mode, curves: {N_PAIRS} pairs in {:.2} ms wall / {:.1} ms CPU \
             ({:.0} ns/pair CPU), {alive} alive; curve build {:.1} ms wall / {:.1} ms CPU",
            s_step * 1e3,
            c_step * 1e3,
            c_step * 1e9 / N_PAIRS as f64,
            s_build * 1e3,
            c_build * 1e3
        );
    }
    // Pools kept alive: a dropped pool's exiting threads would leave the CPU sum.
    let pools: Vec<rayon::ThreadPool> = [1, 2]
        .iter()
        .map(|&n| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .expect("pool")
        })
        .collect();
    // The bank (src/pendular/bank.rs): the same curves stored contiguously in f32; a step on a
    // fresh copy of the bank each repeat (the first step ruptures and removes some bridges).
    for mode in ["volume", "pc"] {
        let mut bank = BridgeBank::new();
        for k in 0..N_PAIRS {
            let (i, j) = p.ij[k];
            let c = if mode == "volume" {
                t.volume_curve(p.rad[i], p.rad[j], p.vol[k], GAMMA)
            } else {
                t.pc_curve(p.rad[i], p.rad[j], pc, GAMMA)
            }
            .expect("in table");
            bank.push(i, j, p.offset[k], p.vol[k], &c).expect("push");
        }
        for (threads, pool) in [1, 2].into_iter().zip(&pools) {
            let (mut best, mut cpu_sum) = (f64::INFINITY, 0.0);
            let mut rep = None;
            for _ in 0..REPEAT {
                let mut b = bank.clone();
                let (t0, c0) = (Instant::now(), process_cpu());
                let r = pool.install(|| {
                    for f in force.iter_mut() {
                        *f = [0.0; 3];
                    }
                    b.step(&p.pos, &mut force).expect("step")
                });
                best = best.min(t0.elapsed().as_secs_f64());
                cpu_sum += process_cpu() - c0;
                black_box(&force);
                rep = Some(r);
            }
            let r = rep.expect("repeats");
            println!(
                "DEM step, {mode:>6} mode, bank (f32), {threads} thread(s): {N_PAIRS} pairs in \
                 {:.2} ms wall / {:.2} ms CPU all threads ({:.0} ns/pair CPU), {} alive, {} \
                 ruptured",
                best * 1e3,
                cpu_sum / REPEAT as f64 * 1e3,
                cpu_sum / REPEAT as f64 * 1e9 / N_PAIRS as f64,
                r.alive,
                r.ruptured
            );
        }
        // DEM sequence: the bank after its first step (ruptured bridges removed, cells
        // cached), then REPEAT steps on spheres moving by ±δ = 1e-5·R̄ per coordinate and
        // step (a random walk; an explicit DEM step moves grains by far less).
        let mut primed = bank.clone();
        primed.step(&p.pos, &mut force).expect("step");
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let delta = 1e-5 * R_MEAN;
        let mut walk = p.pos.clone();
        let moves: Vec<Vec<[f64; 3]>> = (0..REPEAT)
            .map(|_| {
                for c in walk.iter_mut() {
                    for x in c.iter_mut() {
                        *x += delta * (2.0 * rng.random::<f64>() - 1.0);
                    }
                }
                walk.clone()
            })
            .collect();
        for (threads, pool) in [1, 2].into_iter().zip(&pools) {
            let mut b = primed.clone();
            let (mut best, mut cpu_sum, mut ruptured) = (f64::INFINITY, 0.0, 0);
            for pos in &moves {
                let (t0, c0) = (Instant::now(), process_cpu());
                let r = pool.install(|| {
                    for f in force.iter_mut() {
                        *f = [0.0; 3];
                    }
                    b.step(pos, &mut force).expect("step")
                });
                best = best.min(t0.elapsed().as_secs_f64());
                cpu_sum += process_cpu() - c0;
                black_box(&force);
                ruptured += r.ruptured;
            }
            println!(
                "DEM sequence, {mode:>6} mode, bank, {threads} thread(s): {} bridges in {:.2} ms \
                 wall (best) / {:.2} ms CPU all threads (mean of {REPEAT} steps), {ruptured} \
                 ruptured in all",
                primed.len(),
                best * 1e3,
                cpu_sum / REPEAT as f64 * 1e3,
            );
        }
    }
    for mode in ["volume", "pc"] {
        let (s, c, sum) = best_of(|| {
            let mut acc = 0.0;
            for k in 0..N_PAIRS {
                let (i, j) = p.ij[k];
                let gap = dist(p.pos[i], p.pos[j]) - p.offset[k];
                let b = if mode == "volume" {
                    t.volume(p.rad[i], p.rad[j], gap, p.vol[k], GAMMA)
                } else {
                    t.pc(p.rad[i], p.rad[j], gap, pc, GAMMA)
                };
                if let Ok(b) = b {
                    acc += b.force + b.volume + b.pc + b.delta1 + b.delta2 + b.rupture_distance;
                }
            }
            black_box(acc)
        });
        println!(
            "full lookup, {mode:>6} mode: {N_PAIRS} pairs in {:.2} ms wall / {:.1} ms CPU \
             ({:.0} ns/pair CPU) [{sum:.3e}]",
            s * 1e3,
            c * 1e3,
            c * 1e9 / N_PAIRS as f64
        );
    }
    for mode in ["volume", "pc"] {
        let n = 30;
        let c0 = thread_cpu();
        let start = Instant::now();
        let mut ok = 0;
        for k in 0..n {
            let (i, j) = p.ij[k];
            let pair = Pair {
                r1: p.rad[i],
                r2: p.rad[j],
                gap: p.gap[k],
                theta: 0.0,
                gamma: GAMMA,
            };
            let r = if mode == "volume" {
                solve_volume(&pair, p.vol[k])
            } else {
                solve_pc(&pair, pc)
            };
            ok += r.is_ok() as usize;
        }
        let s = start.elapsed().as_secs_f64() / n as f64;
        let c = (thread_cpu() - c0) / n as f64;
        println!(
            "direct, {mode:>6} mode: {:.0} µs/pair wall, {:.0} µs CPU ({ok}/{n} alive) → {:.0} s \
             CPU for {N_PAIRS} pairs",
            s * 1e6,
            c * 1e6,
            c * N_PAIRS as f64
        );
    }
}
