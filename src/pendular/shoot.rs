//! One shooting integration of the axisymmetric Young–Laplace meridian (thesis eq. 7.1) from the
//! contact line on sphere 1 to its landing on sphere 2.
//!
//! Dimensionless units: sphere 1 has radius 1 and is centred at the origin, sphere 2 has radius
//! `r2` (any ratio), γ = 1, `u` = pc·R1/γ (> 0 suction). Arclength form
//! (research/pendular.md §1, robust through vertical tangents):
//! dx/ds = cos ψ, dy/ds = sin ψ, dψ/ds = u + cos ψ / y,
//! start (cos δ1, sin δ1) with ψ = δ1 + θ − π/2; landing at the first upward zero of
//! g(s) = y − r2·cos(θ + ψ); then δ2 = π/2 − θ − ψ and the centre of sphere 2 is
//! x + r2·cos δ2.
//!
//! The tangent is integrated as the unit vector (cos ψ, sin ψ) rather than ψ itself, so the
//! right-hand side needs no trigonometry: d(cos ψ)/ds = −sin ψ·ψ', d(sin ψ)/ds = cos ψ·ψ'.

use std::f64::consts::{FRAC_PI_2, PI};

/// Tolerance of the adaptive integrator (mixed absolute/relative, per step).
pub const SHOOT_TOL: f64 = 1e-10;

/// One Young–Laplace bridge in the dimensionless units of this module.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Meridian {
    /// Filling angle on sphere 1 (rad).
    pub delta1: f64,
    /// Filling angle on sphere 2 (rad).
    pub delta2: f64,
    /// Surface gap (thesis eq. 7.3 with the corrected signs, research note §1).
    pub gap: f64,
    /// Bridge volume (thesis eq. 7.2).
    pub volume: f64,
    /// Capillary force, > 0 attractive (eq. 7.4 as the exact first integral at contact line 1).
    pub force: f64,
    /// Liquid–gas area 2π∫y ds.
    pub area: f64,
    /// Neck radius (y where ψ crosses 0 from below), `None` if the meridian has no neck.
    pub neck: Option<f64>,
}

const N: usize = 6; // x, y, cos ψ, sin ψ, π∫y² dx, 2π∫y ds

#[inline]
fn rhs(u: f64, s: &[f64; N]) -> [f64; N] {
    let (c, sn, y) = (s[2], s[3], s[1]);
    let k = u + c / y; // dψ/ds
    [c, sn, -sn * k, c * k, PI * y * y * c, 2.0 * PI * y]
}

// Dormand–Prince 5(4) coefficients (Dormand & Prince 1980).
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

