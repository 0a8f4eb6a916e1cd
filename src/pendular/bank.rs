//! Many bridges at once: the per-DEM-step bridge update (issue 15 Deliver 6; forces, volumes,
//! ruptures of all live bridges of a packing).
//!
//! A [`BridgeBank`] holds the [`ForceCurve`]s of its bridges contiguously (structure of arrays;
//! ln F at the n_τ table nodes of each curve in f32, one block per bridge), with the sphere
//! pair, R_i + R_j and the bridge volume. One step computes, per bridge, the gap
//! D = |c_j − c_i| − (R_i + R_j), the rupture test D > D_rupt and the force F(D) of the curve
//! (eq. 7.4, attractive along the centre line, thesis eq. 7.7), adds it to both spheres, and
//! drops the ruptured bridges (a ruptured bridge never re-forms while drained, thesis §7.4.1).
//!
//! Speed (benches/pendular.rs, BENCHMARKS.md "Pendular bridges"): the bridges of a block of 64
//! are evaluated in passes so that their scattered loads (sphere centres, curve nodes, sphere
//! forces) overlap; each bridge keeps a copy of the 4 curve nodes of its last cell, which a
//! DEM step rarely leaves (a copy: results do not depend on the history).
//!
//! Accuracy: f32 storage of ln(F/(γ R_s)) (|ln F| ≲ 12) adds ≤ 2e-6 relative to the f64
//! curve (measured 1.4e-7); against the direct solve the bank is as accurate as the tables
//! (tests/pendular_bank.rs measures both, in the bulk and in the last 10 % before rupture).
//!
//! Threads: with more than one rayon thread the per-bridge forces are computed in parallel
//! into a buffer and added to the spheres serially in bridge order, the order of the
//! one-thread loop: the sphere forces are bit-identical for any thread count (project rule).

use super::table::{tau_coord, Axis, ForceCurve};
use rayon::prelude::*;
use thiserror::Error;

#[derive(Debug, Error, PartialEq)]
pub enum BankError {
    #[error("curve built on a different table (σ axis {got} nodes, bank {want})")]
    Axis { got: usize, want: usize },
    #[error("sphere index {index} out of range ({n} spheres)")]
    Sphere { index: usize, n: usize },
    #[error("a bridge needs two spheres (got {i} twice)")]
    SamePair { i: usize },
    #[error("non-finite gap for bridge {bridge} (spheres {i}, {j})")]
    NonFinite { bridge: usize, i: usize, j: usize },
}

/// Outcome of one [`BridgeBank::step`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepReport {
    /// Bridges alive after the step.
    pub alive: usize,
    /// Bridges ruptured (and removed) by this step.
    pub ruptured: usize,
    /// Σ V of the live bridges (m³; the volume given at creation).
    pub volume: f64,
    /// Σ |F| of the live bridges (N).
    pub force_sum: f64,
}

/// Curves and state of many bridges (see the module documentation).
#[derive(Debug, Clone, Default)]
pub struct BridgeBank {
    sigma: Option<Axis>,
    ij: Vec<[u32; 2]>,
    reach: Vec<f64>,
    rupture: Vec<f64>,
    f_scale: Vec<f64>,
    volume: Vec<f64>,
    /// ln(F/(γ R_s)) at the σ nodes, n_τ per bridge.
    ln_f: Vec<f32>,
    /// Per bridge, the cell (first of the 4 nodes, `u8::MAX` = none) of its last evaluation and
    /// a copy of those 4 nodes: a DEM step rarely moves a bridge to another cell, so the hot
    /// loop reads 16 contiguous bytes instead of a scattered load into the 132-byte curve.
    /// A copy, so the result does not depend on the history.
    cell: Vec<u8>,
    near: Vec<[f32; 4]>,
    /// Parallel path scratch: per-bridge force on sphere i (toward j) and |F|; rupture flag.
    pair_force: Vec<[f64; 4]>,
    gone: Vec<bool>,
}

/// Bridges per parallel work item (fixed, so the work split does not depend on the threads;
/// the results do not depend on it either).
const CHUNK: usize = 2048;
/// Bridges per evaluation block (see `BridgeBank::block`); CHUNK is a multiple.
const BLOCK: usize = 64;

impl BridgeBank {
    pub fn new() -> BridgeBank {
        BridgeBank::default()
    }

