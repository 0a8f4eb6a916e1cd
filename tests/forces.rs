//! Fluid forces on the grains (thesis §3.3, eqs. 3.11–3.19; issue 12): physics checks and
//! agreement with YADE 2023.02a's `fluidForce` on the frozen N1000 fixture packing
//! (tests/fixtures/yade-mech/README.md).

#![allow(clippy::needless_range_loop)] // index loops over xyz components read clearer here

use porestudy::drainage::{self, DrainageSpec, Events, Side, Trapping};
use porestudy::geometry::WALLS;
use porestudy::mechanics::{
    self, for_each_step, pore_pressures, BodyForces, FluidArea, ForceOptions, ForceVectors,
};
use porestudy::network::{
    self, facet::throat_geometry, walls::Vertex, walls::Walls, MspSolver, NetworkOptions,
    PoreClass, PoreNetwork, WallPlacement, WallThroat, NO_THROAT,
};
use porestudy::packing::{Aabb, Packing};
use std::collections::HashMap;

const FIX: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/");
const GAMMA: f64 = 0.0728;
/// The p̄c of the YADE dumps and their steps in the 201-step schedule (p̄c_k = 25·k/200).
const DUMPS: [(&str, usize); 5] = [("5", 40), ("8.5", 68), ("10", 80), ("12", 96), ("25", 200)];

fn packing() -> Packing {
    porestudy::packing::io::read(std::path::Path::new(&format!(
        "{FIX}yade/packing_N1000.txt"
    )))
    .unwrap()
}

fn yade_net(p: &Packing) -> PoreNetwork {
    let opts = NetworkOptions {
        wall_throat: WallThroat::Inscribed,
        walls: WallPlacement::FileBox,
        gamma: GAMMA,
        msp_solver: MspSolver::YadeBisection,
    };
    network::build(p, &opts).unwrap()
}

fn yade_events(net: &PoreNetwork) -> Events {
    drainage::solve(
        net,
        &DrainageSpec::yade(Trapping::With, Side::Open, net.d_mean),
    )
    .unwrap()
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}
fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn csv(path: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(format!("{FIX}{path}")).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (head, rows)
}

fn col(head: &[String], name: &str) -> usize {
    head.iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("column {name}"))
}

/// YADE's forces at p̄c `x` per body id (f2 = second call; equal to f1).
fn yade_forces(x: &str) -> Vec<[f64; 3]> {
    let (h, rows) = csv(&format!("yade-mech/frozen_N1000_forces_pc{x}.csv"));
    let (i, fx) = (col(&h, "id"), col(&h, "f2x"));
    let mut out = vec![[0.0; 3]; rows.len()];
    for r in &rows {
        let id: usize = r[i].parse().unwrap();
        out[id] = [0, 1, 2].map(|k| r[fx + k].parse().unwrap());
    }
    out
}

struct YadeCells {
    verts: Vec<[u32; 4]>,
    /// per dump: cell pressure
    p: Vec<Vec<f64>>,
}

fn yade_cells() -> YadeCells {
    let (h, rows) = csv("yade-mech/frozen_N1000_cells.csv");
    let v0 = col(&h, "v0");
    let verts = rows
        .iter()
        .map(|r| [0, 1, 2, 3].map(|k| r[v0 + k].parse().unwrap()))
        .collect();
    let p = DUMPS
        .iter()
        .map(|(x, _)| {
            let c = col(&h, &format!("p_pc{x}"));
            rows.iter().map(|r| r[c].parse().unwrap()).collect()
        })
        .collect();
    YadeCells { verts, p }
}

fn sorted4(v: [u32; 4]) -> [u32; 4] {
    let mut k = v;
    k.sort_unstable();
    k
}

/// Our pore of every YADE cell (same vertex set).
fn cell_map(net: &PoreNetwork, cells: &[[u32; 4]]) -> Vec<usize> {
    let ours: HashMap<[u32; 4], usize> = net
        .pore_vertices
        .iter()
        .enumerate()
        .map(|(p, v)| (sorted4(*v), p))
        .collect();
    assert_eq!(ours.len(), cells.len(), "same number of cells");
    cells
        .iter()
        .map(|v| {
            *ours
                .get(&sorted4(*v))
                .expect("YADE cell not in our network")
        })
        .collect()
}

