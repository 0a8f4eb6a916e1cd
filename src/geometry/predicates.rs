//! Filtered exact predicates for the regular triangulation.
//!
//! Two predicates decide the whole combinatorics:
//!
//! * [`Predicates::orient`]: sign of `det(b − a, c − a, d − a)` (positive for a right-handed
//!   tetrahedron: a = 0, b = e_x, c = e_y, d = e_z), exact via `geogram_predicates::orient_3d`.
//! * [`Predicates::in_conflict`]: the power (lifted) test. With heights h = |p|² − w (w = r²),
//!   a weighted point e is *in conflict* with a positively oriented cell (a, b, c, d) when its
//!   lifted point (e, h_e) lies strictly below the hyperplane through the lifted cell vertices,
//!   i.e. when its power distance to the orthogonal sphere of the cell is smaller than its weight
//!   (Edelsbrunner & Shah 1996; Aurenhammer 1987). Exact ties are broken by the
//!   simulation-of-simplicity perturbation of `geogram_predicates::orient_3dlifted_sos`, keyed by
//!   the stable vertex ids, so the triangulation is the unique regular triangulation of the
//!   symbolically perturbed weights (Edelsbrunner & Mücke 1990).
//!
//! Every exact call sits behind a certified semi-static floating-point filter (Shewchuk 1997;
//! Meyer & Pion 2008): the determinant is evaluated in `f64` together with its *permanent* P
//! (the same expression on absolute values, all signs `+`). For an expression tree whose
//! leaf-to-root paths have at most m operations, and whose monomials have degree k in the rounded
//! input differences, standard forward error analysis (Higham 2002, §3.1, γ_n = nu/(1 − nu))
//! gives |fl(det) − det| ≤ γ_{m+k}·P/(1 − u)^{m+k} < (m + k + 1)·u·fl(P), u = 2⁻⁵³.
//! When |fl(det)| exceeds that bound the sign is certain; otherwise the exact (expansion
//! arithmetic) predicate is called. Counters record how often each path runs.
//!
//! Exactness caveat: geogram's lifted predicate takes the heights h = |p|² − w as `f64`, so the
//! predicates are exact for the rounded heights, which [`height`] computes to about one ulp
//! (CGAL, in YADE, is exact on (p, w) themselves). This is a fixed perturbation of each weight
//! by ≤ 1 ulp of h, the same in every test, so the triangulation stays globally consistent; it
//! can only differ from CGAL's where a power test is decided at that level (none in the YADE
//! fixtures: their cell sets match exactly).

use super::GeometryError;
use geogram_predicates::{orient_3d, orient_3dlifted_sos, Sign, SosPoint};

/// Unit roundoff of `f64` (2⁻⁵³).
const U: f64 = f64::EPSILON * 0.5;
/// orient3d: 2×2 minor (2 ops) + ×third (1) + sum of 3 (2) = 5 ops, degree 3 → 9u.
const ORIENT_BOUND: f64 = 9.0 * U;
/// lifted 4×4: 2×2 minors (2) + 3×3 (×, 2 adds = 3) + 4×4 (×, 3 adds = 4) = 9 ops, degree 4 → 14u.
const LIFTED_BOUND: f64 = 14.0 * U;
/// Permanents outside [TINY, HUGE] (possible underflow / overflow) go to the exact path.
const TINY: f64 = 1e-250;
const HUGE: f64 = 1e250;

/// How often each predicate ran and how often the filter could not decide.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PredicateStats {
    /// orient3d calls.
    pub orient_calls: u64,
    /// orient3d calls that needed the exact path.
    pub orient_exact: u64,
    /// Power (lifted) tests.
    pub power_calls: u64,
    /// Power tests that needed the exact (SoS) path.
    pub power_exact: u64,
    /// Vertices inserted and later removed (hidden by a heavier neighbour inserted after them).
    pub removed: u64,
    /// Cells visited by point location.
    pub walk_steps: u64,
}

impl PredicateStats {
    /// Fraction of all predicate calls decided by the floating-point filter.
    pub fn filter_success_rate(&self) -> f64 {
        let calls = self.orient_calls + self.power_calls;
        if calls == 0 {
            return 1.0;
        }
        1.0 - (self.orient_exact + self.power_exact) as f64 / calls as f64
    }
}

