//! The six wall planes and the vertex model: vertex id 0–5 = wall, 6 + k = sphere k.
//!
//! All wall geometry uses the planes directly (the R → ∞ limit of YADE's fictitious spheres,
//! thesis fig. 3.7–3.9); no huge-sphere coordinate ever enters a formula.

use super::vec3::V3;
use crate::geometry::WALLS;
use crate::packing::Aabb;

/// Wall planes: wall k lies on `coord[k]` along axis k / 2; inward normal sign +1 for the
/// min walls (even k) and −1 for the max walls (odd k) (FlowEngine `normal[]`).
#[derive(Debug, Clone, Copy)]
pub struct Walls {
    pub coord: [f64; 6],
}

impl Walls {
    pub fn new(b: &Aabb) -> Self {
        Self {
            coord: [b.min[0], b.max[0], b.min[1], b.max[1], b.min[2], b.max[2]],
        }
    }
    #[inline]
    pub fn axis(k: usize) -> usize {
        k / 2
    }
    #[inline]
    pub fn sign(k: usize) -> f64 {
        if k.is_multiple_of(2) {
            1.0
        } else {
            -1.0
        }
    }
    /// Signed distance of `p` to wall k, positive inside the box.
    #[inline]
    pub fn height(&self, k: usize, p: V3) -> f64 {
        Self::sign(k) * (p[Self::axis(k)] - self.coord[k])
    }
    /// Unit vector from a point toward wall k (−n_k).
    #[inline]
    pub fn toward(k: usize) -> V3 {
        let mut v = [0.0; 3];
        v[Self::axis(k)] = -Self::sign(k);
        v
    }
    /// Orthogonal projection of `p` onto wall k.
    #[inline]
    pub fn project(&self, k: usize, p: V3) -> V3 {
        let mut q = p;
        q[Self::axis(k)] = self.coord[k];
        q
    }
}

/// A triangulation vertex resolved: a wall index or a sphere (centre, radius).
#[derive(Debug, Clone, Copy)]
pub enum Vertex {
    Wall(usize),
    Sphere(V3, f64),
}

/// Resolve vertex id `v` against the sphere arrays (ids already range-checked).
#[inline]
pub fn vertex(v: u32, centers: &[[f64; 3]], radii: &[f64]) -> Vertex {
    if v < WALLS {
        Vertex::Wall(v as usize)
    } else {
        let k = (v - WALLS) as usize;
        Vertex::Sphere(centers[k], radii[k])
    }
}