/// One DP5 step of size h from `s` (with its derivative `k1`); returns (new state, its
/// derivative (first-same-as-last), error norm).
fn dp_step(u: f64, s: &[f64; N], k1: &[f64; N], h: f64) -> ([f64; N], [f64; N], f64) {
    let mut t = [0.0; N];
    for i in 0..N {
        t[i] = s[i] + h * A21 * k1[i];
    }
    let k2 = rhs(u, &t);
    for i in 0..N {
        t[i] = s[i] + h * (A31 * k1[i] + A32 * k2[i]);
    }
    let k3 = rhs(u, &t);
    for i in 0..N {
        t[i] = s[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
    }
    let k4 = rhs(u, &t);
    for i in 0..N {
        t[i] = s[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
    }
    let k5 = rhs(u, &t);
    for i in 0..N {
        t[i] = s[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
    }
    let k6 = rhs(u, &t);
    let mut out = [0.0; N];
    for i in 0..N {
        out[i] = s[i] + h * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i]);
    }
    let k7 = rhs(u, &out);
    let mut err: f64 = 0.0;
    for i in 0..N {
        let e = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
        let sc = SHOOT_TOL * (1.0 + s[i].abs().max(out[i].abs()));
        err = err.max((e / sc).abs());
    }
    (out, k7, err)
}

/// g = y − r2·cos(θ + ψ), with cos(θ + ψ) = cos θ cos ψ − sin θ sin ψ.
#[inline]
fn landing_g(r2: f64, ct: f64, st: f64, s: &[f64; N]) -> f64 {
    s[1] - r2 * (ct * s[2] - st * s[3])
}

/// Shoot from filling angle `delta1` on sphere 1 at dimensionless pressure `u`. `None` if the
/// meridian pinches, curls back or never lands on sphere 2 (no bridge with these parameters).
pub fn shoot(r2: f64, theta: f64, u: f64, delta1: f64) -> Option<Meridian> {
    if !(delta1 > 0.0 && delta1 < PI && r2 > 0.0 && u.is_finite()) {
        return None;
    }
    let (sd, cd) = (delta1.sin(), delta1.cos());
    let (ct, st) = (theta.cos(), theta.sin());
    let psi0 = delta1 + theta - FRAC_PI_2;
    let mut s = [cd, sd, psi0.cos(), psi0.sin(), 0.0, 0.0];
    let mut g = landing_g(r2, ct, st, &s);
    // Bridge length scale: never longer than a few radii of the larger sphere.
    let s_max = 20.0 * (1.0 + r2);
    let mut h = 0.05 * sd.clamp(1e-6, 1.0);
    let mut arc = 0.0;
    let mut neck: Option<f64> = None;
    let mut k1 = rhs(u, &s);
    let mut steps = 0usize;
    // Net turning of the tangent (rad), to stop meridians that curl up.
    let mut turned = 0.0_f64;
    // F/(2πγ) from the first integral at contact line 1 (research note §1).
    let f_half = sd * (delta1 + theta).sin() + 0.5 * u * sd * sd;
    loop {
        steps += 1;
        if steps > 20_000 || arc > s_max {
            return None;
        }
        let (new, k_new, err) = dp_step(u, &s, &k1, h);
        if err.is_nan() || err > 1.0 || !new[1].is_finite() {
            h *= if err.is_finite() {
                (0.9 * err.powf(-0.2)).clamp(0.1, 0.5)
            } else {
                0.1
            };
            if h < 1e-14 {
                return None;
            }
            continue;
        }
        turned += (s[2] * new[3] - s[3] * new[2]).atan2(s[2] * new[2] + s[3] * new[3]);
        if new[1] <= 0.0 || turned.abs() > 1.5 * PI {
            return None;
        }
        let g_new = landing_g(r2, ct, st, &new);
        if s[3] < 0.0 && new[3] >= 0.0 && new[2] > 0.0 && neck.is_none() {
            // Neck: ψ = 0, so F/(2πγ) = y + (u/2)y²; the root nearest the interpolated y.
            let w = -s[3] / (new[3] - s[3]);
            let y_lin = s[1] + w * (new[1] - s[1]);
            neck = Some(neck_root(u, f_half, y_lin));
        }
        if g < 0.0 && g_new >= 0.0 {
            // Landing inside this step: Illinois regula falsi on the step length.
            let (mut a, mut ga) = (0.0_f64, g);
            let (mut b, mut gb) = (h, g_new);
            let mut side = 0i32;
            let mut it = 0;
            let best = loop {
                let c = (a * gb - b * ga) / (gb - ga);
                let c = if c > a && c < b { c } else { 0.5 * (a + b) };
                let (stt, _, _) = dp_step(u, &s, &k1, c);
                let gc = landing_g(r2, ct, st, &stt);
                it += 1;
                if gc.abs() < 1e-15 || (b - a) < 1e-16 * (1.0 + arc) || it == 60 {
                    break stt;
                }
                if (gc < 0.0) == (ga < 0.0) {
                    a = c;
                    ga = gc;
                    if side == -1 {
                        gb *= 0.5;
                    }
                    side = -1;
                } else {
                    b = c;
                    gb = gc;
                    if side == 1 {
                        ga *= 0.5;
                    }
                    side = 1;
                }
            };
            return Some(finish(r2, theta, delta1, f_half, &best, neck));
        }
        arc += h;
        s = new;
        g = g_new;
        k1 = k_new;
        h *= (0.9 * err.max(1e-10).powf(-0.2)).clamp(0.2, 4.0);
        h = h.min(0.1);
    }
}

fn neck_root(u: f64, f_half: f64, y_guess: f64) -> f64 {
    if u.abs() < 1e-300 {
        return f_half;
    }
    let disc = (1.0 + 2.0 * u * f_half).max(0.0).sqrt();
    let small = 2.0 * f_half / (1.0 + disc);
    let large = -(1.0 + disc) / u;
    if (small - y_guess).abs() <= (large - y_guess).abs() {
        small
    } else {
        large
    }
}

fn finish(
    r2: f64,
    theta: f64,
    delta1: f64,
    f_half: f64,
    end: &[f64; N],
    neck: Option<f64>,
) -> Meridian {
    let delta2 = FRAC_PI_2 - theta - end[3].atan2(end[2]);
    let c2 = end[0] + r2 * delta2.cos();
    let cap = |r: f64, d: f64| PI * r * r * r * (1.0 - d.cos()).powi(2) * (2.0 + d.cos()) / 3.0;
    Meridian {
        delta1,
        delta2,
        gap: c2 - 1.0 - r2,
        // eq. 7.2: π∫y²dx minus the two spherical caps inside the bridge.
        volume: end[4] - cap(1.0, delta1) - cap(r2, delta2),
        force: 2.0 * PI * f_half,
        area: end[5],
        neck,
    }
}

/// Force from the first integral at contact line 2 (an independent evaluation used by tests).
pub fn force_at_contact2(r2: f64, theta: f64, u: f64, m: &Meridian) -> f64 {
    let y = r2 * m.delta2.sin();
    // ψ at landing = π/2 − θ − δ2, so cos ψ = sin(δ2 + θ).
    2.0 * PI * (y * (m.delta2 + theta).sin() + 0.5 * u * y * y)
}
