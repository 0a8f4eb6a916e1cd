//! Pore network tests: MS-P analytic and YADE cases, wall throats, decomposition of the box
//! (conservation), symmetry, validation — on brute-force reference triangulations of small
//! packings (walls as planes, the R → ∞ limit of YADE's fictitious spheres).

use porestudy::geometry::{Triangulation, NO_CELL, WALLS};
use porestudy::network::cell::power_center;
use porestudy::network::msp::{
    self, apollonius_radius, inscribed_radius, inscribed_radius_wall1, inscribed_radius_wall2,
    msp_radius, SphereThroat, Wall1Throat, Wall2Throat,
};
use porestudy::network::walls::{Vertex, Walls};
use porestudy::network::{
    self, build_from_triangulation, facet::throat_geometry, MspSolver, NetworkOptions,
    NetworkSummary, PoreClass, WallThroat,
};
use porestudy::packing::Aabb;
use rand::{Rng, SeedableRng};

const FIX: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/yade/");

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

// ------------------------------------------------------------------------------------------
// MS-P, interior throats
// ------------------------------------------------------------------------------------------

fn equilateral(side: f64) -> ([f64; 3], [f64; 3], [f64; 3]) {
    (
        [0.0, 0.0, 0.0],
        [side, 0.0, 0.0],
        [0.5 * side, 0.5 * side * 3f64.sqrt(), 0.0],
    )
}

#[test]
fn msp_three_touching_equal_spheres() {
    let (a, b, c) = equilateral(2.0);
    let ri = inscribed_radius(a, 1.0, b, 1.0, c, 1.0);
    assert!((ri - (2.0 / 3f64.sqrt() - 1.0)).abs() < 1e-14, "r_ins {ri}");
    // The table value (7 digits) comes from YADE's bisection (tolerance 1e-6·r_max): the
    // YADE solver reproduces it to the rounding, the exact root lies within the tolerance.
    let yade = msp_radius(a, 1.0, b, 1.0, c, 1.0, MspSolver::YadeBisection);
    assert!((yade - 0.0883407).abs() < 5.1e-8, "{yade}");
    let exact = msp_radius(a, 1.0, b, 1.0, c, 1.0, MspSolver::Brent);
    assert!((exact - yade).abs() <= 0.5e-6 * ri, "{exact}");
    // r*/r_ins ≈ 0.57 (yade-2pfv.md §7 item 4)
    assert!((exact / ri - 0.571).abs() < 1e-3);
    // Scale invariance: r*/R is a pure number.
    let s = 3.7e-4;
    let r1 = msp_radius(a, 1.0, b, 1.0, c, 1.0, MspSolver::Brent);
    let rs = msp_radius(
        [0.0; 3],
        s,
        [2.0 * s, 0.0, 0.0],
        s,
        [s, s * 3f64.sqrt(), 0.0],
        s,
        MspSolver::Brent,
    );
    assert!(rel(rs / s, r1) < 1e-11);
}

#[test]
fn msp_equilateral_spacing_2_2() {
    let (a, b, c) = equilateral(2.2);
    let ri = inscribed_radius(a, 1.0, b, 1.0, c, 1.0);
    assert!((ri - (2.2 / 3f64.sqrt() - 1.0)).abs() < 1e-14);
    assert!((ri - 0.2701706).abs() < 1e-7);
    let yade = msp_radius(a, 1.0, b, 1.0, c, 1.0, MspSolver::YadeBisection);
    assert!((yade - 0.1560932).abs() < 5.1e-8, "{yade}");
    let r = msp_radius(a, 1.0, b, 1.0, c, 1.0, MspSolver::Brent);
    assert!((r - yade).abs() <= 0.5e-6 * ri, "{r}");
}

#[test]
fn msp_asymmetric_case_table() {
    // yade-2pfv.md §2.4 check values.
    let (a, b, c) = ([0.0, 0.0, 0.0], [2.1, 0.0, 0.0], [0.9, 1.9, 0.3]);
    let (ra, rb, rc) = (1.0, 0.8, 1.2);
    let ri = inscribed_radius(a, ra, b, rb, c, rc);
    assert!((ri - 0.2588499).abs() < 1e-7, "{ri}");
    let yade = msp_radius(a, ra, b, rb, c, rc, MspSolver::YadeBisection);
    assert!((yade - 0.1526885).abs() < 5.1e-8, "{yade}");
    let r = msp_radius(a, ra, b, rb, c, rc, MspSolver::Brent);
    assert!((r - yade).abs() <= 0.5e-6 * ri, "{r}");
    // The inscribed circle is tangent to the three circles in the plane.
    let t = SphereThroat::new(a, ra, b, rb, c, rc);
    // ΔF(r_ins) = π r_ins: at r = r_ins the NW region is the inscribed disc (§2.2).
    assert!(rel(t.delta_force(ri), std::f64::consts::PI * ri) < 1e-9);
    // The order of the vertices does not matter.
    for (p, q, s) in [
        ((b, rb), (c, rc), (a, ra)),
        ((c, rc), (a, ra), (b, rb)),
        ((b, rb), (a, ra), (c, rc)),
    ] {
        let r2 = msp_radius(p.0, p.1, q.0, q.1, s.0, s.1, MspSolver::Brent);
        assert!(rel(r2, r) < 1e-11, "{r2} vs {r}");
    }
}

