//! Bodies, materials and contacts of a DEM state (dem.md §1, §15.1).

use super::contact_law::ContactLaw;
use super::{DemError, V3};
use std::f64::consts::PI;

/// Number of walls (a box: x_min, x_max, y_min, y_max, z_min, z_max).
pub const N_WALLS: usize = 6;

/// YADE `FrictMat` (dem.md §1, §3). `ks_kn` is what YADE calls `poisson`: under the linear
/// law the ratio ks/kn (thesis eq. 3.29, a = 0.4), not Poisson's ratio; under Hertz–Mindlin
/// (YADE's MindlinPhys Ip2) the same attribute is a true Poisson ratio ν (hertz-mindlin.md §1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Young's modulus E (Pa) of the contact law (thesis eq. 3.28).
    pub young: f64,
    /// YADE's "poisson": ks/kn under the linear law, Poisson's ratio under Hertz–Mindlin.
    pub ks_kn: f64,
    /// Contact friction angle φ (degrees; thesis eq. 3.30).
    pub friction_deg: f64,
    /// Density (kg/m³); unused for walls.
    pub density: f64,
}

impl Material {
    /// Checks the fields; `name` prefixes the field in the error.
    pub fn validate(&self, name: &str) -> Result<(), DemError> {
        let bad = |field: &str, value: f64, reason: &str| DemError::Invalid {
            field: format!("{name}.{field}"),
            value: value.to_string(),
            reason: reason.into(),
        };
        if !(self.young.is_finite() && self.young > 0.0) {
            return Err(bad("young", self.young, "must be finite and > 0"));
        }
        if !(self.ks_kn.is_finite() && self.ks_kn >= 0.0) {
            return Err(bad("ks_kn", self.ks_kn, "must be finite and ≥ 0"));
        }
        if !(self.friction_deg.is_finite() && (0.0..90.0).contains(&self.friction_deg)) {
            return Err(bad("friction_deg", self.friction_deg, "must be in [0, 90)"));
        }
        if !(self.density.is_finite() && self.density >= 0.0) {
            return Err(bad("density", self.density, "must be finite and ≥ 0"));
        }
        Ok(())
    }
}

/// Side of a wall on its axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    Min,
    Max,
}

/// How a wall moves (TriaxialStressController semantics, dem.md §8).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WallControl {
    /// At rest.
    Fixed,
    /// Constant velocity along its axis (m/s, + = toward + axis).
    Velocity(f64),
    /// Servo to a target normal stress (Pa, YADE sign: tension > 0, so −1e5 compresses);
    /// dem.md §8.3.
    Stress(f64),
}

/// An axis-aligned rigid plane wall (YADE `aabbWalls` box of zero thickness, dem.md §1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wall {
    pub axis: usize,
    pub side: Side,
    /// Position of the plane on its axis (m).
    pub pos: f64,
    /// Velocity along its axis (m/s), set by the controller.
    pub vel: f64,
    pub control: WallControl,
    /// Permanent force on the wall (N, full vector; e.g. a fluid force), like YADE `setPermF`.
    pub perm_force: V3,
}

impl Wall {
    /// Body id (0..6) → axis and side, YADE `aabbWalls` order.
    pub fn new(id: usize, pos: f64) -> Self {
        Wall {
            axis: id / 2,
            side: if id.is_multiple_of(2) {
                Side::Min
            } else {
                Side::Max
            },
            pos,
            vel: 0.0,
            control: WallControl::Fixed,
            perm_force: V3::zeros(),
        }
    }
    /// Unit normal pointing into the box (dem.md §8: bottom +y, top −y, …).
    pub fn inward_normal(&self) -> V3 {
        let mut n = V3::zeros();
        n[self.axis] = match self.side {
            Side::Min => 1.0,
            Side::Max => -1.0,
        };
        n
    }
}

/// Spheres as structure of arrays (dem.md §15.1). Index k is body 6 + k.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Spheres {
    pub pos: Vec<V3>,
    pub vel: Vec<V3>,
    pub angvel: Vec<V3>,
    pub radius: Vec<f64>,
    pub mass: Vec<f64>,
    /// Isotropic moment of inertia (2/5) m r² (dem.md §1).
    pub inertia: Vec<f64>,
    /// Permanent force (YADE `setPermF`: replaced, not accumulated; dem.md §9).
    pub perm_force: Vec<V3>,
    /// Blocked degrees of freedom, YADE `blockedDOFs`: bits 0–2 translations x, y, z,
    /// bits 3–5 rotations.
    pub blocked: Vec<u8>,
}

