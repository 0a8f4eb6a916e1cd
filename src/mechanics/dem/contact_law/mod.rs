//! The contact physics of the DEM, in one place (dem.md §§2–4; thesis eqs. 3.25–3.30;
//! hertz-mindlin.md): the geometry of a pair (YADE's Ig2), the material-to-interaction step
//! (YADE's Ip2: the contact's coefficients and tan φ from the two materials), the force law
//! (YADE's Law2: normal force, incremental shear with the Coulomb cap) and its tangent
//! stiffness for the quasi-static solvers, sphere–sphere and sphere–wall.
//!
//! A law is a type implementing [`Law`] in its own file ([`linear`], [`hertz_mindlin`]) and
//! one arm of [`ContactLaw`] (and of its `dispatch!`). The explicit pass runs [`law2`] per
//! contact; a law with [`Law::LANES`] also runs in the SSE2 kernel [`lanes`], bit-equal to
//! its scalar form (tested there); the others take the scalar path. The quasi-static
//! stiffness uses [`Law::tangent`] and [`tangent_matrix`]; the active set takes finite
//! increments with [`ContactLaw::fixed_frame`].

use super::state::{Contact, Material, Wall};
use super::{DemError, V3};
use nalgebra::Matrix3;

pub mod hertz_mindlin;
pub mod lanes;
pub mod linear;

pub use linear::ip2_stiffness;

/// Interaction parameters of a new contact (YADE's Ip2 output), stored in
/// [`Contact::kn`], [`Contact::ks`] and [`Contact::tan_phi`]: the law's normal and shear
/// coefficients (their units are the law's: N/m for the linear law, N·m^-3/2 for
/// Hertz–Mindlin) and tan φ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Phys {
    pub kn: f64,
    pub ks: f64,
    pub tan_phi: f64,
}

/// One contact law: Ip2 (material → interaction) and the normal and shear laws of Law2 as
/// functions of the stored coefficients and the current overlap δ. The shear update itself
/// (rotation of the stored shear force, increment −ks·Δus, Coulomb cap) is common to the
/// laws of YADE's FrictPhys family and lives in [`law2`].
pub trait Law {
    /// The name in study files, CLI flags and DEM state files.
    const NAME: &'static str;
    /// Whether the SSE2 kernel [`lanes`] implements this law (bit-equal to [`law2`]).
    const LANES: bool;
    /// Ip2 for bodies of materials `ma`, `mb` and reference radii `ra`, `rb` (a wall–sphere
    /// pair has ra = rb = r, YADE's Ig2_Box_Sphere_ScGeom, dem.md §3).
    fn ip2(ma: &Material, ra: f64, mb: &Material, rb: f64) -> Phys;
    /// |Fn| at overlap δ (0 for δ ≤ 0) from the stored normal coefficient `kn`.
    fn normal_force(kn: f64, delta: f64) -> f64;
    /// The tangent stiffnesses (dFn/dδ, ks) at overlap δ from the stored coefficients: the
    /// shear increment, the time step, the wall servo and the quasi-static stiffness use
    /// them.
    fn tangent(kn: f64, ks: f64, delta: f64) -> (f64, f64);
    /// Normal elastic energy ∫Fn dδ at overlap δ.
    fn normal_energy(kn: f64, delta: f64) -> f64;
    /// The overlap δ ≥ 0 at which the law carries |Fn| = `fn_` ≥ 0 (the inverse of
    /// [`Law::normal_force`]): the active set takes a contact's stored force as its state.
    fn overlap(kn: f64, fn_: f64) -> f64;
    /// The shear force change per unit shear displacement over a finite increment along a
    /// straight path from overlap `d0` to `d1` (both ≥ 0): the mean of the tangent shear
    /// stiffness ks(δ) over the path, which the explicit law2 integrates step by step
    /// (eq. 3.27 summed). The active set's finite increments use it.
    fn shear_secant(kn: f64, ks: f64, d0: f64, d1: f64) -> f64;
    /// |Fn| after a finite increment that opens the contact by `u` (the relative normal
    /// displacement, > 0 apart) from overlap δ0, i.e. at δ0 − u; ≤ 0 means open. `fn0` is a
    /// real contact's stored |Fn| (δ0 = [`Law::overlap`] of it), `None` for a candidate
    /// pair (δ0 < 0 its gap). The default is [`Law::normal_force`] at δ0 − u; an affine law
    /// may step from the stored force instead (the same number up to rounding).
    fn normal_after(kn: f64, delta0: f64, _fn0: Option<f64>, u: f64) -> f64 {
        Self::normal_force(kn, delta0 - u)
    }
    /// The fraction λ of a straight path from overlap δ0 < 0 (a gap) to δ1 > 0 at which the
    /// contact closes, δ0/(δ0 − δ1); `fn1` = |Fn| at δ1 (an affine law may use forces).
    fn closing_fraction(_kn: f64, delta0: f64, delta1: f64, _fn1: f64) -> f64 {
        delta0 / (delta0 - delta1)
    }
    /// The stored coefficients after all radii are multiplied by m (Shop::growParticles).
    fn grow(kn: f64, ks: f64, m: f64) -> (f64, f64);
    /// Checks what the law needs of a material (`name` prefixes the field in the error).
    fn check_material(m: &Material, name: &str) -> Result<(), DemError>;
}