/// |p|² − w, accurate to about one ulp of the result (error-free squares, Ogita–Rump–Oishi
/// cascaded summation), so that huge wall spheres (|c|² ≈ w) keep their small height.
pub fn height(p: &[f64; 3], w: f64) -> f64 {
    let mut terms = [0.0f64; 7];
    for k in 0..3 {
        let s = p[k] * p[k];
        terms[2 * k] = s;
        terms[2 * k + 1] = p[k].mul_add(p[k], -s);
    }
    terms[6] = -w;
    // Sum2 (Ogita, Rump & Oishi 2005): TwoSum cascade plus the sum of the errors.
    let mut s = 0.0f64;
    let mut e = 0.0f64;
    for t in terms {
        let x = s + t;
        let bp = x - s;
        let err = (s - (x - bp)) + (t - bp);
        s = x;
        e += err;
    }
    s + e
}

/// Filtered predicates over one vertex set (positions and heights indexed by vertex id).
#[derive(Debug)]
pub struct Predicates<'a> {
    pub pts: &'a [[f64; 3]],
    pub h: &'a [f64],
    /// SoS key of each vertex (its stable id); `None`: the index itself.
    pub keys: Option<&'a [u32]>,
    pub stats: PredicateStats,
}

impl<'a> Predicates<'a> {
    /// Predicates whose SoS keys are the vertex indices.
    pub fn new(pts: &'a [[f64; 3]], h: &'a [f64]) -> Self {
        Self {
            pts,
            h,
            keys: None,
            stats: PredicateStats::default(),
        }
    }

    /// Predicates over internally renumbered vertices: `keys[i]` is the stable id of vertex i.
    pub fn with_keys(pts: &'a [[f64; 3]], h: &'a [f64], keys: &'a [u32]) -> Self {
        Self {
            pts,
            h,
            keys: Some(keys),
            stats: PredicateStats::default(),
        }
    }

    /// Sign of det(b − a, c − a, d − a) for vertex ids: +1, 0 or −1 (exact).
    #[inline]
    pub fn orient(&mut self, a: u32, b: u32, c: u32, d: u32) -> i8 {
        let pts = self.pts;
        self.orient_pts(
            &pts[a as usize],
            &pts[b as usize],
            &pts[c as usize],
            &pts[d as usize],
        )
    }

    /// Sign of det(b − a, c − a, d − a) for explicit points: +1, 0 or −1 (exact).
    #[inline]
    pub fn orient_pts(&mut self, a: &[f64; 3], b: &[f64; 3], c: &[f64; 3], d: &[f64; 3]) -> i8 {
        self.stats.orient_calls += 1;
        if let Some(s) = orient_filter(a, b, c, d) {
            return s;
        }
        self.stats.orient_exact += 1;
        orient_3d(a, b, c, d).as_i8()
    }

    /// True when vertex `e` is in conflict with the cell `t` (its power sphere), SoS-perturbed.
    ///
    /// Precondition: `t` is positively oriented (orient > 0) and `e` is not a vertex of `t`;
    /// a violation (an internal bug, never the input's fault) is reported as an error instead
    /// of reaching geogram's panics.
    #[inline]
    pub fn in_conflict(&mut self, t: [u32; 4], e: u32) -> Result<bool, GeometryError> {
        self.stats.power_calls += 1;
        let v = [t[0], t[1], t[2], t[3], e];
        if let Some(s) = lifted_filter(self.pts, self.h, &v) {
            return Ok(s < 0);
        }
        self.stats.power_exact += 1;
        let p = |k: u32| &self.pts[k as usize];
        if t.contains(&e) || orient_3d(p(t[0]), p(t[1]), p(t[2]), p(t[3])) != Sign::Positive {
            return Err(GeometryError::Triangulation(format!(
                "power test on a degenerate cell {t:?} / vertex {e}"
            )));
        }
        Ok(match self.keys {
            None => exact_in_conflict(self.pts, self.h, t, e),
            Some(k) => exact_in_conflict_keyed(self.pts, self.h, k, t, e),
        })
    }
}

/// Unfiltered exact conflict test (geogram SoS), for tests and the filter's fallback.
///
/// Precondition: `t` is not flat and `e` is not a vertex of `t` (geogram panics otherwise).
pub fn exact_in_conflict(pts: &[[f64; 3]], h: &[f64], t: [u32; 4], e: u32) -> bool {
    lifted_sos(pts, h, |v| v as u64, t, e)
}

/// [`exact_in_conflict`] with SoS key `keys[v]` for vertex v.
pub fn exact_in_conflict_keyed(
    pts: &[[f64; 3]],
    h: &[f64],
    keys: &[u32],
    t: [u32; 4],
    e: u32,
) -> bool {
    lifted_sos(pts, h, |v| keys[v as usize] as u64, t, e)
}