/// Reference: plain bisection run to machine precision.
fn bisect_to_machine<F: Fn(f64) -> f64>(f: F, mut a: f64, mut b: f64) -> f64 {
    let fa = f(a);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        if (f(m) > 0.0) == (fa > 0.0) {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

#[test]
fn msp_brent_converges_to_1e12_on_random_throats() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut n_root = 0;
    for _ in 0..400 {
        let r: [f64; 3] = [
            rng.random_range(0.5..1.5),
            rng.random_range(0.5..1.5),
            rng.random_range(0.5..1.5),
        ];
        let a = [0.0, 0.0, 0.0];
        let b = [r[0] + r[1] + rng.random_range(-0.1..0.4), 0.0, 0.0];
        let c = [
            rng.random_range(0.3..1.8),
            rng.random_range(1.2..2.6),
            rng.random_range(-0.5..0.5),
        ];
        let ri = inscribed_radius(a, r[0], b, r[1], c, r[2]);
        let re = msp_radius(a, r[0], b, r[1], c, r[2], MspSolver::Brent);
        assert!(re.is_finite() && re > 0.0);
        let t = SphereThroat::new(a, r[0], b, r[1], c, r[2]);
        for k in 1..10 {
            let x = ri * k as f64 / 9.0;
            let (f1, f2) = (t.delta_force(x), t.delta_force_fast(x));
            assert!(
                (f1 - f2).abs() <= 1e-11 * (f1.abs() + r[0] + r[1] + r[2]),
                "{f1} vs {f2}"
            );
        }
        let (lo, hi) = (t.r_min(), ri);
        let (flo, fhi) = (t.delta_force(lo), t.delta_force(hi));
        if flo <= 0.0 && fhi >= 0.0 && flo <= fhi {
            n_root += 1;
            let reference = bisect_to_machine(|x| t.delta_force_fast(x), lo, hi);
            // Converged: 1e-12 relative to the machine-precision root, or ΔF at its round-off
            // floor (tiny slit-like roots, where ΔF = L − A_eff/r cancels).
            let noise = 1e-12 * (r[0] + r[1] + r[2]);
            assert!(
                rel(re, reference) < 1e-12 || t.delta_force_fast(re).abs() < noise,
                "brent {re} vs bisection {reference}: ΔF {:e}",
                t.delta_force_fast(re)
            );
            let yade = msp_radius(a, r[0], b, r[1], c, r[2], MspSolver::YadeBisection);
            assert!((yade - reference).abs() <= 1e-6 * ri);
            assert!(re <= ri && re >= lo);
        }
    }
    assert!(n_root > 40, "{n_root}");
}

// ------------------------------------------------------------------------------------------
// YADE MS-P oracle (20 facets of N1000)
// ------------------------------------------------------------------------------------------

struct OracleRow {
    wall_ids: Vec<usize>,
    ids: [u32; 3],
    p: [[f64; 3]; 3],
    r: [f64; 3],
    r_entry_yade: f64,
    r_msp: f64,
    r_ins: f64,
}

fn read_oracle() -> Vec<OracleRow> {
    let text = std::fs::read_to_string(format!("{FIX}msp_oracle_N1000.csv")).unwrap();
    let mut rows = Vec::new();
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let num = |i: usize| f[i].parse::<f64>().unwrap();
        let wall_ids = if f[3].is_empty() {
            vec![]
        } else {
            f[3].split(';').map(|s| s.parse().unwrap()).collect()
        };
        let mut p = [[0.0; 3]; 3];
        let mut r = [0.0; 3];
        let mut ids = [0; 3];
        for k in 0..3 {
            let o = 4 + 5 * k;
            ids[k] = f[o].parse().unwrap();
            p[k] = [num(o + 1), num(o + 2), num(o + 3)];
            r[k] = num(o + 4);
        }
        rows.push(OracleRow {
            wall_ids,
            ids,
            p,
            r,
            r_entry_yade: num(19),
            r_msp: num(20),
            r_ins: num(21),
        });
    }
    rows
}

fn read_packing(name: &str) -> porestudy::packing::Packing {
    porestudy::packing::io::read(std::path::Path::new(&format!("{FIX}{name}"))).unwrap()
}

