//! Regular triangulation of spheres + walls: structural invariants, brute-force reference,
//! degenerate lattices, hidden spheres, and agreement with YADE's CGAL triangulation.

use porestudy::geometry::predicates::{exact_in_conflict, height};
use porestudy::geometry::{triangulate, wall_vertices, Triangulation, NO_CELL, WALLS};
use porestudy::packing::Aabb;
use std::collections::{BTreeSet, HashMap, HashSet};

fn vertex_data(centers: &[[f64; 3]], radii: &[f64], walls: &Aabb) -> (Vec<[f64; 3]>, Vec<f64>) {
    let mut pts = Vec::new();
    let mut h = Vec::new();
    for (c, w) in wall_vertices(walls) {
        pts.push(c);
        h.push(height(&c, w));
    }
    for (c, r) in centers.iter().zip(radii) {
        pts.push(*c);
        h.push(height(c, r * r));
    }
    (pts, h)
}

fn facet(t: &[u32; 4], i: usize) -> [u32; 3] {
    let mut f = [0; 3];
    let mut k = 0;
    for (m, &v) in t.iter().enumerate() {
        if m != i {
            f[k] = v;
            k += 1;
        }
    }
    f.sort_unstable();
    f
}

fn sorted(t: &[u32; 4]) -> [u32; 4] {
    let mut s = *t;
    s.sort_unstable();
    s
}

/// Checks every invariant of the contract on the exact predicates. Returns the number of cells.
fn check(tri: &Triangulation, centers: &[[f64; 3]], radii: &[f64], walls: &Aabb) -> usize {
    let (pts, h) = vertex_data(centers, radii, walls);
    let nc = tri.cells.len();
    assert_eq!(tri.neighbors.len(), nc);
    // Orientation (exact), including the omitted wall cells.
    let all: Vec<[u32; 4]> = tri.cells.iter().chain(&tri.wall_cells).copied().collect();
    for t in &all {
        let o = geogram_predicates::orient_3d(
            &pts[t[0] as usize],
            &pts[t[1] as usize],
            &pts[t[2] as usize],
            &pts[t[3] as usize],
        );
        assert_eq!(
            o,
            geogram_predicates::Sign::Positive,
            "cell {t:?} not positively oriented"
        );
    }
    for t in &tri.wall_cells {
        assert!(t.iter().all(|&v| v < WALLS));
    }
    for t in &tri.cells {
        assert!(t.iter().any(|&v| v >= WALLS), "all-wall cell in output");
    }
    // Mutual neighbours sharing the facet; NO_CELL only on all-wall facets.
    for (c, t) in tri.cells.iter().enumerate() {
        for i in 0..4 {
            let n = tri.neighbors[c][i];
            if n == NO_CELL {
                assert!(
                    facet(t, i).iter().all(|&v| v < WALLS),
                    "open facet with a sphere"
                );
                continue;
            }
            let nb = tri.neighbors[n as usize];
            let j = (0..4)
                .find(|&j| nb[j] == c as u32)
                .expect("neighbour not mutual");
            assert_eq!(facet(t, i), facet(&tri.cells[n as usize], j));
        }
    }
    // Full facet map (with wall cells): each facet in ≤ 2 cells; hull = the 8 octahedron faces.
    let mut fmap: HashMap<[u32; 3], Vec<(usize, u32)>> = HashMap::new();
    for (c, t) in all.iter().enumerate() {
        for i in 0..4 {
            fmap.entry(facet(t, i)).or_default().push((c, t[i]));
        }
    }
    let mut hull = 0;
    for (f, cs) in &fmap {
        assert!(cs.len() <= 2, "facet {f:?} in {} cells", cs.len());
        if cs.len() == 1 {
            hull += 1;
            assert!(f.iter().all(|&v| v < WALLS));
        } else {
            // Local regularity, both ways, with the exact SoS power test.
            for (a, b) in [(0, 1), (1, 0)] {
                let (ca, _) = cs[a];
                let (_, opp) = cs[b];
                assert!(
                    !exact_in_conflict(&pts, &h, all[ca], opp),
                    "facet {f:?} not locally regular: {opp} in conflict with {:?}",
                    all[ca]
                );
            }
        }
    }
    assert_eq!(hull, 8, "hull must be the wall octahedron");
    // Euler relation of a triangulated 3-ball: V − E + F − C = 1 (all cells incl. wall cells).
    let mut verts = HashSet::new();
    let mut edges = HashSet::new();
    for t in &all {
        for a in 0..4 {
            verts.insert(t[a]);
            for b in a + 1..4 {
                edges.insert((t[a].min(t[b]), t[a].max(t[b])));
            }
        }
    }
    let euler = verts.len() as i64 - edges.len() as i64 + fmap.len() as i64 - all.len() as i64;
    assert_eq!(euler, 1, "Euler characteristic");
    // Hidden ⟺ not a vertex.
    let hidden: HashSet<u32> = tri.hidden.iter().copied().collect();
    for v in 0..pts.len() as u32 {
        assert_ne!(
            verts.contains(&v),
            hidden.contains(&v),
            "vertex {v}: hidden flag"
        );
    }
    nc
}

