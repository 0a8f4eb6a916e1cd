//! Cached bridge tables built by this crate's own solver (no external table files), for the
//! many-pairs update inside a DEM loop (research/pendular.md §6.2).
//!
//! Coordinates (lengths in the smaller radius R_s, γ = 1; r = R_big/R_s ∈ [1, r_max]):
//! - imposed pressure: (ρ, asinh u, τ) with ρ = √(ln r), u = pc·R_s/γ ∈ [0, u_max];
//! - constant volume: (ρ, ln V*, τ) with V* = V/R_s³ ∈ [V_min, V_max];
//! - τ = √(1 − D/D_rupt) ∈ [0, 1] (τ = 1 contact, τ = 0 rupture), tabulated at nodes
//!   uniform in σ ≈ (2/π)·asin τ (an arcsine-free polynomial form, see `tau_coord`; nodes
//!   τ = sin(πσ/2) before session 6). D_rupt is its own 2-D table,
//!   so rupture is the explicit test D > D_rupt and no cell straddles it (unlike YADE's
//!   "blend to zero", §3.1). Both branches end in a fold, where every quantity varies like
//!   √(D_rupt − D): smooth in τ, singular in D.
//!
//! Interpolation: 4-point Lagrange (cubic) along each axis (64 nodes per 3-D lookup) of
//! ln F, ln V (pc table) or u·√V* (volume table), ln δ1, ln δ2; ln D_rupt on 16 nodes. Accuracy
//! against the direct solve is measured by tests/pendular_table.rs and recorded in
//! ARCHITECTURE.md.

use super::pc_mode;
use super::volume_mode::Branch;
use rayon::prelude::*;
use std::f64::consts::{FRAC_2_PI, FRAC_PI_2, FRAC_PI_4};
use thiserror::Error;

/// Grid of the tables.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableSpec {
    /// Contact angle (rad).
    pub theta: f64,
    /// Largest radius ratio R_big/R_small.
    pub r_max: f64,
    /// Nodes in ρ = √(ln r).
    pub n_r: usize,
    /// Largest u = pc·R_s/γ of the pc table.
    pub u_max: f64,
    /// Nodes in asinh u over [0, asinh u_max].
    pub n_u: usize,
    /// Volume range V/R_s³ of the volume table.
    pub v_min: f64,
    pub v_max: f64,
    /// Nodes in ln V*.
    pub n_v: usize,
    /// Nodes in τ.
    pub n_tau: usize,
}

impl Default for TableSpec {
    fn default() -> Self {
        TableSpec {
            theta: 0.0,
            r_max: 3.0,
            n_r: 9,
            u_max: 2000.0,
            n_u: 72,
            v_min: 1e-6,
            v_max: 0.3,
            n_v: 40,
            n_tau: 33,
        }
    }
}

#[derive(Debug, Error)]
pub enum TableError {
    #[error("invalid table spec: {0}")]
    Spec(&'static str),
    #[error("no {mode} bridge at table node r = {r}, x = {x}, τ = {tau}")]
    Node {
        mode: &'static str,
        r: f64,
        x: f64,
        tau: f64,
    },
}

/// Why a lookup returned no bridge.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Miss {
    /// The gap is beyond the rupture distance: no bridge.
    Ruptured,
    /// The query lies outside the table (radius ratio, pc or volume): use the direct solver.
    OutOfRange,
}

/// One bridge from the tables, SI units (see [`super::Bridge`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableBridge {
    pub force: f64,
    pub volume: f64,
    pub pc: f64,
    pub delta1: f64,
    pub delta2: f64,
    pub rupture_distance: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Axis {
    lo: f64,
    step: f64,
    pub(crate) n: usize,
}

impl Axis {
    fn new(lo: f64, hi: f64, n: usize) -> Axis {
        Axis {
            lo,
            step: (hi - lo) / (n - 1) as f64,
            n,
        }
    }
    fn at(&self, i: usize) -> f64 {
        self.lo + self.step * i as f64
    }
    /// First of the 4 nodes and the cubic Lagrange weights at x (None outside the axis).
    #[inline]
    pub(crate) fn weights(&self, x: f64) -> Option<(usize, [f64; 4])> {
        let t = (x - self.lo) / self.step;
        let top = (self.n - 1) as f64;
        if !(t >= -1e-12 && t <= top + 1e-12) {
            return None;
        }
        // t > −1e-12 here, so truncation is the floor wherever it matters (t ∈ (−1e-12, 0)
        // clamps to node 0 either way); `as` is one instruction, `floor` a libm call on the
        // baseline x86-64 target.
        let i0 = (t as isize - 1).clamp(0, self.n as isize - 4) as usize;
        let z = t - i0 as f64; // nodes at 0, 1, 2, 3
        let (a, b, c, d) = (z, z - 1.0, z - 2.0, z - 3.0);
        Some((
            i0,
            [
                -b * c * d / 6.0,
                a * c * d / 2.0,
                -a * b * d / 2.0,
                a * b * c / 6.0,
            ],
        ))
    }
}

