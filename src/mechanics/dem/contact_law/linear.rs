//! The linear law of the thesis (eqs. 3.25–3.30; dem.md §§3–4): YADE's
//! Ip2_FrictMat_FrictMat_FrictPhys + Law2_ScGeom_FrictPhys_CundallStrack. The stored
//! coefficients are the constant stiffnesses kn, ks (N/m); `Material::ks_kn` is the ratio
//! ks/kn (YADE's `poisson` attribute under this Ip2).

use super::{tan_phi, Law, Phys};
use crate::mechanics::dem::state::Material;
use crate::mechanics::dem::DemError;

/// The linear law.
pub struct Linear;

/// Contact stiffnesses of Ip2_FrictMat_FrictMat_FrictPhys (dem.md §3; thesis eqs. 3.28–3.29):
/// kn = 2·Ea·Ra·Eb·Rb/(Ea·Ra + Eb·Rb), ks = 2·Ea·Ra·νa·Eb·Rb·νb/(Ea·Ra·νa + Eb·Rb·νb),
/// tan φ = tan(min(φa, φb)). For a wall–sphere pair Ra = Rb = r (so kn = E·r, decision D2).
pub fn ip2_stiffness(ma: &Material, ra: f64, mb: &Material, rb: f64) -> (f64, f64, f64) {
    let (ea, eb) = (ma.young * ra, mb.young * rb);
    let kn = 2.0 * ea * eb / (ea + eb);
    let (sa, sb) = (ea * ma.ks_kn, eb * mb.ks_kn);
    let ks = if sa + sb > 0.0 {
        2.0 * sa * sb / (sa + sb)
    } else {
        0.0
    };
    (kn, ks, tan_phi(ma, mb))
}

impl Law for Linear {
    const NAME: &'static str = "linear";
    const LANES: bool = true;

    fn ip2(ma: &Material, ra: f64, mb: &Material, rb: f64) -> Phys {
        let (kn, ks, tan_phi) = ip2_stiffness(ma, ra, mb, rb);
        Phys { kn, ks, tan_phi }
    }

    /// Fn = kn·max(δ, 0) (thesis eq. 3.26).
    #[inline(always)]
    fn normal_force(kn: f64, delta: f64) -> f64 {
        kn * delta.max(0.0)
    }

    /// The constant kn, ks.
    #[inline(always)]
    fn tangent(kn: f64, ks: f64, _delta: f64) -> (f64, f64) {
        (kn, ks)
    }

    /// ½·kn·max(δ, 0)².
    fn normal_energy(kn: f64, delta: f64) -> f64 {
        0.5 * kn * delta.max(0.0).powi(2)
    }

    /// δ = Fn/kn.
    fn overlap(kn: f64, fn_: f64) -> f64 {
        fn_ / kn
    }

    /// The constant ks.
    #[inline(always)]
    fn shear_secant(_kn: f64, ks: f64, _d0: f64, _d1: f64) -> f64 {
        ks
    }

    /// Fn0 − kn·u from the stored force of a real contact, kn·δ0 − kn·u from a gap (the
    /// affine law extended below contact, as the active set has always stepped it).
    #[inline(always)]
    fn normal_after(kn: f64, delta0: f64, fn0: Option<f64>, u: f64) -> f64 {
        fn0.unwrap_or(kn * delta0) - kn * u
    }

    /// From forces: λ = Fn0/(Fn0 − Fn1) with Fn0 = kn·δ0 (the same as δ0/(δ0 − δ1) up to
    /// rounding).
    #[inline(always)]
    fn closing_fraction(kn: f64, delta0: f64, _delta1: f64, fn1: f64) -> f64 {
        let f0 = kn * delta0;
        f0 / (f0 - fn1)
    }

    /// kn, ks ∝ R (eq. 3.28): Shop::growParticles multiplies both by m (dem.md §8.4).
    fn grow(kn: f64, ks: f64, m: f64) -> (f64, f64) {
        (kn * m, ks * m)
    }

    /// `ks_kn` ≥ 0 (checked by `Material::validate`).
    fn check_material(_m: &Material, _name: &str) -> Result<(), DemError> {
        Ok(())
    }
}
