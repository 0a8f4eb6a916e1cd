//! Entry radius r_e of a throat: the Mayer–Stowe–Princen (MS-P) force balance (thesis eqs.
//! 3.3–3.10, appendix eqs. 7.9–7.18) and the inscribed (Apollonius) circle.
//!
//! Interior throats (three spheres) follow YADE's `computeMSPRcByPosRadius` /
//! `computeDeltaForce` / `computeEffRcByPosRadius` exactly (yade-2pfv.md §2.2): same balance
//! function ΔF(r) = L_nw + L_ns − A_eff/r, same bounds, same decision order. Only the root
//! finder differs: [`MspSolver::Brent`] (default) converges to a relative tolerance ≤ 1e-13,
//! [`MspSolver::YadeBisection`] reproduces YADE's recursive bisection (stop at
//! |b − a| ≤ 1e-6·r_max, return the midpoint) bit for bit, for parity tests.
//!
//! Wall throats are solved in the plane of the facet, which contains the wall normal: with one
//! wall the facet is the trapezoid between the two sphere centres and the wall line, with two
//! walls it is the rectangle between the sphere centre and the wall edge (yade-2pfv.md §1.4,
//! §2.3). [`WallThroat::Inscribed`] gives the circle tangent to the wall line(s) and the
//! sphere(s) (YADE's choice, with exact lines instead of its huge spheres);
//! [`WallThroat::Msp`] solves the same MS-P balance with straight wall edges (the limit of
//! the appendix geometry when the wall sphere radius → ∞).

use super::vec3::{acos_clamped, angle, atan_ratio, cross, dot, norm, scale, sub, V3};
use super::WallThroat;
use std::f64::consts::{FRAC_PI_2, PI};

/// Root finder of the MS-P balance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MspSolver {
    /// Brent's method on the bracket [r_min, r_max], relative tolerance ≈ 1e-13 ([`BRENT_RTOL`]).
    #[default]
    Brent,
    /// YADE's bisection (tolerance 1e-6·r_max), reproduced exactly.
    YadeBisection,
}

/// Relative tolerance of the Brent root (the issue asks ≤ 1e-12; tested against a bisection
/// to machine precision).
pub const BRENT_RTOL: f64 = 1e-13;
/// Lower floor of r_min when no gap is open (YADE HEAD `computeMSPRcByPosRadius`: 1e-11).
pub const R_MIN_FLOOR: f64 = 1e-11;
/// r_max fallback when the Apollonius solution is negative (YADE `computeEffRcByPosRadius`).
pub const R_MAX_FLOOR: f64 = 1e-10;

/// Law of cosines: the angle opposite side `a` in a triangle of sides a, b, c, with the cosine
/// clamped to [−1, 1] (appendix eqs. 7.10–7.12; YADE `computeTriRadian`).
#[inline]
pub fn tri_radian(a: f64, b: f64, c: f64) -> f64 {
    let cos_alpha = (b * b + c * c - a * a) / (2.0 * b * c);
    acos_clamped(cos_alpha)
}

