//! Hertz–Mindlin without damping (hertz-mindlin.md; YADE 2023.02a
//! Ip2_FrictMat_FrictMat_MindlinPhys + Law2_ScGeom_MindlinPhys_Mindlin). The stored
//! coefficients are kno and kso (N·m^-3/2), frozen when the contact is created (radius growth
//! leaves them, hertz-mindlin.md §1); `Material::ks_kn` holds YADE's `poisson` attribute,
//! which under this Ip2 is a true Poisson ratio ν.

use super::{tan_phi, Law, Phys};
use crate::mechanics::dem::state::Material;
use crate::mechanics::dem::DemError;

/// The Hertz–Mindlin law.
pub struct HertzMindlin;

impl Law for HertzMindlin {
    const NAME: &'static str = "hertz-mindlin";
    const LANES: bool = false;

    /// hertz-mindlin.md §1 (2023.02a): G_i = E_i/(2(1 + ν_i)),
    /// E* = 1/((1 − νa²)/Ea + (1 − νb²)/Eb), G* = 1/((2 − νa)/Ga + (2 − νb)/Gb),
    /// R* = Ra·Rb/(Ra + Rb), kno = (4/3)·E*·√R*, kso = 8·G*·√R*, tan φ = tan(min(φa, φb)).
    /// A wall contact has Ra = Rb = r, so R* = r/2 (YADE's Ig2_Box_Sphere_ScGeom).
    fn ip2(ma: &Material, ra: f64, mb: &Material, rb: f64) -> Phys {
        let (na, nb) = (ma.ks_kn, mb.ks_kn);
        let ga = ma.young / (2.0 * (1.0 + na));
        let gb = mb.young / (2.0 * (1.0 + nb));
        let e_star = 1.0 / ((1.0 - na * na) / ma.young + (1.0 - nb * nb) / mb.young);
        let g_star = 1.0 / ((2.0 - na) / ga + (2.0 - nb) / gb);
        let r_star = ra * rb / (ra + rb);
        Phys {
            kn: 4.0 / 3.0 * e_star * r_star.sqrt(),
            ks: 8.0 * g_star * r_star.sqrt(),
            tan_phi: tan_phi(ma, mb),
        }
    }

    /// Fn = kno·δ^{3/2} (hertz-mindlin.md §2 step 2; YADE `kno*pow(uN, 1.5)`).
    #[inline(always)]
    fn normal_force(kno: f64, delta: f64) -> f64 {
        kno * delta.max(0.0).powf(1.5)
    }

    /// kn = (3/2)·kno·δ^{1/2} = dFn/dδ, ks = kso·δ^{1/2} (hertz-mindlin.md §2 step 3).
    #[inline(always)]
    fn tangent(kno: f64, kso: f64, delta: f64) -> (f64, f64) {
        let s = delta.max(0.0).sqrt();
        (1.5 * kno * s, kso * s)
    }

    /// ∫ kno·δ^{3/2} dδ = (2/5)·kno·δ^{5/2}.
    fn normal_energy(kno: f64, delta: f64) -> f64 {
        0.4 * kno * delta.max(0.0).powf(2.5)
    }

    /// δ = (Fn/kno)^{2/3}.
    fn overlap(kno: f64, fn_: f64) -> f64 {
        (fn_.max(0.0) / kno).powf(2.0 / 3.0)
    }

    /// Mean of kso·√δ along δ from d0 to d1: (2/3)·kso·(d1^{3/2} − d0^{3/2})/(d1 − d0)
    /// = (2/3)·kso·(a² + ab + b²)/(a + b) with a = √d0, b = √d1 (no cancellation when
    /// d1 ≈ d0, where it tends to kso·√d0).
    fn shear_secant(_kno: f64, kso: f64, d0: f64, d1: f64) -> f64 {
        let (a, b) = (d0.max(0.0).sqrt(), d1.max(0.0).sqrt());
        if a + b > 0.0 {
            2.0 / 3.0 * kso * (a * a + a * b + b * b) / (a + b)
        } else {
            0.0
        }
    }

    /// kno, kso frozen at creation: growParticles rescales only FrictPhys's kn, ks, which
    /// this law recomputes from kno, kso every step (hertz-mindlin.md §1).
    fn grow(kno: f64, kso: f64, _m: f64) -> (f64, f64) {
        (kno, kso)
    }

    /// ν in [0, 0.5] (the `ks_kn` field holds ν under this law).
    fn check_material(m: &Material, name: &str) -> Result<(), DemError> {
        if !(0.0..=0.5).contains(&m.ks_kn) {
            return Err(DemError::Invalid {
                field: format!("{name}.poisson"),
                value: m.ks_kn.to_string(),
                reason: "the Poisson ratio of the Hertz–Mindlin law must be in [0, 0.5]".into(),
            });
        }
        Ok(())
    }
}