#[test]
fn msp_oracle_interior_matches_yade() {
    let rows = read_oracle();
    let mut n = 0;
    for o in rows.iter().filter(|o| o.wall_ids.is_empty()) {
        n += 1;
        let [a, b, c] = o.p;
        let [ra, rb, rc] = o.r;
        let ri = inscribed_radius(a, ra, b, rb, c, rc);
        assert!(rel(ri, o.r_ins) < 1e-9, "inscribed {ri} vs {}", o.r_ins);
        let yade = msp_radius(a, ra, b, rb, c, rc, MspSolver::YadeBisection);
        assert!(
            rel(yade, o.r_msp) < 1e-9,
            "yade-bisection {yade} vs {}",
            o.r_msp
        );
        assert!(rel(yade, o.r_entry_yade) < 1e-9);
        // Brent: the exact root, within YADE's own bisection tolerance (1e-6·r_max) of YADE.
        let brent = msp_radius(a, ra, b, rb, c, rc, MspSolver::Brent);
        assert!(
            (brent - o.r_msp).abs() <= 1e-6 * ri,
            "brent {brent} vs {}",
            o.r_msp
        );
    }
    assert_eq!(n, 15);
}

#[test]
fn msp_oracle_wall_throats_match_yade_inscribed() {
    let packing = read_packing("packing_N1000.txt");
    let walls = Walls::new(&packing.bbox);
    let rows = read_oracle();
    let mut n = 0;
    for o in rows.iter().filter(|o| !o.wall_ids.is_empty()) {
        n += 1;
        let v = o.ids.map(|id| {
            if id < WALLS {
                Vertex::Wall(id as usize)
            } else {
                let k = (id - WALLS) as usize;
                Vertex::Sphere(packing.centers[k], packing.radii[k])
            }
        });
        let g = throat_geometry(&v, &walls, WallThroat::Inscribed, MspSolver::Brent);
        // YADE's wall is a sphere of radius R_f = 50000·L_y centred on the box mid-line: at a
        // lateral distance δ from its axis its surface sags by δ²/(2R_f) off the plane, which
        // moves the inscribed circle by up to about that much. Deviation allowed: 1e-5·r plus
        // twice the sag at the facet's spheres (≈ 1e-4 relative here, up to 2e-4 at a corner).
        let mut sag = 0.0;
        for (k, id) in o.ids.iter().enumerate() {
            if *id < WALLS {
                let a = (*id / 2) as usize;
                let rf = o.r[k];
                for m in 0..3 {
                    if o.ids[m] >= WALLS {
                        let d2: f64 = (0..3)
                            .filter(|&x| x != a)
                            .map(|x| (o.p[m][x] - o.p[k][x]).powi(2))
                            .sum();
                        sag += d2 / (2.0 * rf);
                    }
                }
            }
        }
        let dev = (g.entry_radius - o.r_entry_yade).abs();
        assert!(
            dev <= 1e-5 * o.r_entry_yade + 2.0 * sag,
            "{} vs {} (sag {sag:e})",
            g.entry_radius,
            o.r_entry_yade
        );
        assert!(sag / o.r_entry_yade < 1e-3);
        // YADE's own huge-sphere formula on the stored vertices: the same deviation.
        let huge = apollonius_radius(o.p[0], o.r[0], o.p[1], o.r[1], o.p[2], o.r[2]);
        assert!((g.entry_radius - huge).abs() <= 1e-5 * huge + 2.0 * sag);
        let gm = throat_geometry(&v, &walls, WallThroat::Msp, MspSolver::Brent);
        assert!(gm.entry_radius > 0.0 && gm.entry_radius <= g.entry_radius * (1.0 + 1e-12));
    }
    assert_eq!(n, 5);
}

// ------------------------------------------------------------------------------------------
// Wall throats
// ------------------------------------------------------------------------------------------

#[test]
fn wall_inscribed_analytic() {
    // Two touching unit circles on a line: the circle in the cusp has radius 1/4.
    assert!((inscribed_radius_wall1(1.0, 1.0, 1.0, 1.0, 2.0) - 0.25).abs() < 1e-14);
    // A unit circle in a right-angle corner touching both lines: 3 − 2√2.
    assert!((inscribed_radius_wall2(1.0, 1.0, 1.0) - (3.0 - 2.0 * 2f64.sqrt())).abs() < 1e-14);
    // Symmetric in the two walls / the two spheres.
    let a = inscribed_radius_wall1(1.3, 1.0, 1.1, 0.8, 2.2);
    let b = inscribed_radius_wall1(1.1, 0.8, 1.3, 1.0, 2.2);
    assert!(rel(a, b) < 1e-13);
    assert!(
        rel(
            inscribed_radius_wall2(1.3, 1.1, 0.9),
            inscribed_radius_wall2(1.1, 1.3, 0.9)
        ) < 1e-14
    );
}

/// A wall as YADE's huge sphere (radius R_f, surface on the plane y = 0, centre below).
fn huge_wall(x: f64, rf: f64) -> ([f64; 3], f64) {
    ([x, -rf, 0.0], rf)
}

