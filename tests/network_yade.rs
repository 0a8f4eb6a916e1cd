//! Full networks of the YADE fixture packings (N400, N1000) against YADE 2023.02a's own cell
//! dumps (`cells_N*_trap_open_final.csv`): same tetrahedra, pore volumes, throat radii.
//!
//! Documented deviations (asserted below):
//! * The dump prints 9 significant digits: "exact" agreement means ≤ 6e-9 relative.
//! * Interior throats: YADE's MS-P root is a bisection midpoint (tolerance 1e-6·r_max);
//!   `MspSolver::YadeBisection` reproduces it to print precision, the default Brent solver
//!   differs by ≤ 0.5e-6·r_max from it.
//! * Wall cells and wall throats: YADE evaluates them with its huge wall spheres
//!   (R_f = 50000·L_y): sector solid angles use the far sphere centre and the inscribed
//!   circles see a wall that sags by δ²/(2R_f) off the plane at lateral distance δ. We use the
//!   planes (the R_f → ∞ limit), which makes the box tiling exact; the differences are ≲ 1e-4.

use porestudy::geometry::WALLS;
use porestudy::network::{self, msp, MspSolver, NetworkOptions, NetworkSummary, PoreClass};
use std::collections::HashMap;

const FIX: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/yade/");

struct YadeCell {
    v: [u32; 4],
    throat_r: [f64; 4],
    pore_volume: f64,
    is_fictious: bool,
}

fn read_cells(n: usize) -> Vec<YadeCell> {
    let text = std::fs::read_to_string(format!("{FIX}cells_N{n}_trap_open_final.csv")).unwrap();
    let head: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let (i_v0, i_r0, i_pv, i_f) = (
        col("v0"),
        col("throat_r0"),
        col("pore_volume"),
        col("is_fictious"),
    );
    text.lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            YadeCell {
                v: [0, 1, 2, 3].map(|k| f[i_v0 + k].parse().unwrap()),
                throat_r: [0, 1, 2, 3].map(|k| f[i_r0 + k].parse().unwrap()),
                pore_volume: f[i_pv].parse().unwrap(),
                is_fictious: f[i_f] != "0",
            }
        })
        .collect()
}

