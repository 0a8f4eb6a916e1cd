//! Subdomain statistics (thesis §5.3: porosity and saturation of cubes of several sizes
//! centred on the 64 nodes of a 4×4×4 array).
//!
//! A subdomain's pores are those whose power centre lies inside it (YADE
//! `getCuboidSubdomainSaturation/Porosity`: strict box test; `getSphericalSubdomainSaturation`:
//! |c − centre| ≤ radius), with the saturation exclusions of [`super`]. Its porosity is
//! Σ void / Σ total volume of those pores, i.e. the solid volume is that of the same pores
//! (as YADE does), not an exact clip of the spheres by the subdomain.

use super::{check, counted, saturation, steps_of, StepSums};
use crate::drainage::{DrainageError, Events};
use crate::network::PoreNetwork;
use crate::packing::Aabb;

/// Subdomain shape.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// Axis-aligned cube of edge `side`.
    Cube { side: f64 },
    /// Ball of `radius`.
    Sphere { radius: f64 },
}

impl Shape {
    /// Edge (cube) or diameter (sphere).
    pub fn size(&self) -> f64 {
        match *self {
            Shape::Cube { side } => side,
            Shape::Sphere { radius } => 2.0 * radius,
        }
    }
    fn contains(&self, center: [f64; 3], x: [f64; 3]) -> bool {
        match *self {
            Shape::Cube { side } => (0..3).all(|d| (x[d] - center[d]).abs() < 0.5 * side),
            Shape::Sphere { radius } => {
                let r2: f64 = (0..3).map(|d| (x[d] - center[d]).powi(2)).sum();
                r2 <= radius * radius
            }
        }
    }
}

/// One subdomain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Subdomain {
    pub center: [f64; 3],
    pub shape: Shape,
}

/// Long table: one row per (step, subdomain), step-major; subdomain = index in the input.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Subdomains {
    pub step: Vec<u32>,
    pub subdomain: Vec<u32>,
    pub center_x: Vec<f64>,
    pub center_y: Vec<f64>,
    pub center_z: Vec<f64>,
    /// Cube edge or sphere diameter (m).
    pub size: Vec<f64>,
    pub is_sphere: Vec<bool>,
    /// Counted pores inside.
    pub n_pores: Vec<u32>,
    pub porosity: Vec<f64>,
    pub sw: Vec<f64>,
}

/// The centres of an n×n×n array filling the box: node (i, j, k) at
/// min + (i + ½, j + ½, k + ½)·size/n (x fastest).
pub fn lattice_centers(bbox: &Aabb, n: usize) -> Vec<[f64; 3]> {
    let s = bbox.size();
    let mut out = Vec::with_capacity(n * n * n);
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let f = |d: usize, m: usize| bbox.min[d] + (m as f64 + 0.5) * s[d] / n as f64;
                out.push([f(0, i), f(1, j), f(2, k)]);
            }
        }
    }
    out
}

/// Subdomain table at every step.
pub fn subdomains(
    network: &PoreNetwork,
    events: &Events,
    domains: &[Subdomain],
    include_side: bool,
) -> Result<Subdomains, DrainageError> {
    check(network, events)?;
    if network.pore_total_volume.len() != network.n_pores() {
        return Err(DrainageError::ColumnLength {
            column: "pore_total_volume",
            len: network.pore_total_volume.len(),
            expected: network.n_pores(),
        });
    }
    // Counted pores bucketed in a uniform g×g×g grid over the box: each subdomain only scans
    // the buckets its bounding cube overlaps.
    let bb = &network.bbox;
    let ext = bb.size();
    let g = ((network.n_pores() as f64 / 8.0).cbrt().ceil() as usize).clamp(1, 64);
    let cell_of = |x: f64, d: usize| -> usize {
        let f = if ext[d] > 0.0 {
            (x - bb.min[d]) / ext[d] * g as f64
        } else {
            0.0
        };
        if f.is_nan() || f < 0.0 {
            0
        } else {
            (f as usize).min(g - 1)
        }
    };
    let mut bucket_start = vec![0usize; g * g * g + 1];
    let mut pore_bucket = Vec::new();
    for p in 0..network.n_pores() {
        if counted(network, events, p, include_side) {
            let c = network.pore_center[p];
            let b = cell_of(c[0], 0) + g * (cell_of(c[1], 1) + g * cell_of(c[2], 2));
            bucket_start[b + 1] += 1;
            pore_bucket.push((p as u32, b));
        }
    }
    for b in 0..g * g * g {
        bucket_start[b + 1] += bucket_start[b];
    }
    let mut fill = bucket_start.clone();
    let mut bucketed = vec![0u32; pore_bucket.len()];
    for &(p, b) in &pore_bucket {
        bucketed[fill[b]] = p;
        fill[b] += 1;
    }
    let mut members: Vec<Vec<u32>> = Vec::with_capacity(domains.len());
    let mut porosity = Vec::with_capacity(domains.len());
    for d in domains {
        let h = 0.5 * d.shape.size();
        let lo = [0, 1, 2].map(|k| cell_of(d.center[k] - h, k));
        let hi = [0, 1, 2].map(|k| cell_of(d.center[k] + h, k));
        let mut inside: Vec<u32> = Vec::new();
        for k in lo[2]..=hi[2] {
            for j in lo[1]..=hi[1] {
                for i in lo[0]..=hi[0] {
                    let b = i + g * (j + g * k);
                    for &p in &bucketed[bucket_start[b]..bucket_start[b + 1]] {
                        if d.shape.contains(d.center, network.pore_center[p as usize]) {
                            inside.push(p);
                        }
                    }
                }
            }
        }
        inside.sort_unstable(); // pore-id order: fixed summation order
        let void: f64 = inside
            .iter()
            .map(|&p| network.pore_volume[p as usize])
            .sum();
        let total: f64 = inside
            .iter()
            .map(|&p| network.pore_total_volume[p as usize])
            .sum();
        porosity.push(if total > 0.0 { void / total } else { f64::NAN });
        members.push(inside);
    }
    let inv_step = steps_of(events, &events.invaded_at);
    let prefixes: Vec<StepSums> = members
        .iter()
        .map(|m| StepSums::new(events, m, &inv_step, |p| network.pore_volume[p]))
        .collect();
    let mut out = Subdomains::default();
    for k in 0..events.schedule.pc.len() {
        for (i, d) in domains.iter().enumerate() {
            out.step.push(k as u32);
            out.subdomain.push(i as u32);
            out.center_x.push(d.center[0]);
            out.center_y.push(d.center[1]);
            out.center_z.push(d.center[2]);
            out.size.push(d.shape.size());
            out.is_sphere.push(matches!(d.shape, Shape::Sphere { .. }));
            out.n_pores.push(members[i].len() as u32);
            out.porosity.push(porosity[i]);
            let (_, v) = prefixes[i].at(k);
            out.sw.push(saturation(prefixes[i].total(), v));
        }
    }
    Ok(out)
}
