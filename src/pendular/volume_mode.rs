//! Constant-volume bridges (thesis eq. 7.6): the branch V(δ1, u) = V that starts at contact
//! (D = 0, fixed-pc-stable) and is followed by pseudo-arclength continuation in the direction
//! of increasing D, through fixed-pc-unstable states and pc < 0, to its true rupture, the first
//! maximum of D along the branch (research/pendular.md §1 "Given V"; D4: exact rupture).
//!
//! Continuation variables q = (ln δ1, asinh u): neither δ1 nor u is monotone along the branch
//! (e.g. V = 0.05, R2 = R1: u rises from 5.116 to 5.133 before falling), so the branch is
//! followed as a curve, not as a graph over either variable.

use super::pc_mode::{self, RUPTURE_SLACK};
use super::roots::{golden_max, illinois};
use super::shoot::{shoot, Meridian};

/// One solution on the branch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// (ln δ1, asinh u).
    pub q: [f64; 2],
    /// u = pc·R1/γ.
    pub u: f64,
    pub m: Meridian,
}

fn eval(r2: f64, theta: f64, q: [f64; 2]) -> Option<Point> {
    let u = q[1].sinh();
    let m = shoot(r2, theta, u, q[0].exp())?;
    (m.volume > 0.0).then_some(Point { q, u, m })
}

/// A traced constant-volume branch: points with increasing D from contact to rupture.
#[derive(Debug, Clone)]
pub struct Branch {
    pub r2: f64,
    pub theta: f64,
    pub volume: f64,
    /// Ascending in D along the branch; the first is the contact bridge, the last the rupture.
    pub points: Vec<Point>,
}

const FD: f64 = 1e-7;

fn residual(p: &Point, lnv: f64) -> [f64; 2] {
    [p.m.volume.ln() - lnv, p.m.gap]
}

/// Contact bridge (D = 0) of volume `v`: 2-D Newton in q from the Derjaguin guess
/// a⁴ ≈ 2V·R_h/π, R_h = 2R1R2/(R1+R2) (research note §7), with a nested fallback.
fn contact(r2: f64, theta: f64, v: f64) -> Option<(Point, [[f64; 2]; 2])> {
    let lnv = v.ln();
    let rh = 2.0 * r2 / (1.0 + r2);
    let a = (2.0 * v * rh / std::f64::consts::PI).powf(0.25).min(0.9);
    let u0 = 2.0 * rh * theta.cos() / (a * a) - 1.0 / a;
    let mut q = [a.asin().ln(), u0.asinh()];
    let mut p = eval(r2, theta, q);
    if p.is_none() {
        return contact_nested(r2, theta, v);
    }
    for _ in 0..60 {
        let pc = p?;
        let r = residual(&pc, lnv);
        let j = jacobian(r2, theta, &pc, lnv)?;
        if r[0].abs() < 1e-12 && r[1].abs() < 1e-14 {
            return Some((pc, j));
        }
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        if det == 0.0 || !det.is_finite() {
            break;
        }
        let dq = [
            -(j[1][1] * r[0] - j[0][1] * r[1]) / det,
            -(-j[1][0] * r[0] + j[0][0] * r[1]) / det,
        ];
        let norm = |r: [f64; 2]| r[0].abs() + r[1].abs() / v.cbrt();
        let n0 = norm(r);
        let mut lam = 1.0;
        let mut next = None;
        for _ in 0..12 {
            let qt = [q[0] + lam * dq[0], q[1] + lam * dq[1]];
            if let Some(pt) = eval(r2, theta, qt) {
                if norm(residual(&pt, lnv)) < n0 || n0 < 1e-10 {
                    next = Some((qt, pt));
                    break;
                }
            }
            lam *= 0.5;
        }
        let (qn, pn) = next?;
        q = qn;
        p = Some(pn);
    }
    contact_nested(r2, theta, v)
}

/// Finite-difference Jacobian of (ln V, D) with respect to q.
fn jacobian(r2: f64, theta: f64, p: &Point, lnv: f64) -> Option<[[f64; 2]; 2]> {
    let r = residual(p, lnv);
    let mut j = [[0.0; 2]; 2];
    for k in 0..2 {
        let mut q = p.q;
        q[k] += FD;
        let pk = eval(r2, theta, q)?;
        let rk = residual(&pk, lnv);
        j[0][k] = (rk[0] - r[0]) / FD;
        j[1][k] = (rk[1] - r[1]) / FD;
    }
    Some(j)
}

