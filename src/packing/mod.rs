//! Sphere packings: the box with six rigid walls and the poly-disperse spheres inside it.
//!
//! * [`Psd`]: size distributions by mass fraction (YADE `psdSizes`/`psdCumm`, mass-weighted).
//! * [`generate()`]: dense random packings at a target porosity.
//! * [`io`]: YADE-style `x y z r` text files and CSV.
//! * [`info`]: porosity (box and core), PSD by mass, overlaps, coordination.

pub mod generate;
pub mod grid;
pub mod info;
pub mod io;
pub mod psd;

pub use generate::{generate, GenerateSpec, OnUnreachable, PorosityTarget, SampleSize};
pub use psd::Psd;

use std::f64::consts::PI;

/// Axis-aligned box: the inner faces of the six walls (SI units, metres).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Aabb {
    pub min: [f64; 3],
    pub max: [f64; 3],
}

impl Aabb {
    pub fn new(min: [f64; 3], max: [f64; 3]) -> Self {
        Self { min, max }
    }
    /// Edge lengths along x, y, z.
    pub fn size(&self) -> [f64; 3] {
        [
            self.max[0] - self.min[0],
            self.max[1] - self.min[1],
            self.max[2] - self.min[2],
        ]
    }
    pub fn volume(&self) -> f64 {
        let s = self.size();
        s[0] * s[1] * s[2]
    }
    /// True when every edge is finite and positive.
    pub fn is_valid(&self) -> bool {
        (0..3).all(|k| {
            self.min[k].is_finite() && self.max[k].is_finite() && self.max[k] > self.min[k]
        })
    }
}

/// A sphere packing in struct-of-arrays form (ARCHITECTURE.md §3).
///
/// Sphere `k` has centre `centers[k]` and radius `radii[k]`. In YADE numbering it is body
/// `6 + k` (bodies 0–5 are the walls x_min, x_max, y_min, y_max, z_min, z_max).
#[derive(Debug, Clone, PartialEq)]
pub struct Packing {
    pub bbox: Aabb,
    pub centers: Vec<[f64; 3]>,
    pub radii: Vec<f64>,
}

impl Packing {
    pub fn len(&self) -> usize {
        self.radii.len()
    }
    pub fn is_empty(&self) -> bool {
        self.radii.is_empty()
    }
    /// Σ 4/3 π r³ (overlaps not subtracted, as in YADE's porosity).
    pub fn solid_volume(&self) -> f64 {
        self.radii.iter().map(|r| sphere_volume(*r)).sum()
    }
    /// Box porosity 1 − Σ V_sphere / V_box (YADE convention: overlaps not subtracted).
    pub fn box_porosity(&self) -> f64 {
        1.0 - self.solid_volume() / self.bbox.volume()
    }
    /// Number-mean diameter D̄ (thesis eq. 4.1 normalisation; YADE fixtures' `Dmean`).
    pub fn mean_diameter(&self) -> f64 {
        if self.radii.is_empty() {
            return 0.0;
        }
        2.0 * self.radii.iter().sum::<f64>() / self.radii.len() as f64
    }
    /// Spheres' bounding box min(x−r) … max(x+r) (YADE `boundaryUseMaxMin`).
    pub fn sphere_bounds(&self) -> Aabb {
        let mut min = [f64::INFINITY; 3];
        let mut max = [f64::NEG_INFINITY; 3];
        for (c, r) in self.centers.iter().zip(&self.radii) {
            for k in 0..3 {
                min[k] = min[k].min(c[k] - r);
                max[k] = max[k].max(c[k] + r);
            }
        }
        Aabb { min, max }
    }
}

/// 4/3 π r³.
pub fn sphere_volume(r: f64) -> f64 {
    4.0 / 3.0 * PI * r * r * r
}

/// Errors of packing generation, reading and validation.
#[derive(Debug, thiserror::Error)]
pub enum PackingError {
    #[error("{file}:{line}: {reason}")]
    Parse {
        file: String,
        line: usize,
        reason: String,
    },
    #[error("{file}: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("invalid packing specification: {field} = {value}: {reason}")]
    Spec {
        field: String,
        value: String,
        reason: String,
    },
    #[error(
        "target porosity {target:.4} ({kind}) is not reachable: the densest packing reached has \
         {kind} porosity {reached:.4}; raise the target or set on_unreachable = \"densest\""
    )]
    Unreachable {
        kind: &'static str,
        target: f64,
        reached: f64,
    },
    #[error("invalid PSD {name}: {reason}")]
    Psd { name: String, reason: String },
}