const NV: usize = 4;

/// Largest number of σ nodes (the size of a [`ForceCurve`]).
pub const MAX_TAU: usize = 48;

/// The force of one bridge as a function of its gap at fixed (R1, R2, V) or (R1, R2, pc): the
/// table contracted over the radius-ratio and volume/pressure axes once (at bridge creation,
/// or when the reservoir pc changes), so that a DEM step costs two square roots, one division,
/// a 4-point cubic and one exponential per bridge. Identical (to rounding) to the full lookup.
/// Many bridges: [`super::bank::BridgeBank`] stores the same curves contiguously in f32.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceCurve {
    /// Rupture distance (m).
    pub rupture_distance: f64,
    pub(crate) f_scale: f64,
    pub(crate) sigma: Axis,
    pub(crate) ln_f: [f64; MAX_TAU],
}

impl ForceCurve {
    /// Capillary force (N) at `gap` (m; overlap = contact), `None` beyond rupture.
    #[inline]
    pub fn force(&self, gap: f64) -> Option<f64> {
        if gap > self.rupture_distance {
            return None;
        }
        let (i0, w) = self.sigma.weights(tau_coord(gap, self.rupture_distance))?;
        let f = &self.ln_f[i0..i0 + 4];
        Some((w[0] * f[0] + w[1] * f[1] + w[2] * f[2] + w[3] * f[3]).exp() * self.f_scale)
    }
}

/// Values on a 3-D grid (r, x, τ), τ fastest.
#[derive(Debug, Clone)]
struct Grid3 {
    ax: [Axis; 3],
    v: Vec<[f64; NV]>,
}

impl Grid3 {
    #[inline]
    fn interp(&self, w: &[(usize, [f64; 4]); 3]) -> [f64; NV] {
        let (n1, n2) = (self.ax[1].n, self.ax[2].n);
        let mut out = [0.0; NV];
        for (a, wa) in w[0].1.iter().enumerate() {
            for (b, wb) in w[1].1.iter().enumerate() {
                let wab = wa * wb;
                let base = ((w[0].0 + a) * n1 + w[1].0 + b) * n2 + w[2].0;
                for (c, wc) in w[2].1.iter().enumerate() {
                    let wt = wab * wc;
                    let node = &self.v[base + c];
                    for (o, x) in out.iter_mut().zip(node) {
                        *o += wt * x;
                    }
                }
            }
        }
        out
    }
}

/// ln D_rupt on the 2-D grid (r, x).
#[derive(Debug, Clone)]
struct Grid2 {
    n1: usize,
    v: Vec<f64>,
}

impl Grid2 {
    #[inline]
    fn interp(&self, w0: &(usize, [f64; 4]), w1: &(usize, [f64; 4])) -> f64 {
        let mut out = 0.0;
        for (a, wa) in w0.1.iter().enumerate() {
            for (b, wb) in w1.1.iter().enumerate() {
                out += wa * wb * self.v[(w0.0 + a) * self.n1 + w1.0 + b];
            }
        }
        out
    }
}

/// Imposed-pressure and constant-volume tables for one contact angle.
#[derive(Debug, Clone)]
pub struct BridgeTables {
    pub spec: TableSpec,
    pc: Grid3,
    pc_rupt: Grid2,
    vol: Grid3,
    vol_rupt: Grid2,
}

fn tau_gap(tau: f64, d_rupt: f64) -> f64 {
    (1.0 - tau * tau) * d_rupt
}

/// Radius ratio of ratio-axis coordinate ρ = √(ln r).
#[inline]
fn ratio_of(rho: f64) -> f64 {
    (rho * rho).exp()
}

/// Ratio-axis coordinate ρ = √(ln r) of r ≥ 1.
#[inline]
fn rho_of(ratio: f64) -> f64 {
    ratio.ln().max(0.0).sqrt()
}