/// Radius of the circle in the plane of the three centres, externally tangent to the three
/// sphere cross-sections (Apollonius problem; YADE `computeEffectiveRadiusByPosRadius`,
/// reproduced operation for operation). May be negative or NaN for degenerate input.
pub fn apollonius_radius(pa: V3, ra: f64, pb: V3, rb: f64, pc: V3, rc: f64) -> f64 {
    let bv = sub(pb, pa);
    let nb = norm(bv);
    let x = [bv[0] / nb, bv[1] / nb, bv[2] / nb];
    let cv = sub(pc, pa);
    let z = cross(x, cv);
    let y0 = cross(x, z);
    let ny = norm(y0);
    let y = [y0[0] / ny, y0[1] / ny, y0[2] / ny];
    let b1 = [dot(bv, x), dot(bv, y)];
    let c1 = [dot(cv, x), dot(cv, y)];
    let p2 = |v: f64| v * v;
    let a_ = (p2(ra) * (1.0 - c1[0] / b1[0]) + ((p2(rb) * c1[0]) / b1[0]) - p2(rc)
        + p2(c1[0])
        + p2(c1[1])
        - ((p2(b1[0]) + p2(b1[1])) * c1[0] / b1[0]))
        / (2.0 * c1[1] - 2.0 * b1[1] * c1[0] / b1[0]);
    let bb = (ra - rc - ((ra - rb) * c1[0] / b1[0])) / (c1[1] - b1[1] * c1[0] / b1[0]);
    let cc = (p2(ra) - p2(rb) + p2(b1[0]) + p2(b1[1])) / (2.0 * b1[0]);
    let d = (ra - rb) / b1[0];
    let e = b1[1] / b1[0];
    let f = p2(cc) + p2(e) * p2(a_) - 2.0 * cc * e * a_;
    let c = -f - p2(a_) + p2(ra);
    let b = 2.0 * ra - 2.0 * (d - bb * e) * (cc - e * a_) - 2.0 * a_ * bb;
    let a = 1.0 - p2(d - bb * e) - p2(bb);
    (-b + (p2(b) - 4.0 * a * c).sqrt()) / (2.0 * a)
}

/// The MS-P upper bound r_max: the inscribed circle, 1e-10 when the solution is negative
/// (appendix "determination of lower and upper bounds"; YADE `computeEffRcByPosRadius`).
pub fn inscribed_radius(pa: V3, ra: f64, pb: V3, rb: f64, pc: V3, rc: f64) -> f64 {
    let r = apollonius_radius(pa, ra, pb, rb, pc, rc);
    if r < 0.0 {
        R_MAX_FLOOR
    } else {
        r
    }
}

/// Throat between three spheres, with the r-independent parts of ΔF precomputed.
#[derive(Debug, Clone, Copy)]
pub struct SphereThroat {
    r: [f64; 3],
    /// e[0] = |B − C|, e[1] = |C − A|, e[2] = |B − A| (YADE order).
    e: [f64; 3],
    /// Interior angles θ_A, θ_B, θ_C of the centre triangle.
    theta: [f64; 3],
    /// Void area of the facet: triangle minus sphere sectors (YADE HEAD; appendix eq. 7.14).
    s_void: f64,
}

impl SphereThroat {
    pub fn new(pa: V3, ra: f64, pb: V3, rb: f64, pc: V3, rc: f64) -> Self {
        let e = [norm(sub(pb, pc)), norm(sub(pc, pa)), norm(sub(pb, pa))];
        // θ at each centre from tan θ = 2K / (u·v), K the triangle area from the cross product
        // (appendix eqs. 7.10–7.12; well conditioned for small and obtuse angles).
        let fs = scale(cross(sub(pa, pc), sub(pb, pc)), 0.5);
        let area = dot(fs, fs).sqrt();
        let theta = [
            angle(2.0 * area, dot(sub(pb, pa), sub(pc, pa))),
            angle(2.0 * area, dot(sub(pc, pb), sub(pa, pb))),
            angle(2.0 * area, dot(sub(pa, pc), sub(pb, pc))),
        ];
        let s_void =
            area - (0.5 * theta[0] * ra * ra + 0.5 * theta[1] * rb * rb + 0.5 * theta[2] * rc * rc);
        Self {
            r: [ra, rb, rc],
            e,
            theta,
            s_void,
        }
    }