/// All 4-subsets whose (SoS-perturbed) power sphere is empty: the regular triangulation.
fn brute_force(centers: &[[f64; 3]], radii: &[f64], walls: &Aabb) -> BTreeSet<[u32; 4]> {
    let (pts, h) = vertex_data(centers, radii, walls);
    let n = pts.len() as u32;
    let mut out = BTreeSet::new();
    for a in 0..n {
        for b in a + 1..n {
            for c in b + 1..n {
                for d in c + 1..n {
                    let mut t = [a, b, c, d];
                    let o = geogram_predicates::orient_3d(
                        &pts[a as usize],
                        &pts[b as usize],
                        &pts[c as usize],
                        &pts[d as usize],
                    );
                    if o == geogram_predicates::Sign::Zero {
                        continue;
                    }
                    if o == geogram_predicates::Sign::Negative {
                        t.swap(0, 1);
                    }
                    if (0..n)
                        .filter(|e| !t.contains(e))
                        .all(|e| !exact_in_conflict(&pts, &h, t, e))
                    {
                        out.insert([a, b, c, d]);
                    }
                }
            }
        }
    }
    out
}

fn full_set(tri: &Triangulation) -> BTreeSet<[u32; 4]> {
    tri.cells
        .iter()
        .chain(&tri.wall_cells)
        .map(sorted)
        .collect()
}

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64) / ((1u64 << 53) as f64)
    }
}

fn unit_box() -> Aabb {
    Aabb::new([0.0; 3], [1.0; 3])
}

#[test]
fn random_small_sets_match_brute_force() {
    let mut rng = Lcg(42);
    for case in 0..12 {
        let n = 1 + case % 10;
        let walls = Aabb::new([0.0, 0.0, 0.0], [1.0, 1.3 + 0.1 * case as f64, 0.8]);
        let mut c = Vec::new();
        let mut r = Vec::new();
        for _ in 0..n {
            c.push([
                rng.next() * 1.0,
                rng.next() * walls.max[1],
                rng.next() * 0.8,
            ]);
            r.push(0.02 + 0.3 * rng.next());
        }
        let tri = triangulate(&c, &r, &walls).unwrap();
        check(&tri, &c, &r, &walls);
        assert_eq!(full_set(&tri), brute_force(&c, &r, &walls), "case {case}");
    }
}

#[test]
fn hidden_spheres_small_inside_big_match_brute_force() {
    // Three big spheres and small ones inside them or in their power cells.
    let walls = unit_box();
    let c = vec![
        [0.3, 0.3, 0.3],
        [0.31, 0.305, 0.3], // inside the first, near its centre: hidden
        [0.7, 0.6, 0.5],
        [0.5, 0.45, 0.4], // small, between big neighbours: keeps a (small) power cell
        [0.3, 0.7, 0.7],
        [0.69, 0.6, 0.5], // inside the second, near its centre: hidden
        [0.8, 0.2, 0.8],
        [0.1, 0.9, 0.1],
    ];
    let r = vec![0.25, 0.02, 0.25, 0.01, 0.25, 0.03, 0.1, 0.1];
    let tri = triangulate(&c, &r, &walls).unwrap();
    check(&tri, &c, &r, &walls);
    assert_eq!(full_set(&tri), brute_force(&c, &r, &walls));
    // For a sphere at offset δ from the centre of a bigger one, pow_big − pow_small < 0 within
    // (R² − r² + δ²)/(2δ) ≥ 2.8 of the centre along δ: the whole box, so it is hidden.
    assert_eq!(tri.hidden, vec![WALLS + 1, WALLS + 5]);
}

