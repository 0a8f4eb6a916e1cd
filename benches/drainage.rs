//! Drainage events + all observables on the real networks of 10k- and 64k-sphere packings (the
//! YADE N4000 fixture tiled periodically and cropped, as benches/network.rs, built with
//! `network::build`), on synthetic networks of the same pore counts (~65k and ~420k pores) and
//! on a 250,000-pore synthetic network (OpenPNM's benchmark size). Network build excluded.
//!
//! Synthetic network: jittered cubic lattice of pores in a cube, each lattice edge kept with
//! probability 2/3 (mean degree 4, as the tetrahedra of a regular triangulation), p̄_e = p_e·D̄/γ
//! log-normal with median 8 and σ_ln = 0.25 (interior MS-P throats, thesis fig. 4.3 range),
//! throats between two wall pores median 5 (wall effect, thesis §5.4.1).
//!
//! Run: `cargo bench --no-default-features --bench drainage`
//! (`DRAINAGE_BENCH_ONLY=real` / `synthetic`: only those rows.)

use porestudy::drainage::{solve, Cascade, DrainageSpec, Side, Trapping};
use porestudy::network::{self, NetworkOptions, PoreNetwork};
use porestudy::observe::{self, LayerOptions, Shape, Subdomain};
use porestudy::packing::{Aabb, Packing};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

const GAMMA: f64 = 0.0728;
const D_MEAN: f64 = 7.0e-4;
mod common;
use common::tiled;

/// Number-mean diameter of a packing (D̄ of thesis eq. 4.1).
fn d_mean(p: &Packing) -> f64 {
    2.0 * p.radii.iter().sum::<f64>() / p.len() as f64
}

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    // Box–Muller.
    let (u, v): (f64, f64) = (rng.random::<f64>().max(1e-300), rng.random());
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

fn synthetic(target_pores: usize, seed: u64) -> PoreNetwork {
    let m = (target_pores as f64).cbrt().round() as usize;
    let (nx, ny, nz) = (m, m, m);
    let l = m as f64 * 0.5 * D_MEAN;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut net = PoreNetwork {
        bbox: Aabb::new([0.0; 3], [l; 3]),
        ..Default::default()
    };
    let id = |i: usize, j: usize, k: usize| (i + nx * (j + ny * k)) as u32;
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let mut walls = 0u8;
                for (b, on) in [
                    (0, i == 0),
                    (1, i + 1 == nx),
                    (2, j == 0),
                    (3, j + 1 == ny),
                    (4, k == 0),
                    (5, k + 1 == nz),
                ] {
                    if on {
                        walls |= 1 << b;
                    }
                }
                let class = network::classify(walls);
                let h = l / m as f64;
                let c = [i, j, k].map(|x| (x as f64 + 0.5 + 0.4 * (rng.random::<f64>() - 0.5)) * h);
                let v = h * h * h * (0.2 + 0.4 * rng.random::<f64>());
                net.pore_vertices.push([0; 4]);
                net.pore_volume.push(v);
                net.pore_total_volume.push(h * h * h);
                net.pore_center.push(c);
                net.pore_barycenter.push(c);
                net.pore_walls.push(walls);
                net.pore_class.push(class);
                net.pore_throats.push([u32::MAX; 4]);
            }
        }
    }
    let unit = GAMMA / D_MEAN;
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let a = id(i, j, k);
                for (ok, b) in [
                    (i + 1 < nx, (i + 1, j, k)),
                    (j + 1 < ny, (i, j + 1, k)),
                    (k + 1 < nz, (i, j, k + 1)),
                ] {
                    if !ok || rng.random::<f64>() >= 2.0 / 3.0 {
                        continue;
                    }
                    let b = id(b.0, b.1, b.2);
                    let wall = net.pore_walls[a as usize] != 0 && net.pore_walls[b as usize] != 0;
                    let median = if wall { 5.0 } else { 8.0 };
                    let pe = unit * median * (0.25 * normal(&mut rng)).exp();
                    net.throat_pores.push([a, b]);
                    net.throat_entry_pressure.push(pe);
                    net.throat_entry_radius.push(GAMMA / pe);
                }
            }
        }
    }
    net
}