    /// MS-P balance divided by γ: ΔF(r) = L_nw + L_ns − A_eff / r (thesis eq. 3.10 with eqs.
    /// 3.6, 3.9; appendix eqs. 7.13–7.17; YADE `computeDeltaForce`).
    pub fn delta_force(&self, r: f64) -> f64 {
        let [ra, rb, rc] = self.r;
        let e = self.e;
        let rrc = [ra + r, rb + r, rc + r];
        // Corner k: triangle (two centres, meniscus centre O_k); φ at O_k, α at the centres.
        let r00 = tri_radian(e[0], rrc[1], rrc[2]);
        let r01 = tri_radian(rrc[2], e[0], rrc[1]);
        let r02 = tri_radian(rrc[1], rrc[2], e[0]);
        let r10 = tri_radian(rrc[2], e[1], rrc[0]);
        let r11 = tri_radian(e[1], rrc[0], rrc[2]);
        let r12 = tri_radian(rrc[0], rrc[2], e[1]);
        let r20 = tri_radian(rrc[1], e[2], rrc[0]);
        let r21 = tri_radian(rrc[0], rrc[1], e[2]);
        let r22 = tri_radian(e[2], rrc[0], rrc[1]);
        let [t0, t1, t2] = self.theta;
        // eq. 7.16
        let l_nw = (r00 + r11 + r22) * r;
        // eq. 7.17
        let l_ns = (t0 - r10 - r20) * ra + (t1 - r21 - r01) * rb + (t2 - r12 - r02) * rc;
        // eq. 7.13: wetting corner areas
        let sw0 = 0.5 * rrc[1] * rrc[2] * r00.sin()
            - 0.5 * r00 * r * r
            - 0.5 * r01 * rb * rb
            - 0.5 * r02 * rc * rc;
        let sw1 = 0.5 * rrc[2] * rrc[0] * r11.sin()
            - 0.5 * r11 * r * r
            - 0.5 * r12 * rc * rc
            - 0.5 * r10 * ra * ra;
        let sw2 = 0.5 * rrc[0] * rrc[1] * r22.sin()
            - 0.5 * r22 * r * r
            - 0.5 * r20 * ra * ra
            - 0.5 * r21 * rb * rb;
        // eq. 7.14
        let s_interface = self.s_void - (sw0 + sw1 + sw2);
        (l_nw + l_ns) - s_interface / r
    }

    /// ΔF(r) as [`Self::delta_force`] with cheaper angle formulas (used by the Brent solver).
    /// Per corner triangle (sides e_k, R_i = r_i + r, R_j = r_j + r) the half-angle
    /// tangents tan(A/2) = ρ/(s − a), with s the half perimeter and ρ² = (s − e)(s − R_i)(s −
    /// R_j)/s the squared inradius (Heron), give φ and α_i; α_j = π − φ − α_i (angle sum) and
    /// the triangle area ½R_iR_j sin φ = ρs (appendix eq. 7.13). Two [`atan_ratio`] and one
    /// `sqrt` per corner instead of two libm `acos`; equal to `delta_force` up to round-off (tested).
    pub fn delta_force_fast(&self, r: f64) -> f64 {
        let [ra, rb, rc] = self.r;
        let e = self.e;
        let rrc = [ra + r, rb + r, rc + r];
        // corner between spheres i, j at distance ek: (φ, triangle area, α_i, α_j)
        let corner = |ek: f64, ri: f64, rj: f64| {
            let s = 0.5 * (ek + ri + rj);
            let (x, yi, yj) = (s - ek, s - rj, s - ri);
            if x <= 0.0 {
                // circles do not meet (a gap wider than the meniscus): φ = π (clamped cosines)
                (PI, 0.0, 0.0, 0.0)
            } else if yi <= 0.0 {
                (0.0, 0.0, PI, 0.0)
            } else if yj <= 0.0 {
                (0.0, 0.0, 0.0, PI)
            } else {
                let rho = (x * yi * yj / s).sqrt();
                let phi = 2.0 * atan_ratio(rho, x);
                let ai = 2.0 * atan_ratio(rho, yi);
                (phi, rho * s, ai, (PI - phi - ai).max(0.0))
            }
        };
        let (p0, k0, a0b, a0c) = corner(e[0], rrc[1], rrc[2]);
        let (p1, k1, a1c, a1a) = corner(e[1], rrc[2], rrc[0]);
        let (p2, k2, a2a, a2b) = corner(e[2], rrc[0], rrc[1]);
        let [t0, t1, t2] = self.theta;
        let l_nw = (p0 + p1 + p2) * r;
        let l_ns = (t0 - a1a - a2a) * ra + (t1 - a2b - a0b) * rb + (t2 - a1c - a0c) * rc;
        let sw0 = k0 - 0.5 * p0 * r * r - 0.5 * a0b * rb * rb - 0.5 * a0c * rc * rc;
        let sw1 = k1 - 0.5 * p1 * r * r - 0.5 * a1c * rc * rc - 0.5 * a1a * ra * ra;
        let sw2 = k2 - 0.5 * p2 * r * r - 0.5 * a2a * ra * ra - 0.5 * a2b * rb * rb;
        let s_interface = self.s_void - (sw0 + sw1 + sw2);
        (l_nw + l_ns) - s_interface / r
    }

