//! Quasi-static DEM (issue 13 Deliver 5): pattern + symbolic analysis, numeric factorisation,
//! one load increment (active set, Δσ = 1e-3 σ0 on the top wall) and the adjoint ε shortcut,
//! then three increments of a force on every sphere, rattlers included (printed to stderr),
//! on the YADE consolidated 1k state (tests/fixtures/yade-mech) and on 10k / 40k states tiled
//! from it (as benches/dem.rs: copies trimmed along x, contacts from the overlaps, then an
//! explicit relaxation of `relax` iterations with the top servo).
//!
//! `cargo bench --no-default-features --bench dem_qs [-- quick] [-- sizes 1000,10000]
//! [-- orderings amd,nd] [-- renumber 0|1]`
//!
//! `-- state PATH [configs amd,nd64b,nd32,...] [batch 32]`: the oedometer's factor
//! (`quasi_static::QuasiStatic` on a porestudy DEM state, e.g. a `packing consolidate`
//! output): DOF, nnz of K and L, analysis + factorisation time, one solve, and a batched solve
//! of `batch` right-hand sides per right-hand side. Configs: `amd`, or `nd<leaf>` with a
//! `b` (best-cut axis and side) and/or `c` (minimum vertex cover separator).

use porestudy::mechanics::dem::active_set::{ActiveSet, ActiveSetParams, Load};
use porestudy::mechanics::dem::stiffness::FactorOrdering;
use porestudy::mechanics::dem::{io, DemState, Explicit, Material, WallControl, V3};
use std::path::Path;
use std::time::Instant;

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/yade-mech");

fn mats() -> (Material, Material) {
    let sphere = Material {
        young: 15e7,
        ks_kn: 0.4,
        friction_deg: 30.0,
        density: 2600.0,
    };
    (
        sphere,
        Material {
            friction_deg: 0.0,
            ..sphere
        },
    )
}

fn yade_1k() -> DemState {
    let (s, w) = mats();
    io::read_yade(
        &Path::new(DIR).join("oed_N1000_s1_trap_packing.txt"),
        &Path::new(DIR).join("oed_N1000_s1_trap_contacts.csv"),
        s,
        w,
    )
    .expect("fixture")
}

/// Tiles the 1k state tx×ty×tz times and keeps the `n` spheres with the smallest x + r.
fn tiled(n: usize, t: [usize; 3]) -> DemState {
    let base = yade_1k();
    let size = base.box_size();
    let lo = V3::new(base.walls[0].pos, base.walls[2].pos, base.walls[4].pos);
    let mut all = Vec::new();
    for i in 0..t[0] {
        for j in 0..t[1] {
            for k in 0..t[2] {
                let off = V3::new(i as f64 * size.x, j as f64 * size.y, k as f64 * size.z);
                for q in 0..base.spheres.len() {
                    all.push((base.spheres.pos[q] + off, base.spheres.radius[q]));
                }
            }
        }
    }
    let mut ext: Vec<f64> = all.iter().map(|a| a.0.x + a.1).collect();
    ext.sort_by(f64::total_cmp);
    let xmax = ext[n - 1];
    all.retain(|a| a.0.x + a.1 <= xmax);
    all.truncate(n);
    let (sm, wm) = mats();
    let hi = V3::new(
        xmax,
        lo.y + t[1] as f64 * size.y,
        lo.z + t[2] as f64 * size.z,
    );
    let mut st = DemState::new_box([lo.x, lo.y, lo.z], [hi.x, hi.y, hi.z], sm, wm);
    for (p, r) in all {
        st.spheres.push(p, r, sm.density);
    }
    st
}

/// Explicit oedometer relaxation (top servo at −1e5 Pa) of `relax` iterations; velocities
/// zeroed; top wall under stress control for the quasi-static solver.
fn relaxed(st: DemState, relax: u64) -> DemState {
    let p = ActiveSetParams::default().explicit;
    let mut s = Explicit::new(st, p).expect("state");
    s.set_wall_control(3, WallControl::Stress(-1e5));
    s.run(relax.max(1)).expect("relax");
    let goal = s.wall_stress(3);
    eprintln!("  relaxed {relax} it., unb {:.2e}", s.unbalanced_force());
    let mut st = s.snapshot();
    for v in st
        .spheres
        .vel
        .iter_mut()
        .chain(st.spheres.angvel.iter_mut())
    {
        *v = V3::zeros();
    }
    st.walls[3].control = WallControl::Stress(goal);
    st
}

