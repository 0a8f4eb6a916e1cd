//! Network build time (triangulation + geometry + MS-P) for ~10k and ~64k sphere packings,
//! 1 and 2 threads.
//!
//! Packings: the YADE N4000 fixture tiled periodically (translations by the box size) and
//! cropped to a box holding the wanted number of spheres.
//!
//!     CARGO_TARGET_DIR=/work/targets/net cargo bench --no-default-features --bench network

use porestudy::network::{self, NetworkOptions};
use porestudy::packing::{Aabb, Packing};
use std::time::Instant;

const FIX: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/fixtures/yade/packing_N4000.txt");

fn tiled(base: &Packing, n_target: usize) -> Packing {
    let s = base.bbox.size();
    let reps = ((n_target as f64 / base.len() as f64).cbrt().ceil() as usize).max(1);
    // crop edge so that the crop holds ≈ n_target spheres
    let frac = (n_target as f64 / (base.len() * reps * reps * reps) as f64).cbrt();
    let max = [
        base.bbox.min[0] + frac * reps as f64 * s[0],
        base.bbox.min[1] + frac * reps as f64 * s[1],
        base.bbox.min[2] + frac * reps as f64 * s[2],
    ];
    let mut centers = Vec::new();
    let mut radii = Vec::new();
    for i in 0..reps {
        for j in 0..reps {
            for k in 0..reps {
                for (c, r) in base.centers.iter().zip(&base.radii) {
                    let p = [c[0] + i as f64 * s[0], c[1] + j as f64 * s[1], c[2] + k as f64 * s[2]];
                    if (0..3).all(|a| p[a] < max[a]) {
                        centers.push(p);
                        radii.push(*r);
                    }
                }
            }
        }
    }
    Packing { bbox: Aabb::new(base.bbox.min, max), centers, radii }
}

fn time<T>(reps: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..reps {
        let t = Instant::now();
        let v = f();
        best = best.min(t.elapsed().as_secs_f64());
        out = Some(v);
    }
    (best, out.expect("reps > 0"))
}

fn main() {
    let base = porestudy::packing::io::read(std::path::Path::new(FIX)).expect("fixture");
    let opts = NetworkOptions::default();
    println!("| spheres | threads | triangulate s | network s (geometry + MS-P) | total s | pores | throats |");
    println!("|---|---|---|---|---|---|---|");
    for n in [10_000usize, 64_000] {
        let p = tiled(&base, n);
        for threads in [1usize, 2] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
            pool.install(|| {
                let reps = if n > 20_000 { 2 } else { 3 };
                let (t_tri, tri) = time(reps, || {
                    porestudy::geometry::triangulate(&p.centers, &p.radii, &p.bbox).expect("triangulate")
                });
                let (t_net, net) = time(reps, || {
                    network::build_from_triangulation(&p.centers, &p.radii, &p.bbox, &tri, &opts).expect("network")
                });
                let (t_all, _) = time(reps, || network::build(&p, &opts).expect("build"));
                println!(
                    "| {} | {} | {:.3} | {:.3} | {:.3} | {} | {} |",
                    p.len(),
                    threads,
                    t_tri,
                    t_net,
                    t_all,
                    net.n_pores(),
                    net.n_throats()
                );
            });
        }
    }
}