    /// Interior angles θ_A, θ_B, θ_C of the centre triangle.
    pub fn theta(&self) -> [f64; 3] {
        self.theta
    }

    /// MS-P entry radius given the upper bound `r_max` (finite; [`inscribed_radius`]).
    pub fn entry_radius(&self, r_max: f64, solver: MspSolver) -> f64 {
        match solver {
            MspSolver::YadeBisection => {
                solve_balance(|r| self.delta_force(r), self.r_min(), r_max, solver)
            }
            MspSolver::Brent => {
                solve_balance(|r| self.delta_force_fast(r), self.r_min(), r_max, solver)
            }
        }
    }

    /// Lower bound r_min (appendix eq. 7.18): the largest half gap, floor 1e-11.
    pub fn r_min(&self) -> f64 {
        let [ra, rb, rc] = self.r;
        let g = |e: f64, r1: f64, r2: f64| {
            if e - r1 - r2 > 0.0 {
                0.5 * (e - r1 - r2)
            } else {
                0.0
            }
        };
        let m = g(self.e[0], rb, rc).max(g(self.e[1], rc, ra).max(g(self.e[2], ra, rb)));
        if m == 0.0 {
            R_MIN_FLOOR
        } else {
            m
        }
    }
}

/// MS-P entry radius of a throat between three spheres (thesis eq. 3.10).
///
/// `r_max` is the inscribed radius [`inscribed_radius`]. Returns 0 for degenerate facets
/// (collinear centres: non-finite r_max), i.e. a closed throat.
pub fn msp_radius(pa: V3, ra: f64, pb: V3, rb: f64, pc: V3, rc: f64, solver: MspSolver) -> f64 {
    let r_max = inscribed_radius(pa, ra, pb, rb, pc, rc);
    if !r_max.is_finite() {
        return 0.0;
    }
    SphereThroat::new(pa, ra, pb, rb, pc, rc).entry_radius(r_max, solver)
}

/// The decision logic of YADE `computeMSPRcByPosRadius` (yade-2pfv.md §2.2), then the root.
///
/// 1. ΔF(r_min) > ΔF(r_max) → r_max;
/// 2. ΔF(r_max) < 0 → r_max;
/// 3. ΔF(r_min) > 0 → r_min (a gap wider than the meniscus: slit);
/// 4. the root of ΔF in [r_min, r_max].
pub fn solve_balance<F: Fn(f64) -> f64>(f: F, r_min: f64, r_max: f64, solver: MspSolver) -> f64 {
    let f_min = f(r_min);
    let f_max = f(r_max);
    if f_min > f_max || f_max < 0.0 {
        r_max
    } else if f_min > 0.0 {
        r_min
    } else if !(f_min <= 0.0 && f_max >= 0.0) {
        // NaN anywhere: no usable balance; keep the upper bound (finite by construction).
        r_max
    } else {
        match solver {
            MspSolver::YadeBisection => yade_bisection(&f, r_min, r_max, r_max * 1.0e-6),
            // Brent on g(r) = r·ΔF(r): same root and sign for r > 0, but bounded as r → 0
            // (ΔF ~ −A_eff/r there), so the interpolation steps work from the first one
            // (≈ 3.8 instead of 4.8 evaluations per throat, both bounds included).
            MspSolver::Brent => brent(
                &|r| r * f(r),
                r_min,
                r_min * f_min,
                r_max,
                r_max * f_max,
                BRENT_RTOL,
            ),
        }
    }
}

