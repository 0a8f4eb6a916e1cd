//! Triangulation build times: `cargo bench --no-default-features --bench triangulation`.
//!
//! Dense poly-disperse packings from a jittered cubic lattice (radii uniform in
//! [0.3, 0.5]·spacing, centres jittered by ±0.1·spacing), plus the YADE fixture packing_N4000.
//! Single-threaded. Prints best-of-k wall time, points/s and the predicate counters.

use porestudy::geometry::triangulate;
use porestudy::packing::Aabb;
use std::time::Instant;

struct SplitMix(u64);
impl SplitMix {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn jittered_packing(n_target: usize, seed: u64) -> (Vec<[f64; 3]>, Vec<f64>, Aabb) {
    let m = (n_target as f64).cbrt().round() as usize;
    let d = 1e-3;
    let mut rng = SplitMix(seed);
    let mut c = Vec::new();
    let mut r = Vec::new();
    for i in 0..m {
        for j in 0..m {
            for k in 0..m {
                c.push([
                    d * (i as f64 + 0.5 + 0.2 * (rng.next() - 0.5)),
                    d * (j as f64 + 0.5 + 0.2 * (rng.next() - 0.5)),
                    d * (k as f64 + 0.5 + 0.2 * (rng.next() - 0.5)),
                ]);
                r.push(d * (0.3 + 0.2 * rng.next()));
            }
        }
    }
    let l = d * m as f64;
    (c, r, Aabb::new([0.0; 3], [l; 3]))
}

/// CPU time of this thread (s) from /proc/thread-self/schedstat (Linux), if available: on a
/// shared, oversubscribed machine it is less affected by other jobs than wall time.
fn thread_cpu() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

fn bench(name: &str, c: &[[f64; 3]], r: &[f64], walls: &Aabb, reps: usize) {
    let mut best = f64::INFINITY;
    let mut best_cpu = f64::INFINITY;
    let mut tri = None;
    for _ in 0..reps {
        let c0 = thread_cpu();
        let t0 = Instant::now();
        let t = triangulate(c, r, walls).expect("triangulation");
        best = best.min(t0.elapsed().as_secs_f64());
        if let (Some(a), Some(b)) = (c0, thread_cpu()) {
            best_cpu = best_cpu.min(b - a);
        }
        tri = Some(t);
    }
    let t = tri.expect("at least one rep");
    let s = t.stats;
    println!(
        "| {name} | {} | {} | {} | {:.4} | {:.4} | {:.0} | {} / {} | {} / {} | {:.6} |",
        c.len(),
        t.cells.len(),
        t.hidden.len(),
        best,
        best_cpu,
        c.len() as f64 / best_cpu.min(best),
        s.orient_exact,
        s.orient_calls,
        s.power_exact,
        s.power_calls,
        s.filter_success_rate(),
    );
}

fn main() {
    println!(
        "| packing | spheres | cells | hidden | best wall (s) | best CPU (s) | points/CPU-s | orient exact / calls | power exact / calls | filter success |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for (n, reps) in [(10_000usize, 5), (40_000, 3), (64_000, 3)] {
        let (c, r, w) = jittered_packing(n, 1);
        bench(&format!("jittered {n}"), &c, &r, &w, reps);
    }
    // Same 64k packing in random file order (as a generator may write it).
    let (mut c, mut r, w) = jittered_packing(64_000, 1);
    let mut rng = SplitMix(3);
    for i in (1..c.len()).rev() {
        let j = (rng.next() * (i + 1) as f64) as usize;
        c.swap(i, j);
        r.swap(i, j);
    }
    bench("jittered 64000 shuffled", &c, &r, &w, 3);
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/yade/packing_N4000.txt"
    );
    match porestudy::packing::io::read(std::path::Path::new(path)) {
        Ok(p) => bench("YADE packing_N4000", &p.centers, &p.radii, &p.bbox, 5),
        Err(e) => println!("packing_N4000 not read: {e}"),
    }
    // Degenerate input: simple cubic lattice of touching equal spheres.
    let m = 22;
    let d = 1e-3;
    let mut c = Vec::new();
    for i in 0..m {
        for j in 0..m {
            for k in 0..m {
                c.push([
                    d * (i as f64 + 0.5),
                    d * (j as f64 + 0.5),
                    d * (k as f64 + 0.5),
                ]);
            }
        }
    }
    let r = vec![d / 2.0; c.len()];
    let l = d * m as f64;
    bench(
        "cubic lattice (degenerate)",
        &c,
        &r,
        &Aabb::new([0.0; 3], [l; 3]),
        1,
    );
}