fn lifted_sos(pts: &[[f64; 3]], h: &[f64], key: impl Fn(u32) -> u64, t: [u32; 4], e: u32) -> bool {
    let sp = |v: u32| SosPoint::new(pts[v as usize], key(v));
    let hh = |v: u32| h[v as usize];
    // geogram: Positive ⟺ the lifted p4 lies below the hyperplane of p0..p3 (any orientation).
    orient_3dlifted_sos(
        &sp(t[0]),
        &sp(t[1]),
        &sp(t[2]),
        &sp(t[3]),
        &sp(e),
        [hh(t[0]), hh(t[1]), hh(t[2]), hh(t[3]), hh(e)],
    ) == Sign::Positive
}

/// Certified sign of det(b − a, c − a, d − a), or None when the filter cannot decide.
#[inline]
pub fn orient_filter(a: &[f64; 3], b: &[f64; 3], c: &[f64; 3], d: &[f64; 3]) -> Option<i8> {
    let (bx, by, bz) = (b[0] - a[0], b[1] - a[1], b[2] - a[2]);
    let (cx, cy, cz) = (c[0] - a[0], c[1] - a[1], c[2] - a[2]);
    let (dx, dy, dz) = (d[0] - a[0], d[1] - a[1], d[2] - a[2]);
    // Expansion along z: bz·(cx dy − dx cy) − cz·(bx dy − dx by) + dz·(bx cy − cx by).
    let m_cd = cx * dy - dx * cy;
    let m_bd = bx * dy - dx * by;
    let m_bc = bx * cy - cx * by;
    let det = bz * m_cd - cz * m_bd + dz * m_bc;
    let p_cd = (cx * dy).abs() + (dx * cy).abs();
    let p_bd = (bx * dy).abs() + (dx * by).abs();
    let p_bc = (bx * cy).abs() + (cx * by).abs();
    let perm = bz.abs() * p_cd + cz.abs() * p_bd + dz.abs() * p_bc;
    certified(det, perm, ORIENT_BOUND)
}

/// Certified sign of the lifted determinant D of (a, b, c, d, e) with rows
/// (p − a, h_p − h_a), p = b, c, d, e; or None. For a positively oriented (a, b, c, d),
/// D < 0 ⟺ e is in conflict (its lift is below the hyperplane of the cell's lifts).
#[inline]
pub fn lifted_filter(pts: &[[f64; 3]], h: &[f64], v: &[u32; 5]) -> Option<i8> {
    let a = &pts[v[0] as usize];
    let ha = h[v[0] as usize];
    let mut r = [[0.0f64; 4]; 4];
    for i in 0..4 {
        let p = &pts[v[i + 1] as usize];
        r[i] = [
            p[0] - a[0],
            p[1] - a[1],
            p[2] - a[2],
            h[v[i + 1] as usize] - ha,
        ];
    }
    let [x1, y1, z1, h1] = r[0];
    let [x2, y2, z2, h2] = r[1];
    let [x3, y3, z3, h3] = r[2];
    let [x4, y4, z4, h4] = r[3];
    // 2×2 minors of the (x, y) columns.
    let m12 = x1 * y2 - x2 * y1;
    let m13 = x1 * y3 - x3 * y1;
    let m14 = x1 * y4 - x4 * y1;
    let m23 = x2 * y3 - x3 * y2;
    let m24 = x2 * y4 - x4 * y2;
    let m34 = x3 * y4 - x4 * y3;
    let q12 = (x1 * y2).abs() + (x2 * y1).abs();
    let q13 = (x1 * y3).abs() + (x3 * y1).abs();
    let q14 = (x1 * y4).abs() + (x4 * y1).abs();
    let q23 = (x2 * y3).abs() + (x3 * y2).abs();
    let q24 = (x2 * y4).abs() + (x4 * y2).abs();
    let q34 = (x3 * y4).abs() + (x4 * y3).abs();
    // 3×3 minors (x, y, z) of row triples, expanded along z.
    let m123 = z1 * m23 - z2 * m13 + z3 * m12;
    let m124 = z1 * m24 - z2 * m14 + z4 * m12;
    let m134 = z1 * m34 - z3 * m14 + z4 * m13;
    let m234 = z2 * m34 - z3 * m24 + z4 * m23;
    let (az1, az2, az3, az4) = (z1.abs(), z2.abs(), z3.abs(), z4.abs());
    let q123 = az1 * q23 + az2 * q13 + az3 * q12;
    let q124 = az1 * q24 + az2 * q14 + az4 * q12;
    let q134 = az1 * q34 + az3 * q14 + az4 * q13;
    let q234 = az2 * q34 + az3 * q24 + az4 * q23;
    // Laplace expansion along the height column.
    let det = -h1 * m234 + h2 * m134 - h3 * m124 + h4 * m123;
    let perm = h1.abs() * q234 + h2.abs() * q134 + h3.abs() * q124 + h4.abs() * q123;
    certified(det, perm, LIFTED_BOUND)
}