/// The contact law of a DEM state (recorded in its file, see [`super::io`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ContactLaw {
    /// Ip2_FrictMat_FrictMat_FrictPhys + Law2_ScGeom_FrictPhys_CundallStrack (thesis eqs.
    /// 3.28–3.30): the thesis's law.
    #[default]
    Linear,
    /// Ip2_FrictMat_FrictMat_MindlinPhys + Law2_ScGeom_MindlinPhys_Mindlin, no damping
    /// (hertz-mindlin.md).
    HertzMindlin,
}

/// Runs `$e` with `$l` the [`Law`] type of `$law` (one arm per law).
macro_rules! dispatch {
    ($law:expr, $l:ident => $e:expr) => {
        match $law {
            ContactLaw::Linear => {
                type $l = linear::Linear;
                $e
            }
            ContactLaw::HertzMindlin => {
                type $l = hertz_mindlin::HertzMindlin;
                $e
            }
        }
    };
}

impl ContactLaw {
    /// Every law, in the order of the docs.
    pub const ALL: [ContactLaw; 2] = [ContactLaw::Linear, ContactLaw::HertzMindlin];

    pub fn name(self) -> &'static str {
        dispatch!(self, L => L::NAME)
    }
    /// The law of a name ([`Law::NAME`]).
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|l| l.name() == s)
    }
    /// The names, for error messages: `linear | hertz-mindlin`.
    pub fn names() -> String {
        Self::ALL.map(|l| l.name()).join(" | ")
    }
    #[inline(always)]
    pub fn has_lanes(self) -> bool {
        dispatch!(self, L => L::LANES)
    }
    /// [`Law::ip2`].
    #[inline]
    pub fn ip2(self, ma: &Material, ra: f64, mb: &Material, rb: f64) -> Phys {
        dispatch!(self, L => L::ip2(ma, ra, mb, rb))
    }
    /// [`Law::normal_force`].
    #[inline(always)]
    pub fn normal_force(self, kn: f64, delta: f64) -> f64 {
        dispatch!(self, L => L::normal_force(kn, delta))
    }
    /// [`Law::tangent`] at overlap δ.
    #[inline(always)]
    pub fn tangent_at(self, kn: f64, ks: f64, delta: f64) -> (f64, f64) {
        dispatch!(self, L => L::tangent(kn, ks, delta))
    }
    /// [`Law::tangent`] of a contact at its stored overlap.
    #[inline(always)]
    pub fn tangent(self, c: &Contact) -> (f64, f64) {
        self.tangent_at(c.kn, c.ks, c.delta)
    }
    /// [`Law::overlap`].
    #[inline]
    pub fn overlap(self, kn: f64, fn_: f64) -> f64 {
        dispatch!(self, L => L::overlap(kn, fn_))
    }
    /// [`Law::shear_secant`].
    #[inline]
    pub fn shear_secant(self, kn: f64, ks: f64, d0: f64, d1: f64) -> f64 {
        dispatch!(self, L => L::shear_secant(kn, ks, d0, d1))
    }
    /// [`Law::normal_after`].
    #[inline]
    pub fn normal_after(self, kn: f64, delta0: f64, fn0: Option<f64>, u: f64) -> f64 {
        dispatch!(self, L => L::normal_after(kn, delta0, fn0, u))
    }
    /// [`Law::closing_fraction`].
    #[inline]
    pub fn closing_fraction(self, kn: f64, delta0: f64, delta1: f64, fn1: f64) -> f64 {
        dispatch!(self, L => L::closing_fraction(kn, delta0, delta1, fn1))
    }
    /// [`Law::normal_energy`] of a contact at its stored overlap.
    pub fn normal_energy(self, c: &Contact) -> f64 {
        dispatch!(self, L => L::normal_energy(c.kn, c.delta))
    }
    /// [`Law::grow`] on a contact.
    pub fn grow(self, c: &mut Contact, m: f64) {
        (c.kn, c.ks) = dispatch!(self, L => L::grow(c.kn, c.ks, m));
    }
    /// [`Law::check_material`].
    pub fn check_material(self, m: &Material, name: &str) -> Result<(), DemError> {
        dispatch!(self, L => L::check_material(m, name))
    }
}