#[test]
fn many_hidden_spheres_some_removed_after_insertion() {
    // 40 big spheres on a jittered grid, each with 3 tiny spheres within 0.0087 of its centre:
    // pow_big < pow_tiny within (R² − r²)/(2δ) > 0.57 of the centre, beyond the big sphere's
    // power cell, so every tiny one ends hidden, whatever the insertion order (some are inserted
    // first and removed when their big sphere arrives).
    let walls = unit_box();
    let mut rng = Lcg(7);
    let mut c = Vec::new();
    let mut r = Vec::new();
    let mut tiny = Vec::new();
    for i in 0..4 {
        for j in 0..5 {
            for k in 0..2 {
                let p = [
                    0.125 + 0.25 * i as f64 + 0.02 * rng.next(),
                    0.1 + 0.2 * j as f64 + 0.02 * rng.next(),
                    0.25 + 0.5 * k as f64 + 0.02 * rng.next(),
                ];
                c.push(p);
                r.push(0.1);
                for _ in 0..3 {
                    tiny.push(c.len() as u32 + WALLS);
                    c.push([
                        p[0] + 0.01 * (rng.next() - 0.5),
                        p[1] + 0.01 * (rng.next() - 0.5),
                        p[2] + 0.01 * (rng.next() - 0.5),
                    ]);
                    r.push(0.01);
                }
            }
        }
    }
    let tri = triangulate(&c, &r, &walls).unwrap();
    check(&tri, &c, &r, &walls);
    assert_eq!(tri.hidden, tiny);
    assert!(
        tri.stats.removed > 0,
        "no vertex was removed after insertion"
    );
}

fn cubic_lattice(m: usize, a: f64) -> (Vec<[f64; 3]>, Vec<f64>, Aabb) {
    let mut c = Vec::new();
    for i in 0..m {
        for j in 0..m {
            for k in 0..m {
                c.push([
                    a * (i as f64 + 0.5),
                    a * (j as f64 + 0.5),
                    a * (k as f64 + 0.5),
                ]);
            }
        }
    }
    let r = vec![a / 2.0; c.len()];
    let l = a * m as f64;
    (c, r, Aabb::new([0.0; 3], [l; 3]))
}

#[test]
fn simple_cubic_lattice_touching_walls() {
    // Touching equal spheres, every one tangent to its neighbours, the outer ones to the walls:
    // every cube of 8 centres is co-spherical, every wall-sphere configuration symmetric.
    let (c, r, walls) = cubic_lattice(5, 1e-3);
    let tri = triangulate(&c, &r, &walls).unwrap();
    check(&tri, &c, &r, &walls);
    assert!(tri.hidden.is_empty());
    assert!(
        tri.stats.power_exact > 0,
        "the lattice must exercise the exact path"
    );
    // Small lattice against brute force.
    let (c, r, walls) = cubic_lattice(2, 1.0);
    let tri = triangulate(&c, &r, &walls).unwrap();
    check(&tri, &c, &r, &walls);
    assert_eq!(full_set(&tri), brute_force(&c, &r, &walls));
}

#[test]
fn fcc_lattice() {
    let a = 1.0;
    let m = 3;
    let mut c = Vec::new();
    let basis = [
        [0.0, 0.0, 0.0],
        [0.5, 0.5, 0.0],
        [0.5, 0.0, 0.5],
        [0.0, 0.5, 0.5],
    ];
    for i in 0..m {
        for j in 0..m {
            for k in 0..m {
                for b in basis {
                    c.push([
                        a * (i as f64 + b[0] + 0.25),
                        a * (j as f64 + b[1] + 0.25),
                        a * (k as f64 + b[2] + 0.25),
                    ]);
                }
            }
        }
    }
    // Touching: nearest-neighbour distance a/√2.
    let r = vec![a / (2.0 * 2f64.sqrt()); c.len()];
    let walls = Aabb::new([0.0; 3], [a * m as f64; 3]);
    let tri = triangulate(&c, &r, &walls).unwrap();
    check(&tri, &c, &r, &walls);
    assert!(tri.hidden.is_empty());
    // One FCC cell (+ a few) against brute force.
    let c8: Vec<[f64; 3]> = c
        .iter()
        .copied()
        .filter(|p| p.iter().all(|&x| x < 1.2))
        .collect();
    let r8 = vec![r[0]; c8.len()];
    assert!(c8.len() <= 12);
    let tri = triangulate(&c8, &r8, &walls).unwrap();
    check(&tri, &c8, &r8, &walls);
    assert_eq!(full_set(&tri), brute_force(&c8, &r8, &walls));
}

#[test]
fn two_sizes_ratio_ten() {
    let walls = Aabb::new([0.0; 3], [1.0, 1.2, 1.0]);
    let mut rng = Lcg(99);
    let mut c = Vec::new();
    let mut r = Vec::new();
    for k in 0..300 {
        c.push([rng.next(), 1.2 * rng.next(), rng.next()]);
        r.push(if k % 10 == 0 { 0.1 } else { 0.01 });
    }
    let tri = triangulate(&c, &r, &walls).unwrap();
    check(&tri, &c, &r, &walls);
    let c = c[..9].to_vec();
    let r = r[..9].to_vec();
    let tri = triangulate(&c, &r, &walls).unwrap();
    assert_eq!(full_set(&tri), brute_force(&c, &r, &walls));
}

