//! Bridge update of a 40,000-sphere step (issue 15 Deliver 6): 120,000 bridges (≈ 3 per sphere
//! when drained), each with its gap from the sphere centres, force, volume or pc, rupture test
//! and the force added to both spheres along the centre line. From the cached tables
//! (src/pendular/table.rs) in both modes, versus the direct Young–Laplace solve per pair.
//!
//! Pairs: radii uniform in [0.5, 1.5]·R̄ (ratio ≤ 3), R̄ = 0.35 mm, γ = 0.0728 N/m; reservoir
//! p̄c = pc·D̄/γ = 10 (thesis §4.2 range); constant-volume bridges carry the volume of a contact
//! bridge formed at that pc; gaps uniform in [−0.05, 1.1]·D_rupt (some ruptured, some overlaps).
//!
//! Run: `cargo bench --no-default-features --bench pendular` (one thread).

use porestudy::pendular::table::{BridgeTables, TableSpec};
use porestudy::pendular::{solve_pc, solve_volume, Pair};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

const GAMMA: f64 = 0.0728;
const R_MEAN: f64 = 3.5e-4;
const N_SPHERES: usize = 40_000;
const N_PAIRS: usize = 120_000;

struct Pairs {
    pos: Vec<[f64; 3]>,
    rad: Vec<f64>,
    ij: Vec<(u32, u32)>,
    vol: Vec<f64>,
}

fn setup(t: &BridgeTables, pc: f64) -> Pairs {
    let mut rng = ChaCha8Rng::seed_from_u64(40_000);
    let rad: Vec<f64> = (0..N_SPHERES)
        .map(|_| R_MEAN * (0.5 + rng.random::<f64>()))
        .collect();
    let mut pos = vec![[0.0; 3]; N_SPHERES];
    let mut ij = Vec::with_capacity(N_PAIRS);
    let mut vol = Vec::with_capacity(N_PAIRS);
    // Each pair gets its own sphere 2 position relative to sphere 1 along a random direction:
    // place sphere j at a chosen gap from sphere i (positions are rewritten per pair, so the
    // gaps below are those seen by the bench loop for this pair's last writer; we store them).
    for k in 0..N_PAIRS {
        let i = (k / 3) % N_SPHERES;
        let j = (i + 1 + rng.random_range(0..N_SPHERES - 1)) % N_SPHERES;
        ij.push((i as u32, j as u32));
        let (ri, rj) = (rad[i], rad[j]);
        let rs = ri.min(rj);
        // Volume of a contact bridge at this pc (from the pc table, V ∝ R_small³).
        let v = t.pc(ri, rj, 0.0, pc, GAMMA).expect("in table").volume;
        vol.push(v);
        let _ = rs;
    }
    // Positions: random in a box; the gaps then come from `gaps` below instead.
    for p in pos.iter_mut() {
        *p = [rng.random(), rng.random(), rng.random()];
    }
    Pairs { pos, rad, ij, vol }
}

/// Centre distances that give each pair a chosen gap (stored per pair, since a sphere is in
/// several pairs): gap uniform in [−0.05, 1.1]·D_rupt(V).
fn target_distances(t: &BridgeTables, p: &Pairs, rng: &mut ChaCha8Rng) -> Vec<f64> {
    p.ij.iter()
        .zip(&p.vol)
        .map(|(&(i, j), &v)| {
            let (ri, rj) = (p.rad[i as usize], p.rad[j as usize]);
            let d = t.rupture_volume(ri, rj, v).expect("in table");
            ri + rj + (-0.05 + 1.15 * rng.random::<f64>()) * d
        })
        .collect()
}

fn main() {
    let t0 = Instant::now();
    let t = BridgeTables::build(TableSpec::default()).expect("tables");
    let build_s = t0.elapsed().as_secs_f64();
    println!(
        "table build (θ = 0, r ≤ 3, {} threads): {build_s:.2} s",
        rayon::current_num_threads()
    );
    let d_mean = 2.0 * R_MEAN;
    let pc = 10.0 * GAMMA / d_mean; // p̄c = 10
    let p = setup(&t, pc);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let dist = target_distances(&t, &p, &mut rng);
    // Direction of each pair's centre line: from the random positions (unit vector).
    let dirs: Vec<[f64; 3]> = p
        .ij
        .iter()
        .map(|&(i, j)| {
            let (a, b) = (p.pos[i as usize], p.pos[j as usize]);
            let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            [d[0] / n, d[1] / n, d[2] / n]
        })
        .collect();

    let mut force = vec![[0.0f64; 3]; N_SPHERES];
    let mut run = |mode: &str| -> (f64, usize, f64, f64) {
        let mut best = f64::INFINITY;
        let (mut alive, mut vsum, mut fsum) = (0, 0.0, 0.0);
        for _ in 0..15 {
            for f in force.iter_mut() {
                *f = [0.0; 3];
            }
            let start = Instant::now();
            alive = 0;
            vsum = 0.0;
            fsum = 0.0;
            for k in 0..N_PAIRS {
                let (i, j) = (p.ij[k].0 as usize, p.ij[k].1 as usize);
                let (ri, rj) = (p.rad[i], p.rad[j]);
                let gap = dist[k] - ri - rj;
                let b = if mode == "volume" {
                    t.volume(ri, rj, gap, p.vol[k], GAMMA)
                } else {
                    t.pc(ri, rj, gap, pc, GAMMA)
                };
                if let Ok(b) = b {
                    alive += 1;
                    vsum += b.volume;
                    fsum += b.force;
                    let n = dirs[k];
                    for c in 0..3 {
                        force[i][c] += b.force * n[c];
                        force[j][c] -= b.force * n[c];
                    }
                }
            }
            best = best.min(start.elapsed().as_secs_f64());
        }
        (best, alive, vsum, fsum)
    };
    for mode in ["volume", "pc"] {
        let (s, alive, vsum, fsum) = run(mode);
        println!(
            "tables, {mode:>6} mode: {N_PAIRS} pairs in {:.2} ms ({:.0} ns/pair), {alive} alive, \
             ΣV = {vsum:.4e} m³, mean F = {:.4e} N",
            s * 1e3,
            s * 1e9 / N_PAIRS as f64,
            fsum / alive as f64
        );
    }
    // Direct solve per pair (a sample).
    for mode in ["volume", "pc"] {
        let n = 40;
        let start = Instant::now();
        let mut ok = 0;
        for k in 0..n {
            let (i, j) = (p.ij[k].0 as usize, p.ij[k].1 as usize);
            let pair = Pair {
                r1: p.rad[i],
                r2: p.rad[j],
                gap: dist[k] - p.rad[i] - p.rad[j],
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
        println!(
            "direct, {mode:>6} mode: {:.0} µs/pair ({ok}/{n} alive) → {:.1} s for {N_PAIRS} pairs",
            s * 1e6,
            s * N_PAIRS as f64
        );
    }
}