fn max_sphere_force(f: &[[f64; 3]]) -> f64 {
    f[WALLS as usize..]
        .iter()
        .map(|x| norm(*x))
        .fold(0.0, f64::max)
}

fn totals(f: &BodyForces) -> Vec<[f64; 3]> {
    (0..f.n_bodies()).map(|v| f.total(v)).collect()
}

#[test]
fn uniform_pressure_gives_zero_on_spheres_and_p_area_on_walls() {
    let p = packing();
    let net = yade_net(&p);
    for mode in [FluidArea::Network, FluidArea::Yade] {
        let fv = ForceVectors::new(
            &net,
            &p.centers,
            &p.radii,
            ForceOptions {
                fluid_area: mode,
                ..Default::default()
            },
        )
        .unwrap();
        let p0 = -1000.0;
        let f = fv.evaluate(&vec![p0; net.n_pores()]).unwrap();
        let mut worst = 0.0f64;
        for k in 0..p.len() {
            let v = k + WALLS as usize;
            if fv.incidences(v).is_empty() {
                continue; // hidden sphere: no power cell
            }
            let r = p.radii[k];
            // F^c and F^t* cancel separately (facet by facet)
            for x in [f.pressure[v], f.interfacial[v], f.total(v)] {
                worst = worst.max(norm(x) / (p0.abs() * r * r));
            }
        }
        assert!(worst <= 1e-12, "{mode:?}: worst |F|/(p r²) = {worst:e}");
        let s = p.bbox.size();
        for w in 0..6 {
            let a = Walls::axis(w);
            let area = s[(a + 1) % 3] * s[(a + 2) % 3];
            let fw = f.total(w);
            // pushes the wall outward: F·n_w = p·A with n_w inward … here F = −p·A·n_w
            let along = fw[a] * Walls::sign(w);
            let rel = (along / (-p0 * area) - 1.0).abs();
            let tangential = norm([
                if a == 0 { 0.0 } else { fw[0] },
                if a == 1 { 0.0 } else { fw[1] },
                if a == 2 { 0.0 } else { fw[2] },
            ]);
            assert!(rel <= 1e-12, "{mode:?} wall {w}: F/(−pA) − 1 = {rel:e}");
            assert!(tangential <= 1e-12 * p0.abs() * area, "wall {w} tangential");
        }
        eprintln!("uniform {mode:?}: worst sphere |F|/(|p| r²) = {worst:.2e}");
    }
}