#[inline(always)]
fn certified(det: f64, perm: f64, c: f64) -> Option<i8> {
    // NaN-safe (comparisons with NaN are false); a permanent that may have under- or
    // overflowed, or is zero, goes to the exact path.
    if perm > TINY && perm < HUGE {
        let bound = c * perm;
        if det > bound {
            return Some(1);
        }
        if det < -bound {
            return Some(-1);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*state >> 11) as f64) / ((1u64 << 53) as f64)
    }

    #[test]
    fn orient_convention() {
        let p = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let h = [0.0; 4];
        let mut pr = Predicates::new(&p, &h);
        assert_eq!(pr.orient(0, 1, 2, 3), 1);
        assert_eq!(pr.orient(1, 0, 2, 3), -1);
    }

    #[test]
    fn conflict_convention_unweighted() {
        // Circumsphere of the unit corner tetrahedron: centre (.5,.5,.5), radius² 0.75.
        let p = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.25, 0.25, 0.25],
            [10.0, 0.0, 0.0],
        ];
        let h: Vec<f64> = p.iter().map(|q| height(q, 0.0)).collect();
        let mut pr = Predicates::new(&p, &h);
        assert!(pr.in_conflict([0, 1, 2, 3], 4).unwrap());
        assert!(!pr.in_conflict([0, 1, 2, 3], 5).unwrap());
        assert!(exact_in_conflict(&p, &h, [0, 1, 2, 3], 4));
        assert!(!exact_in_conflict(&p, &h, [0, 1, 2, 3], 5));
        // Weight moves the verdict: a heavy far point conflicts (w > power distance).
        let mut h2 = h.clone();
        h2[5] = height(&p[5], 100.0); // power distance to the sphere ≈ 90.25 − 0.75 < 100
        let mut pr = Predicates::new(&p, &h2);
        assert!(pr.in_conflict([0, 1, 2, 3], 5).unwrap());
        // A flat cell is an error, not a panic.
        assert!(pr.in_conflict([0, 1, 2, 0], 5).is_err());
    }

    #[test]
    fn filter_agrees_with_exact_on_random_and_near_degenerate_inputs() {
        let mut s = 12345u64;
        let mut certified_count = 0;
        for trial in 0..3000 {
            let mut p = [[0.0; 3]; 5];
            for q in p.iter_mut() {
                for x in q.iter_mut() {
                    *x = lcg(&mut s);
                }
            }
            if trial % 3 == 1 {
                // e exactly on a cospherical lattice: unit cube corners.
                p = [
                    [0.0, 0.0, 0.0],
                    [1.0, 0.0, 0.0],
                    [0.0, 1.0, 0.0],
                    [0.0, 0.0, 1.0],
                    [1.0, 1.0, 1.0],
                ];
                let d = lcg(&mut s) * 1e-15;
                p[4][0] += d;
            }
            let h: Vec<f64> = p.iter().map(|q| height(q, 0.01 * lcg(&mut s))).collect();
            let mut t = [0u32, 1, 2, 3];
            let o = orient_3d(&p[0], &p[1], &p[2], &p[3]).as_i8();
            if o == 0 {
                continue;
            }
            if o < 0 {
                t.swap(0, 1);
            }
            if let Some(sg) = orient_filter(&p[0], &p[1], &p[2], &p[3]) {
                assert_eq!(sg, o);
            }
            if let Some(sg) = lifted_filter(&p, &h, &[t[0], t[1], t[2], t[3], 4]) {
                certified_count += 1;
                assert_eq!(sg < 0, exact_in_conflict(&p, &h, t, 4), "trial {trial}");
            }
        }
        assert!(certified_count > 1500);
    }

    #[test]
    fn height_is_accurate_for_huge_wall_spheres() {
        // Wall sphere x_min of a 5 × 6 × 5 mm box: R_f = 50000 · 0.006 = 300 m.
        let rf: f64 = 50000.0 * 0.006;
        let c = [0.0 - rf, 0.003, 0.0025];
        let h = height(&c, rf * rf);
        // Exact: c_x² − fl(R_f²) + 0.003² + 0.0025² with c_x = −R_f exactly.
        let err = rf.mul_add(rf, -(rf * rf));
        let expect = err + 0.003f64 * 0.003 + 0.0025f64 * 0.0025;
        assert!((h - expect).abs() <= 4.0 * f64::EPSILON * expect.abs());
    }
}
