//! The sphere–sphere contact law on `LANES` contacts at once, structure-of-arrays: every
//! quantity is one `[f64; LANES]` per component, and every lane runs the same IEEE operations
//! in the same order as [`super::sphere_sphere_geom`], [`super::sphere_sphere_relvel`] and
//! [`super::cundall_strack`] (element-wise +, −, ×, ÷, √ and max are exact per lane; Rust does not
//! contract to FMA), so each lane's result is the scalar one to the bit. Written on plain
//! arrays so that LLVM vectorises it with SSE2 (x86_64 baseline) without `unsafe`.
use std::ops::{Add, Div, Mul, Neg, Sub};
use wide::f64x2;

/// Contacts per batch (one SSE2 register per quantity).
pub const LANES: usize = 2;

/// One scalar quantity of `LANES` contacts: `wide::f64x2` (SSE2 on x86_64, safe; its
/// +, −, ×, ÷ and √ are the IEEE operations per lane).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct L(pub f64x2);

impl L {
    #[inline(always)]
    pub fn splat(v: f64) -> Self {
        L(f64x2::splat(v))
    }
    /// Lane j.
    #[inline(always)]
    pub fn lane(&self, j: usize) -> f64 {
        self.0.as_array()[j]
    }
    /// Sets lane j.
    #[inline(always)]
    pub fn set_lane(&mut self, j: usize, v: f64) {
        self.0.as_mut_array()[j] = v;
    }
    #[inline(always)]
    pub fn sqrt(self) -> Self {
        L(self.0.sqrt())
    }
    /// f64::max per lane: the other operand where one is NaN (wide's `max`).
    #[inline(always)]
    pub fn max(self, o: Self) -> Self {
        L(self.0.max(o.0))
    }
    /// Per lane: `a` where the mask `m` (all bits set) is, else `b`.
    #[inline(always)]
    pub fn select(m: f64x2, a: Self, b: Self) -> Self {
        L(m.select(a.0, b.0))
    }
    /// Per-lane mask self > o.
    #[inline(always)]
    pub fn gt(self, o: Self) -> f64x2 {
        self.0.simd_gt(o.0)
    }
    /// Per-lane mask self < o.
    #[inline(always)]
    pub fn lt(self, o: Self) -> f64x2 {
        self.0.simd_lt(o.0)
    }
    /// The mask of the lanes where `m` holds.
    #[inline(always)]
    pub fn mask(m: [bool; LANES]) -> f64x2 {
        f64x2::new(m.map(|b| f64::from_bits(if b { u64::MAX } else { 0 })))
    }
}

macro_rules! lane_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for L {
            type Output = L;
            #[inline(always)]
            fn $f(self, o: L) -> L {
                L(self.0 $op o.0)
            }
        }
    };
}
lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);

impl Neg for L {
    type Output = L;
    #[inline(always)]
    fn neg(self) -> L {
        L(-self.0)
    }
}

/// A 3-vector of `LANES` contacts (one [`L`] per component).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct V {
    pub x: L,
    pub y: L,
    pub z: L,
}