/// Odd quintic p(x) ≈ atan x on [−1, 1] with p(±1) = ±π/4, p′(0) = 1 and p′(±1) = ½ (as atan),
/// strictly increasing (p′ ≥ ½ there); |p − atan| ≤ 3.4e-3. Coefficients of x³ and x⁵.
const P5: f64 = (3.0 * (1.0 - FRAC_PI_4) - 0.5) / 2.0;
const P3: f64 = FRAC_PI_4 - 1.0 - P5;

#[inline]
fn p_atan(x: f64) -> f64 {
    let x2 = x * x;
    x * (1.0 + x2 * (P3 + x2 * P5))
}

/// The table coordinate σ ∈ [0, 1] of a gap (clamped to contact; σ = 1 contact, σ = 0
/// rupture), inverse of [`node_tau`]. With s = D/D_rupt, τ = √(1 − s) = sin φ and √s = cos φ,
/// so φ = π/4 + atan x with x = (τ − √s)/(τ + √s) (tan(φ − π/4), exact). σ = ½ + (2/π)·p(x)
/// replaces atan by the polynomial [`p_atan`]: σ is a smooth, strictly increasing function of φ
/// within 2.2e-3 of the earlier arcsine coordinate 2φ/π, so the nodes keep its distribution
/// (clustered towards contact, s ≈ (π/2)²(1 − σ)², where constant-volume forces are steep: F
/// halves between s = 0 and 0.1 at V* = 10⁻⁴, research note §6.3; smooth at rupture, where
/// every quantity varies like √(D_rupt − D), i.e. linearly in τ) at two square roots and one
/// division instead of a libm arcsine per query.
#[inline]
pub(crate) fn tau_coord(gap: f64, d_rupt: f64) -> f64 {
    let s = (gap.max(0.0) / d_rupt).min(1.0);
    let (tau, a) = ((1.0 - s).sqrt(), s.sqrt());
    0.5 + FRAC_2_PI * p_atan((tau - a) / (tau + a))
}

/// τ = √(1 − D/D_rupt) of table node coordinate σ ∈ [0, 1] (inverse of [`tau_coord`]):
/// p(x) = (σ − ½)·π/2 solved by bisection (p is increasing), then τ = sin(π/4 + atan x).
fn node_tau(sigma: f64) -> f64 {
    if sigma <= 0.0 {
        return 0.0;
    }
    if sigma >= 1.0 {
        return 1.0;
    }
    let target = (sigma - 0.5) * FRAC_PI_2;
    let (mut lo, mut hi) = (-1.0f64, 1.0f64);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if p_atan(mid) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (FRAC_PI_4 + (0.5 * (lo + hi)).atan()).sin()
}