/// A bipyramid of five spheres: two positively oriented tetrahedra sharing facet {0, 1, 2};
/// all other facets are hull facets (no throat).
fn bipyramid(swap: bool) -> (PoreNetwork, Vec<[f64; 3]>, Vec<f64>) {
    let centers = vec![
        [0.0, 0.0, 0.0],
        [1.0e-3, 0.1e-3, 0.05e-3],
        [0.3e-3, 0.9e-3, -0.1e-3],
        [0.4e-3, 0.35e-3, 0.8e-3],
        [0.45e-3, 0.3e-3, -0.7e-3],
    ];
    let radii = vec![0.45e-3, 0.4e-3, 0.5e-3, 0.3e-3, 0.35e-3];
    let id = |k: u32| k + WALLS;
    let orient = |c: [u32; 4]| {
        let q = c.map(|v| centers[(v - WALLS) as usize]);
        let (a, b, d) = (sub(q[1], q[0]), sub(q[2], q[0]), sub(q[3], q[0]));
        a[0] * (b[1] * d[2] - b[2] * d[1]) - a[1] * (b[0] * d[2] - b[2] * d[0])
            + a[2] * (b[0] * d[1] - b[1] * d[0])
    };
    // cell with the shared facet as vertices 0..2 and apex 3: facet 3 (opposite the apex)
    let mut ca = [id(0), id(1), id(2), id(3)];
    let mut cb = [id(0), id(1), id(2), id(4)];
    for c in [&mut ca, &mut cb] {
        if orient(*c) < 0.0 {
            c.swap(0, 1);
        }
        assert!(orient(*c) > 0.0);
    }
    let (ca, cb) = if swap { (cb, ca) } else { (ca, cb) };
    let bbox = Aabb::new([-1e-2; 3], [1e-2; 3]);
    let walls = Walls::new(&bbox);
    let tv = [ca[0], ca[1], ca[2]];
    let g = throat_geometry(
        &tv.map(|v| Vertex::Sphere(centers[(v - WALLS) as usize], radii[(v - WALLS) as usize])),
        &walls,
        WallThroat::Inscribed,
        MspSolver::default(),
    );
    let net = PoreNetwork {
        bbox,
        n_spheres: 5,
        pore_vertices: vec![ca, cb],
        pore_throats: vec![
            [NO_THROAT, NO_THROAT, NO_THROAT, 0],
            [NO_THROAT, NO_THROAT, NO_THROAT, 0],
        ],
        pore_walls: vec![0, 0],
        pore_class: vec![PoreClass::Interior; 2],
        throat_pores: vec![[0, 1]],
        throat_vertices: vec![tv],
        throat_area: vec![g.area],
        throat_void_area: vec![g.area - g.sector.iter().sum::<f64>()],
        throat_sector_area: vec![g.sector],
        throat_solid_length: vec![g.solid_length],
        ..Default::default()
    };
    (net, centers, radii)
}

#[test]
fn single_interface_pulls_toward_the_water_with_dp_times_area() {
    for swap in [false, true] {
        let (net, c, r) = bipyramid(swap);
        let fv = ForceVectors::new(&net, &c, &r, ForceOptions::default()).unwrap();
        // W pore (p_w) is the one whose apex is sphere 4 (below), NW pore (p_n = 0) above
        let (p_n, p_w) = (0.0, -250.0);
        let w_pore = net
            .pore_vertices
            .iter()
            .position(|v| v.contains(&(4 + WALLS)))
            .unwrap();
        let mut pr = vec![p_n; 2];
        pr[w_pore] = p_w;
        let f = fv.evaluate(&pr).unwrap();
        // unit normal toward the W side (toward apex 4)
        let q = |k: usize| c[k];
        let nraw = {
            let (a, b) = (sub(q(1), q(0)), sub(q(2), q(0)));
            [
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ]
        };
        let s = if nraw
            .iter()
            .zip(sub(q(4), q(0)))
            .map(|(a, b)| a * b)
            .sum::<f64>()
            > 0.0
        {
            1.0
        } else {
            -1.0
        };
        let n_w = nraw.map(|x| s * x / norm(nraw));
        let area = net.throat_area[0];
        let mut sum = [0.0; 3];
        let mut sum_t = [0.0; 3];
        for v in 0..f.n_bodies() {
            let t = f.total(v);
            for k in 0..3 {
                sum[k] += t[k];
                sum_t[k] += f.interfacial[v][k];
            }
        }
        let dp = p_n - p_w;
        for k in 0..3 {
            assert!(
                (sum[k] - dp * area * n_w[k]).abs() <= 1e-12 * dp * area,
                "swap {swap}"
            );
            let af = net.throat_void_area[0];
            assert!((sum_t[k] - dp * af * n_w[k]).abs() <= 1e-12 * dp * area);
        }
        // per sphere: Δp·(A_f·ℓ_y/Σℓ + σ_y) toward W; apexes get nothing (hull facets)
        let l = net.throat_solid_length[0];
        let ls: f64 = l.iter().sum();
        for (k, &v) in net.throat_vertices[0].iter().enumerate() {
            let want = dp * (net.throat_void_area[0] * l[k] / ls + net.throat_sector_area[0][k]);
            let got = f.total(v as usize);
            for i in 0..3 {
                assert!((got[i] - want * n_w[i]).abs() <= 1e-12 * dp * area);
            }
        }
        for apex in [3 + WALLS as usize, 4 + WALLS as usize] {
            assert_eq!(f.total(apex), [0.0; 3]);
        }
    }
}