impl V {
    pub const ZERO: V = V {
        x: L(f64x2::ZERO),
        y: L(f64x2::ZERO),
        z: L(f64x2::ZERO),
    };
    /// Lane j of the vector.
    #[inline(always)]
    pub fn get(&self, j: usize) -> super::V3 {
        super::V3::new(self.x.lane(j), self.y.lane(j), self.z.lane(j))
    }
    /// Sets lane j.
    #[inline(always)]
    pub fn set(&mut self, j: usize, v: &super::V3) {
        self.x.set_lane(j, v.x);
        self.y.set_lane(j, v.y);
        self.z.set_lane(j, v.z);
    }
    /// nalgebra's Vector3::dot order: (x·x' + y·y') + z·z'.
    #[inline(always)]
    pub fn dot(&self, o: &V) -> L {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    /// nalgebra's Vector3::cross: (y·z' − z·y', z·x' − x·z', x·y' − y·x').
    #[inline(always)]
    pub fn cross(&self, o: &V) -> V {
        V {
            x: self.y * o.z - self.z * o.y,
            y: self.z * o.x - self.x * o.z,
            z: self.x * o.y - self.y * o.x,
        }
    }
    #[inline(always)]
    pub fn scale(&self, s: L) -> V {
        V {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }
    /// Component-wise ÷ s (nalgebra's Vector3 / f64: three divisions).
    #[inline(always)]
    pub fn div(&self, s: L) -> V {
        V {
            x: self.x / s,
            y: self.y / s,
            z: self.z / s,
        }
    }
    #[inline(always)]
    pub fn select(m: f64x2, a: &V, b: &V) -> V {
        V {
            x: L::select(m, a.x, b.x),
            y: L::select(m, a.y, b.y),
            z: L::select(m, a.z, b.z),
        }
    }
}

impl Add for V {
    type Output = V;
    #[inline(always)]
    fn add(self, o: V) -> V {
        V {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }
}
impl Sub for V {
    type Output = V;
    #[inline(always)]
    fn sub(self, o: V) -> V {
        V {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }
}
impl Neg for V {
    type Output = V;
    #[inline(always)]
    fn neg(self) -> V {
        V {
            x: -self.x,
            y: -self.y,
            z: -self.z,
        }
    }
}

/// Inputs of a batch of sphere–sphere contacts: body 1 and 2 kinematics and radii, the
/// stored normal and shear force, stiffnesses, and which lanes are new contacts.
#[derive(Debug, Clone, Copy)]
pub struct In {
    pub x1: V,
    pub x2: V,
    pub v1: V,
    pub v2: V,
    pub w1: V,
    pub w2: V,
    pub r1: L,
    pub r2: L,
    pub normal: V,
    pub fs: V,
    pub kn: L,
    pub ks: L,
    pub tan_phi: L,
    pub is_new: [bool; LANES],
}

/// Results of a batch: the contact's new normal, overlap, point, Fn, Fs, and its force
/// on body 1 f1 = −(Fn + Fs) with the torques (r_i − δ/2)·n × f1 on both bodies.
#[derive(Debug, Clone, Copy)]
pub struct Out {
    pub normal: V,
    pub delta: L,
    pub point: V,
    pub fn_: V,
    pub fs: V,
    pub f1: V,
    pub t1: V,
    pub t2: V,
}

/// Geometry (Ig2_Sphere_Sphere_ScGeom, dem.md §2.1), relative velocity with
/// avoidGranularRatcheting (dem.md §4.1) and Law2_ScGeom_FrictPhys_CundallStrack
/// (dem.md §4; thesis eqs. 3.25–3.30), each lane exactly as the scalar functions. Lanes
/// with δ < 0 are to be erased by the caller (their Fn, Fs are not used).
#[inline(always)]
pub fn sphere_sphere_law(i: &In, dt: f64) -> Out {
    let half = L::splat(0.5);
    // sphere_sphere_geom: n = d/|d|, δ = r1 + r2 − |d|, c = x1 + (r1 − δ/2)·n.
    let d = i.x2 - i.x1;
    let l = d.dot(&d).sqrt();
    let n = d.div(l);
    let rsum = i.r1 + i.r2;
    let delta = rsum - l;
    let arm1 = i.r1 - half * delta;
    let arm2 = i.r2 - half * delta;
    let point = i.x1 + n.scale(arm1);
    // sphere_sphere_relvel: α·(v2 − v1) − (r2·ω2 + r1·ω1) × n.
    let alpha = rsum / (rsum - delta);
    let vrel = (i.v2 - i.v1).scale(alpha) - (i.w2.scale(i.r2) + i.w1.scale(i.r1)).cross(&n);
    let wsum = i.w1 + i.w2;
    let t = Tail {
        n,
        delta,
        vrel,
        wsum,
        old_normal: i.normal,
        fs: i.fs,
        kn: i.kn,
        ks: i.ks,
        tan_phi: i.tan_phi,
        is_new: i.is_new,
    };
    let (fn_, fs) = cundall_strack(&t, dt);
    // Forces on the bodies (dem.md §4 item 6), as the fused pass adds them.
    let f1 = -(fn_ + fs);
    let nf = n.cross(&f1);
    Out {
        normal: n,
        delta,
        point,
        fn_,
        fs,
        f1,
        t1: nf.scale(arm1),
        t2: nf.scale(arm2),
    }
}

/// Inputs of [`cundall_strack`]: the new normal and overlap, relative velocity, spin
/// sum, and the stored state of the contacts.
struct Tail {
    n: V,
    delta: L,
    vrel: V,
    wsum: V,
    old_normal: V,
    fs: V,
    kn: L,
    ks: L,
    tan_phi: L,
    is_new: [bool; LANES],
}

/// [`super::cundall_strack`] per lane: returns (Fn, Fs).
#[inline(always)]
fn cundall_strack(i: &Tail, dt: f64) -> (V, V) {
    let n = i.n;
    let o = i.old_normal.cross(&n);
    let t = i
        .old_normal
        .scale(L::splat(0.5 * dt) * i.old_normal.dot(&i.wsum));
    let mut fs = i.fs;
    fs = fs - fs.cross(&o);
    fs = fs - fs.cross(&t);
    fs = V::select(L::mask(i.is_new), &V::ZERO, &fs);
    let fn_ = n.scale(i.kn * i.delta.max(L::splat(0.0)));
    let vt = i.vrel - n.scale(n.dot(&i.vrel));
    fs = fs - vt.scale(L::splat(dt) * i.ks);
    let max_fs2 = fn_.dot(&fn_) * i.tan_phi * i.tan_phi;
    let fs2 = fs.dot(&fs);
    let slip = fs2.gt(max_fs2);
    fs = V::select(slip, &fs.scale(max_fs2.sqrt() / fs2.sqrt()), &fs);
    (fn_, fs)
}

/// Inputs of a batch of wall–sphere contacts: the sphere (x, v, ω, r), the wall's inward
/// normal, the centre projected on the wall plane `proj`, the wall velocity vector `vw`,
/// and the stored normal, shear force and stiffnesses.
#[derive(Debug, Clone, Copy)]
pub struct InWall {
    pub x: V,
    pub v: V,
    pub w: V,
    pub r: L,
    pub wall_normal: V,
    pub proj: V,
    pub vw: V,
    pub normal: V,
    pub fs: V,
    pub kn: L,
    pub ks: L,
    pub tan_phi: L,
    pub is_new: [bool; LANES],
}

/// [`super::wall_sphere_geom`], [`super::wall_sphere_relvel`] (no ratcheting
/// correction, spin sum = the sphere's ω) and the Cundall–Strack step per lane, each
/// exactly as the scalar functions. `f1` is −(Fn + Fs) (on the wall; −f1 on the
/// sphere), `t2` the torque (r − δ/2)·n × f1 on the sphere, `t1` is Fn + Fs.
#[inline(always)]
pub fn wall_sphere_law(i: &InWall, dt: f64) -> Out {
    let half = L::splat(0.5);
    let n = i.wall_normal;
    let dist = n.dot(&(i.x - i.proj));
    let delta = i.r - dist;
    let point = (i.proj + i.x - n.scale(i.r)).scale(half);
    let arm = i.r - half * delta;
    let vrel = i.v + i.w.cross(&(point - i.x)) - i.vw;
    let t = Tail {
        n,
        delta,
        vrel,
        wsum: i.w,
        old_normal: i.normal,
        fs: i.fs,
        kn: i.kn,
        ks: i.ks,
        tan_phi: i.tan_phi,
        is_new: i.is_new,
    };
    let (fn_, fs) = cundall_strack(&t, dt);
    let fnfs = fn_ + fs;
    let f1 = -fnfs;
    let nf = n.cross(&f1);
    Out {
        normal: n,
        delta,
        point,
        fn_,
        fs,
        f1,
        t1: fnfs,
        t2: nf.scale(arm),
    }
}

#[cfg(test)]
mod tests {
    use super::super::{
        cundall_strack, sphere_sphere_geom, sphere_sphere_relvel, wall_sphere_geom,
        wall_sphere_relvel, Kin,
    };
    use crate::mechanics::dem::state::{Contact, Side, Wall, WallControl};
    use crate::mechanics::dem::V3;

    /// A deterministic scatter in [−0.5, 0.5) (no rand: a 64-bit LCG, Knuth's MMIX constants).
    fn lcg(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        }
    }

    /// The lane law gives, on every lane, the bits of the scalar geometry, relative velocity
    /// and Cundall–Strack step (sliding, sticking, new and erased contacts mixed in lanes).
    #[test]
    fn lanes_are_bit_identical_to_scalar() {
        use super::super::lanes::{In, L, LANES, V};
        let dt = 1.3e-6;
        // A deterministic scatter of cases (no rand: a small LCG).
        let mut u = lcg(0x2545_f491_4f6c_dd1du64);
        let mut cases = Vec::new();
        for c in 0..64 {
            let r1 = 3e-4 * (1.0 + u());
            let r2 = 3e-4 * (1.0 + u());
            let x1 = V3::new(u(), u(), u()) * 1e-2;
            let dir = V3::new(u(), u(), u()).normalize();
            // Overlaps from −1 % to +1 % of r1 + r2 (c % 7 == 0: apart, erased).
            let gap = if c % 7 == 0 {
                -0.01
            } else {
                0.01 * (0.5 + u())
            };
            let x2 = x1 + dir * ((r1 + r2) * (1.0 - gap));
            let mut kin = |s: f64| Kin {
                pos: V3::zeros(),
                vel: V3::new(u(), u(), u()) * s,
                angvel: V3::new(u(), u(), u()) * (10.0 * s),
            };
            let (k1, k2) = (kin(1e-2), kin(1e-2));
            let old_n = (dir + V3::new(u(), u(), u()) * 1e-3).normalize();
            let contact = Contact {
                id1: 6,
                id2: 7,
                kn: 1e5 * (1.0 + u()),
                ks: 4e4 * (1.0 + u()),
                tan_phi: 0.577 * (1.0 + u()),
                normal: old_n,
                delta: 0.0,
                point: V3::zeros(),
                fn_: V3::zeros(),
                // Large stored shear on some (slip), small on others.
                fs: V3::new(u(), u(), u()) * if c % 3 == 0 { 10.0 } else { 1e-3 },
            };
            cases.push((x1, r1, x2, r2, k1, k2, contact, c % 5 == 0));
        }
        let (mut erased, mut slid, mut new_ok) = (0, 0, 0);
        for chunk in cases.chunks_exact(LANES) {
            let z = L::splat(0.0);
            let mut i = In {
                x1: V::ZERO,
                x2: V::ZERO,
                v1: V::ZERO,
                v2: V::ZERO,
                w1: V::ZERO,
                w2: V::ZERO,
                r1: z,
                r2: z,
                normal: V::ZERO,
                fs: V::ZERO,
                kn: z,
                ks: z,
                tan_phi: z,
                is_new: [false; LANES],
            };
            for (j, (x1, r1, x2, r2, k1, k2, c, new)) in chunk.iter().enumerate() {
                i.x1.set(j, x1);
                i.x2.set(j, x2);
                i.v1.set(j, &k1.vel);
                i.v2.set(j, &k2.vel);
                i.w1.set(j, &k1.angvel);
                i.w2.set(j, &k2.angvel);
                i.r1.set_lane(j, *r1);
                i.r2.set_lane(j, *r2);
                i.normal.set(j, &c.normal);
                i.fs.set(j, &c.fs);
                i.kn.set_lane(j, c.kn);
                i.ks.set_lane(j, c.ks);
                i.tan_phi.set_lane(j, c.tan_phi);
                i.is_new[j] = *new;
            }
            let out = super::super::lanes::sphere_sphere_law(&i, dt);
            for (j, (x1, r1, x2, r2, k1, k2, c, new)) in chunk.iter().enumerate() {
                let g = sphere_sphere_geom(x1, *r1, x2, *r2);
                assert_eq!(out.delta.lane(j).to_bits(), g.delta.to_bits());
                assert_eq!(out.normal.get(j), g.normal);
                assert_eq!(out.point.get(j), g.point);
                if g.delta < 0.0 {
                    erased += 1;
                    continue;
                }
                let k1 = Kin { pos: *x1, ..*k1 };
                let k2 = Kin { pos: *x2, ..*k2 };
                let vrel = sphere_sphere_relvel(&g, *r1, &k1, *r2, &k2);
                let mut cs = *c;
                cundall_strack(&mut cs, &g, &vrel, &(k1.angvel + k2.angvel), dt, *new);
                slid += usize::from(cs.is_sliding(1e-12));
                new_ok += usize::from(*new);
                let bits = |v: V3| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()];
                assert_eq!(bits(out.fn_.get(j)), bits(cs.fn_));
                assert_eq!(bits(out.fs.get(j)), bits(cs.fs));
                let f1 = -(cs.fn_ + cs.fs);
                let nf = cs.normal.cross(&f1);
                assert_eq!(bits(out.f1.get(j)), bits(f1));
                assert_eq!(bits(out.t1.get(j)), bits(nf * (r1 - 0.5 * cs.delta)));
                assert_eq!(bits(out.t2.get(j)), bits(nf * (r2 - 0.5 * cs.delta)));
            }
        }
        // Every branch of the law was exercised.
        assert!(
            erased > 0 && slid > 0 && slid < 50 && new_ok > 0,
            "{erased} {slid} {new_ok}"
        );
    }

    /// The wall lane law gives the bits of wall_sphere_geom + wall_sphere_relvel +
    /// cundall_strack on every lane (all six walls, moving, new and erased contacts).
    #[test]
    fn wall_lanes_are_bit_identical_to_scalar() {
        use super::super::lanes::{InWall, L, LANES, V};
        let dt = 1.1e-6;
        let mut u = lcg(0x9e37_79b9_7f4a_7c15u64);
        let mut erased = 0;
        let mut slid = 0;
        for c in 0..48 {
            let mut i = InWall {
                x: V::ZERO,
                v: V::ZERO,
                w: V::ZERO,
                r: L::splat(0.0),
                wall_normal: V::ZERO,
                proj: V::ZERO,
                vw: V::ZERO,
                normal: V::ZERO,
                fs: V::ZERO,
                kn: L::splat(0.0),
                ks: L::splat(0.0),
                tan_phi: L::splat(0.0),
                is_new: [false; LANES],
            };
            let mut cases = Vec::new();
            for j in 0..LANES {
                let k = (c * LANES + j) % 6;
                let wall = Wall {
                    axis: k / 2,
                    side: if k.is_multiple_of(2) {
                        Side::Min
                    } else {
                        Side::Max
                    },
                    pos: 1e-3 * u(),
                    vel: 1e-2 * u(),
                    control: WallControl::Fixed,
                    perm_force: V3::zeros(),
                };
                let r = 3e-4 * (1.0 + u());
                let n = wall.inward_normal();
                let gap = if (c + j) % 5 == 0 {
                    -0.01
                } else {
                    0.01 * (0.5 + u())
                };
                let mut x = V3::new(u(), u(), u()) * 1e-2;
                x[wall.axis] = wall.pos + n[wall.axis] * r * (1.0 - gap);
                let k2 = Kin {
                    pos: x,
                    vel: V3::new(u(), u(), u()) * 1e-2,
                    angvel: V3::new(u(), u(), u()) * 0.1,
                };
                let contact = Contact {
                    id1: k as u32,
                    id2: 7,
                    kn: 1e5 * (1.0 + u()),
                    ks: 4e4 * (1.0 + u()),
                    tan_phi: 0.3 * (1.0 + u()),
                    normal: (n + V3::new(u(), u(), u()) * 1e-3).normalize(),
                    delta: 0.0,
                    point: V3::zeros(),
                    fn_: V3::zeros(),
                    fs: V3::new(u(), u(), u()) * if c % 3 == 0 { 10.0 } else { 1e-3 },
                };
                let new = (c + j) % 4 == 0;
                let mut proj = x;
                proj[wall.axis] = wall.pos;
                let mut vw = V3::zeros();
                vw[wall.axis] = wall.vel;
                i.x.set(j, &x);
                i.v.set(j, &k2.vel);
                i.w.set(j, &k2.angvel);
                i.r.set_lane(j, r);
                i.wall_normal.set(j, &n);
                i.proj.set(j, &proj);
                i.vw.set(j, &vw);
                i.normal.set(j, &contact.normal);
                i.fs.set(j, &contact.fs);
                i.kn.set_lane(j, contact.kn);
                i.ks.set_lane(j, contact.ks);
                i.tan_phi.set_lane(j, contact.tan_phi);
                i.is_new[j] = new;
                cases.push((wall, r, k2, contact, new));
            }
            let out = super::super::lanes::wall_sphere_law(&i, dt);
            let bits = |v: V3| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()];
            for (j, (wall, r, k2, contact, new)) in cases.iter().enumerate() {
                let g = wall_sphere_geom(wall, &k2.pos, *r);
                assert_eq!(out.delta.lane(j).to_bits(), g.delta.to_bits());
                assert_eq!(bits(out.point.get(j)), bits(g.point));
                if g.delta < 0.0 {
                    erased += 1;
                    continue;
                }
                let vrel = wall_sphere_relvel(&g, wall, k2);
                let mut cs = *contact;
                cundall_strack(&mut cs, &g, &vrel, &k2.angvel, dt, *new);
                slid += usize::from(cs.is_sliding(1e-12));
                assert_eq!(bits(out.fn_.get(j)), bits(cs.fn_));
                assert_eq!(bits(out.fs.get(j)), bits(cs.fs));
                let f1 = -(cs.fn_ + cs.fs);
                assert_eq!(bits(out.f1.get(j)), bits(f1));
                assert_eq!(bits(out.t1.get(j)), bits(cs.fn_ + cs.fs));
                let t = cs.normal.cross(&f1) * (r - 0.5 * cs.delta);
                assert_eq!(bits(out.t2.get(j)), bits(t));
            }
        }
        assert!(erased > 0 && slid > 0, "{erased} {slid}");
    }
}