/// YADE `TwoPhaseFlowEngine::bisection`: m = (a+b)/2; while |b − a| > tol: if
/// ΔF(m)·ΔF(a) < 0 then b = m else a = m; return the last midpoint.
fn yade_bisection<F: Fn(f64) -> f64>(f: &F, mut a: f64, mut b: f64, tol: f64) -> f64 {
    loop {
        let m = 0.5 * (a + b);
        if (b - a).abs() > tol {
            if f(m) * f(a) < 0.0 {
                b = m;
            } else {
                a = m;
            }
        } else {
            return m;
        }
    }
}

/// Brent's root finder (Brent 1973, "zeroin") on a bracket with f(a)·f(b) ≤ 0.
/// Converges to |error| ≤ (4ε + rtol)|x|.
fn brent<F: Fn(f64) -> f64>(f: &F, a0: f64, fa0: f64, b0: f64, fb0: f64, rtol: f64) -> f64 {
    let (mut a, mut fa, mut b, mut fb) = (a0, fa0, b0, fb0);
    if fa == 0.0 {
        return a;
    }
    if fb == 0.0 {
        return b;
    }
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    for _ in 0..200 {
        if (fb > 0.0) == (fc > 0.0) {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol1 = (2.0 * f64::EPSILON + 0.5 * rtol) * b.abs();
        let xm = 0.5 * (c - b);
        if xm.abs() <= tol1 || fb == 0.0 {
            return b;
        }
        if e.abs() >= tol1 && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * xm * s;
                q = 1.0 - s;
            } else {
                let qq = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * xm * qq * (qq - r) - (b - a) * (r - 1.0));
                q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            }
            p = p.abs();
            let min1 = 3.0 * xm * q - (tol1 * q).abs();
            let min2 = (e * q).abs();
            if 2.0 * p < min1.min(min2) {
                e = d;
                d = p / q;
            } else {
                d = xm;
                e = d;
            }
        } else {
            d = xm;
            e = d;
        }
        a = b;
        fa = fb;
        if d.abs() > tol1 {
            b += d;
        } else {
            b += tol1.copysign(xm);
        }
        fb = f(b);
    }
    b
}

// ---------------------------------------------------------------------------------------------
// Wall throats. Coordinates in the facet plane: h = distance of a centre to a wall plane
// (positive inside the box), d = distance between the two centres' projections on the wall.
// ---------------------------------------------------------------------------------------------

/// Smallest positive root of a·x² + b·x + c = 0 (numerically stable), NaN if none.
fn smallest_positive_root(a: f64, b: f64, c: f64) -> f64 {
    let scale_ab = b.abs().max(c.abs().sqrt());
    if a.abs() <= 1e-14 * scale_ab.max(f64::MIN_POSITIVE) {
        let x = -c / b;
        return if x > 0.0 { x } else { f64::NAN };
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return f64::NAN;
    }
    let q = -0.5 * (b + disc.sqrt().copysign(b));
    let x1 = q / a;
    let x2 = if q != 0.0 { c / q } else { f64::NAN };
    let (lo, hi) = if x1 <= x2 { (x1, x2) } else { (x2, x1) };
    if lo > 0.0 {
        lo
    } else if hi > 0.0 {
        hi
    } else {
        f64::NAN
    }
}

/// Circle tangent to the wall line and to two sphere sections P = (0, hp), Q = (d, hq) in the
/// plane perpendicular to the wall (yade-2pfv.md §2.3, one fictitious vertex, exact line).
/// Returns 0 when no positive solution exists.
pub fn inscribed_radius_wall1(hp: f64, rp: f64, hq: f64, rq: f64, d: f64) -> f64 {
    // Centre (x, R): x² = rp² − hp² + 2R(rp + hp), (x − d)² = rq² − hq² + 2R(rq + hq).
    // Subtracting gives x = p + qR; substituting gives q²R² + 2(pq − rp − hp)R + p² + hp² − rp² = 0.
    if d <= 0.0 {
        return 0.0;
    }
    let p = (d * d + rp * rp - hp * hp - rq * rq + hq * hq) / (2.0 * d);
    let q = (rp + hp - rq - hq) / d;
    let r = smallest_positive_root(q * q, 2.0 * (p * q - rp - hp), p * p + hp * hp - rp * rp);
    if r.is_finite() {
        r
    } else {
        0.0
    }
}