#[test]
fn mirror_packing_mirrors_the_forces() {
    let p = packing();
    let mut m = p.clone();
    let (lo, hi) = (p.bbox.min[0], p.bbox.max[0]);
    for c in &mut m.centers {
        c[0] = (hi - c[0]) + lo;
    }
    let (na, nb) = (yade_net(&p), yade_net(&m));
    let (ea, eb) = (yade_events(&na), yade_events(&nb));
    let opts = ForceOptions::default();
    let fa = ForceVectors::new(&na, &p.centers, &p.radii, opts).unwrap();
    let fb = ForceVectors::new(&nb, &m.centers, &m.radii, opts).unwrap();
    let mut worst = 0.0f64;
    for (_, k) in DUMPS {
        let a = totals(
            &fa.evaluate(&pore_pressures(&na, &ea, k, 0.0).unwrap())
                .unwrap(),
        );
        let b = totals(
            &fb.evaluate(&pore_pressures(&nb, &eb, k, 0.0).unwrap())
                .unwrap(),
        );
        let scale = max_sphere_force(&a);
        for v in 0..a.len() {
            // walls 0 ↔ 1 swap under x → −x
            let u = match v {
                0 => 1,
                1 => 0,
                _ => v,
            };
            let mirrored = [-b[u][0], b[u][1], b[u][2]];
            let d = norm(sub(a[v], mirrored)) / scale;
            worst = worst.max(d);
        }
    }
    eprintln!("mirror: worst |F − M F'| / max|F| = {worst:.2e}");
    assert!(worst <= 1e-12, "mirror symmetry broken: {worst:e}");
}

#[test]
fn thread_count_does_not_change_a_bit() {
    let p = packing();
    let net = yade_net(&p);
    let ev = yade_events(&net);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let fv =
                    ForceVectors::new(&net, &p.centers, &p.radii, ForceOptions::default()).unwrap();
                let full = fv
                    .evaluate(&pore_pressures(&net, &ev, 80, 0.0).unwrap())
                    .unwrap();
                let mut bits = Vec::new();
                for_each_step(&fv, &net, &ev, 0.0, |_, f| {
                    bits.extend(f.iter().flatten().map(|x| x.to_bits()));
                })
                .unwrap();
                (full, bits)
            })
    };
    let (f1, s1) = run(1);
    let (f3, s3) = run(3);
    assert_eq!(f1, f3);
    assert_eq!(s1, s3);
}

#[test]
fn incremental_steps_equal_full_evaluations() {
    let p = packing();
    let net = yade_net(&p);
    let ev = yade_events(&net);
    assert!(
        ev.trapped_at.iter().any(|x| x.is_finite()),
        "the curve traps"
    );
    let fv = ForceVectors::new(&net, &p.centers, &p.radii, ForceOptions::default()).unwrap();
    let p_n = 120.0; // a non-zero NW pressure exercises the p_n·U term
    let r2max = p.radii.iter().fold(0.0f64, |m, r| m.max(r * r));
    let mut worst = 0.0f64;
    let mut n = 0;
    for_each_step(&fv, &net, &ev, p_n, |k, f| {
        let pr = pore_pressures(&net, &ev, k, p_n).unwrap();
        let full = totals(&fv.evaluate(&pr).unwrap());
        // rounding is relative to the terms p·u ~ |p|·r², not to the (small) net forces
        let scale = pr.iter().fold(0.0f64, |m, x| m.max(x.abs())) * r2max;
        for v in 0..f.len() {
            worst = worst.max(norm(sub(f[v], full[v])) / scale);
        }
        n += 1;
    })
    .unwrap();
    assert_eq!(n, 201);
    eprintln!("incremental vs full: worst |ΔF|/max|F| = {worst:.2e}");
    assert!(worst <= 1e-12, "{worst:e}");
    // the summaries are sums of the same forces
    let sums = mechanics::step_summaries(&fv, &net, &ev, p_n).unwrap();
    assert_eq!(sums.len(), 201);
}