#[test]
fn wall_throats_are_the_limit_of_huge_spheres() {
    // Inscribed circle: YADE's Apollonius formula with R_f = 1e6 is accurate; MS-P with a
    // huge sphere is not (its sector ½R_f²θ_W cancels the triangle area, and acos near 1
    // loses half the digits), so the straight-wall MS-P is compared with R_f = 1e3, where the
    // sphere's sag ~ d²/(8R_f) ≈ 6e-4 dominates, and must converge as R_f grows.
    let rf = 1e6;
    let rf_msp = [1e2, 1e3];
    let cases = [
        (1.3, 1.0, 1.1, 0.8, 2.2),
        (1.0, 1.0, 1.0, 1.0, 2.0),
        (1.6, 1.2, 0.9, 0.85, 2.4),
    ];
    for (hp, rp, hq, rq, d) in cases {
        let p = [0.0, hp, 0.0];
        let q = [d, hq, 0.0];
        let (w, rw) = huge_wall(0.5 * d, rf);
        // inscribed
        let exact = inscribed_radius_wall1(hp, rp, hq, rq, d);
        let yade = apollonius_radius(p, rp, q, rq, w, rw);
        assert!(rel(exact, yade) < 1e-5, "{exact} vs {yade}");
        // MS-P with a straight wall edge vs MS-P with the huge sphere
        let t = Wall1Throat::new(hp, rp, hq, rq, d);
        assert!(rel(t.delta_force(exact), std::f64::consts::PI * exact) < 1e-9);
        let m_exact = msp::wall1_radius(hp, rp, hq, rq, d, WallThroat::Msp, MspSolver::Brent);
        let errs = rf_msp.map(|rf| {
            let (w, rw) = huge_wall(0.5 * d, rf);
            rel(m_exact, msp_radius(p, rp, q, rq, w, rw, MspSolver::Brent))
        });
        assert!(
            errs[1] < 3e-3 && errs[1] < 0.3 * errs[0],
            "{m_exact}: {errs:?}"
        );
        let _ = rw;
        assert!(m_exact < exact);
    }
    // Two walls (corner): the sphere at (h1, h2) from the edge.
    for (h1, h2, rs) in [(1.0, 1.0, 1.0), (1.3, 1.1, 0.9), (1.05, 1.6, 1.0)] {
        let exact = inscribed_radius_wall2(h1, h2, rs);
        let s = [h1, h2, 0.0];
        let w1 = ([-rf, 0.5 * h2, 0.0], rf);
        let w2 = ([0.5 * h1, -rf, 0.0], rf);
        let yade = apollonius_radius(s, rs, w1.0, w1.1, w2.0, w2.1);
        assert!(rel(exact, yade) < 1e-5, "{exact} vs {yade}");
        let t = Wall2Throat::new(h1, h2, rs);
        assert!(rel(t.delta_force(exact), std::f64::consts::PI * exact) < 1e-9);
        let m_exact = msp::wall2_radius(h1, h2, rs, WallThroat::Msp, MspSolver::Brent);
        let errs = rf_msp.map(|rf| {
            let w1 = [-rf, 0.5 * h2, 0.0];
            let w2 = [0.5 * h1, -rf, 0.0];
            rel(m_exact, msp_radius(s, rs, w1, rf, w2, rf, MspSolver::Brent))
        });
        assert!(
            errs[1] < 3e-3 && errs[1] < 0.3 * errs[0],
            "{m_exact}: {errs:?}"
        );
        assert!(m_exact < exact);
    }
}

// ------------------------------------------------------------------------------------------
// Brute-force reference triangulation (small inputs): all 4-subsets of {6 walls + spheres}
// whose power centre (on the planes of its walls) is inside the box and has minimal power.
// ------------------------------------------------------------------------------------------

fn brute_triangulation(centers: &[[f64; 3]], radii: &[f64], bbox: &Aabb) -> Triangulation {
    let walls = Walls::new(bbox);
    let nv = centers.len() + 6;
    let mut cells = Vec::new();
    let power = |x: [f64; 3], k: usize| {
        let d = [
            x[0] - centers[k][0],
            x[1] - centers[k][1],
            x[2] - centers[k][2],
        ];
        d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - radii[k] * radii[k]
    };
    for a in 0..nv {
        for b in a + 1..nv {
            for c in b + 1..nv {
                for d in c + 1..nv {
                    let ids = [a, b, c, d];
                    let wk: Vec<usize> = ids.iter().copied().filter(|&v| v < 6).collect();
                    let sk: Vec<usize> = ids
                        .iter()
                        .copied()
                        .filter(|&v| v >= 6)
                        .map(|v| v - 6)
                        .collect();
                    if sk.is_empty() {
                        continue;
                    }
                    let sp: Vec<([f64; 3], f64)> =
                        sk.iter().map(|&k| (centers[k], radii[k])).collect();
                    let Some(x) = power_center(&sp, &wk, &walls) else {
                        continue;
                    };
                    let pw = power(x, sk[0]);
                    let inside = (0..6)
                        .filter(|k| !wk.contains(k))
                        .all(|k| walls.height(k, x) > 0.0);
                    let empty = (0..centers.len())
                        .filter(|k| !sk.contains(k))
                        .all(|k| power(x, k) > pw);
                    if inside && empty {
                        cells.push(ids.map(|v| v as u32));
                    }
                }
            }
        }
    }
    let neighbors = neighbours(&cells);
    Triangulation {
        cells,
        neighbors,
        ..Default::default()
    }
}