/// Fallback: the imposed-pressure contact bridge as a function of u, V_c(u) decreasing,
/// solved for V_c = v in asinh u.
fn contact_nested(r2: f64, theta: f64, v: f64) -> Option<(Point, [[f64; 2]; 2])> {
    let lnv = v.ln();
    let f = |w: f64| {
        let u = w.sinh();
        pc_mode::solve(r2, theta, u, 0.0).map(|(m, _)| (m.volume.ln() - lnv, m))
    };
    let (mut a, mut b) = (0.0_f64, 2.0_f64);
    let (mut fa, _) = f(a)?;
    let (mut fb, _) = f(b)?;
    let mut n = 0;
    while fa.signum() == fb.signum() {
        n += 1;
        if n > 20 {
            return None;
        }
        if fa < 0.0 {
            // even u = sinh(a) gives too little volume: go lower
            b = a;
            fb = fa;
            a -= 1.0;
            fa = f(a)?.0;
        } else {
            a = b;
            fa = fb;
            b += 1.0;
            fb = f(b)?.0;
        }
    }
    let (w, m) = illinois(f, a, fa, b, fb, 1e-14)?;
    let p = Point {
        q: [m.delta1.ln(), w],
        u: w.sinh(),
        m,
    };
    let j = jacobian(r2, theta, &p, lnv)?;
    Some((p, j))
}

/// Project `base` onto V = v along direction `n` (secant in the offset μ). Returns the point
/// and the last secant estimate of d ln V/dμ.
fn correct(
    r2: f64,
    theta: f64,
    lnv: f64,
    base: [f64; 2],
    n: [f64; 2],
    slope: f64,
    mu_max: f64,
) -> Option<(Point, f64)> {
    let at = |mu: f64| eval(r2, theta, [base[0] + mu * n[0], base[1] + mu * n[1]]);
    let mut m0 = 0.0;
    let p0 = at(m0)?;
    let mut h0 = p0.m.volume.ln() - lnv;
    if h0.abs() < 1e-12 {
        return Some((p0, slope));
    }
    let mut m1 = -h0 / slope;
    for _ in 0..30 {
        if m1.abs() > mu_max || !m1.is_finite() {
            return None;
        }
        let p1 = at(m1)?;
        let h1 = p1.m.volume.ln() - lnv;
        let sl = if m1 != m0 {
            (h1 - h0) / (m1 - m0)
        } else {
            slope
        };
        if h1.abs() < 1e-12 || (m1 - m0).abs() < 1e-15 {
            return Some((p1, sl));
        }
        let m2 = m1 - h1 * (m1 - m0) / (h1 - h0);
        m0 = m1;
        h0 = h1;
        m1 = m2;
    }
    None
}

fn normalize(v: [f64; 2]) -> [f64; 2] {
    let n = (v[0] * v[0] + v[1] * v[1]).sqrt();
    [v[0] / n, v[1] / n]
}