impl std::fmt::Display for ContactLaw {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is not a contact law's ([`ContactLaw`]'s `FromStr`: study files, `--contact-law`).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown contact law `{name}`: expected {}", ContactLaw::names())]
pub struct UnknownLaw {
    pub name: String,
}

impl std::str::FromStr for ContactLaw {
    type Err = UnknownLaw;
    fn from_str(s: &str) -> Result<Self, UnknownLaw> {
        Self::from_name(s).ok_or_else(|| UnknownLaw {
            name: s.to_string(),
        })
    }
}

impl<'de> serde::Deserialize<'de> for ContactLaw {
    /// A law by its name (study files: `contact_law = "hertz-mindlin"`).
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

/// tan φ = tan(min(φa, φb)) of two materials (Ip2.frictAngle = None, dem.md §3).
#[inline]
pub fn tan_phi(ma: &Material, mb: &Material) -> f64 {
    ma.friction_deg.min(mb.friction_deg).to_radians().tan()
}

/// Tangent D of a contact with normal n and tangent stiffnesses kn, ks (dem.md §15.3):
/// D = kn·nnᵀ + ks·(I − nnᵀ) while sticking; sliding along the unit direction t,
/// D = kn·nnᵀ + ks·(I − nnᵀ − ttᵀ) (the shear force stays at the cap along t).
#[inline]
pub fn tangent_matrix(n: &V3, kn: f64, ks: f64, slip: Option<&V3>) -> Matrix3<f64> {
    let nn = n * n.transpose();
    let p = Matrix3::identity() - nn;
    match slip {
        None => nn * kn + p * ks,
        Some(t) => nn * kn + (p - t * t.transpose()) * ks,
    }
}

/// Current geometry of a pair (ScGeom): normal from 1 to 2, overlap, contact point, torque
/// arms and the incident relative velocity of body 2 w.r.t. body 1 at the contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geom {
    pub normal: V3,
    pub delta: f64,
    pub point: V3,
    /// Torque arms r1 − δ/2 and r2 − δ/2 (dem.md §4 item 6).
    pub arm1: f64,
    pub arm2: f64,
}

/// Kinematics of one body at the half step (leap-frog velocities, dem.md §4.1).
#[derive(Debug, Clone, Copy)]
pub struct Kin {
    pub pos: V3,
    pub vel: V3,
    pub angvel: V3,
}