fn neighbours(cells: &[[u32; 4]]) -> Vec<[u32; 4]> {
    use std::collections::HashMap;
    let mut map: HashMap<[u32; 3], Vec<(usize, usize)>> = HashMap::new();
    for (c, cell) in cells.iter().enumerate() {
        for j in 0..4 {
            let mut f: Vec<u32> = (0..4).filter(|&i| i != j).map(|i| cell[i]).collect();
            f.sort_unstable();
            map.entry([f[0], f[1], f[2]]).or_default().push((c, j));
        }
    }
    let mut nb = vec![[NO_CELL; 4]; cells.len()];
    for v in map.values() {
        assert!(v.len() <= 2, "facet shared by {} cells", v.len());
        if v.len() == 2 {
            nb[v[0].0][v[0].1] = v[1].0 as u32;
            nb[v[1].0][v[1].1] = v[0].0 as u32;
        }
    }
    nb
}

/// Jittered-lattice poly-disperse packing in the box [0, L]³ (spheres not touching walls).
fn small_packing(n_side: usize, seed: u64) -> (Vec<[f64; 3]>, Vec<f64>, Aabb) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let h = 1.0;
    let l = n_side as f64 * h;
    let mut c = Vec::new();
    let mut r = Vec::new();
    for i in 0..n_side {
        for j in 0..n_side {
            for k in 0..n_side {
                let j3 = |rng: &mut rand_chacha::ChaCha8Rng| rng.random_range(-0.15..0.15);
                c.push([
                    (i as f64 + 0.5 + j3(&mut rng)) * h,
                    (j as f64 + 0.5 + j3(&mut rng)) * h,
                    (k as f64 + 0.5 + j3(&mut rng)) * h,
                ]);
                r.push(rng.random_range(0.25..0.34) * h);
            }
        }
    }
    (c, r, Aabb::new([0.0; 3], [l; 3]))
}

fn sphere_volume_sum(r: &[f64]) -> f64 {
    r.iter()
        .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r * r * r)
        .sum()
}

#[test]
fn one_sphere_box_is_eight_corner_boxes() {
    let c = vec![[0.3, 0.45, 0.6]];
    let r = vec![0.2];
    let bbox = Aabb::new([0.0; 3], [1.0, 1.1, 1.2]);
    let tri = brute_triangulation(&c, &r, &bbox);
    assert_eq!(tri.cells.len(), 8);
    let net = build_from_triangulation(&c, &r, &bbox, &tri, &NetworkOptions::default()).unwrap();
    assert_eq!(net.n_throats(), 12);
    assert!(rel(net.total_volume(), bbox.volume()) < 1e-14);
    let solid: f64 = (0..8)
        .map(|p| net.pore_total_volume[p] - net.pore_volume[p])
        .sum();
    assert!(rel(solid, sphere_volume_sum(&r)) < 1e-14);
    for p in 0..8 {
        // every cell touches one x, one y, one z wall: its power centre is the box corner
        let v = net.pore_center[p];
        for (a, x) in v.iter().enumerate() {
            assert!(*x == bbox.min[a] || *x == bbox.max[a]);
        }
    }
    network::validate(&net).unwrap();
}

#[test]
fn small_packings_tile_the_box_and_conserve_solid() {
    for seed in 0..3 {
        let (c, r, bbox) = small_packing(2, seed);
        let tri = brute_triangulation(&c, &r, &bbox);
        let net =
            build_from_triangulation(&c, &r, &bbox, &tri, &NetworkOptions::default()).unwrap();
        // Σ (void + solid) over all cells = box volume (plane formulas of every cell type).
        assert!(
            rel(net.total_volume(), bbox.volume()) < 1e-12,
            "seed {seed}: {} vs {}",
            net.total_volume(),
            bbox.volume()
        );
        // Spheres fully inside the box: Σ sectors = Σ sphere volumes (solid angles sum to 4π).
        let solid = net.total_volume() - net.void_volume();
        assert!(rel(solid, sphere_volume_sum(&r)) < 1e-12);
        // every wall-cell type occurs
        let mut nwalls = [0usize; 4];
        for w in &net.pore_walls {
            nwalls[w.count_ones() as usize] += 1;
        }
        assert!(nwalls.iter().all(|&k| k > 0), "{nwalls:?}");
        // a closed surface: every facet is shared (hull facets are all-wall facets only)
        for p in 0..net.n_pores() {
            for j in 0..4 {
                if net.pore_throats[p][j] == network::NO_THROAT {
                    let nw = (0..4)
                        .filter(|&i| i != j && net.pore_vertices[p][i] < 6)
                        .count();
                    assert_eq!(nw, 3);
                }
            }
        }
        network::validate(&net).unwrap();
        let s = NetworkSummary::new(&net);
        assert_eq!(s.pores_by_class.iter().sum::<usize>(), net.n_pores());
        assert!(s.porosity > 0.0 && s.porosity < 1.0);
        let text = format!("{s}");
        assert!(text.contains("pores"));
    }
}