impl Branch {
    /// Trace the constant-volume branch of volume `v` (units R1³) from contact to rupture.
    pub fn trace(r2: f64, theta: f64, v: f64) -> Option<Branch> {
        if !(v > 0.0 && v.is_finite()) {
            return None;
        }
        let lnv = v.ln();
        let (p0, j) = contact(r2, theta, v)?;
        // Tangent ⟂ ∇ln V, oriented towards increasing D.
        let g = j[0];
        let mut t = normalize([-g[1], g[0]]);
        if j[1][0] * t[0] + j[1][1] * t[1] < 0.0 {
            t = [-t[0], -t[1]];
        }
        let mut slope = {
            let n = [-t[1], t[0]];
            g[0] * n[0] + g[1] * n[1]
        };
        let mut pts = vec![p0];
        let mut h = 0.02;
        loop {
            let last = *pts.last()?;
            let base = [last.q[0] + h * t[0], last.q[1] + h * t[1]];
            let n = [-t[1], t[0]];
            let Some((p, sl)) = correct(r2, theta, lnv, base, n, slope, h) else {
                h *= 0.5;
                if h < 1e-9 {
                    // The branch cannot be continued: its end is the rupture.
                    break;
                }
                continue;
            };
            if p.m.gap < last.m.gap {
                // D passed its maximum between the point before `last` and `p`.
                let a = if pts.len() >= 2 {
                    pts[pts.len() - 2]
                } else {
                    last
                };
                let rupt = Self::refine_max(r2, theta, lnv, &a, &p, slope)?;
                let c = [p.q[0] - a.q[0], p.q[1] - a.q[1]];
                let cc = c[0] * c[0] + c[1] * c[1];
                let lam_last = ((last.q[0] - a.q[0]) * c[0] + (last.q[1] - a.q[1]) * c[1]) / cc;
                if pts.len() >= 2 && rupt.1 < lam_last {
                    pts.pop();
                }
                pts.push(rupt.0);
                break;
            }
            // New tangent from the secant of the last two points; the corrector slope (only a
            // starting guess for the secant) from this step's corrector.
            t = normalize([p.q[0] - last.q[0], p.q[1] - last.q[1]]);
            if sl.is_finite() && sl != 0.0 && sl.signum() == slope.signum() {
                slope = sl;
            }
            pts.push(p);
            h = (h * 1.5).min(0.05);
            if pts.len() > 5000 {
                return None;
            }
        }
        Some(Branch {
            r2,
            theta,
            volume: v,
            points: pts,
        })
    }

    /// Maximum of D between branch points `a` and `b`, parametrised along their chord with the
    /// corrector perpendicular to it. Returns the point and its chord parameter.
    fn refine_max(
        r2: f64,
        theta: f64,
        lnv: f64,
        a: &Point,
        b: &Point,
        slope_hint: f64,
    ) -> Option<(Point, f64)> {
        let c = [b.q[0] - a.q[0], b.q[1] - a.q[1]];
        let len = (c[0] * c[0] + c[1] * c[1]).sqrt();
        let n = [-c[1] / len, c[0] / len];
        let slope = Self::normal_slope(r2, theta, lnv, a, n).unwrap_or(slope_hint);
        let (lam, _, p) = golden_max(
            |lam| {
                let base = [a.q[0] + lam * c[0], a.q[1] + lam * c[1]];
                correct(r2, theta, lnv, base, n, slope, len).map(|(p, _)| (p.m.gap, p))
            },
            0.0,
            1.0,
            48,
        )?;
        Some((p, lam))
    }

    fn normal_slope(r2: f64, theta: f64, lnv: f64, a: &Point, n: [f64; 2]) -> Option<f64> {
        let j = jacobian(r2, theta, a, lnv)?;
        Some(j[0][0] * n[0] + j[0][1] * n[1])
    }

    /// The rupture bridge (first maximum of D along the branch).
    pub fn rupture(&self) -> &Point {
        self.points
            .last()
            .expect("a branch has at least its contact point")
    }

    /// The bridge of this branch at gap `gap` (clamped to ≥ 0); `None` beyond rupture.
    pub fn at(&self, gap: f64) -> Option<Point> {
        let gap = gap.max(0.0);
        let pts = &self.points;
        let d_rupt = self.rupture().m.gap;
        if gap > d_rupt * (1.0 + RUPTURE_SLACK) {
            return None;
        }
        if gap >= d_rupt {
            return Some(*self.rupture());
        }
        let i = pts.partition_point(|p| p.m.gap < gap);
        if i < pts.len() && pts[i].m.gap == gap {
            return Some(pts[i]);
        }
        if i == 0 {
            return Some(pts[0]);
        }
        let (a, b) = (&pts[i - 1], &pts[i]);
        let lnv = self.volume.ln();
        let c = [b.q[0] - a.q[0], b.q[1] - a.q[1]];
        let len = (c[0] * c[0] + c[1] * c[1]).sqrt();
        let n = [-c[1] / len, c[0] / len];
        let slope = Self::normal_slope(self.r2, self.theta, lnv, a, n)?;
        let (_, p) = illinois(
            |lam| {
                let base = [a.q[0] + lam * c[0], a.q[1] + lam * c[1]];
                correct(self.r2, self.theta, lnv, base, n, slope, len)
                    .map(|(p, _)| (p.m.gap - gap, p))
            },
            0.0,
            a.m.gap - gap,
            1.0,
            b.m.gap - gap,
            1e-14,
        )?;
        Some(p)
    }
}
