//! Explicit DEM iterations per second (issue 13 Deliver 5) on the YADE consolidated 1k state
//! (tests/fixtures/yade-mech) and on 10k and 40k states tiled from it (3×2×2 and 4×4×3 copies
//! trimmed to 10,000 / 40,000 spheres along x, contacts rebuilt from the overlaps, relaxed 2000
//! iterations first).
//! `cargo bench --no-default-features --bench dem [-- quick] [iters K] [only N] [one-thread] [morton]` (`only
//! 1000 one-thread`: one case, one thread, e.g. for a profiler; `morton`: also the 40k state with
//! its spheres in Morton order, a locality experiment).
//!
//! `cargo bench --no-default-features --bench dem -- write-states DIR` only writes the three
//! states as timed here *before* the relaxation (`bench_<N>_packing.txt`: YADE packing text,
//! header box = the six wall planes, `x y z r` per sphere in body order; `bench_<N>_contacts.csv`:
//! the contacts in the fixture's YADE CSV columns, empty for the tiled states) for the same-run
//! YADE side-by-side, benches/yade/explicit_iterations.py (BENCHMARKS.md).

use porestudy::mechanics::dem::{
    io, DemState, Explicit, ExplicitParams, Material, WallControl, V3,
};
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

/// Tiles the 1k state (period = wall box) tx×ty×tz times and keeps the `n` spheres with the
/// smallest x + r; the x_max wall is put at the largest kept x + r.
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
    // Keep the n smallest x + r, in tile order (no spatial sorting, like YADE's body order).
    let mut ext: Vec<f64> = all.iter().map(|a| a.0.x + a.1).collect();
    ext.sort_by(f64::total_cmp);
    let xmax = ext
        .get(n.saturating_sub(1))
        .copied()
        .unwrap_or(lo.x + size.x);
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

/// `st` with its spheres in Morton (Z-order) order (`stiffness::morton_order`): the same
/// packing with neighbours close in memory — the locality experiment of BENCHMARKS.md
/// ("spatial renumbering"). The spheres carry no contacts (tiled states).
fn morton_sorted(st: &DemState) -> DemState {
    let order = porestudy::mechanics::dem::stiffness::morton_order(&st.spheres.pos);
    let (sm, wm) = mats();
    let w = &st.walls;
    let mut out = DemState::new_box(
        [w[0].pos, w[2].pos, w[4].pos],
        [w[1].pos, w[3].pos, w[5].pos],
        sm,
        wm,
    );
    for k in order {
        out.spheres
            .push(st.spheres.pos[k], st.spheres.radius[k], sm.density);
    }
    out
}

/// CPU time of this process, all threads (s): the sum of the first field of
/// /proc/self/task/*/schedstat (ns on the CPU; Linux). None elsewhere.
fn process_cpu_s() -> Option<f64> {
    let mut ns = 0u64;
    for t in std::fs::read_dir("/proc/self/task").ok()? {
        let s = std::fs::read_to_string(t.ok()?.path().join("schedstat")).ok()?;
        ns += s.split_whitespace().next()?.parse::<u64>().ok()?;
    }
    Some(ns as f64 * 1e-9)
}

/// Timing of one case: wall and CPU (all threads) seconds per iteration, real contacts before
/// and after the timed iterations, and the time step.
struct Timing {
    per_iter: f64,
    cpu_per_iter: f64,
    contacts_before: usize,
    contacts_after: usize,
    candidates: usize,
    rebuilds: u64,
    dt: f64,
}

/// `parallel`: the two parallel passes whatever the size (`par_min_pairs` = 0).
fn time_run(st: &DemState, threads: usize, parallel: bool, relax: u64, iters: u64) -> Timing {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool");
    pool.install(|| {
        let mut p = ExplicitParams {
            max_vel: 10.0,
            ..Default::default()
        };
        if parallel {
            p.par_min_pairs = 0;
        }
        let mut s = Explicit::new(st.clone(), p).expect("state");
        s.set_wall_control(3, WallControl::Stress(-1e5));
        s.run(relax).expect("relax");
        let contacts_before = s.n_contacts();
        let (t0, c0) = (Instant::now(), process_cpu_s());
        s.run(iters).expect("run");
        let el = t0.elapsed().as_secs_f64();
        let cpu = match (c0, process_cpu_s()) {
            (Some(a), Some(b)) => b - a,
            _ => f64::NAN,
        };
        Timing {
            per_iter: el / iters as f64,
            cpu_per_iter: cpu / iters as f64,
            contacts_before,
            contacts_after: s.n_contacts(),
            candidates: s.n_candidates(),
            rebuilds: s.rebuilds(),
            dt: s.dt(),
        }
    })
}