/// CPU time (user + system) of this thread in ms, from /proc/thread-self/stat (10 ms ticks),
/// so that timings on a shared, overloaded machine measure our work rather than the wait for
/// a core.
fn cpu_ms() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
    let rest = &s[s.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let (u, k): (f64, f64) = (f.get(11)?.parse().ok()?, f.get(12)?.parse().ok()?);
    Some((u + k) * 10.0)
}

/// Mean CPU ms per call of `f`, repeated until ≥ 300 ms of CPU (and ≥ 3 calls); wall clock if
/// /proc is unavailable.
fn median_ms(mut f: impl FnMut(), min_reps: usize) -> f64 {
    let (c0, w0) = (cpu_ms(), Instant::now());
    let mut n = 0;
    loop {
        f();
        n += 1;
        let used = match (c0, cpu_ms()) {
            (Some(a), Some(b)) => b - a,
            _ => w0.elapsed().as_secs_f64() * 1e3,
        };
        if n >= min_reps.max(3) && used >= 300.0 {
            return used / n as f64;
        }
    }
}

fn main() {
    let wall = Instant::now();
    println!(
        "CPU ms per call (mean over ≥ 300 ms of CPU), single thread; /proc CPU clock: {}",
        cpu_ms().is_some()
    );
    println!("| network | pores | throats | mode | solve ms | curve ms | layers ms | subdomains ms | clusters ms | total ms | vtk ms |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    // DRAINAGE_BENCH_SOLVE_ONLY=<pores> (synthetic) or real:<spheres>: only time `solve`
    // (with-trap per-step) on one network, for profiling.
    if let Ok(arg) = std::env::var("DRAINAGE_BENCH_SOLVE_ONLY") {
        let (net, d) = match arg.strip_prefix("real:") {
            Some(n) => {
                let base = common::fixture();
                let p = tiled(&base, n.parse().expect("sphere count"));
                let (net, _) =
                    network::build_checked(&p, &NetworkOptions::default()).expect("network build");
                (net, d_mean(&p))
            }
            None => (synthetic(arg.parse().expect("pore count"), 1), D_MEAN),
        };
        // Locality of the pore numbering: share of throats whose two pore ids differ by
        // < 64 (same few cache lines of a per-pore u32 column) and < 4096.
        let near = |w: u32| {
            net.throat_pores
                .iter()
                .filter(|[a, b]| a.abs_diff(*b) < w)
                .count() as f64
                / net.n_throats() as f64
        };
        eprintln!(
            "throats with |a − b| < 64: {:.1} %, < 4096: {:.1} %",
            100.0 * near(64),
            100.0 * near(4096)
        );
        let spec = DrainageSpec::yade(Trapping::With, Side::Open, d);
        // DRAINAGE_BENCH_OBSERVABLE=curve|layers|subdomains|clusters: time that one instead.
        if let Ok(which) = std::env::var("DRAINAGE_BENCH_OBSERVABLE") {
            let ev = solve(&net, &spec).unwrap();
            let doms = cube_subdomains(&net);
            let t = median_ms(
                || match which.as_str() {
                    "curve" => drop(std::hint::black_box(observe::curve(&net, &ev).unwrap())),
                    "layers" => drop(std::hint::black_box(
                        observe::layers(&net, &ev, &LayerOptions::default()).unwrap(),
                    )),
                    "subdomains" => drop(std::hint::black_box(
                        observe::subdomains(&net, &ev, &doms, false).unwrap(),
                    )),
                    _ => drop(std::hint::black_box(
                        observe::trapped_clusters(&net, &ev).unwrap(),
                    )),
                },
                200,
            );
            println!("{which} only, {} pores: {t:.2} ms", net.n_pores());
            return;
        }
        let t = median_ms(
            || {
                std::hint::black_box(solve(&net, &spec).unwrap());
            },
            20,
        );
        println!("solve only, {} pores: {t:.1} ms", net.n_pores());
        return;
    }
    // DRAINAGE_BENCH_DIGEST=1: print a hash of every output (events and all observables, every
    // mode, two schedules), to check that an optimisation leaves them bit-identical.
    if std::env::var("DRAINAGE_BENCH_DIGEST").is_ok() {
        digest();
        return;
    }
    let only = std::env::var("DRAINAGE_BENCH_ONLY").unwrap_or_default();
    let mut nets: Vec<(String, PoreNetwork, f64)> = Vec::new();
    if only.is_empty() || only == "real" {
        let base = common::fixture();
        for (label, n) in [
            ("10k spheres (real)", 10_000),
            ("64k spheres (real)", 64_000),
        ] {
            let p = tiled(&base, n);
            let (net, _) =
                network::build_checked(&p, &NetworkOptions::default()).expect("network build");
            nets.push((format!("{label}, {} spheres", p.len()), net, d_mean(&p)));
        }
    }
    if only.is_empty() || only == "synthetic" {
        for (label, n) in [
            ("10k-size synthetic", 65_000),
            ("64k-size synthetic", 420_000),
            ("OpenPNM size synthetic", 250_000),
        ] {
            nets.push((label.to_string(), synthetic(n, 1), D_MEAN));
        }
    }
    for (label, net, d_mean) in &nets {
        let (net, d_mean) = (net, *d_mean);
        let doms = cube_subdomains(net);
        for (mode, trapping, cascade) in [
            ("with-trap per-step 201", Trapping::With, Cascade::PerStep),
            (
                "without-trap per-step 201",
                Trapping::Without,
                Cascade::PerStep,
            ),
            ("with-trap continuous", Trapping::With, Cascade::Continuous),
        ] {
            let mut spec = DrainageSpec::yade(trapping, Side::Open, d_mean);
            spec.cascade = cascade;
            let reps = 3;
            let mut ev = solve(net, &spec).unwrap();
            let t_solve = median_ms(|| ev = solve(net, &spec).unwrap(), reps);
            let t_curve = median_ms(
                || {
                    std::hint::black_box(observe::curve(net, &ev).unwrap());
                },
                reps,
            );
            let t_layers = median_ms(
                || {
                    std::hint::black_box(
                        observe::layers(net, &ev, &LayerOptions::default()).unwrap(),
                    );
                },
                reps,
            );
            let t_sub = median_ms(
                || {
                    std::hint::black_box(observe::subdomains(net, &ev, &doms, false).unwrap());
                },
                reps,
            );
            let t_cl = median_ms(
                || {
                    std::hint::black_box(observe::trapped_clusters(net, &ev).unwrap());
                },
                reps,
            );
            let t_vtk = median_ms(
                || {
                    let mut buf = Vec::with_capacity(64 << 20);
                    observe::vtk::write_vtk(&mut buf, net, &ev, ev.schedule.pc[120]).unwrap();
                    std::hint::black_box(buf);
                },
                3,
            );
            let c = observe::curve(net, &ev).unwrap();
            eprintln!(
                "{label} {mode}: final sw {:.3}, D* at step 120 {:.3}",
                c.sw.last().unwrap(),
                c.depth_norm[120]
            );
            println!(
                "| {label} | {} | {} | {mode} | {t_solve:.1} | {t_curve:.1} | {t_layers:.1} | {t_sub:.1} | {t_cl:.1} | {:.1} | {t_vtk:.0} |",
                net.n_pores(),
                net.n_throats(),
                t_solve + t_curve + t_layers + t_sub + t_cl
            );
        }
    }
    eprintln!("bench wall time {:.1} s", wall.elapsed().as_secs_f64());
}

/// The smallest edge of the network's box.
fn min_edge(net: &PoreNetwork) -> f64 {
    net.bbox
        .size()
        .iter()
        .cloned()
        .fold(f64::INFINITY, f64::min)
}

/// 192 cubes: the 4×4×4 centres of [`observe::lattice_centers`], edges 0.1, 0.2 and 0.25 of
/// the smallest box edge.
fn cube_subdomains(net: &PoreNetwork) -> Vec<Subdomain> {
    let centers = observe::lattice_centers(&net.bbox, 4);
    let l = min_edge(net);
    [0.1, 0.2, 0.25]
        .iter()
        .flat_map(|&f| {
            centers.iter().map(move |&c| Subdomain {
                center: c,
                shape: Shape::Cube { side: f * l },
            })
        })
        .collect()
}

/// Hash of the `Debug` text of a value (f64 `Debug` round-trips bits, −0.0 included).
fn hash_of(x: &impl std::fmt::Debug) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    format!("{x:?}").hash(&mut h);
    h.finish()
}