fn arg<'a>(args: &'a [String], key: &str) -> Option<&'a str> {
    args.iter()
        .position(|a| a == key)
        .and_then(|i| args.get(i + 1))
        .map(|s| s.as_str())
}

/// The `state PATH` mode (module docs).
fn state_mode(path: &str, args: &[String]) {
    use porestudy::mechanics::dem::quasi_static::{QsParams, QuasiStatic};
    use porestudy::mechanics::dem::stiffness::NdParams;
    let st = io::read(Path::new(path)).expect("DEM state");
    let n = st.spheres.len();
    let batch: usize = arg(args, "batch").map_or(32, |b| b.parse().expect("batch"));
    println!(
        "| N | contacts | ordering | DOF | nnz K | nnz L | analyse + factor s | solve s | \
         batched solve s per RHS ({batch}) | max rel. diff batch vs single |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for cfg in arg(args, "configs").unwrap_or("amd,nd64b").split(',') {
        let params = if cfg == "amd" {
            QsParams {
                ordering: FactorOrdering::Amd,
                ..Default::default()
            }
        } else {
            let c = cfg.strip_prefix("nd").expect("config amd | nd<leaf>[b][c]");
            let digits = c.chars().take_while(|ch| ch.is_ascii_digit()).count();
            let (leaf, flags) = c.split_at(digits);
            QsParams {
                ordering: FactorOrdering::NestedDissection,
                nd: NdParams {
                    leaf: leaf.parse().expect("leaf"),
                    best_cut: flags.contains('b'),
                    min_cover: flags.contains('c'),
                },
            }
        };
        let t0 = Instant::now();
        let qs = QuasiStatic::with_params(&st, Some(3), params).expect("factor");
        let t_fac = t0.elapsed().as_secs_f64();
        // Loads: a downward force growing with the column index on every sphere, plus the
        // wall (the shapes of the oedometer's loads do not matter for the cost).
        let loads: Vec<(Vec<V3>, f64)> = (0..batch)
            .map(|j| {
                let f: Vec<V3> = (0..n)
                    .map(|k| V3::new(1e-6 * (k % 7) as f64, -1e-5 * (1 + j) as f64, 0.0))
                    .collect();
                (f, 1e-3 * j as f64)
            })
            .collect();
        let t1 = Instant::now();
        let single = qs.solve(&loads[0].0, loads[0].1);
        let t_solve = t1.elapsed().as_secs_f64();
        let refs: Vec<(&[V3], f64)> = loads.iter().map(|(f, w)| (f.as_slice(), *w)).collect();
        let t2 = Instant::now();
        let many = qs.solve_batch(&refs);
        let t_batch = t2.elapsed().as_secs_f64() / batch as f64;
        let scale = single.du.iter().map(|v| v.norm()).fold(0.0, f64::max);
        let diff = single
            .du
            .iter()
            .zip(&many[0].du)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max)
            / scale;
        println!(
            "| {n} | {} | {cfg} | {} | {:.3e} | {:.3e} | {t_fac:.2} | {t_solve:.3} | {t_batch:.4} | {diff:.1e} |",
            st.contacts.len(),
            qs.ndof(),
            qs.nnz as f64,
            qs.len_l() as f64
        );
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(path) = arg(&args, "state") {
        state_mode(path, &args);
        return;
    }
    let quick = args.iter().any(|a| a == "quick");
    let sizes: Vec<usize> = arg(&args, "sizes")
        .map(|s| s.split(',').map(|x| x.parse().expect("size")).collect())
        .unwrap_or_else(|| {
            if quick {
                vec![1000]
            } else {
                vec![1000, 10_000, 40_000]
            }
        });
    let orderings: Vec<FactorOrdering> = arg(&args, "orderings")
        .unwrap_or("amd,nd")
        .split(',')
        .map(|o| match o {
            "amd" => FactorOrdering::Amd,
            "nd" => FactorOrdering::NestedDissection,
            _ => panic!("ordering amd|nd"),
        })
        .collect();
    let renumber = arg(&args, "renumber").map(|s| s == "1").unwrap_or(true);
    println!(
        "| N | contacts | ordering | renumber | nnz K | nnz L | analyse s | factor s | \
         increment s (iters, PCG, factors) | adjoint ε s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for &n in &sizes {
        let st = match n {
            1000 => {
                let mut st = yade_1k();
                st.walls[3].control = WallControl::Stress(-99999.45200949117);
                st
            }
            10_000 => relaxed(tiled(10_000, [3, 2, 2]), if quick { 200 } else { 2000 }),
            40_000 => relaxed(tiled(40_000, [4, 4, 3]), if quick { 100 } else { 1000 }),
            _ => panic!("sizes: 1000, 10000, 40000"),
        };
        for &ordering in &orderings {
            let params = ActiveSetParams {
                ordering,
                renumber,
                ..Default::default()
            };
            let t0 = Instant::now();
            let mut qs = ActiveSet::new(&st, 3, params).expect("analyse");
            let t_an = t0.elapsed().as_secs_f64();
            let t1 = Instant::now();
            qs.factorize(&st).expect("factor");
            let t_fac = t1.elapsed().as_secs_f64();
            let (nnz_k, nnz_l) = qs.nnz();
            let mut s1 = st.clone();
            let goal = match s1.walls[3].control {
                WallControl::Stress(g) => g,
                _ => unreachable!(),
            };
            let mut load = Load::zeros(s1.spheres.len());
            load.wall_goal = 1e-3 * goal;
            let t2 = Instant::now();
            let rep = qs.step(&mut s1, &load).expect("step");
            let t_inc = t2.elapsed().as_secs_f64();
            // Adjoint: w = K⁻¹e_wall once, then Δu_wall = wᵀΔF per increment (here the
            // solve on the factor of the new state is timed).
            let fvec = qs.load_vector(&s1, &load);
            let t3 = Instant::now();
            let w = qs.wall_influence(&s1).expect("adjoint");
            let du: f64 = w.iter().zip(&fvec).map(|(a, b)| a * b).sum();
            let t_adj = t3.elapsed().as_secs_f64();
            eprintln!(
                "  N {n}: {:?}; du_wall {:.6e} (adjoint {:.6e})",
                rep.solver, rep.du_wall, du
            );
            println!(
                "| {} | {} | {:?} | {} | {:.3e} | {:.3e} | {:.3} | {:.3} | {:.3} ({}, {}, {}) | {:.3} |",
                n,
                st.contacts.len(),
                ordering,
                renumber,
                nnz_k as f64,
                nnz_l as f64,
                t_an,
                t_fac,
                t_inc,
                rep.iterations,
                rep.pcg_iterations,
                rep.factorizations,
                t_adj
            );
        }
        // The coupled oedometer's case: a downward force of 1e-4 of the mean contact force on
        // every sphere, rattlers included (settled, then solved or handed to the explicit
        // solver; the solver used is printed).
        let fmean = st.contacts.iter().map(|c| c.force().norm()).sum::<f64>()
            / st.contacts.len().max(1) as f64;
        let mut load = Load::zeros(st.spheres.len());
        for f in load.sphere_force.iter_mut() {
            *f = V3::new(0.0, -1e-4 * fmean, 0.0);
        }
        let mut s2 = st.clone();
        let mut qs = ActiveSet::new(&s2, 3, ActiveSetParams::default()).expect("analyse");
        for step in 0..3 {
            let t = Instant::now();
            let rep = qs.step(&mut s2, &load).expect("step");
            eprintln!(
                "  N {n}, all spheres loaded, step {step}: {:.3} s, settled {}, {} QS iterations, \
                 {:?}",
                t.elapsed().as_secs_f64(),
                rep.settled,
                rep.iterations,
                rep.solver
            );
        }
    }
}