#[test]
fn larger_packing_is_valid_and_bounded() {
    let (c, r, bbox) = small_packing(3, 11);
    let tri = brute_triangulation(&c, &r, &bbox);
    for wt in [WallThroat::Inscribed, WallThroat::Msp] {
        let opts = NetworkOptions {
            wall_throat: wt,
            ..Default::default()
        };
        let net = build_from_triangulation(&c, &r, &bbox, &tri, &opts).unwrap();
        assert!(rel(net.total_volume(), bbox.volume()) < 1e-12);
        network::validate(&net).unwrap();
        // entry radii within [0, r_inscribed], r_inscribed below the largest sphere radius scale
        let rmax = r.iter().cloned().fold(0.0, f64::max);
        for t in 0..net.n_throats() {
            let re = net.throat_entry_radius[t];
            assert!(
                re.is_finite() && re >= 0.0 && re <= net.throat_inscribed_radius[t] * (1.0 + 1e-12)
            );
            assert!(net.throat_inscribed_radius[t] < 2.0 * rmax);
        }
        // classes match wall masks
        for p in 0..net.n_pores() {
            let w = net.pore_walls[p];
            let expect = if w & 8 != 0 {
                PoreClass::NwReservoir
            } else if w & 4 != 0 {
                PoreClass::WReservoir
            } else if w != 0 {
                PoreClass::Side
            } else {
                PoreClass::Interior
            };
            assert_eq!(net.pore_class[p], expect);
        }
        // edges: each interior sphere-sphere edge is surrounded by ≥ 3 pores
        for e in 0..net.n_edges() {
            let [a, b] = net.edge_vertices[e];
            if a >= WALLS && b >= WALLS {
                assert!(net.edge_pores(e).len() >= 3);
            }
        }
    }
}

#[test]
fn mirrored_packing_gives_mirrored_network() {
    let (c, r, bbox) = small_packing(2, 5);
    let l = bbox.max[0];
    // mirror x → L − x: walls 0 and 1 swap
    let cm: Vec<[f64; 3]> = c.iter().map(|p| [l - p[0], p[1], p[2]]).collect();
    let t1 = brute_triangulation(&c, &r, &bbox);
    let t2 = brute_triangulation(&cm, &r, &bbox);
    let opts = NetworkOptions {
        wall_throat: WallThroat::Msp,
        ..Default::default()
    };
    let n1 = build_from_triangulation(&c, &r, &bbox, &t1, &opts).unwrap();
    let n2 = build_from_triangulation(&cm, &r, &bbox, &t2, &opts).unwrap();
    assert_eq!(n1.n_pores(), n2.n_pores());
    assert_eq!(n1.n_throats(), n2.n_throats());
    let swap = |v: u32| match v {
        0 => 1,
        1 => 0,
        v => v,
    };
    let key = |v: [u32; 4]| {
        let mut k = v.map(swap);
        k.sort_unstable();
        k
    };
    let key2 = |v: [u32; 4]| {
        let mut k = v;
        k.sort_unstable();
        k
    };
    use std::collections::HashMap;
    let m2: HashMap<[u32; 4], usize> = (0..n2.n_pores())
        .map(|p| (key2(n2.pore_vertices[p]), p))
        .collect();
    for p in 0..n1.n_pores() {
        let q = m2[&key(n1.pore_vertices[p])];
        assert!(rel(n1.pore_volume[p], n2.pore_volume[q]) < 1e-11);
        assert!(rel(n1.pore_total_volume[p], n2.pore_total_volume[q]) < 1e-11);
        assert!((n1.pore_center[p][0] - (l - n2.pore_center[q][0])).abs() < 1e-12);
    }
    let tkey = |v: [u32; 3], f: &dyn Fn(u32) -> u32| {
        let mut k = v.map(f);
        k.sort_unstable();
        k
    };
    let mt2: HashMap<[u32; 3], usize> = (0..n2.n_throats())
        .map(|t| (tkey(n2.throat_vertices[t], &|v| v), t))
        .collect();
    for t in 0..n1.n_throats() {
        let u = mt2[&tkey(n1.throat_vertices[t], &swap)];
        assert!(rel(n1.throat_entry_radius[t], n2.throat_entry_radius[u]) < 1e-9);
        assert!(
            (n1.throat_area[t] - n2.throat_area[u]).abs() <= 1e-12 * n1.throat_area[t].max(1e-300)
        );
    }
}