fn digest() {
    use porestudy::drainage::Schedule;
    let base = common::fixture();
    let p = tiled(&base, 10_000);
    let nets = [
        (
            "real 10k".to_string(),
            network::build_checked(&p, &NetworkOptions::default())
                .expect("build")
                .0,
            d_mean(&p),
        ),
        ("synthetic 20k".to_string(), synthetic(20_000, 7), D_MEAN),
    ];
    let unit = GAMMA / D_MEAN;
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut irregular: Vec<f64> = (0..57).map(|_| unit * 14.0 * rng.random::<f64>()).collect();
    irregular.sort_by(f64::total_cmp);
    irregular[10] = irregular[9]; // a repeated value
    irregular[30] = irregular[29];
    for (label, net, d) in &nets {
        let l = min_edge(net);
        let centers = observe::lattice_centers(&net.bbox, 4);
        let mut doms: Vec<Subdomain> = Vec::new();
        for &f in &[0.1, 0.2, 0.25] {
            for &c in &centers {
                doms.push(Subdomain {
                    center: c,
                    shape: Shape::Cube { side: f * l },
                });
                doms.push(Subdomain {
                    center: c,
                    shape: Shape::Sphere {
                        radius: 0.6 * f * l,
                    },
                });
            }
        }
        doms.push(Subdomain {
            center: [0.0; 3],
            shape: Shape::Cube { side: 0.3 * l },
        });
        doms.push(Subdomain {
            center: [-1.0; 3],
            shape: Shape::Sphere { radius: 0.1 * l },
        });
        doms.push(Subdomain {
            center: centers[5],
            shape: Shape::Cube { side: 4.0 * l },
        });
        for (sname, schedule) in [
            ("yade", Schedule::yade_fixture()),
            ("irregular", Schedule::Pascal(irregular.clone())),
        ] {
            for trapping in [Trapping::With, Trapping::Without] {
                for cascade in [Cascade::PerStep, Cascade::Continuous] {
                    for side in [Side::Open, Side::Closed, Side::ClosedThroats] {
                        let mut spec = DrainageSpec::yade(trapping, side, *d);
                        spec.cascade = cascade;
                        spec.schedule = schedule.clone();
                        let ev = solve(net, &spec).unwrap();
                        let h = [
                            hash_of(&ev),
                            hash_of(&observe::curve(net, &ev).unwrap()),
                            hash_of(&observe::layers(net, &ev, &LayerOptions::default()).unwrap()),
                            hash_of(
                                &observe::layers(
                                    net,
                                    &ev,
                                    &LayerOptions {
                                        n_layers: 7,
                                        include_side: true,
                                    },
                                )
                                .unwrap(),
                            ),
                            hash_of(&observe::subdomains(net, &ev, &doms, false).unwrap()),
                            hash_of(&observe::subdomains(net, &ev, &doms, true).unwrap()),
                            hash_of(&observe::trapped_clusters(net, &ev).unwrap()),
                        ];
                        println!("{label} {sname} {trapping:?} {cascade:?} {side:?}: {h:016x?}");
                    }
                }
            }
        }
    }
}