/// Sphere–sphere geometry, Ig2_Sphere_Sphere_ScGeom (dem.md §2.1):
/// n = (x2 − x1)/l, δ = r1 + r2 − l, c = x1 + (r1 − δ/2)·n.
#[inline]
pub fn sphere_sphere_geom(x1: &V3, r1: f64, x2: &V3, r2: f64) -> Geom {
    let d = x2 - x1;
    let l = d.norm();
    let normal = d / l;
    let delta = r1 + r2 - l;
    Geom {
        normal,
        delta,
        point: x1 + normal * (r1 - 0.5 * delta),
        arm1: r1 - 0.5 * delta,
        arm2: r2 - 0.5 * delta,
    }
}

/// Overlap only (cheap pre-test for candidate pairs).
#[inline]
pub fn sphere_sphere_overlap(x1: &V3, r1: f64, x2: &V3, r2: f64) -> f64 {
    r1 + r2 - (x2 - x1).norm()
}

/// Wall–sphere geometry, Ig2_Box_Sphere_ScGeom with a zero-thickness box (dem.md §2.2):
/// p = projection of the centre on the plane, δ = r − dist, n = inward wall normal,
/// c = ½(p + x − n·r); radius1 = radius2 = r.
#[inline]
pub fn wall_sphere_geom(w: &Wall, x: &V3, r: f64) -> Geom {
    let normal = w.inward_normal();
    let mut p = *x;
    p[w.axis] = w.pos;
    let dist = normal.dot(&(x - p));
    let delta = r - dist;
    Geom {
        normal,
        delta,
        point: (p + x - normal * r) * 0.5,
        arm1: r - 0.5 * delta,
        arm2: r - 0.5 * delta,
    }
}

/// Overlap of a sphere with a wall.
#[inline]
pub fn wall_sphere_overlap(w: &Wall, x: &V3, r: f64) -> f64 {
    let s = match w.side {
        super::state::Side::Min => 1.0,
        super::state::Side::Max => -1.0,
    };
    r - s * (x[w.axis] - w.pos)
}

/// Relative velocity of 2 w.r.t. 1, sphere–sphere with `avoidGranularRatcheting`
/// (dem.md §4.1): v = α·(v2 − v1) − (r2·ω2 + r1·ω1) × n, α = (r1 + r2)/(r1 + r2 − δ).
#[inline]
pub fn sphere_sphere_relvel(g: &Geom, r1: f64, k1: &Kin, r2: f64, k2: &Kin) -> V3 {
    let alpha = (r1 + r2) / (r1 + r2 - g.delta);
    (k2.vel - k1.vel) * alpha - (k2.angvel * r2 + k1.angvel * r1).cross(&g.normal)
}

/// Relative velocity, wall–sphere without the ratcheting correction (dem.md §4.2):
/// v = (v_s + ω_s × (c − x_s)) − v_w (walls do not rotate).
#[inline]
pub fn wall_sphere_relvel(g: &Geom, w: &Wall, k2: &Kin) -> V3 {
    let mut vw = V3::zeros();
    vw[w.axis] = w.vel;
    k2.vel + k2.angvel.cross(&(g.point - k2.pos)) - vw
}

/// One step of Law2 (Law2_ScGeom_FrictPhys_CundallStrack, dem.md §4; or
/// Law2_ScGeom_MindlinPhys_Mindlin, hertz-mindlin.md §2) on a contact whose geometry is `g`,
/// relative velocity `vrel`, body spins `w1 + w2 = wsum`:
/// * rotate the stored shear force with the old normal (ScGeom::rotate, first order):
///   Fs ← Fs − Fs × (n_old × n_new); Fs ← Fs − Fs × ((dt/2)(n_old·wsum) n_old);
///   skipped for a new contact (`is_new`);
/// * Fn = [`Law::normal_force`]·n (linear: kn·max(δ, 0), eqs. 3.25–3.26; Hertz: kno·δ^{3/2});
/// * Fs ← Fs − ks·Δus, Δus = dt·(vrel − (n·vrel) n) (eq. 3.27), ks the law's tangent shear
///   stiffness at the current δ (linear: the constant ks; Hertz: kso·√δ); the stored Fs is
///   not rescaled when δ changes;
/// * Coulomb cap |Fs| ≤ tan φ·|Fn| by radial return (eq. 3.30).
///
/// Updates normal, overlap, point and forces of `c`.
#[inline(always)]
pub fn law2(
    law: ContactLaw,
    c: &mut Contact,
    g: &Geom,
    vrel: &V3,
    wsum: &V3,
    dt: f64,
    is_new: bool,
) {
    let mut fs = c.fs;
    if !is_new {
        let o = c.normal.cross(&g.normal);
        let t = c.normal * (0.5 * dt * c.normal.dot(wsum));
        fs -= fs.cross(&o);
        fs -= fs.cross(&t);
    } else {
        fs = V3::zeros();
    }
    let n = g.normal;
    c.normal = n;
    c.delta = g.delta;
    c.point = g.point;
    let fn_ = law.normal_force(c.kn, g.delta);
    let ks = law.tangent_at(c.kn, c.ks, g.delta).1;
    c.fn_ = n * fn_;
    let vt = vrel - n * n.dot(vrel);
    fs -= vt * (dt * ks);
    let max_fs2 = c.fn_.norm_squared() * c.tan_phi * c.tan_phi;
    let fs2 = fs.norm_squared();
    if fs2 > max_fs2 {
        fs *= max_fs2.sqrt() / fs2.sqrt();
    }
    c.fs = fs;
}