impl Spheres {
    pub fn len(&self) -> usize {
        self.radius.len()
    }
    pub fn is_empty(&self) -> bool {
        self.radius.is_empty()
    }
    /// Adds a sphere at rest with mass (4/3)πr³ρ and inertia (2/5)mr² (dem.md §1).
    pub fn push(&mut self, pos: V3, r: f64, density: f64) {
        let m = 4.0 / 3.0 * PI * r * r * r * density;
        self.pos.push(pos);
        self.vel.push(V3::zeros());
        self.angvel.push(V3::zeros());
        self.radius.push(r);
        self.mass.push(m);
        self.inertia.push(0.4 * m * r * r);
        self.perm_force.push(V3::zeros());
        self.blocked.push(0);
    }
}

/// A real contact (YADE interaction with ScGeom + FrictPhys). Forces are those on body 2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    pub id1: u32,
    pub id2: u32,
    /// Normal coefficient of the law, fixed at creation (Ip2, dem.md §3): the stiffness kn
    /// (N/m) of the linear law, kno (N·m^-3/2) of Hertz–Mindlin (the tangent stiffness is
    /// `ContactLaw::tangent`).
    pub kn: f64,
    /// Shear coefficient: ks (N/m) of the linear law, kso (N·m^-3/2) of Hertz–Mindlin.
    pub ks: f64,
    /// tan φ of the contact (dem.md §3).
    pub tan_phi: f64,
    /// Unit normal from body 1 to body 2 (as of the last step).
    pub normal: V3,
    /// Overlap δ (> 0 overlapping).
    pub delta: f64,
    /// Contact point.
    pub point: V3,
    /// Normal force on body 2, Fn(δ)·n (linear: kn·δ·n, dem.md §4 item 2).
    pub fn_: V3,
    /// Shear force on body 2 (dem.md §4 items 3–5).
    pub fs: V3,
}

impl Contact {
    /// Total force on body 2.
    pub fn force(&self) -> V3 {
        self.fn_ + self.fs
    }
    /// Sliding: |Fs| at the Coulomb limit within `tol` (relative).
    pub fn is_sliding(&self, tol: f64) -> bool {
        let lim = self.fn_.norm() * self.tan_phi;
        lim > 0.0 && self.fs.norm() >= (1.0 - tol) * lim
    }
}

/// A DEM state: six walls, spheres, their materials and contacts (sorted by (id1, id2)).
#[derive(Debug, Clone, PartialEq)]
pub struct DemState {
    pub walls: [Wall; N_WALLS],
    pub spheres: Spheres,
    pub sphere_mat: Material,
    pub wall_mat: Material,
    pub contacts: Vec<Contact>,
    /// The contact law of every contact (Ip2 + Law2; recorded in the state file).
    pub law: ContactLaw,
}

impl DemState {
    /// Walls on the faces of `[lo, hi]`, all fixed; no spheres.
    pub fn new_box(lo: [f64; 3], hi: [f64; 3], sphere_mat: Material, wall_mat: Material) -> Self {
        let walls = std::array::from_fn(|id| {
            let axis = id / 2;
            Wall::new(
                id,
                if id.is_multiple_of(2) {
                    lo[axis]
                } else {
                    hi[axis]
                },
            )
        });
        DemState {
            walls,
            spheres: Spheres::default(),
            sphere_mat,
            wall_mat,
            contacts: Vec::new(),
            law: ContactLaw::Linear,
        }
    }

    /// Box edge lengths from the wall positions (TriaxialStressController width, height,
    /// depth with thickness 0; dem.md §8.1).
    pub fn box_size(&self) -> V3 {
        V3::new(
            self.walls[1].pos - self.walls[0].pos,
            self.walls[3].pos - self.walls[2].pos,
            self.walls[5].pos - self.walls[4].pos,
        )
    }

    /// Box volume from the wall positions.
    pub fn box_volume(&self) -> f64 {
        let s = self.box_size();
        s.x * s.y * s.z
    }

    /// Area of wall `w` (product of the two other box edges).
    pub fn wall_area(&self, w: usize) -> f64 {
        let s = self.box_size();
        let a = self.walls[w].axis;
        s[(a + 1) % 3] * s[(a + 2) % 3]
    }