    pub fn len(&self) -> usize {
        self.ij.len()
    }

    pub fn is_empty(&self) -> bool {
        self.ij.is_empty()
    }

    /// Sphere pairs of the live bridges, in bank order (push order, except that a step with
    /// few ruptures moves the last bridges into the removed ones' places).
    pub fn pairs(&self) -> &[[u32; 2]] {
        &self.ij
    }

    /// Volumes (m³) of the live bridges, in bank order.
    pub fn volumes(&self) -> &[f64] {
        &self.volume
    }

    /// Add the bridge between spheres `i` and `j`: `reach` = R_i + R_j (m), so that the gap is
    /// |c_j − c_i| − reach; `volume` (m³) is carried for the saturation sums (constant-volume
    /// bridges; with imposed pc rebuild the bank when pc changes).
    pub fn push(
        &mut self,
        i: usize,
        j: usize,
        reach: f64,
        volume: f64,
        curve: &ForceCurve,
    ) -> Result<(), BankError> {
        if i == j {
            return Err(BankError::SamePair { i });
        }
        for index in [i, j] {
            if index > u32::MAX as usize {
                return Err(BankError::Sphere {
                    index,
                    n: u32::MAX as usize,
                });
            }
        }
        let n = curve.sigma.n;
        match self.sigma {
            None => self.sigma = Some(curve.sigma),
            Some(a) if a == curve.sigma => {}
            Some(a) => return Err(BankError::Axis { got: n, want: a.n }),
        }
        self.ij.push([i as u32, j as u32]);
        self.reach.push(reach);
        self.rupture.push(curve.rupture_distance);
        self.f_scale.push(curve.f_scale);
        self.volume.push(volume);
        self.ln_f.extend(curve.ln_f[..n].iter().map(|&x| x as f32));
        self.cell.push(u8::MAX);
        self.near.push([0.0; 4]);
        Ok(())
    }

    /// Force (N) of bridge `k` at `gap` (m), `None` beyond rupture (same as its curve, with
    /// ln F rounded to f32).
    pub fn force(&self, k: usize, gap: f64) -> Option<f64> {
        let sigma = self.sigma?;
        if gap > self.rupture[k] || gap.is_nan() {
            return None;
        }
        let (i0, w) = weights(&sigma, gap, self.rupture[k]);
        let b = k * sigma.n + i0;
        Some(dot(&w, &self.ln_f[b..b + 4]).exp() * self.f_scale[k])
    }

    /// One bridge update: add every live bridge's force to `forces` (N; attractive, on i toward
    /// j and the opposite on j), then remove the ruptured bridges (see `remove_gone`). On error
    /// (non-finite gap) `forces` may be partly updated and no bridge is removed.
    pub fn step(
        &mut self,
        centers: &[[f64; 3]],
        forces: &mut [[f64; 3]],
    ) -> Result<StepReport, BankError> {
        let n_s = centers.len().min(forces.len());
        if let Some(&[i, j]) = self.ij.iter().find(|p| p[0].max(p[1]) as usize >= n_s) {
            return Err(BankError::Sphere {
                index: i.max(j) as usize,
                n: n_s,
            });
        }
        let Some(sigma) = self.sigma else {
            return Ok(StepReport::default());
        };
        let n = self.ij.len();
        self.gone.clear();
        self.gone.resize(n, false);
        let mut force_sum = 0.0;
        let mut ruptured = 0usize;
        let mut gone = std::mem::take(&mut self.gone);
        let mut cell = std::mem::take(&mut self.cell);
        let mut near = std::mem::take(&mut self.near);
        let res = if rayon::current_num_threads() <= 1 {
            // One thread: each block evaluated into a stack buffer, then added in bridge order.
            let mut buf = [[0.0; 4]; BLOCK];
            let mut res = Ok(());
            for (b, ((g, c), nr)) in gone
                .chunks_mut(BLOCK)
                .zip(cell.chunks_mut(BLOCK))
                .zip(near.chunks_mut(BLOCK))
                .enumerate()
            {
                let k0 = b * BLOCK;
                let out = &mut buf[..g.len()];
                if let Err(e) = self.block(&sigma, k0, centers, out, g, (c, nr)) {
                    res = Err(e);
                    break;
                }
                scatter(
                    forces,
                    &self.ij[k0..k0 + g.len()],
                    out,
                    g,
                    &mut ruptured,
                    &mut force_sum,
                );
            }
            res
        } else {
            // Threads: blocks evaluated in parallel into a buffer (fixed CHUNK split), then
            // added serially in bridge order: the same additions as the one-thread loop.
            let mut pf = std::mem::take(&mut self.pair_force);
            pf.clear();
            pf.resize(n, [0.0; 4]);
            let me = &*self;
            let res: Result<(), BankError> = pf
                .par_chunks_mut(CHUNK)
                .zip(gone.par_chunks_mut(CHUNK))
                .zip(cell.par_chunks_mut(CHUNK))
                .zip(near.par_chunks_mut(CHUNK))
                .enumerate()
                .try_for_each(|(c, (((pf, gone), cell), near))| {
                    for (b, (((out, g), cl), nr)) in pf
                        .chunks_mut(BLOCK)
                        .zip(gone.chunks_mut(BLOCK))
                        .zip(cell.chunks_mut(BLOCK))
                        .zip(near.chunks_mut(BLOCK))
                        .enumerate()
                    {
                        me.block(&sigma, c * CHUNK + b * BLOCK, centers, out, g, (cl, nr))?;
                    }
                    Ok(())
                });
            if res.is_ok() {
                for ((ij, f), g) in self
                    .ij
                    .chunks(BLOCK)
                    .zip(pf.chunks(BLOCK))
                    .zip(gone.chunks(BLOCK))
                {
                    scatter(forces, ij, f, g, &mut ruptured, &mut force_sum);
                }
            }
            self.pair_force = pf;
            res
        };
        self.gone = gone;
        self.cell = cell;
        self.near = near;
        res?;
        if ruptured > 0 {
            self.remove_gone(ruptured);
        }
        Ok(StepReport {
            alive: self.ij.len(),
            ruptured,
            volume: self.volume.iter().sum(),
            force_sum,
        })
    }