impl BridgeTables {
    /// Build both tables with the direct solver (parallel over (r, x) nodes; each node is
    /// independent, so the result does not depend on the thread count).
    pub fn build(spec: TableSpec) -> Result<BridgeTables, TableError> {
        if !(spec.r_max >= 1.0 && spec.n_r >= 4 && spec.n_u >= 4 && spec.n_v >= 4) {
            return Err(TableError::Spec("r_max ≥ 1 and at least 4 nodes per axis"));
        }
        if spec.n_tau > MAX_TAU {
            return Err(TableError::Spec("n_tau ≤ MAX_TAU"));
        }
        if !(spec.n_tau >= 4 && spec.u_max > 0.0 && spec.v_min > 0.0 && spec.v_max > spec.v_min) {
            return Err(TableError::Spec("n_tau ≥ 4, u_max > 0, 0 < v_min < v_max"));
        }
        // Ratio axis ρ = √(ln r): D_rupt(V) bends sharply just above r = 1 (cubic in ln r is
        // off by 3e-4 there, in ρ by 3e-5). r_max = 1 still needs a non-degenerate axis.
        let ar = Axis::new(0.0, spec.r_max.ln().max(1e-6).sqrt(), spec.n_r);
        let au = Axis::new(0.0, spec.u_max.asinh(), spec.n_u);
        let av = Axis::new(spec.v_min.ln(), spec.v_max.ln(), spec.n_v);
        let at = Axis::new(0.0, 1.0, spec.n_tau);
        let th = spec.theta;

        let nodes = |n: usize| -> Vec<(usize, usize)> {
            (0..spec.n_r)
                .flat_map(|i| (0..n).map(move |j| (i, j)))
                .collect()
        };
        type Col = (f64, Vec<[f64; NV]>);
        let pc_cols: Vec<Result<Col, TableError>> = nodes(spec.n_u)
            .par_iter()
            .map(|&(i, j)| {
                let (r, u) = (ratio_of(ar.at(i)), au.at(j).sinh());
                let err = |tau| TableError::Node {
                    mode: "pc",
                    r,
                    x: u,
                    tau,
                };
                let rupt = pc_mode::rupture(r, th, u).ok_or(err(0.0))?;
                // Sweep from rupture (τ = 0) to contact (τ = 1): each node's root lies between
                // the previous node and a bound beyond contact (D < 0).
                let hi = pc_mode::upper_bracket(r, th, u, &rupt, 0.0).ok_or(err(1.0))?;
                let mut lo = (rupt.delta1, rupt.gap);
                let mut col = Vec::with_capacity(spec.n_tau);
                for k in 0..spec.n_tau {
                    let tau = node_tau(at.at(k));
                    let m = if k == 0 {
                        rupt
                    } else {
                        pc_mode::solve_between(r, th, u, tau_gap(tau, rupt.gap), lo, hi)
                            .ok_or(err(tau))?
                    };
                    lo = (m.delta1, m.gap);
                    col.push([m.force.ln(), m.volume.ln(), m.delta1.ln(), m.delta2.ln()]);
                }
                Ok((rupt.gap.ln(), col))
            })
            .collect();
        let vol_cols: Vec<Result<Col, TableError>> = nodes(spec.n_v)
            .par_iter()
            .map(|&(i, j)| {
                let (r, v) = (ratio_of(ar.at(i)), av.at(j).exp());
                let err = |tau| TableError::Node {
                    mode: "volume",
                    r,
                    x: v,
                    tau,
                };
                let br = Branch::trace(r, th, v).ok_or(err(1.0))?;
                let d_rupt = br.rupture().m.gap;
                let mut col = Vec::with_capacity(spec.n_tau);
                for k in 0..spec.n_tau {
                    let tau = node_tau(at.at(k));
                    let p = if k == 0 {
                        *br.rupture()
                    } else {
                        br.at(tau_gap(tau, d_rupt)).ok_or(err(tau))?
                    };
                    let m = p.m;
                    col.push([m.force.ln(), p.u * v.sqrt(), m.delta1.ln(), m.delta2.ln()]);
                }
                Ok((d_rupt.ln(), col))
            })
            .collect();
        let assemble =
            |cols: Vec<Result<Col, TableError>>, ax1: Axis| -> Result<(Grid3, Grid2), TableError> {
                let mut v = Vec::new();
                let mut rv = Vec::new();
                for c in cols {
                    let (d, col) = c?;
                    rv.push(d);
                    v.extend(col);
                }
                Ok((
                    Grid3 {
                        ax: [ar, ax1, at],
                        v,
                    },
                    Grid2 { n1: ax1.n, v: rv },
                ))
            };
        let (pc, pc_rupt) = assemble(pc_cols, au)?;
        let (vol, vol_rupt) = assemble(vol_cols, av)?;
        Ok(BridgeTables {
            spec,
            pc,
            pc_rupt,
            vol,
            vol_rupt,
        })
    }

    /// Sort the radii: (R_small, ratio, swapped).
    #[inline]
    fn norm(r1: f64, r2: f64) -> (f64, f64, bool) {
        if r1 <= r2 {
            (r1, r2 / r1, false)
        } else {
            (r2, r1 / r2, true)
        }
    }

    #[inline]
    fn lookup(
        &self,
        g: &Grid3,
        gr: &Grid2,
        lr: f64,
        x: f64,
        gap: f64,
    ) -> Result<([f64; NV], f64), Miss> {
        let w0 = g.ax[0].weights(lr).ok_or(Miss::OutOfRange)?;
        let w1 = g.ax[1].weights(x).ok_or(Miss::OutOfRange)?;
        let d_rupt = gr.interp(&w0, &w1).exp();
        if gap > d_rupt {
            return Err(Miss::Ruptured);
        }
        let w2 = g.ax[2]
            .weights(tau_coord(gap, d_rupt))
            .ok_or(Miss::OutOfRange)?;
        Ok((g.interp(&[w0, w1, w2]), d_rupt))
    }

    /// Imposed-pressure bridge (eq. 7.5) from the table; overlap clamped to contact.
    #[inline]
    pub fn pc(&self, r1: f64, r2: f64, gap: f64, pc: f64, gamma: f64) -> Result<TableBridge, Miss> {
        let (rs, ratio, sw) = Self::norm(r1, r2);
        let u = pc * rs / gamma;
        let (v, d) = self.lookup(&self.pc, &self.pc_rupt, rho_of(ratio), u.asinh(), gap / rs)?;
        let (d1, d2) = (v[2].exp(), v[3].exp());
        let (delta1, delta2) = if sw { (d2, d1) } else { (d1, d2) };
        Ok(TableBridge {
            force: v[0].exp() * gamma * rs,
            volume: v[1].exp() * rs * rs * rs,
            pc,
            delta1,
            delta2,
            rupture_distance: d * rs,
        })
    }

