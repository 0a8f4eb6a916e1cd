//! Network build time (triangulation + geometry + MS-P) for ~10k, ~40k and ~64k sphere packings,
//! 1 and 2 threads.
//!
//! Packings: the YADE N4000 fixture tiled periodically (translations by the box size) and
//! cropped to a box holding the wanted number of spheres.
//!
//!     CARGO_TARGET_DIR=/work/targets/net cargo bench --no-default-features --bench network

use porestudy::network::{self, NetworkOptions};
use std::time::Instant;

mod common;
use common::tiled;

/// Process CPU time (user + system, all threads) from /proc/self/stat, seconds (Linux).
fn cpu_seconds() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let after = s.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = after.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).unwrap_or(0.0);
    // fields 14 (utime) and 15 (stime) of stat = indices 11, 12 after the ')'
    (ticks(11) + ticks(12)) / 100.0
}

/// Best wall time and the CPU time of that run.
fn time<T>(reps: usize, mut f: impl FnMut() -> T) -> (f64, f64, T) {
    let mut best = (f64::INFINITY, 0.0);
    let mut out = None;
    for _ in 0..reps {
        let c = cpu_seconds();
        let t = Instant::now();
        let v = f();
        let w = t.elapsed().as_secs_f64();
        if w < best.0 {
            best = (w, cpu_seconds() - c);
        }
        out = Some(v);
    }
    (best.0, best.1, out.expect("reps > 0"))
}

fn main() {
    let base = common::fixture();
    let opts = NetworkOptions::default();
    println!("| spheres | threads | triangulate s (cpu s) | network s (cpu s) | build total s (cpu s) | pores | throats |");
    println!("|---|---|---|---|---|---|---|");
    for n in [10_000usize, 40_000, 64_000] {
        let p = tiled(&base, n);
        for threads in [1usize, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool");
            pool.install(|| {
                let reps = if n > 20_000 { 5 } else { 7 };
                let (t_tri, c_tri, tri) = time(reps, || {
                    porestudy::geometry::triangulate(&p.centers, &p.radii, &p.bbox)
                        .expect("triangulate")
                });
                let (t_net, c_net, net) = time(reps, || {
                    network::build_from_triangulation(&p.centers, &p.radii, &p.bbox, &tri, &opts)
                        .expect("network")
                });
                let (t_all, c_all, _) = time(reps, || network::build(&p, &opts).expect("build"));
                if threads == 1 {
                    // phases, serial
                    use porestudy::network::walls::{vertex, Walls};
                    let walls = Walls::new(&p.bbox);
                    let res = |v: u32| vertex(v, &p.centers, &p.radii);
                    let (tp, _, _) = time(1, || {
                        tri.cells
                            .iter()
                            .map(|c| network::cell::pore_geometry(&c.map(res), &walls).total)
                            .sum::<f64>()
                    });
                    let (tt, _, _) = time(1, || {
                        net.throat_vertices
                            .iter()
                            .map(|f| {
                                network::facet::throat_geometry(
                                    &f.map(res),
                                    &walls,
                                    opts.wall_throat,
                                    opts.msp_solver,
                                )
                                .entry_radius
                            })
                            .sum::<f64>()
                    });
                    eprintln!(
                        "  phases (1 thread): pores {tp:.3} s, throats {tt:.3} s, rest {:.3} s",
                        t_net - tp - tt
                    );
                    // the checks of network::build_checked (invariants + hygiene), serial
                    // (on a copy: the checks clamp sliver pores in place)
                    let mut checked_net = net.clone();
                    let (tc, _, _) = time(reps, || {
                        network::check_built(&p, &mut checked_net).expect("checks")
                    });
                    eprintln!(
                        "  runner checks (validate + hygiene, 1 thread): {tc:.4} s = {:.1} % of the build",
                        100.0 * tc / t_all
                    );
                }
                println!(
                    "| {} | {} | {:.3} ({:.2}) | {:.3} ({:.2}) | {:.3} ({:.2}) | {} | {} |",
                    p.len(),
                    threads,
                    t_tri,
                    c_tri,
                    t_net,
                    c_net,
                    t_all,
                    c_all,
                    net.n_pores(),
                    net.n_throats()
                );
            });
        }
    }
}