/// A link at the start of a finite quasi-static increment in a frame fixed at that start
/// (dem.md §15.3; the active set's link): the stored coefficients, the overlap and the shear
/// force at the start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedFrame {
    pub kn: f64,
    /// Shear coefficient (the active set passes 0 for a frictionless link, dem.md §4.3).
    pub ks: f64,
    pub tan_phi: f64,
    /// Overlap at the start (< 0: the gap of a candidate pair).
    pub delta0: f64,
    /// |Fn| stored in a real contact (its state; δ0 is [`ContactLaw::overlap`] of it).
    pub fn0: f64,
    /// Shear force on body 2 at the start (0 for a candidate).
    pub fs0: V3,
    /// A real contact; else a candidate, whose shear starts when its gap closes.
    pub real: bool,
}

/// The forces of a link after a finite increment ([`ContactLaw::fixed_frame`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Increment {
    /// Overlap at the end (> 0).
    pub delta: f64,
    /// |Fn| (> 0) along the fixed normal, and the shear force (on body 2).
    pub fn_: f64,
    pub fs: V3,
    /// Unit slip direction (along the trial shear force) when the Coulomb cap holds.
    pub slip: Option<V3>,
}

impl ContactLaw {
    /// Law2 for a finite relative displacement `rel` of the contact point (body 2 w.r.t.
    /// body 1) in the frame fixed at the increment's start, normal `n` (dem.md §15.3):
    /// * δ = δ0 − n·rel, |Fn| = [`Law::normal_after`] (the law at δ); `None` when |Fn| ≤ 0
    ///   (the link is open: contact lost or not made, dem.md §2.3);
    /// * trial shear Fs = Fs0 − k̄s·P·rel (eq. 3.27, P = I − nnᵀ), k̄s the law's
    ///   [`Law::shear_secant`] from max(δ0, 0) to δ; a candidate (δ0 < 0) shears only after
    ///   its gap closed, assuming a straight path: Fs = −k̄s·P·rel·(1 − λ), λ = δ0/(δ0 − δ)
    ///   the fraction of the path at which δ crossed 0 ([`Law::closing_fraction`]), k̄s from
    ///   0 to δ;
    /// * Coulomb (eq. 3.30, radial return as in [`law2`]): |Fs| > tan φ·|Fn| → slip,
    ///   Fs ← tan φ·|Fn|·t with t = Fs/|Fs| (a link with ks = 0 does not slip).
    #[inline]
    pub fn fixed_frame(self, s: &FixedFrame, n: &V3, rel: &V3) -> Option<Increment> {
        let u = n.dot(rel);
        let delta = s.delta0 - u;
        let fn_ = self.normal_after(s.kn, s.delta0, s.real.then_some(s.fn0), u);
        if fn_ <= 0.0 {
            return None;
        }
        let prel = rel - n * n.dot(rel);
        let trial = if s.real {
            s.fs0 - prel * self.shear_secant(s.kn, s.ks, s.delta0.max(0.0), delta)
        } else {
            // λ = 0 for a candidate overlapping from the start (δ0 ≥ 0; avoids 0/0).
            let (lam, d0) = if s.delta0 >= 0.0 {
                (0.0, s.delta0)
            } else {
                (self.closing_fraction(s.kn, s.delta0, delta, fn_), 0.0)
            };
            -prel * (self.shear_secant(s.kn, s.ks, d0, delta) * (1.0 - lam))
        };
        let lim = s.tan_phi * fn_;
        let tn = trial.norm();
        Some(if s.ks > 0.0 && tn > lim {
            let t = trial / tn;
            Increment {
                delta,
                fn_,
                fs: t * lim,
                slip: Some(t),
            }
        } else {
            Increment {
                delta,
                fn_,
                fs: trial,
                slip: None,
            }
        })
    }
}