    /// Checks the state (finite values, positive radii and masses, sorted unique contacts).
    pub fn validate(&self) -> Result<(), DemError> {
        self.sphere_mat.validate("sphere_mat")?;
        self.wall_mat.validate("wall_mat")?;
        self.law.check_material(&self.sphere_mat, "sphere_mat")?;
        self.law.check_material(&self.wall_mat, "wall_mat")?;
        let s = &self.spheres;
        let n = s.len();
        for (name, len) in [
            ("pos", s.pos.len()),
            ("vel", s.vel.len()),
            ("angvel", s.angvel.len()),
            ("mass", s.mass.len()),
            ("inertia", s.inertia.len()),
            ("perm_force", s.perm_force.len()),
            ("blocked", s.blocked.len()),
        ] {
            if len != n {
                return Err(DemError::Invalid {
                    field: format!("spheres.{name}"),
                    value: len.to_string(),
                    reason: format!("length differs from spheres.radius ({n})"),
                });
            }
        }
        for k in 0..n {
            let ok = s.pos[k].iter().all(|v| v.is_finite())
                && s.vel[k].iter().all(|v| v.is_finite())
                && s.angvel[k].iter().all(|v| v.is_finite())
                && s.radius[k].is_finite()
                && s.radius[k] > 0.0
                && s.mass[k].is_finite()
                && s.mass[k] > 0.0
                && s.inertia[k].is_finite()
                && s.inertia[k] > 0.0;
            if !ok {
                return Err(DemError::Invalid {
                    field: format!("sphere {k} (body {})", k + N_WALLS),
                    value: format!("pos {:?} r {} m {}", s.pos[k], s.radius[k], s.mass[k]),
                    reason: "needs finite values, radius, mass and inertia > 0".into(),
                });
            }
        }
        for (w, wall) in self.walls.iter().enumerate() {
            if !wall.pos.is_finite() || !wall.vel.is_finite() {
                return Err(DemError::Invalid {
                    field: format!("wall {w}"),
                    value: format!("pos {} vel {}", wall.pos, wall.vel),
                    reason: "must be finite".into(),
                });
            }
        }
        let size = self.box_size();
        if !(size.x > 0.0 && size.y > 0.0 && size.z > 0.0) {
            return Err(DemError::Invalid {
                field: "walls".into(),
                value: format!("{size:?}"),
                reason: "box edges from wall positions must be > 0".into(),
            });
        }
        self.check_walls_enclose()?;
        let nb = (n + N_WALLS) as u32;
        for (i, c) in self.contacts.iter().enumerate() {
            if c.id1 >= c.id2 || c.id2 >= nb || (c.id2 as usize) < N_WALLS {
                return Err(DemError::Invalid {
                    field: format!("contact {i}"),
                    value: format!("({}, {})", c.id1, c.id2),
                    reason: format!("needs id1 < id2 < {nb} and id2 a sphere (≥ 6)"),
                });
            }
            if i > 0 {
                let p = &self.contacts[i - 1];
                if (p.id1, p.id2) >= (c.id1, c.id2) {
                    return Err(DemError::Invalid {
                        field: format!("contact {i}"),
                        value: format!("({}, {})", c.id1, c.id2),
                        reason: "contacts must be sorted by (id1, id2) without duplicates".into(),
                    });
                }
            }
            let fin = [c.kn, c.ks, c.tan_phi, c.delta]
                .iter()
                .all(|v| v.is_finite())
                && c.normal.iter().all(|v| v.is_finite())
                && c.fs.iter().all(|v| v.is_finite());
            if !fin || c.kn <= 0.0 || c.ks < 0.0 || c.tan_phi < 0.0 {
                return Err(DemError::Invalid {
                    field: format!("contact ({}, {})", c.id1, c.id2),
                    value: format!("kn {} ks {} tan_phi {}", c.kn, c.ks, c.tan_phi),
                    reason: "needs finite values, kn > 0, ks ≥ 0, tan_phi ≥ 0".into(),
                });
            }
        }
        Ok(())
    }

    /// Every sphere centre must lie inside the box of the six walls: a wall whose plane cuts the
    /// packing (a centre beyond it) is an input error, named before any solve — otherwise the
    /// first DEM step would push the sphere through the wall and report a blow-up.
    fn check_walls_enclose(&self) -> Result<(), DemError> {
        for (w, wall) in self.walls.iter().enumerate() {
            let axis = wall.axis;
            let outside = |p: &V3| match wall.side {
                Side::Min => p[axis] < wall.pos,
                Side::Max => p[axis] > wall.pos,
            };
            if let Some((k, p)) = self
                .spheres
                .pos
                .iter()
                .enumerate()
                .find(|(_, p)| outside(p))
            {
                let count = self.spheres.pos.iter().filter(|p| outside(p)).count();
                return Err(DemError::Invalid {
                    field: format!("wall {w} ({})", crate::network::hygiene::wall_name(w)),
                    value: format!("{}", wall.pos),
                    reason: format!(
                        "the wall cuts the packing: {count} sphere centre(s) lie beyond it, \
                         the first sphere {k} (body {}) at {} = {}",
                        k + N_WALLS,
                        ["x", "y", "z"][axis],
                        p[axis]
                    ),
                });
            }
        }
        Ok(())
    }

    /// Sets the friction angle of the sphere material and of every existing contact,
    /// tan φ = tan(min(φ1, φ2)) (YADE `setContactFriction`, dem.md §3).
    pub fn set_friction(&mut self, friction_deg: f64) {
        self.sphere_mat.friction_deg = friction_deg;
        let ts = friction_deg.to_radians().tan();
        let tw = friction_deg
            .min(self.wall_mat.friction_deg)
            .to_radians()
            .tan();
        for c in &mut self.contacts {
            c.tan_phi = if (c.id1 as usize) < N_WALLS { tw } else { ts };
        }
    }
}