#[test]
fn pressures_follow_the_phases_and_trapping() {
    let p = packing();
    let net = yade_net(&p);
    let ev = yade_events(&net);
    let k = 200;
    let pc = ev.schedule.pc[k];
    let pr = pore_pressures(&net, &ev, k, 10.0).unwrap();
    let mut n_trapped = 0;
    for (c, &x) in pr.iter().enumerate() {
        match net.pore_class[c] {
            PoreClass::NwReservoir => assert_eq!(x, 10.0),
            PoreClass::WReservoir => assert_eq!(x, 10.0 - pc),
            _ => {}
        }
        if ev.trapped_at[c] <= pc {
            assert_eq!(x, 10.0 - ev.trapped_at[c]);
            assert!(ev.trapped_at[c] < pc);
            n_trapped += 1;
        }
    }
    assert!(n_trapped > 0);
    assert!(pore_pressures(&net, &ev, 201, 0.0).is_err());
    assert!(pore_pressures(&net, &ev, 0, f64::NAN).is_err());
}

/// YADE's u(c, v) per cell against ours (FluidArea::Yade).
#[test]
fn force_vectors_match_yades_per_cell() {
    let p = packing();
    let net = yade_net(&p);
    let fv = ForceVectors::new(
        &net,
        &p.centers,
        &p.radii,
        ForceOptions {
            fluid_area: FluidArea::Yade,
            ..Default::default()
        },
    )
    .unwrap();
    let (h, rows) = csv("yade-mech/ufv_N1000.csv");
    let (i_cell, i_v0) = (col(&h, "cell"), col(&h, "v0"));
    let verts: Vec<[u32; 4]> = rows
        .iter()
        .map(|r| [0, 1, 2, 3].map(|k| r[i_v0 + 4 * k].parse().unwrap()))
        .collect();
    let map = cell_map(&net, &verts);
    let fv_net = ForceVectors::new(&net, &p.centers, &p.radii, ForceOptions::default()).unwrap();
    let (mut worst_closure_net, mut n_open) = (0.0f64, 0);
    // worst deviation per number of wall vertices, relative to the cell's largest |u|
    let mut worst = [(0.0f64, 0usize); 4];
    let mut scale_all = 0.0f64;
    for (r, row) in rows.iter().enumerate() {
        let c = map[r];
        let nw = net.pore_vertices[c].iter().filter(|&&v| v < WALLS).count();
        let mut cell_max = 0.0f64;
        let mut dev = 0.0f64;
        for k in 0..4 {
            let v: u32 = row[i_v0 + 4 * k].parse().unwrap();
            let uy: [f64; 3] = [1, 2, 3].map(|i| row[i_v0 + 4 * k + i].parse().unwrap());
            let loc = net.pore_vertices[c].iter().position(|&x| x == v).unwrap();
            cell_max = cell_max.max(norm(uy));
            dev = dev.max(norm(sub(fv.u(c, loc), uy)));
        }
        scale_all = scale_all.max(cell_max);
        let rel = dev / cell_max;
        let cell: usize = row[i_cell].parse().unwrap();
        if rel > worst[nw].0 {
            worst[nw] = (rel, cell);
        }
        // closure Σ_k u(c, v_k): YADE's (columns sum_x..z) against ours in both modes
        let sum_y: [f64; 3] = [0, 1, 2].map(|i| row[col(&h, "sum_x") + i].parse().unwrap());
        let mut sum_o = [0.0; 3];
        let mut sum_n = [0.0; 3];
        for k in 0..4 {
            let (a, b) = (fv.u(c, k), fv_net.u(c, k));
            for i in 0..3 {
                sum_o[i] += a[i];
                sum_n[i] += b[i];
            }
        }
        worst_closure_net = worst_closure_net.max(norm(sum_n));
        if norm(sum_y) > 1e-12 {
            // YADE's non-closing cells: the S0 term of its fluid area, reproduced in Yade mode
            eprintln!(
                "cell {cell}: YADE closure {:.4e}, ours (Yade area) {:.4e}, ours (Network) {:.1e}, |Δu|/max|u| {rel:.1e}",
                norm(sum_y),
                norm(sum_o),
                norm(sum_n)
            );
            assert!(norm(sub(sum_o, sum_y)) <= 1e-3 * norm(sum_y), "cell {cell}");
            n_open += 1;
        }
    }
    eprintln!("per-cell u: worst relative deviation (value, YADE cell) by wall count {worst:?}");
    eprintln!("Network-mode closure: worst |Σ_k u| = {worst_closure_net:.1e} N/Pa");
    // interior cells: same formulas, rounding only; wall cells: plane walls vs huge spheres
    assert!(worst[0].0 <= 1e-11, "interior cells {:?}", worst[0]);
    for w in 1..4 {
        assert!(worst[w].0 <= 2e-5, "cells with {w} walls {:?}", worst[w]);
    }
    assert_eq!(n_open, 4, "YADE lists four non-closing cells");
    assert!(
        worst_closure_net <= 1e-12 * scale_all,
        "{worst_closure_net:e}"
    );
}

