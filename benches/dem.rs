//! Explicit DEM iterations per second (issue 13 Deliver 5) on the YADE consolidated 1k state
//! (tests/fixtures/yade-mech) and on 10k and 40k states tiled from it (3×2×2 and 4×4×3 copies
//! trimmed to 10,000 / 40,000 spheres along x, contacts rebuilt from the overlaps, relaxed 2000
//! iterations first).
//! `cargo bench --no-default-features --bench dem [-- quick]`.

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

fn time_run(st: &DemState, threads: usize, relax: u64, iters: u64) -> (f64, usize) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool");
    pool.install(|| {
        let p = ExplicitParams {
            max_vel: 10.0,
            ..Default::default()
        };
        let mut s = Explicit::new(st.clone(), p).expect("state");
        s.set_wall_control(3, WallControl::Stress(-1e5));
        s.run(relax).expect("relax");
        let t0 = Instant::now();
        s.run(iters).expect("run");
        (t0.elapsed().as_secs_f64() / iters as f64, s.n_contacts())
    })
}

fn main() {
    let quick = std::env::args().any(|a| a == "quick");
    let iters = if quick { 100 } else { 1000 };
    let cases = [
        ("1k YADE state", yade_1k(), 0u64),
        ("10k tiled", tiled(10_000, [3, 2, 2]), 2000),
        ("40k tiled", tiled(40_000, [4, 4, 3]), 2000),
    ];
    println!("| state | N | contacts | threads | ms/iter | ns per sphere·iter |");
    println!("|---|---|---|---|---|---|");
    for (name, st, relax) in &cases {
        for threads in [1usize, 2] {
            let (t, nc) = time_run(st, threads, if quick { relax / 10 } else { *relax }, iters);
            println!(
                "| {name} | {} | {nc} | {threads} | {:.3} | {:.0} |",
                st.spheres.len(),
                t * 1e3,
                t * 1e9 / st.spheres.len() as f64
            );
        }
    }
}