    /// Constant-volume bridge (eq. 7.6) from the table; overlap clamped to contact.
    #[inline]
    pub fn volume(
        &self,
        r1: f64,
        r2: f64,
        gap: f64,
        volume: f64,
        gamma: f64,
    ) -> Result<TableBridge, Miss> {
        let (rs, ratio, sw) = Self::norm(r1, r2);
        let vs = volume / (rs * rs * rs);
        let (v, d) = self.lookup(&self.vol, &self.vol_rupt, rho_of(ratio), vs.ln(), gap / rs)?;
        let (d1, d2) = (v[2].exp(), v[3].exp());
        let (delta1, delta2) = if sw { (d2, d1) } else { (d1, d2) };
        Ok(TableBridge {
            force: v[0].exp() * gamma * rs,
            volume,
            pc: v[1] / vs.sqrt() * gamma / rs,
            delta1,
            delta2,
            rupture_distance: d * rs,
        })
    }

    fn curve(
        g: &Grid3,
        gr: &Grid2,
        lr: f64,
        x: f64,
        rs: f64,
        gamma: f64,
    ) -> Result<ForceCurve, Miss> {
        let w0 = g.ax[0].weights(lr).ok_or(Miss::OutOfRange)?;
        let w1 = g.ax[1].weights(x).ok_or(Miss::OutOfRange)?;
        let (n1, n2) = (g.ax[1].n, g.ax[2].n);
        let mut ln_f = [0.0; MAX_TAU];
        for (a, wa) in w0.1.iter().enumerate() {
            for (b, wb) in w1.1.iter().enumerate() {
                let wab = wa * wb;
                let base = ((w0.0 + a) * n1 + w1.0 + b) * n2;
                for (k, f) in ln_f.iter_mut().take(n2).enumerate() {
                    *f += wab * g.v[base + k][0];
                }
            }
        }
        Ok(ForceCurve {
            rupture_distance: gr.interp(&w0, &w1).exp() * rs,
            f_scale: gamma * rs,
            sigma: g.ax[2],
            ln_f,
        })
    }

    /// [`ForceCurve`] of a constant-volume bridge (eq. 7.6).
    pub fn volume_curve(
        &self,
        r1: f64,
        r2: f64,
        volume: f64,
        gamma: f64,
    ) -> Result<ForceCurve, Miss> {
        let (rs, ratio, _) = Self::norm(r1, r2);
        let x = (volume / (rs * rs * rs)).ln();
        Self::curve(&self.vol, &self.vol_rupt, rho_of(ratio), x, rs, gamma)
    }

    /// [`ForceCurve`] of an imposed-pressure bridge (eq. 7.5).
    pub fn pc_curve(&self, r1: f64, r2: f64, pc: f64, gamma: f64) -> Result<ForceCurve, Miss> {
        let (rs, ratio, _) = Self::norm(r1, r2);
        let x = (pc * rs / gamma).asinh();
        Self::curve(&self.pc, &self.pc_rupt, rho_of(ratio), x, rs, gamma)
    }

    /// Constant-volume rupture distance D_rupt(V) (m) from the table.
    pub fn rupture_volume(&self, r1: f64, r2: f64, volume: f64) -> Result<f64, Miss> {
        let (rs, ratio, _) = Self::norm(r1, r2);
        let w0 = self.vol.ax[0]
            .weights(rho_of(ratio))
            .ok_or(Miss::OutOfRange)?;
        let w1 = self.vol.ax[1]
            .weights((volume / (rs * rs * rs)).ln())
            .ok_or(Miss::OutOfRange)?;
        Ok(self.vol_rupt.interp(&w0, &w1).exp() * rs)
    }

    /// Fixed-pressure rupture distance D_rupt(pc) (m) from the table.
    pub fn rupture_pc(&self, r1: f64, r2: f64, pc: f64, gamma: f64) -> Result<f64, Miss> {
        let (rs, ratio, _) = Self::norm(r1, r2);
        let w0 = self.pc.ax[0]
            .weights(rho_of(ratio))
            .ok_or(Miss::OutOfRange)?;
        let w1 = self.pc.ax[1]
            .weights((pc * rs / gamma).asinh())
            .ok_or(Miss::OutOfRange)?;
        Ok(self.pc_rupt.interp(&w0, &w1).exp() * rs)
    }
}