/// Forces at the five YADE dumps: (a) YADE's cell pressures on our force vectors, (b) our own
/// drainage states where they equal YADE's.
#[test]
fn forces_match_yade_2023_at_five_pressures() {
    let p = packing();
    let net = yade_net(&p);
    let ev = yade_events(&net);
    let cells = yade_cells();
    let map = cell_map(&net, &cells.verts);
    let fv = ForceVectors::new(
        &net,
        &p.centers,
        &p.radii,
        ForceOptions {
            fluid_area: FluidArea::Yade,
            ..Default::default()
        },
    )
    .unwrap();
    for (d, (x, k)) in DUMPS.iter().enumerate() {
        let yf = yade_forces(x);
        let scale = max_sphere_force(&yf);
        // (a) YADE's pressures
        let mut py = vec![f64::NAN; net.n_pores()];
        for (r, &c) in map.iter().enumerate() {
            py[c] = cells.p[d][r];
        }
        let fa = totals(&fv.evaluate(&py).unwrap());
        // (b) our pressures
        let ours = pore_pressures(&net, &ev, *k, 0.0).unwrap();
        let pc = ev.schedule.pc[*k];
        let same: Vec<bool> = (0..net.n_pores())
            .map(|c| (ours[c] - py[c]).abs() <= 1e-9 * pc)
            .collect();
        let n_diff = same.iter().filter(|s| !**s).count();
        let fb = totals(&fv.evaluate(&ours).unwrap());
        let (mut wa, mut wb, mut ba, mut bb) = (0.0f64, 0.0f64, 0, 0);
        let (mut wi, mut n_cmp) = (0.0f64, 0);
        for v in WALLS as usize..yf.len() {
            let da = norm(sub(fa[v], yf[v])) / scale;
            if da > wa {
                (wa, ba) = (da, v);
            }
            let interior = fv
                .incidences(v)
                .iter()
                .all(|&e| net.pore_walls[e as usize / 4] == 0);
            if interior {
                wi = wi.max(da);
            }
            if fv.incidences(v).iter().all(|&e| same[e as usize / 4]) {
                n_cmp += 1;
                let db = norm(sub(fb[v], yf[v])) / scale;
                if db > wb {
                    (wb, bb) = (db, v);
                }
            }
        }
        let mut wall = 0.0f64;
        for w in 0..6 {
            wall = wall.max(norm(sub(fa[w], yf[w])) / norm(yf[w]));
        }
        eprintln!(
            "p̄c {x}: YADE pressures: worst sphere {wa:.2e} (body {ba}), spheres off the walls \
             {wi:.2e}, walls {wall:.2e}; our states: {n_diff} cells differ, {n_cmp} spheres \
             compared, worst {wb:.2e} (body {bb})"
        );
        // spheres: 1e-6·max|F| (the worst touch a wall: wall-cell geometry differs ~1e-5);
        // spheres whose cells have no wall vertex: the dump's 10 printed digits of the cell
        // pressures (≤ 5e-10 relative) times the cancellation of terms p·u much larger than
        // the net force give ≤ 4.2e-10 (p̄c 10); walls: 1e-3 relative
        assert!(wa <= 1e-6 && wb <= 1e-6, "p̄c {x}: {wa:e} / {wb:e}");
        assert!(wi <= 2e-9, "p̄c {x}: interior spheres {wi:e}");
        assert!(wall <= 1e-3, "p̄c {x}: walls {wall:e}");
        // our drainage reproduces YADE's pore states exactly at these pressures
        assert_eq!(n_diff, 0, "p̄c {x}");
        assert_eq!(n_cmp, 1000);
    }
}