    /// Bridges k0 .. k0 + out.len(): `out[q]` = force on sphere i toward j and |F|, or
    /// `gone[q]` = true beyond rupture. Four passes over the block (centre differences;
    /// distance, rupture test and weights; the 4 ln F nodes, from the per-bridge copy when the
    /// cell is unchanged, else from the curve; exp and direction) so that the scattered loads
    /// of a block (centres, curve nodes) are independent of each other and overlap in memory
    /// (the one-pass loop waited on each curve load: ≈ 40 % of its time).
    #[inline]
    fn block(
        &self,
        sigma: &Axis,
        k0: usize,
        centers: &[[f64; 3]],
        out: &mut [[f64; 4]],
        gone: &mut [bool],
        (cell, near): (&mut [u8], &mut [[f32; 4]]),
    ) -> Result<(), BankError> {
        let m = out.len();
        debug_assert!(m <= BLOCK && gone.len() == m);
        let mut at = [0usize; BLOCK];
        let mut wt = [[0.0f64; 4]; BLOCK];
        let mut ln = [0.0f64; BLOCK];
        let mut dd = [[0.0f64; 3]; BLOCK];
        // Pass 0: centre differences only (short iterations: many centre loads in flight).
        for (q, d) in dd.iter_mut().enumerate().take(m) {
            let [i, j] = self.ij[k0 + q];
            let (p, c) = (centers[i as usize], centers[j as usize]);
            *d = [c[0] - p[0], c[1] - p[1], c[2] - p[2]];
        }
        for q in 0..m {
            let k = k0 + q;
            let d = dd[q];
            let dist = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let gap = dist - self.reach[k];
            let d_rupt = self.rupture[k];
            if gap > d_rupt {
                gone[q] = true;
                continue;
            }
            if gap.is_nan() {
                let [i, j] = self.ij[k];
                return Err(BankError::NonFinite {
                    bridge: k,
                    i: i as usize,
                    j: j as usize,
                });
            }
            let (i0, w) = weights(sigma, gap, d_rupt);
            at[q] = i0;
            wt[q] = w;
            out[q] = [d[0], d[1], d[2], dist];
        }
        for q in 0..m {
            if gone[q] {
                continue;
            }
            let i0 = at[q];
            if cell[q] as usize != i0 {
                let b = (k0 + q) * sigma.n + i0;
                let f = &self.ln_f[b..b + 4];
                near[q] = [f[0], f[1], f[2], f[3]];
                cell[q] = i0 as u8;
            }
            ln[q] = dot(&wt[q], &near[q]);
        }
        for q in 0..m {
            if gone[q] {
                continue;
            }
            let [dx, dy, dz, dist] = out[q];
            let mag = ln[q].exp() * self.f_scale[k0 + q];
            // Coincident centres: no direction, no force.
            let s = if dist > 0.0 { mag / dist } else { 0.0 };
            out[q] = [s * dx, s * dy, s * dz, mag];
        }
        Ok(())
    }