/// Writes `st` for YADE (module docs): the packing text (shortest round-trip floats, so
/// Python's float() reads the same doubles) and the contacts as YADE's CSV (forces on id2).
fn write_state(st: &DemState, dir: &Path, n: usize) -> std::io::Result<()> {
    use std::fmt::Write as _;
    let w = &st.walls;
    let mut p = format!(
        "# xmin={:e} ymin={:e} zmin={:e} xmax={:e} ymax={:e} zmax={:e} n={}\n",
        w[0].pos,
        w[2].pos,
        w[4].pos,
        w[1].pos,
        w[3].pos,
        w[5].pos,
        st.spheres.len()
    );
    for k in 0..st.spheres.len() {
        let c = st.spheres.pos[k];
        let _ = writeln!(
            p,
            "{:e} {:e} {:e} {:e}",
            c.x, c.y, c.z, st.spheres.radius[k]
        );
    }
    std::fs::write(dir.join(format!("bench_{n}_packing.txt")), p)?;
    let mut c = String::from(
        "id1,id2,fn_x,fn_y,fn_z,fs_x,fs_y,fs_z,cp_x,cp_y,cp_z,penetration_depth,kn,ks\n",
    );
    for q in &st.contacts {
        let _ = writeln!(
            c,
            "{},{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}",
            q.id1,
            q.id2,
            q.fn_.x,
            q.fn_.y,
            q.fn_.z,
            q.fs.x,
            q.fs.y,
            q.fs.z,
            q.point.x,
            q.point.y,
            q.point.z,
            q.delta,
            q.kn,
            q.ks
        );
    }
    std::fs::write(dir.join(format!("bench_{n}_contacts.csv")), c)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "quick");
    let write_dir = args
        .iter()
        .position(|a| a == "write-states")
        .map(|i| args.get(i + 1).expect("write-states DIR"));
    let arg_after = |flag: &str| {
        args.iter()
            .position(|a| a == flag)
            .and_then(|i| args.get(i + 1))
    };
    // `iters K`: timed iterations per case; `only N`: just the case with N spheres (profiling).
    let iters = arg_after("iters")
        .and_then(|v| v.parse::<u64>().ok())
        .unwrap_or(if quick { 100 } else { 1000 });
    let only = arg_after("only").and_then(|v| v.parse::<usize>().ok());
    let one_thread = args.iter().any(|a| a == "one-thread");
    let mut cases = vec![
        ("1k YADE state", yade_1k(), 0u64),
        ("10k tiled", tiled(10_000, [3, 2, 2]), 2000),
        ("40k tiled", tiled(40_000, [4, 4, 3]), 2000),
    ];
    if args.iter().any(|a| a == "morton") {
        // Same 40k packing, spheres renumbered in Morton order (only with `morton`).
        let m = morton_sorted(&cases[2].1);
        cases.push(("40k tiled, Morton order", m, 2000));
    }
    if let Some(n) = only {
        cases.retain(|c| c.1.spheres.len() == n);
    }
    if let Some(dir) = write_dir {
        let dir = Path::new(dir);
        std::fs::create_dir_all(dir).expect("create the states directory");
        for (name, st, relax) in &cases {
            write_state(st, dir, st.spheres.len()).expect("write a state");
            println!(
                "{name}: {} spheres, {} contacts, relax {relax} iterations, written to {}",
                st.spheres.len(),
                st.contacts.len(),
                dir.display()
            );
        }
        return;
    }
    println!(
        "| state | N | contacts before / after timing | candidates, rebuilds | threads | dt (s) | ms/iter | CPU ms/iter | ns per sphere·iter |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for (name, st, relax) in &cases {
        // 1 thread; 2 threads with the default size switch; 2 threads, parallel passes.
        for (threads, parallel) in [(1usize, false), (2, false), (2, true)] {
            if one_thread && threads > 1 {
                continue;
            }
            let relax = if quick { relax / 10 } else { *relax };
            let t = time_run(st, threads, parallel, relax, iters);
            let mode = if parallel { " (parallel passes)" } else { "" };
            println!(
                "| {name} | {} | {} / {} | {}, {} | {threads}{mode} | {:.4e} | {:.3} | {:.3} | {:.0} |",
                st.spheres.len(),
                t.contacts_before,
                t.contacts_after,
                t.candidates,
                t.rebuilds,
                t.dt,
                t.per_iter * 1e3,
                t.cpu_per_iter * 1e3,
                t.per_iter * 1e9 / st.spheres.len() as f64
            );
        }
    }
}