#[test]
fn nearly_flat_slivers_and_cospherical_points() {
    let walls = unit_box();
    // A square with 1e-13 out-of-plane jitter, cube corners (co-spherical) and the centre.
    let mut c = vec![
        [0.2, 0.2, 0.5],
        [0.8, 0.2, 0.5 + 1e-13],
        [0.8, 0.8, 0.5],
        [0.2, 0.8, 0.5 - 1e-13],
        [0.5, 0.5, 0.5 + 1e-14],
    ];
    for i in 0..2 {
        for j in 0..2 {
            for k in 0..2 {
                c.push([
                    0.3 + 0.4 * i as f64,
                    0.3 + 0.4 * j as f64,
                    0.1 + 0.4 * k as f64,
                ]);
            }
        }
    }
    let r = vec![0.05; c.len()];
    let tri = triangulate(&c, &r, &walls).unwrap();
    check(&tri, &c, &r, &walls);
    assert_eq!(full_set(&tri), brute_force(&c, &r, &walls));
}

#[test]
fn duplicate_centres_do_not_panic_one_is_hidden() {
    let walls = unit_box();
    let c = vec![
        [0.5, 0.5, 0.5],
        [0.2, 0.3, 0.4],
        [0.5, 0.5, 0.5],
        [0.7, 0.2, 0.6],
    ];
    // Equal radii: the perturbation keeps exactly one of the pair.
    let r = vec![0.1, 0.1, 0.1, 0.1];
    let tri = triangulate(&c, &r, &walls).unwrap();
    check(&tri, &c, &r, &walls);
    assert_eq!(tri.hidden.len(), 1);
    // The SoS perturbation favours the smaller key: the second sphere (larger id) is hidden,
    // independently of the insertion order.
    assert_eq!(tri.hidden, vec![WALLS + 2]);
    // Different radii: the smaller one is hidden.
    let r = vec![0.1, 0.1, 0.2, 0.1];
    let tri = triangulate(&c, &r, &walls).unwrap();
    check(&tri, &c, &r, &walls);
    assert_eq!(tri.hidden, vec![WALLS]);
}

#[test]
fn bad_input_is_an_error() {
    let walls = unit_box();
    assert!(triangulate(&[[0.5; 3]], &[], &walls).is_err());
    assert!(triangulate(&[[f64::NAN, 0.5, 0.5]], &[0.1], &walls).is_err());
    assert!(triangulate(&[[0.5; 3]], &[-0.1], &walls).is_err());
    assert!(triangulate(&[[1e9, 0.5, 0.5]], &[0.1], &walls).is_err());
    assert!(triangulate(&[[0.5; 3]], &[0.1], &Aabb::new([0.0; 3], [0.0; 3])).is_err());
    // No spheres: only wall cells.
    let tri = triangulate(&[], &[], &walls).unwrap();
    assert!(tri.cells.is_empty());
    assert_eq!(tri.wall_cells.len(), 4);
}

fn fixture(name: &str) -> String {
    format!(
        "{}/tests/fixtures/yade/{}",
        env!("CARGO_MANIFEST_DIR"),
        name
    )
}

fn yade_cells(name: &str) -> BTreeSet<[u32; 4]> {
    let text = std::fs::read_to_string(fixture(name)).unwrap();
    text.lines()
        .skip(1)
        .map(|l| {
            let f: Vec<u32> = l
                .split(',')
                .skip(1)
                .take(4)
                .map(|x| x.parse().unwrap())
                .collect();
            sorted(&[f[0], f[1], f[2], f[3]])
        })
        .collect()
}

fn compare_with_yade(n: usize) {
    let p =
        porestudy::packing::io::read(std::path::Path::new(&fixture(&format!("packing_N{n}.txt"))))
            .unwrap();
    let tri = triangulate(&p.centers, &p.radii, &p.bbox).unwrap();
    check(&tri, &p.centers, &p.radii, &p.bbox);
    let ours: BTreeSet<[u32; 4]> = tri.cells.iter().map(sorted).collect();
    let yade = yade_cells(&format!("cells_N{n}_trap_open_final.csv"));
    let only_ours: Vec<_> = ours.difference(&yade).collect();
    let only_yade: Vec<_> = yade.difference(&ours).collect();
    assert!(
        only_ours.is_empty() && only_yade.is_empty(),
        "N{n}: {} cells, YADE {}; only ours {:?}, only YADE {:?}",
        ours.len(),
        yade.len(),
        &only_ours[..only_ours.len().min(10)],
        &only_yade[..only_yade.len().min(10)]
    );
}

