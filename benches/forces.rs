//! Fluid forces on the grains (issue 12) on the real networks of 10k- and 64k-sphere packings
//! (the YADE N4000 fixture tiled periodically and cropped, as benches/drainage.rs; with-trap,
//! open side, the 201-step YADE schedule p̄c = 25·k/200): building the force vectors, one full
//! evaluation, and all 201 steps (incremental, with the per-step sums; and, for comparison,
//! 201 full evaluations). Network and drainage excluded.
//!
//! Run: `cargo bench --no-default-features --bench forces` (wall clock, median of repeats;
//! set RAYON_NUM_THREADS to fix the thread count).

use porestudy::drainage::{solve, DrainageSpec, Side, Trapping};
use porestudy::mechanics::{pore_pressures, step_summaries, ForceOptions, ForceVectors};
use porestudy::network::{self, NetworkOptions};
use std::hint::black_box;
use std::time::Instant;

mod common;
use common::tiled;

/// Process CPU time (user + system, all threads) in ms from /proc/self/stat (10 ms ticks):
/// on a shared, overloaded machine this measures our work rather than the wait for a core.
fn cpu_ms() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = &s[s.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let (u, k): (f64, f64) = (f.get(11)?.parse().ok()?, f.get(12)?.parse().ok()?);
    Some((u + k) * 10.0)
}

/// (median wall-clock ms, mean CPU ms) of `f` over repeats (≥ `min_reps`, and until ≥ 1 s
/// wall and ≥ 500 ms CPU, at most 2000 calls).
fn median_ms(mut f: impl FnMut(), min_reps: usize) -> (f64, f64) {
    let mut t = Vec::new();
    let start = Instant::now();
    let c0 = cpu_ms();
    loop {
        let cpu = cpu_ms()
            .zip(c0)
            .map(|(a, b)| a - b)
            .unwrap_or(f64::INFINITY);
        let enough = t.len() >= min_reps && start.elapsed().as_secs_f64() >= 1.0 && cpu >= 500.0;
        if enough || t.len() >= 2000 {
            break;
        }
        let t0 = Instant::now();
        f();
        t.push(t0.elapsed().as_secs_f64() * 1e3);
    }
    let cpu = cpu_ms().zip(c0).map(|(a, b)| (a - b) / t.len() as f64);
    t.sort_by(f64::total_cmp);
    (t[t.len() / 2], cpu.unwrap_or(f64::NAN))
}

fn main() {
    let base = common::fixture();
    println!(
        "threads: {}; each cell: wall-clock median ms / mean process CPU ms per call",
        rayon::current_num_threads()
    );
    println!(
        "{:>7} {:>7} {:>13} {:>13} {:>13} {:>15} {:>17}",
        "spheres", "pores", "build", "full", "full+p", "201 incr", "201 full"
    );
    for target in [10_000usize, 64_000] {
        let p = tiled(&base, target);
        let (net, _) = network::build_checked(&p, &NetworkOptions::default()).expect("network");
        let d = p.mean_diameter();
        let ev = solve(&net, &DrainageSpec::yade(Trapping::With, Side::Open, d)).expect("drain");
        let opts = ForceOptions::default();
        let fv = ForceVectors::new(&net, &p.centers, &p.radii, opts).expect("fv");
        let k = 80;
        let pr = pore_pressures(&net, &ev, k, 0.0).expect("pressures");
        let t_build = median_ms(
            || {
                black_box(ForceVectors::new(&net, &p.centers, &p.radii, opts).expect("fv"));
            },
            3,
        );
        let t_full = median_ms(
            || {
                black_box(fv.evaluate(&pr).expect("eval"));
            },
            5,
        );
        let t_full_p = median_ms(
            || {
                let pr = pore_pressures(&net, &ev, k, 0.0).expect("pressures");
                black_box(fv.evaluate(&pr).expect("eval"));
            },
            5,
        );
        let t_incr = median_ms(
            || {
                black_box(step_summaries(&fv, &net, &ev, 0.0).expect("steps"));
            },
            3,
        );
        let t_all_full = median_ms(
            || {
                for s in 0..ev.schedule.len() {
                    let pr = pore_pressures(&net, &ev, s, 0.0).expect("pressures");
                    black_box(fv.evaluate(&pr).expect("eval"));
                }
            },
            1,
        );
        let c = |x: (f64, f64)| format!("{:.2}/{:.2}", x.0, x.1);
        println!(
            "{:>7} {:>7} {:>13} {:>13} {:>13} {:>15} {:>17}",
            p.len(),
            net.n_pores(),
            c(t_build),
            c(t_full),
            c(t_full_p),
            c(t_incr),
            c(t_all_full)
        );
    }
}