#[test]
fn results_do_not_depend_on_thread_count() {
    let (c, r, bbox) = small_packing(3, 3);
    let tri = brute_triangulation(&c, &r, &bbox);
    let opts = NetworkOptions::default();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| build_from_triangulation(&c, &r, &bbox, &tri, &opts).unwrap())
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(
        a.pore_volume
            .iter()
            .map(|x| x.to_bits())
            .collect::<Vec<_>>(),
        b.pore_volume
            .iter()
            .map(|x| x.to_bits())
            .collect::<Vec<_>>()
    );
    assert_eq!(
        a.throat_entry_radius
            .iter()
            .map(|x| x.to_bits())
            .collect::<Vec<_>>(),
        b.throat_entry_radius
            .iter()
            .map(|x| x.to_bits())
            .collect::<Vec<_>>()
    );
    assert_eq!(a.edge_pores, b.edge_pores);
}

#[test]
fn validate_catches_broken_networks() {
    let (c, r, bbox) = small_packing(2, 1);
    let tri = brute_triangulation(&c, &r, &bbox);
    let net = build_from_triangulation(&c, &r, &bbox, &tri, &NetworkOptions::default()).unwrap();
    network::validate(&net).unwrap();
    let mut bad = net.clone();
    bad.pore_total_volume[0] *= 1.5;
    assert!(network::violations(&bad)
        .iter()
        .any(|v| v.contains("box volume")));
    let mut bad = net.clone();
    bad.pore_volume[1] = f64::NAN;
    assert!(network::validate(&bad).is_err());
    let mut bad = net.clone();
    bad.throat_entry_radius[0] = 2.0 * bad.throat_inscribed_radius[0] + 1.0;
    assert!(network::violations(&bad)
        .iter()
        .any(|v| v.contains("entry radius")));
    let mut bad = net.clone();
    let other = (0..net.n_pores())
        .find(|&p| !net.pore_throats[p].contains(&0))
        .unwrap();
    bad.throat_pores[0][1] = other as u32;
    assert!(network::violations(&bad)
        .iter()
        .any(|v| v.contains("throat 0")));
    let mut bad = net;
    bad.pore_class[0] = PoreClass::NwReservoir;
    bad.pore_walls[0] = 0;
    assert!(network::validate(&bad).is_err());
}

#[test]
fn bad_inputs_are_errors() {
    let (c, r, bbox) = small_packing(2, 1);
    let tri = brute_triangulation(&c, &r, &bbox);
    let opts = NetworkOptions::default();
    let mut t2 = tri.clone();
    t2.cells[0][0] = 1000;
    assert!(build_from_triangulation(&c, &r, &bbox, &t2, &opts).is_err());
    let mut t3 = tri.clone();
    let nb = t3.neighbors[0].iter().position(|&x| x != NO_CELL).unwrap();
    t3.neighbors[0][nb] = 0;
    assert!(build_from_triangulation(&c, &r, &bbox, &t3, &opts).is_err());
    let mut r2 = r.clone();
    r2[0] = -1.0;
    assert!(build_from_triangulation(&c, &r2, &bbox, &tri, &opts).is_err());
    let flat = Aabb::new([0.0; 3], [1.0, 0.0, 1.0]);
    assert!(build_from_triangulation(&c, &r, &flat, &tri, &opts).is_err());
}