#[test]
fn matches_yade_n400() {
    compare_with_yade(400);
}

#[test]
fn matches_yade_n1000() {
    compare_with_yade(1000);
}

#[test]
fn deterministic_and_independent_of_box_offset_and_shape() {
    let mut rng = Lcg(5);
    let walls = Aabb::new([0.0, 0.0, 0.0], [8.0, 1.0, 6.0]); // flat box: R_f from y only
    let mut c = Vec::new();
    let mut r = Vec::new();
    for _ in 0..400 {
        c.push([8.0 * rng.next(), rng.next(), 6.0 * rng.next()]);
        r.push(0.05 + 0.1 * rng.next());
    }
    // Spheres penetrating the walls (centres outside the box) are accepted.
    c.push([-0.05, 0.5, 3.0]);
    r.push(0.1);
    c.push([4.0, 1.04, 3.0]);
    r.push(0.1);
    let a = triangulate(&c, &r, &walls).unwrap();
    let b = triangulate(&c, &r, &walls).unwrap();
    assert_eq!(a.cells, b.cells);
    assert_eq!(a.neighbors, b.neighbors);
    assert_eq!(a.hidden, b.hidden);
    check(&a, &c, &r, &walls);
    // Far from the origin: same cells (no exact tie in this random set).
    let off = [1000.0, -250.0, 37.0];
    let c2: Vec<[f64; 3]> = c
        .iter()
        .map(|p| [p[0] + off[0], p[1] + off[1], p[2] + off[2]])
        .collect();
    let walls2 = Aabb::new(off, [8.0 + off[0], 1.0 + off[1], 6.0 + off[2]]);
    let t2 = triangulate(&c2, &r, &walls2).unwrap();
    check(&t2, &c2, &r, &walls2);
    assert_eq!(full_set(&a), full_set(&t2));
}

#[test]
fn wall_vertices_follow_yade() {
    // YADE Network::addBoundingPlane: R_f = 50000·(y_max − y_min), weight R_f², centre at the
    // box mid-point along the other axes, surface on the wall plane.
    let walls = Aabb::new([0.0, 0.001, -0.002], [0.005, 0.007, 0.003]);
    let rf = 50000.0 * 0.006;
    let wv = wall_vertices(&walls);
    let mid = [0.0025, 0.004, 0.0005];
    for (k, (c, w)) in wv.iter().enumerate() {
        let a = k / 2;
        assert_eq!(*w, rf * rf);
        let plane = if k % 2 == 0 {
            walls.min[a]
        } else {
            walls.max[a]
        };
        let outward = if k % 2 == 0 { -1.0 } else { 1.0 };
        assert!(((c[a] - plane) * outward - rf).abs() < 1e-12);
        for b in (0..3).filter(|&b| b != a) {
            assert_eq!(c[b], mid[b]);
        }
    }
}

#[test]
fn cells_are_listed_in_a_spatially_coherent_order() {
    // Cells are sorted along a Hilbert curve of their spheres, so neighbouring cells are
    // close in memory: in a random order the median index gap would be ≈ n/3.
    let mut s = 12345u64;
    let mut u = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let m = 14;
    let mut centers = Vec::new();
    let mut radii = Vec::new();
    // shuffled file order: the output order must not depend on it
    let mut ids: Vec<usize> = (0..m * m * m).collect();
    for i in (1..ids.len()).rev() {
        ids.swap(i, (u() * (i + 1) as f64) as usize % (i + 1));
    }
    for &k in &ids {
        let (x, y, z) = (k % m, (k / m) % m, k / (m * m));
        centers.push([x, y, z].map(|a| a as f64 + 0.5 + 0.3 * (u() - 0.5)));
        radii.push(0.3 + 0.15 * u());
    }
    let walls = Aabb::new([0.0; 3], [m as f64; 3]);
    let tri = triangulate(&centers, &radii, &walls).unwrap();
    let n = tri.cells.len();
    let mut gaps: Vec<usize> = (0..n)
        .flat_map(|c| tri.neighbors[c].iter().map(move |&b| (c, b)))
        .filter(|&(_, b)| b != NO_CELL)
        .map(|(c, b)| c.abs_diff(b as usize))
        .collect();
    gaps.sort_unstable();
    let median = gaps[gaps.len() / 2];
    assert!(
        median * 200 < n,
        "median neighbour index gap {median} of {n} cells"
    );
}
