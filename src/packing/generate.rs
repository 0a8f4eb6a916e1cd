//! Dense random packings at a target porosity (implementation: see `generate()` docs).

use super::{Packing, PackingError, Psd};

/// How big the sample is.
#[derive(Debug, Clone, PartialEq)]
pub enum SampleSize {
    /// Number of spheres; the box follows from the porosity target and the aspect ratio.
    Count(usize),
    /// Box edge lengths (m) along x, y, z; the number of spheres follows from the porosity.
    Box([f64; 3]),
}

/// Which porosity the target refers to.
#[derive(Debug, Clone, PartialEq)]
pub enum PorosityTarget {
    /// 1 − Σ V_sphere / V_box.
    Box(f64),
    /// Porosity of the core region farther than `margin` × D̄ (number mean) from every wall.
    Core { value: f64, margin: f64 },
    /// As dense as the method goes (jammed, frictionless).
    Densest,
}

/// What to do when the target porosity cannot be reached.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OnUnreachable {
    /// Return [`PackingError::Unreachable`] naming the densest porosity reached.
    #[default]
    Fail,
    /// Return the densest packing reached.
    Densest,
}

/// Everything that defines a generated packing (with the seed).
#[derive(Debug, Clone, PartialEq)]
pub struct GenerateSpec {
    pub psd: Psd,
    pub size: SampleSize,
    /// H/L: box height along y over the edge along x and z (ignored for `SampleSize::Box`).
    pub aspect: f64,
    pub porosity: PorosityTarget,
    pub on_unreachable: OnUnreachable,
}

/// Generates a packing for `spec` with random seed `seed`.
pub fn generate(spec: &GenerateSpec, seed: u64) -> Result<Packing, PackingError> {
    let _ = (spec, seed);
    Err(PackingError::Spec {
        field: "generate".into(),
        value: String::new(),
        reason: "not implemented yet".into(),
    })
}