#[test]
fn throat_numbering_is_consistent_and_corrupt_triangulations_are_rejected() {
    let (c, r, bbox) = small_packing(3, 5);
    let tri = brute_triangulation(&c, &r, &bbox);
    let opts = NetworkOptions::default();
    let net = build_from_triangulation(&c, &r, &bbox, &tri, &opts).unwrap();
    // Every shared facet is one throat, numbered from the lower cell in (cell, facet) order.
    let shared: usize = tri
        .neighbors
        .iter()
        .flatten()
        .filter(|&&n| n != NO_CELL)
        .count();
    assert_eq!(2 * net.n_throats(), shared);
    let mut expected = 0u32;
    for (p, ids) in net.pore_throats.iter().enumerate() {
        for (j, &t) in ids.iter().enumerate() {
            let nb = tri.neighbors[p][j];
            if nb == NO_CELL {
                assert_eq!(t, network::NO_THROAT);
                continue;
            }
            let [a, b] = net.throat_pores[t as usize];
            assert_eq!(
                [a, b],
                [p.min(nb as usize) as u32, p.max(nb as usize) as u32]
            );
            if (nb as usize) > p {
                assert_eq!(t, expected);
                expected += 1;
            }
            let mut fv: Vec<u32> = (0..4)
                .filter(|&i| i != j)
                .map(|i| tri.cells[p][i])
                .collect();
            let mut tv = net.throat_vertices[t as usize].to_vec();
            fv.sort_unstable();
            tv.sort_unstable();
            assert_eq!(fv, tv);
        }
    }
    let err = |t: &Triangulation| {
        build_from_triangulation(&c, &r, &bbox, t, &opts)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default()
    };
    // (a) a one-sided neighbour link
    let (p, j) = (0..tri.cells.len())
        .flat_map(|p| (0..4).map(move |j| (p, j)))
        .find(|&(p, j)| tri.neighbors[p][j] != NO_CELL)
        .unwrap();
    let q = tri.neighbors[p][j] as usize;
    let far = (0..tri.cells.len())
        .find(|&x| x != p && x != q && !tri.neighbors[p].contains(&(x as u32)))
        .unwrap();
    let mut t1 = tri.clone();
    t1.neighbors[p][j] = far as u32;
    assert!(
        err(&t1).contains("mutual") || err(&t1).contains("share"),
        "{}",
        err(&t1)
    );
    // (b) mutual neighbours that do not share the facet's vertices
    let mut t2 = tri.clone();
    let k = (0..4).find(|&i| i != j).unwrap();
    t2.cells[p][k] = (0..(WALLS + c.len() as u32))
        .find(|v| !tri.cells[p].contains(v) && !tri.cells[q].contains(v))
        .unwrap();
    assert!(err(&t2).contains("share"), "{}", err(&t2));
    // (c) the same neighbour across two facets
    let mut t3 = tri.clone();
    let j2 = (0..4).find(|&i| i != j).unwrap();
    t3.neighbors[p][j2] = q as u32;
    assert!(!err(&t3).is_empty());
}

#[test]
fn brent_needs_few_evaluations() {
    // Cost guard: Brent from the [r_min, r_max] bracket converges in a handful of ΔF calls.
    let packing = read_packing("packing_N1000.txt");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let (mut calls, mut solves) = (0usize, 0usize);
    for _ in 0..300 {
        let k = rng.random_range(0..packing.len());
        // three nearest neighbours of k make a throat-like triangle
        let c = packing.centers[k];
        let mut d: Vec<(f64, usize)> = (0..packing.len())
            .filter(|&j| j != k)
            .map(|j| {
                let p = packing.centers[j];
                (
                    (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2),
                    j,
                )
            })
            .collect();
        d.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (i, j) = (d[0].1, d[1].1);
        let (pa, pb, pc) = (c, packing.centers[i], packing.centers[j]);
        let (ra, rb, rc) = (packing.radii[k], packing.radii[i], packing.radii[j]);
        let t = SphereThroat::new(pa, ra, pb, rb, pc, rc);
        let ri = inscribed_radius(pa, ra, pb, rb, pc, rc);
        let n = std::cell::Cell::new(0usize);
        let r = msp::solve_balance(
            |x| {
                n.set(n.get() + 1);
                t.delta_force_fast(x)
            },
            t.r_min(),
            ri,
            MspSolver::Brent,
        );
        assert!(r > 0.0);
        calls += n.get();
        solves += 1;
    }
    let mean = calls as f64 / solves as f64;
    eprintln!("mean ΔF evaluations per throat: {mean}");
    // 3.3 with Brent on r·ΔF (both bounds included); 4.8 before, on ΔF itself.
    assert!(mean < 4.0, "{mean}");
}

#[test]
fn csv_writers_write_one_line_per_row() {
    let (c, r, bbox) = small_packing(2, 2);
    let tri = brute_triangulation(&c, &r, &bbox);
    let net = build_from_triangulation(&c, &r, &bbox, &tri, &NetworkOptions::default()).unwrap();
    for (buf, n) in [
        {
            let mut b = Vec::new();
            network::csv::write_pores(&net, &mut b).unwrap();
            (b, net.n_pores())
        },
        {
            let mut b = Vec::new();
            network::csv::write_throats(&net, &mut b).unwrap();
            (b, net.n_throats())
        },
    ] {
        let text = String::from_utf8(buf).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), n + 1);
        let ncol = lines[0].split(',').count();
        assert!(lines.iter().all(|l| l.split(',').count() == ncol));
        // the volume / radius columns parse back to the stored values
        let hdr: Vec<&str> = lines[0].split(',').collect();
        let col = hdr
            .iter()
            .position(|h| *h == "void_volume" || *h == "entry_radius")
            .unwrap();
        let v: f64 = lines[1].split(',').nth(col).unwrap().parse().unwrap();
        let want = if hdr[0] == "pore" {
            net.pore_volume[0]
        } else {
            net.throat_entry_radius[0]
        };
        assert_eq!(v, want);
    }
}