fn sorted4(v: [u32; 4]) -> [u32; 4] {
    let mut k = v;
    k.sort_unstable();
    k
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// Compare one packing; returns (max rel. pore-volume deviation interior / wall,
/// max rel. throat deviation interior (yade solver) / wall).
fn compare(n: usize) -> [f64; 4] {
    let packing =
        porestudy::packing::io::read(std::path::Path::new(&format!("{FIX}packing_N{n}.txt")))
            .unwrap();
    let cells = read_cells(n);
    let opts_y = NetworkOptions {
        msp_solver: MspSolver::YadeBisection,
        ..Default::default()
    };
    let net = network::build(&packing, &opts_y).unwrap();
    let net_b = network::build(&packing, &NetworkOptions::default()).unwrap();
    network::validate(&net).unwrap();
    network::validate(&net_b).unwrap();
    // Σ total = box volume (plane formulas tile the box exactly).
    assert!(rel(net.total_volume(), packing.bbox.volume()) < 1e-10);

    // Same set of tetrahedra.
    assert_eq!(net.n_pores(), cells.len(), "N{n}: number of cells");
    let ours: HashMap<[u32; 4], usize> = (0..net.n_pores())
        .map(|p| (sorted4(net.pore_vertices[p]), p))
        .collect();
    let mut dev = [0.0f64; 4];
    let mut dev_unexplained = 0.0f64;
    let mut max_spread = 0.0f64;
    let b = packing.bbox;
    let mid = [0, 1, 2].map(|a| 0.5 * (b.min[a] + b.max[a]));
    let y_ext = packing.sphere_bounds().size()[1];
    let r_f = 50000.0 * y_ext;
    let huge: Vec<([f64; 3], f64)> = (0..6)
        .map(|k| {
            let a = k / 2;
            let (plane, sgn) = if k % 2 == 0 {
                (b.min[a], 1.0)
            } else {
                (b.max[a], -1.0)
            };
            let mut c = mid;
            c[a] = plane - sgn * r_f;
            (c, r_f)
        })
        .collect();
    for c in &cells {
        let p = *ours
            .get(&sorted4(c.v))
            .unwrap_or_else(|| panic!("N{n}: YADE cell {:?} missing", c.v));
        let wall_cell = c.v.iter().any(|&v| v < WALLS);
        assert_eq!(wall_cell, c.is_fictious);
        assert_eq!(wall_cell, net.pore_class[p] != PoreClass::Interior);
        let d = rel(net.pore_volume[p], c.pore_volume);
        let k = if wall_cell { 1 } else { 0 };
        dev[k] = dev[k].max(d);
        for i in 0..4 {
            // YADE facet i is opposite YADE vertex i; find our local index of that vertex.
            let j = net.pore_vertices[p]
                .iter()
                .position(|&v| v == c.v[i])
                .unwrap();
            let t = net.pore_throats[p][j];
            if t == network::NO_THROAT {
                assert_eq!(c.throat_r[i], 0.0, "hull facet");
                continue;
            }
            let t = t as usize;
            let r_y = c.throat_r[i];
            if net.throat_walls[t] == 0 {
                let d = rel(net.throat_entry_radius[t], r_y);
                dev[2] = dev[2].max(d);
                let rb = net_b.throat_entry_radius[t];
                assert!(
                    (rb - r_y).abs() <= 0.5e-6 * net.throat_inscribed_radius[t] + 6e-9 * r_y,
                    "Brent {rb} vs YADE {r_y}"
                );
            } else {
                // Wall throat: YADE computes the inscribed circle with its huge wall spheres
                // (radius R_f = 50000·L_y, centre on the box mid-line), in a formula where
                // terms of order R_f² cancel down to r²: its value carries round-off noise of
                // ~1e-4 relative (the oracle shows the same facet giving 4e-5 different values
                // through two YADE entry points). Emulate YADE for the 6 vertex orders: ours
                // must lie within the spread of those emulations (+ 1e-5) of YADE's value.
                let r = net.throat_entry_radius[t];
                let fv = net.throat_vertices[t];
                let pos = fv.map(|v| {
                    if v < WALLS {
                        (huge[v as usize].0, r_f)
                    } else {
                        let k = (v - WALLS) as usize;
                        (packing.centers[k], packing.radii[k])
                    }
                });
                let mut lo = f64::INFINITY;
                let mut hi = 0.0f64;
                for [i, j, k] in [
                    [0, 1, 2],
                    [1, 2, 0],
                    [2, 0, 1],
                    [0, 2, 1],
                    [2, 1, 0],
                    [1, 0, 2],
                ] {
                    let e = msp::apollonius_radius(
                        pos[i].0, pos[i].1, pos[j].0, pos[j].1, pos[k].0, pos[k].1,
                    )
                    .abs();
                    lo = lo.min(e);
                    hi = hi.max(e);
                }
                let spread = (hi - lo).max((r - 0.5 * (lo + hi)).abs());
                assert!(
                    (r - r_y).abs() <= 1e-5 * r_y + 4.0 * spread,
                    "wall throat {r} vs YADE {r_y}, emulated [{lo}, {hi}]"
                );
                let emu = 0.5 * (lo + hi);
                dev[3] = dev[3].max(rel(r, r_y));
                dev_unexplained =
                    dev_unexplained.max(((r - r_y).abs() - (r - emu).abs()).max(0.0) / r_y);
                max_spread = max_spread.max(spread / r_y);
            }
        }
    }
    let s = NetworkSummary::new(&net);
    eprintln!(
        "N{n}: max rel dev pore volume interior {:.2e} wall {:.2e}; throat r interior {:.2e} wall {:.2e} (beyond the huge-sphere value {:.2e}, emulation spread {:.2e})\n{s}",
        dev[0], dev[1], dev[2], dev[3], dev_unexplained, max_spread
    );
    dev
}

#[test]
fn yade_n400_cells_match() {
    let d = compare(400);
    assert!(d[0] < 6e-9, "interior pore volume {:e}", d[0]);
    assert!(d[1] < 1e-4, "wall pore volume {:e}", d[1]);
    assert!(d[2] < 6e-9, "interior throat {:e}", d[2]);
    assert!(d[3] < 1e-3, "wall throat {:e}", d[3]);
}

#[test]
fn yade_n1000_cells_match() {
    let d = compare(1000);
    assert!(d[0] < 6e-9, "interior pore volume {:e}", d[0]);
    assert!(d[1] < 1e-4, "wall pore volume {:e}", d[1]);
    assert!(d[2] < 6e-9, "interior throat {:e}", d[2]);
    assert!(d[3] < 1e-3, "wall throat {:e}", d[3]);
}

fn packing(n: usize) -> porestudy::packing::Packing {
    porestudy::packing::io::read(std::path::Path::new(&format!("{FIX}packing_N{n}.txt"))).unwrap()
}

#[test]
fn n1000_options_msp_walls_and_sphere_bounds() {
    let p = packing(1000);
    let base = network::build(&p, &NetworkOptions::default()).unwrap();
    for opts in [
        NetworkOptions {
            wall_throat: network::WallThroat::Msp,
            ..Default::default()
        },
        NetworkOptions {
            walls: network::WallPlacement::SphereBounds,
            ..Default::default()
        },
    ] {
        let net = network::build(&p, &opts).unwrap();
        network::validate(&net).unwrap();
        let bbox = network::wall_box(&p, opts.walls);
        assert!(rel(net.total_volume(), bbox.volume()) < 1e-10);
        assert_eq!(net.bbox, bbox);
        if opts.wall_throat == network::WallThroat::Msp {
            // same network; wall throats get a smaller (MS-P) radius, interior ones unchanged
            assert_eq!(net.pore_vertices, base.pore_vertices);
            for t in 0..net.n_throats() {
                if net.throat_walls[t] == 0 {
                    assert_eq!(net.throat_entry_radius[t], base.throat_entry_radius[t]);
                } else if base.throat_entry_radius[t] > 0.0 {
                    assert!(net.throat_entry_radius[t] < base.throat_entry_radius[t]);
                    assert!(net.throat_entry_radius[t] > 0.3 * base.throat_entry_radius[t]);
                }
            }
        }
    }
}

#[test]
fn n400_mirrored_in_y_gives_mirrored_network() {
    let p = packing(400);
    let (lo, hi) = (p.bbox.min[1], p.bbox.max[1]);
    let mut m = p.clone();
    for c in &mut m.centers {
        c[1] = lo + hi - c[1];
    }
    let opts = NetworkOptions::default();
    let a = network::build(&p, &opts).unwrap();
    let b = network::build(&m, &opts).unwrap();
    assert_eq!(a.n_pores(), b.n_pores());
    let swap = |v: u32| match v {
        2 => 3,
        3 => 2,
        v => v,
    };
    let idx: HashMap<[u32; 4], usize> = (0..b.n_pores())
        .map(|q| (sorted4(b.pore_vertices[q]), q))
        .collect();
    let mut n_res = [0usize; 2];
    for q in 0..a.n_pores() {
        let k = idx[&sorted4(a.pore_vertices[q].map(swap))];
        assert!(
            rel(a.pore_volume[q], b.pore_volume[k]) < 1e-9,
            "{} vs {}",
            a.pore_volume[q],
            b.pore_volume[k]
        );
        assert!((a.pore_center[q][1] - (lo + hi - b.pore_center[k][1])).abs() < 1e-12);
        // the W and NW reservoirs swap
        match (a.pore_class[q], b.pore_class[k]) {
            (PoreClass::WReservoir, PoreClass::NwReservoir) => n_res[0] += 1,
            (PoreClass::NwReservoir, PoreClass::WReservoir) => n_res[1] += 1,
            (x, y) => assert_eq!(x, y),
        }
        for j in 0..4 {
            let t = a.pore_throats[q][j];
            if t == network::NO_THROAT {
                continue;
            }
            let v = swap(a.pore_vertices[q][j]);
            let jb = b.pore_vertices[k].iter().position(|&x| x == v).unwrap();
            let u = b.pore_throats[k][jb] as usize;
            let (ra, rb) = (a.throat_entry_radius[t as usize], b.throat_entry_radius[u]);
            assert!(rel(ra, rb) < 1e-9, "{ra} vs {rb}");
        }
    }
    assert!(n_res[0] > 0 && n_res[1] > 0);
}

#[test]
fn n1000_bit_identical_for_1_and_2_threads() {
    let p = packing(1000);
    let run = |n: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
            .install(|| network::build(&p, &NetworkOptions::default()).unwrap())
    };
    let (a, b) = (run(1), run(2));
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(a.pore_vertices, b.pore_vertices);
    assert_eq!(bits(&a.pore_volume), bits(&b.pore_volume));
    assert_eq!(bits(&a.throat_entry_radius), bits(&b.throat_entry_radius));
    assert_eq!(bits(&a.throat_void_area), bits(&b.throat_void_area));
    assert_eq!(a.edge_pores, b.edge_pores);
}