/// The VTK file parsed back: counts, connectivity, exact round trip of centres and forces.
#[test]
fn vtk_has_tetrahedral_pores_spheres_and_force_vectors() {
    let p = packing();
    let net = yade_net(&p);
    let ev = yade_events(&net);
    let fv = ForceVectors::new(&net, &p.centers, &p.radii, ForceOptions::default()).unwrap();
    let k = 80;
    let f = fv
        .evaluate(&pore_pressures(&net, &ev, k, 0.0).unwrap())
        .unwrap();
    let mut buf = Vec::new();
    mechanics::vtk::write_phase_vtk(&mut buf, &net, &p.centers, &p.radii, &ev, k, 0.0, Some(&f))
        .unwrap();
    let text = String::from_utf8(buf).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[0].starts_with("# vtk DataFile"));
    let find = |key: &str| lines.iter().position(|l| l.starts_with(key)).unwrap();
    let ip = find("POINTS ");
    let npts: usize = lines[ip]
        .split_whitespace()
        .nth(1)
        .unwrap()
        .parse()
        .unwrap();
    let pts: Vec<[f64; 3]> = lines[ip + 1..ip + 1 + npts]
        .iter()
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect();
    for (k, c) in p.centers.iter().enumerate() {
        assert_eq!(pts[k], *c);
    }
    let ic = find("CELLS ");
    let ncells: usize = lines[ic]
        .split_whitespace()
        .nth(1)
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(ncells, net.n_pores() + p.len());
    let mut n_wall_pts = 0;
    for (c, l) in lines[ic + 1..ic + 1 + net.n_pores()].iter().enumerate() {
        let v: Vec<usize> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
        assert_eq!(v[0], 4);
        for (i, &q) in v[1..].iter().enumerate() {
            assert!(q < npts);
            let id = net.pore_vertices[c][i];
            if id >= WALLS {
                assert_eq!(q, (id - WALLS) as usize);
            } else {
                // a wall point lies on its wall plane
                let w = id as usize;
                let plane = if w.is_multiple_of(2) {
                    net.bbox.min[w / 2]
                } else {
                    net.bbox.max[w / 2]
                };
                assert_eq!(pts[q][w / 2], plane);
                n_wall_pts += 1;
            }
        }
    }
    assert_eq!(npts, p.len() + n_wall_pts);
    let it = find("CELL_TYPES ");
    assert!(lines[it + 1..it + 1 + net.n_pores()]
        .iter()
        .all(|l| *l == "10"));
    assert!(lines[it + 1 + net.n_pores()..it + 1 + ncells]
        .iter()
        .all(|l| *l == "1"));
    let is = find("SCALARS state");
    let pc = ev.schedule.pc[k];
    for c in 0..net.n_pores() {
        let s: u8 = lines[is + 2 + c].parse().unwrap();
        assert_eq!(s, ev.state(c, pc) as u8);
    }
    let iv = find("VECTORS F ");
    for k in 0..p.len() {
        let v: Vec<f64> = lines[iv + 1 + k]
            .split_whitespace()
            .map(|x| x.parse().unwrap())
            .collect();
        assert_eq!([v[0], v[1], v[2]], f.total(k + WALLS as usize));
    }
}