    /// Remove the `ruptured` bridges flagged in `gone`. Few (≤ 1/8 of the bank, the DEM
    /// case): in descending index order, each replaced by the last bridge (O(ruptured)
    /// copies). Many (a pc change, or the first step on a new geometry): one order-keeping
    /// compaction pass (O(n)). Either way the resulting order depends only on which bridges
    /// ruptured, not on the thread count.
    fn remove_gone(&mut self, ruptured: usize) {
        let n_tau = self.sigma.map_or(0, |a| a.n);
        let n = self.ij.len();
        if ruptured * 8 <= n {
            for k in (0..n).rev() {
                if !self.gone[k] {
                    continue;
                }
                let last = self.ij.len() - 1;
                self.ij.swap_remove(k);
                self.reach.swap_remove(k);
                self.rupture.swap_remove(k);
                self.f_scale.swap_remove(k);
                self.volume.swap_remove(k);
                self.cell.swap_remove(k);
                self.near.swap_remove(k);
                if k != last {
                    self.ln_f
                        .copy_within(last * n_tau..(last + 1) * n_tau, k * n_tau);
                }
                self.ln_f.truncate(last * n_tau);
            }
            return;
        }
        let mut w = 0;
        for k in 0..n {
            if self.gone[k] {
                continue;
            }
            if w != k {
                self.ij[w] = self.ij[k];
                self.reach[w] = self.reach[k];
                self.rupture[w] = self.rupture[k];
                self.f_scale[w] = self.f_scale[k];
                self.volume[w] = self.volume[k];
                self.cell[w] = self.cell[k];
                self.near[w] = self.near[k];
                self.ln_f.copy_within(k * n_tau..(k + 1) * n_tau, w * n_tau);
            }
            w += 1;
        }
        self.ij.truncate(w);
        self.reach.truncate(w);
        self.rupture.truncate(w);
        self.f_scale.truncate(w);
        self.volume.truncate(w);
        self.cell.truncate(w);
        self.near.truncate(w);
        self.ln_f.truncate(w * n_tau);
    }
}

/// Add one block's bridge forces to the spheres in bridge order (the order of every path);
/// count the ruptured ones and Σ|F| in the same order.
#[inline]
fn scatter(
    forces: &mut [[f64; 3]],
    ij: &[[u32; 2]],
    pf: &[[f64; 4]],
    gone: &[bool],
    ruptured: &mut usize,
    force_sum: &mut f64,
) {
    // Touch the block's sphere forces first: independent loads overlap, the additions then
    // hit the cache (the additions alone waited on each load).
    let mut touch = 0.0;
    for &[i, j] in ij {
        touch += forces[i as usize][0] + forces[j as usize][0];
    }
    std::hint::black_box(touch);
    for ((&[i, j], f), &g) in ij.iter().zip(pf).zip(gone) {
        if g {
            *ruptured += 1;
        } else {
            let (i, j) = (i as usize, j as usize);
            for x in 0..3 {
                forces[i][x] += f[x];
                forces[j][x] -= f[x];
            }
            *force_sum += f[3];
        }
    }
}

/// Node and cubic weights of a gap 0 ≤ gap ≤ D_rupt (overlap = contact) on the σ axis.
#[inline(always)]
fn weights(sigma: &Axis, gap: f64, d_rupt: f64) -> (usize, [f64; 4]) {
    // σ ∈ [0, 1] by construction of tau_coord, so the weights exist.
    sigma
        .weights(tau_coord(gap, d_rupt))
        .unwrap_or((0, [1.0, 0.0, 0.0, 0.0]))
}

/// The 4-point cubic of ln F (the same sum as [`ForceCurve::force`]).
#[inline(always)]
fn dot(w: &[f64; 4], f: &[f32]) -> f64 {
    w[0] * f[0] as f64 + w[1] * f[1] as f64 + w[2] * f[2] as f64 + w[3] * f[3] as f64
}