/// Circle tangent to two perpendicular wall lines and one sphere section S = (h1, h2)
/// (yade-2pfv.md §2.3, two fictitious vertices, exact lines). 0 when none.
pub fn inscribed_radius_wall2(h1: f64, h2: f64, rs: f64) -> f64 {
    // Centre (R, R): (h1 − R)² + (h2 − R)² = (rs + R)² → R² − 2sR + c = 0, s = h1 + h2 + rs.
    let s = h1 + h2 + rs;
    let c = h1 * h1 + h2 * h2 - rs * rs;
    let disc = s * s - c;
    if disc < 0.0 || c <= 0.0 {
        return 0.0;
    }
    c / (s + disc.sqrt())
}

/// Horizontal offset of the centre of a meniscus of radius r tangent to a wall and to a sphere
/// of radius rs whose centre is at height h, and the angle α at the sphere centre between the
/// wall normal (pointing to the wall) and the meniscus centre.
#[inline]
fn wall_corner(h: f64, rs: f64, r: f64) -> (f64, f64) {
    let rr = rs + r;
    let dh = h - r;
    let delta = (rr * rr - dh * dh).max(0.0).sqrt();
    (delta, angle(delta, dh))
}

/// Wetting area of a sphere–wall corner: trapezoid (centre, its foot, the meniscus centre's
/// foot, the meniscus centre) minus the sphere sector (angle α) and the meniscus sector
/// (angle φ = π − α): the straight-wall limit of appendix eq. 7.13.
#[inline]
fn wall_corner_area(h: f64, rs: f64, r: f64, delta: f64, alpha: f64) -> f64 {
    0.5 * (h + r) * delta - 0.5 * alpha * rs * rs - 0.5 * (PI - alpha) * r * r
}

/// MS-P with one straight wall edge: spheres P = (0, hp), Q = (d, hq) above the wall line.
#[derive(Debug, Clone, Copy)]
pub struct Wall1Throat {
    hp: f64,
    rp: f64,
    hq: f64,
    rq: f64,
    d: f64,
    e: f64,
    theta_p: f64,
    theta_q: f64,
    s_void: f64,
}

impl Wall1Throat {
    pub fn new(hp: f64, rp: f64, hq: f64, rq: f64, d: f64) -> Self {
        let e = (d * d + (hq - hp) * (hq - hp)).sqrt();
        // Angle at P between PQ and the direction to the wall (−n): cos = (hp − hq)/e.
        let theta_p = angle(d, hp - hq);
        let theta_q = angle(d, hq - hp);
        let s_void = 0.5 * d * (hp + hq) - 0.5 * rp * rp * theta_p - 0.5 * rq * rq * theta_q;
        Self {
            hp,
            rp,
            hq,
            rq,
            d,
            e,
            theta_p,
            theta_q,
            s_void,
        }
    }
    /// ΔF(r) = L_nw + L_ns − A_eff / r with the wall as a straight solid edge.
    pub fn delta_force(&self, r: f64) -> f64 {
        let (rp, rq) = (self.rp, self.rq);
        // sphere–sphere corner (appendix eqs. 7.10–7.13)
        let phi = tri_radian(self.e, rp + r, rq + r);
        let ap = tri_radian(rq + r, self.e, rp + r);
        let aq = tri_radian(rp + r, rq + r, self.e);
        let sw_pq = 0.5 * (rp + r) * (rq + r) * phi.sin()
            - 0.5 * phi * r * r
            - 0.5 * ap * rp * rp
            - 0.5 * aq * rq * rq;
        // sphere–wall corners
        let (dp, apw) = wall_corner(self.hp, rp, r);
        let (dq, aqw) = wall_corner(self.hq, rq, r);
        let sw_p = wall_corner_area(self.hp, rp, r, dp, apw);
        let sw_q = wall_corner_area(self.hq, rq, r, dq, aqw);
        let l_nw = r * (phi + (PI - apw) + (PI - aqw));
        let l_ns =
            rp * (self.theta_p - ap - apw) + rq * (self.theta_q - aq - aqw) + (self.d - dq - dp);
        let a_eff = self.s_void - (sw_pq + sw_p + sw_q);
        l_nw + l_ns - a_eff / r
    }
    pub fn r_min(&self) -> f64 {
        let g = (0.5 * (self.e - self.rp - self.rq))
            .max(0.5 * (self.hp - self.rp))
            .max(0.5 * (self.hq - self.rq))
            .max(0.0);
        if g == 0.0 {
            R_MIN_FLOOR
        } else {
            g
        }
    }
}