/// [`law2`] with the linear law (Law2_ScGeom_FrictPhys_CundallStrack).
#[inline(always)]
pub fn cundall_strack(c: &mut Contact, g: &Geom, vrel: &V3, wsum: &V3, dt: f64, is_new: bool) {
    law2(ContactLaw::Linear, c, g, vrel, wsum, dt, is_new);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mat(e: f64, nu: f64, phi: f64) -> Material {
        Material {
            young: e,
            ks_kn: nu,
            friction_deg: phi,
            density: 2600.0,
        }
    }

    /// Every law parses from its name; another name is refused, naming it and the laws.
    #[test]
    fn laws_parse_by_name() {
        for l in ContactLaw::ALL {
            assert_eq!(l.name().parse::<ContactLaw>(), Ok(l));
        }
        let e = "hertz".parse::<ContactLaw>().unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown contact law `hertz`: expected linear | hertz-mindlin"
        );
    }

    #[test]
    fn ip2_equal_materials() {
        let m = mat(15e7, 0.4, 30.0);
        let (kn, ks, t) = ip2_stiffness(&m, 0.5, &m, 0.8);
        let want = 2.0 * 15e7 * 0.5 * 0.8 / 1.3;
        assert!((kn - want).abs() <= 1e-15 * want);
        assert!((ks - 0.4 * want).abs() <= 1e-15 * want);
        assert!((t - 30f64.to_radians().tan()).abs() < 1e-15);
        // Wall: Ra = Rb = r gives kn = E·r (dem.md §3), and the frictionless wall wins.
        let w = mat(15e7, 0.4, 0.0);
        let (kn, _, t) = ip2_stiffness(&w, 0.7, &m, 0.7);
        assert!((kn - 15e7 * 0.7).abs() <= 1e-15 * kn);
        assert_eq!(t, 0.0);
    }

    #[test]
    fn coulomb_cap_is_radial_return() {
        let mut c = Contact {
            id1: 6,
            id2: 7,
            kn: 1e6,
            ks: 4e5,
            tan_phi: 0.5,
            normal: V3::y(),
            delta: 0.0,
            point: V3::zeros(),
            fn_: V3::zeros(),
            fs: V3::zeros(),
        };
        let g = Geom {
            normal: V3::y(),
            delta: 1e-3,
            point: V3::zeros(),
            arm1: 1.0,
            arm2: 1.0,
        };
        // Large slip along x: |Fs| capped at tanφ·kn·δ = 500 N, opposing the slip.
        cundall_strack(
            &mut c,
            &g,
            &V3::new(1.0, 0.0, 0.0),
            &V3::zeros(),
            1e-2,
            false,
        );
        assert!((c.fn_.y - 1e3).abs() < 1e-9);
        assert!((c.fs.x + 500.0).abs() < 1e-9 && c.fs.y == 0.0);
        // Small slip: elastic increment −ks·v·dt.
        let mut c2 = c;
        c2.fs = V3::zeros();
        cundall_strack(
            &mut c2,
            &g,
            &V3::new(0.0, 0.0, 1e-2),
            &V3::zeros(),
            1e-2,
            false,
        );
        assert!((c2.fs.z + 4e5 * 1e-4).abs() < 1e-9);
    }
}
