//! Subdomain statistics (thesis §5.3: porosity and saturation of cubes of several sizes
//! centred on the 64 nodes of a 4×4×4 array).
//!
//! A subdomain's pores are those whose power centre lies inside it (YADE
//! `getCuboidSubdomainSaturation/Porosity`: strict box test; `getSphericalSubdomainSaturation`:
//! |c − centre| ≤ radius), with the saturation exclusions of [`super`]. Its porosity is
//! Σ void / Σ total volume of those pores, i.e. the solid volume is that of the same pores
//! (as YADE does), not an exact clip of the spheres by the subdomain.

use super::{check, counted, saturation, suffix_rest, StepIndex};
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
    // A uniform g×g×g grid over the box; each cell lists the subdomains whose bounding cube
    // overlaps it. One pass over the counted pores in ascending id tests each pore against its
    // cell's subdomains only, so every subdomain's sums run in pore-id order (deterministic).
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
    let ranges: Vec<([usize; 3], [usize; 3])> = domains
        .iter()
        .map(|d| {
            let h = 0.5 * d.shape.size();
            (
                [0, 1, 2].map(|k| cell_of(d.center[k] - h, k)),
                [0, 1, 2].map(|k| cell_of(d.center[k] + h, k)),
            )
        })
        .collect();
    let mut cell_start = vec![0u32; g * g * g + 1];
    let each_cell = |r: &([usize; 3], [usize; 3]), f: &mut dyn FnMut(usize)| {
        for k in r.0[2]..=r.1[2] {
            for j in r.0[1]..=r.1[1] {
                for i in r.0[0]..=r.1[0] {
                    f(i + g * (j + g * k));
                }
            }
        }
    };
    for r in &ranges {
        each_cell(r, &mut |b| cell_start[b + 1] += 1);
    }
    for b in 0..g * g * g {
        cell_start[b + 1] += cell_start[b];
    }
    let mut fill = cell_start.clone();
    let mut cell_domains = vec![0u32; cell_start[g * g * g] as usize];
    for (i, r) in ranges.iter().enumerate() {
        each_cell(r, &mut |b| {
            cell_domains[fill[b] as usize] = i as u32;
            fill[b] += 1;
        });
    }
    let k_max = events.schedule.pc.len();
    let idx = StepIndex::new(events);
    let nd = domains.len();
    let mut n_pores = vec![0u32; nd];
    // Σ void and Σ total from −0.0 (as `Iterator::sum`), Σ W weight from 0.0 (as StepSums).
    let mut void = vec![-0.0f64; nd];
    let mut total = vec![-0.0f64; nd];
    let mut weight = vec![0.0f64; nd];
    let mut hist = vec![0.0f64; nd * (k_max + 1)];
    for p in 0..network.n_pores() {
        if !counted(network, events, p, include_side) {
            continue;
        }
        let c = network.pore_center[p];
        let b = cell_of(c[0], 0) + g * (cell_of(c[1], 1) + g * cell_of(c[2], 2));
        let cands = &cell_domains[cell_start[b] as usize..cell_start[b + 1] as usize];
        if cands.is_empty() {
            continue;
        }
        let s = idx.step(events.invaded_at[p]) as usize;
        let (v, tv) = (network.pore_volume[p], network.pore_total_volume[p]);
        for &i in cands {
            let d = &domains[i as usize];
            if d.shape.contains(d.center, c) {
                let i = i as usize;
                n_pores[i] += 1;
                void[i] += v;
                total[i] += tv;
                weight[i] += v;
                hist[i * (k_max + 1) + s] += v;
            }
        }
    }
    let porosity: Vec<f64> = (0..nd)
        .map(|i| {
            if total[i] > 0.0 {
                void[i] / total[i]
            } else {
                f64::NAN
            }
        })
        .collect();
    let rest: Vec<f64> = hist.chunks(k_max + 1).flat_map(suffix_rest).collect();
    let mut out = Subdomains::default();
    for k in 0..k_max {
        for (i, d) in domains.iter().enumerate() {
            out.step.push(k as u32);
            out.subdomain.push(i as u32);
            out.center_x.push(d.center[0]);
            out.center_y.push(d.center[1]);
            out.center_z.push(d.center[2]);
            out.size.push(d.shape.size());
            out.is_sphere.push(matches!(d.shape, Shape::Sphere { .. }));
            out.n_pores.push(n_pores[i]);
            out.porosity.push(porosity[i]);
            out.sw
                .push(saturation(weight[i], rest[i * (k_max + 1) + k]));
        }
    }
    Ok(out)
}