/// MS-P with two straight wall edges (the wall corner): sphere S = (h1, h2).
#[derive(Debug, Clone, Copy)]
pub struct Wall2Throat {
    h1: f64,
    h2: f64,
    rs: f64,
    s_void: f64,
}

impl Wall2Throat {
    pub fn new(h1: f64, h2: f64, rs: f64) -> Self {
        Self {
            h1,
            h2,
            rs,
            s_void: h1 * h2 - 0.25 * PI * rs * rs,
        }
    }
    pub fn delta_force(&self, r: f64) -> f64 {
        let rs = self.rs;
        let (d1, a1) = wall_corner(self.h1, rs, r);
        let (d2, a2) = wall_corner(self.h2, rs, r);
        let sw1 = wall_corner_area(self.h1, rs, r, d1, a1);
        let sw2 = wall_corner_area(self.h2, rs, r, d2, a2);
        // wall–wall corner: square r² minus a quarter disc
        let sw12 = r * r - 0.25 * PI * r * r;
        let l_nw = r * ((PI - a1) + (PI - a2) + FRAC_PI_2);
        let l_ns = rs * (FRAC_PI_2 - a1 - a2) + (self.h2 - d1 - r) + (self.h1 - d2 - r);
        let a_eff = self.s_void - (sw1 + sw2 + sw12);
        l_nw + l_ns - a_eff / r
    }
    pub fn r_min(&self) -> f64 {
        let g = (0.5 * (self.h1 - self.rs))
            .max(0.5 * (self.h2 - self.rs))
            .max(0.0);
        if g == 0.0 {
            R_MIN_FLOOR
        } else {
            g
        }
    }
}

/// Entry radius of a one-wall throat.
pub fn wall1_radius(
    hp: f64,
    rp: f64,
    hq: f64,
    rq: f64,
    d: f64,
    mode: WallThroat,
    solver: MspSolver,
) -> f64 {
    let r_max = inscribed_radius_wall1(hp, rp, hq, rq, d);
    match mode {
        WallThroat::Inscribed => r_max,
        WallThroat::Msp => {
            if r_max <= 0.0 {
                return 0.0;
            }
            let t = Wall1Throat::new(hp, rp, hq, rq, d);
            solve_balance(|r| t.delta_force(r), t.r_min(), r_max, solver)
        }
    }
}

/// Entry radius of a two-wall (wall edge) throat.
pub fn wall2_radius(h1: f64, h2: f64, rs: f64, mode: WallThroat, solver: MspSolver) -> f64 {
    let r_max = inscribed_radius_wall2(h1, h2, rs);
    match mode {
        WallThroat::Inscribed => r_max,
        WallThroat::Msp => {
            if r_max <= 0.0 {
                return 0.0;
            }
            let t = Wall2Throat::new(h1, h2, rs);
            solve_balance(|r| t.delta_force(r), t.r_min(), r_max, solver)
        }
    }
}
