//! Physical-unit API of the bridge solver: two spheres R1, R2 at surface gap D (overlap clamped
//! to contact, decision D1), contact angle θ, tension γ, and either pc (thesis eq. 7.5) or the
//! volume V (eq. 7.6). Internally lengths are scaled by R1, pressures by γ/R1 (module
//! [`super::shoot`]); sphere 1 is the first sphere given (no reordering, so the R1 ↔ R2
//! symmetry is a property of the solver, checked by tests).

use super::pc_mode::RUPTURE_SLACK;
use super::shoot::Meridian;
use super::{pc_mode, volume_mode};
use thiserror::Error;

/// The two spheres and the liquid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pair {
    /// Radius of sphere 1 (m).
    pub r1: f64,
    /// Radius of sphere 2 (m).
    pub r2: f64,
    /// Surface gap ‖c2 − c1‖ − R1 − R2 (m); < 0 (overlap) is treated as contact.
    pub gap: f64,
    /// Contact angle θ (rad), measured through the liquid.
    pub theta: f64,
    /// W–NW interfacial tension γ (N/m).
    pub gamma: f64,
}

/// One bridge in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bridge {
    /// Capillary force along the centre line (N), > 0 attractive (eq. 7.4).
    pub force: f64,
    /// Liquid volume (m³, eq. 7.2).
    pub volume: f64,
    /// Capillary pressure p_NW − p_W (Pa), > 0 suction.
    pub pc: f64,
    /// Neck radius (m); `None` if the meridian has no neck.
    pub neck_radius: Option<f64>,
    /// Filling angle on sphere 1 (rad).
    pub delta1: f64,
    /// Filling angle on sphere 2 (rad).
    pub delta2: f64,
    /// Liquid–gas area (m²).
    pub area: f64,
    /// Gap used (m): the input gap clamped to ≥ 0.
    pub gap: f64,
    /// Rupture distance (m) of this bridge's mode: D_rupt(pc) at fixed pc, D_rupt(V) at fixed V.
    pub rupture_distance: f64,
}

/// Why no bridge was returned.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum BridgeError {
    #[error("invalid {field} = {value}: {why}")]
    Invalid {
        field: &'static str,
        value: f64,
        why: &'static str,
    },
    #[error("gap {gap:e} m is beyond the rupture distance {rupture:e} m: no bridge")]
    BeyondRupture { gap: f64, rupture: f64 },
    #[error("no Young–Laplace bridge: {0}")]
    NoSolution(&'static str),
}

fn check(pair: &Pair) -> Result<(), BridgeError> {
    let bad = |field, value, why| Err(BridgeError::Invalid { field, value, why });
    if !(pair.r1 > 0.0 && pair.r1.is_finite()) {
        return bad("r1", pair.r1, "must be positive and finite");
    }
    if !(pair.r2 > 0.0 && pair.r2.is_finite()) {
        return bad("r2", pair.r2, "must be positive and finite");
    }
    if !pair.gap.is_finite() {
        return bad("gap", pair.gap, "must be finite");
    }
    if !(pair.theta >= 0.0 && pair.theta < std::f64::consts::FRAC_PI_2) {
        return bad("theta", pair.theta, "must be in [0, π/2) rad");
    }
    if !(pair.gamma > 0.0 && pair.gamma.is_finite()) {
        return bad("gamma", pair.gamma, "must be positive and finite");
    }
    Ok(())
}

fn to_si(pair: &Pair, m: &Meridian, u: f64, rupture: f64) -> Bridge {
    let r = pair.r1;
    Bridge {
        force: m.force * pair.gamma * r,
        volume: m.volume * r * r * r,
        pc: u * pair.gamma / r,
        neck_radius: m.neck.map(|y| y * r),
        delta1: m.delta1,
        delta2: m.delta2,
        area: m.area * r * r,
        gap: pair.gap.max(0.0),
        rupture_distance: rupture * r,
    }
}

/// Imposed-pressure bridge (eq. 7.5) on the fixed-pc-stable branch.
pub fn solve_pc(pair: &Pair, pc: f64) -> Result<Bridge, BridgeError> {
    check(pair)?;
    if !pc.is_finite() {
        return Err(BridgeError::Invalid {
            field: "pc",
            value: pc,
            why: "must be finite",
        });
    }
    let (r2, u) = (pair.r2 / pair.r1, pc * pair.r1 / pair.gamma);
    let gap = pair.gap.max(0.0) / pair.r1;
    let rupt = pc_mode::rupture(r2, pair.theta, u)
        .ok_or(BridgeError::NoSolution("no meridian family at this pc"))?;
    if gap > rupt.gap * (1.0 + RUPTURE_SLACK) {
        return Err(BridgeError::BeyondRupture {
            gap: pair.gap,
            rupture: rupt.gap * pair.r1,
        });
    }
    let m = pc_mode::solve_with(r2, pair.theta, u, gap, &rupt)
        .ok_or(BridgeError::NoSolution("fixed-pc branch not bracketed"))?;
    Ok(to_si(pair, &m, u, rupt.gap))
}

/// Constant-volume bridge (eq. 7.6) on the branch that starts at contact.
pub fn solve_volume(pair: &Pair, volume: f64) -> Result<Bridge, BridgeError> {
    check(pair)?;
    if !(volume > 0.0 && volume.is_finite()) {
        return Err(BridgeError::Invalid {
            field: "volume",
            value: volume,
            why: "must be positive and finite",
        });
    }
    let r = pair.r1;
    let br = volume_mode::Branch::trace(pair.r2 / r, pair.theta, volume / (r * r * r))
        .ok_or(BridgeError::NoSolution("constant-volume branch not found"))?;
    let rupt = br.rupture().m.gap;
    if pair.gap / r > rupt * (1.0 + RUPTURE_SLACK) {
        return Err(BridgeError::BeyondRupture {
            gap: pair.gap,
            rupture: rupt * r,
        });
    }
    let p = br.at(pair.gap / r).ok_or(BridgeError::NoSolution(
        "constant-volume branch not bracketed",
    ))?;
    Ok(to_si(pair, &p.m, p.u, rupt))
}

/// D_rupt(pc) (m): the largest gap with a bridge at this pc.
pub fn rupture_pc(pair: &Pair, pc: f64) -> Result<f64, BridgeError> {
    check(pair)?;
    pc_mode::rupture(pair.r2 / pair.r1, pair.theta, pc * pair.r1 / pair.gamma)
        .map(|m| m.gap * pair.r1)
        .ok_or(BridgeError::NoSolution("no meridian family at this pc"))
}

/// D_rupt(V) (m): the constant-volume rupture distance.
pub fn rupture_volume(pair: &Pair, volume: f64) -> Result<f64, BridgeError> {
    check(pair)?;
    let r = pair.r1;
    volume_mode::Branch::trace(pair.r2 / r, pair.theta, volume / (r * r * r))
        .map(|b| b.rupture().m.gap * r)
        .ok_or(BridgeError::NoSolution("constant-volume branch not found"))
}
