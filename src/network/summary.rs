//! A printable summary of a [`PoreNetwork`] (for `porestudy network`).

use super::{PoreClass, PoreNetwork};
use std::fmt;

/// Quantile levels reported for p̄_e.
pub const QUANTILES: [f64; 7] = [0.0, 0.05, 0.25, 0.5, 0.75, 0.95, 1.0];

/// Counts, volumes and the distribution of normalised entry pressures p̄_e = p_e·D̄/γ
/// (thesis eq. 4.1 normalisation, D̄ = number-mean diameter).
#[derive(Debug, Clone, PartialEq)]
pub struct NetworkSummary {
    pub n_spheres: usize,
    pub n_pores: usize,
    /// Pores per class, indexed by `PoreClass as usize`.
    pub pores_by_class: [usize; 4],
    pub n_throats: usize,
    /// Throats with at least one wall vertex.
    pub n_wall_throats: usize,
    /// Throats with r_e = 0 (never invaded).
    pub n_closed_throats: usize,
    pub n_edges: usize,
    pub box_volume: f64,
    pub total_volume: f64,
    pub void_volume: f64,
    /// Σ void / box volume.
    pub porosity: f64,
    pub d_mean: f64,
    /// (level, p̄_e) over throats with finite p_e, all throats.
    pub pe_norm_quantiles: Vec<(f64, f64)>,
    /// The same over interior throats (no wall vertex).
    pub pe_norm_quantiles_interior: Vec<(f64, f64)>,
}

/// Linear-interpolation quantile of sorted data (type 7).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let h = q * (sorted.len() - 1) as f64;
    let i = h.floor() as usize;
    let j = (i + 1).min(sorted.len() - 1);
    sorted[i] + (h - i as f64) * (sorted[j] - sorted[i])
}

impl NetworkSummary {
    pub fn new(net: &PoreNetwork) -> Self {
        let mut by = [0usize; 4];
        for c in &net.pore_class {
            by[*c as usize] += 1;
        }
        let norm = if net.gamma > 0.0 {
            net.d_mean / net.gamma
        } else {
            f64::NAN
        };
        let mut all = Vec::new();
        let mut inner = Vec::new();
        for t in 0..net.n_throats() {
            let p = net.throat_entry_pressure[t];
            if p.is_finite() {
                all.push(p * norm);
                if net.throat_walls[t] == 0 {
                    inner.push(p * norm);
                }
            }
        }
        all.sort_unstable_by(f64::total_cmp);
        inner.sort_unstable_by(f64::total_cmp);
        let box_volume = net.bbox.volume();
        let void_volume = net.void_volume();
        Self {
            n_spheres: net.n_spheres,
            n_pores: net.n_pores(),
            pores_by_class: by,
            n_throats: net.n_throats(),
            n_wall_throats: net.throat_walls.iter().filter(|&&w| w != 0).count(),
            n_closed_throats: net
                .throat_entry_radius
                .iter()
                .filter(|&&r| r <= 0.0)
                .count(),
            n_edges: net.n_edges(),
            box_volume,
            total_volume: net.total_volume(),
            void_volume,
            porosity: void_volume / box_volume,
            d_mean: net.d_mean,
            pe_norm_quantiles: QUANTILES.iter().map(|&q| (q, quantile(&all, q))).collect(),
            pe_norm_quantiles_interior: QUANTILES
                .iter()
                .map(|&q| (q, quantile(&inner, q)))
                .collect(),
        }
    }
}

impl fmt::Display for NetworkSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = &self.pores_by_class;
        writeln!(f, "spheres            {}", self.n_spheres)?;
        writeln!(
            f,
            "pores              {} (interior {}, side {}, W reservoir {}, NW reservoir {})",
            self.n_pores,
            c[PoreClass::Interior as usize],
            c[PoreClass::Side as usize],
            c[PoreClass::WReservoir as usize],
            c[PoreClass::NwReservoir as usize]
        )?;
        writeln!(
            f,
            "throats            {} (with a wall vertex {}, closed {})",
            self.n_throats, self.n_wall_throats, self.n_closed_throats
        )?;
        writeln!(f, "sphere pairs       {}", self.n_edges)?;
        writeln!(
            f,
            "volume             box {:.6e} m³, cells {:.6e} m³ (rel. diff {:.1e})",
            self.box_volume,
            self.total_volume,
            (self.total_volume - self.box_volume) / self.box_volume
        )?;
        writeln!(
            f,
            "void volume        {:.6e} m³, porosity {:.4}",
            self.void_volume, self.porosity
        )?;
        writeln!(f, "mean diameter D̄    {:.6e} m", self.d_mean)?;
        for (name, qs) in [
            ("all", &self.pe_norm_quantiles),
            ("interior", &self.pe_norm_quantiles_interior),
        ] {
            write!(f, "p̄_e = p_e·D̄/γ ({name}):")?;
            for (q, v) in qs.iter() {
                write!(f, " q{:02.0}={:.3}", q * 100.0, v)?;
            }
            writeln!(f)?;
        }
        Ok(())
    }
}
