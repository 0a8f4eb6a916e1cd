//! Soft frictionless spheres in a box with hard walls, relaxed by FIRE.
//!
//! Lengths are in units of the number-mean diameter D̄. Sphere `i` has radius `s · base_r[i]`;
//! the scale `s` is the growth (or shrink) parameter of the compaction. Pairs interact through
//! the harmonic overlap energy E = ½ Σ δ_ij², δ_ij = r_i + r_j − |x_i − x_j| > 0 (stiffness 1,
//! O'Hern et al., PRE 68, 011306 (2003)); walls are hard constraints: centres are projected onto
//! [lo + r, hi − r] after every move and force components pushing into a wall are dropped
//! (projected gradient), so every sphere is always inside the box.
//!
//! Minimiser: FIRE (Bitzek, Koskinen, Gähler, Moseler & Gumbsch, PRL 97, 170201 (2006)) in the
//! "FIRE 2.0" form of Guénolé et al., Comput. Mater. Sci. 175, 109584 (2020): semi-implicit Euler,
//! velocity mixing v ← (1−α)v + α|v|F̂, a half-step back and a velocity reset on uphill motion,
//! N_delay steps before the time step grows. Unit masses.
//!
//! Neighbours: a Verlet list (pairs with surface gap < `skin`) built on the cell grid of
//! [`crate::packing::grid`], rebuilt when some sphere has moved more than skin/2 since the last
//! build (Allen & Tildesley, Computer Simulation of Liquids, §5.3). All loops run in index order,
//! so results are bit-identical on every run.

use crate::packing::grid::Grid;

/// FIRE 2.0 parameters (Guénolé et al. 2020, table 1, with Δt in units of √(m/k)).
const N_DELAY: usize = 5;
const F_INC: f64 = 1.1;
const F_DEC: f64 = 0.5;
const ALPHA_START: f64 = 0.1;
const F_ALPHA: f64 = 0.99;
const DT_START: f64 = 0.1;
const DT_MAX: f64 = 0.3;
const DT_MIN: f64 = 0.002;

/// Converged: the largest net force is below this fraction of the mean contact force (a local
/// energy minimum, with E > 0 when jammed; O'Hern et al. 2003).
const JAM_FORCE_RATIO: f64 = 1e-3;
/// Stalled: the feasible scale `s_ok` gained less than `STALL_GAIN`·s over `STALL_WINDOW` steps.
const STALL_WINDOW: usize = 300;
/// Overlap statistics are computed every STATS_EVERY steps (a multiple divides STALL_WINDOW).
const STATS_EVERY: usize = 10;
const STALL_GAIN: f64 = 5e-6;

/// Overlap statistics of a configuration.
#[derive(Debug, Clone, Copy, Default)]
pub struct Stats {
    /// Mean δ_ij over overlapping pairs (= mean contact force, stiffness 1).
    pub mean_force: f64,
    /// Largest net (projected) force on a sphere.
    pub max_force: f64,
    /// Largest scale s' ≤ s at which the current centres have every pair overlap within the
    /// tolerance: shrinking all radii by s'/s (centres fixed) reduces δ_ij by (s − s')(b_i + b_j),
    /// so s' = min over pairs of (s(b_i+b_j) − δ_ij)/(b_i + b_j − tol·min(b_i, b_j)).
    pub s_ok: f64,
}

/// How a minimisation ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// `s_ok` reached the goal scale.
    Reached,
    /// Forces balanced (a local minimum) or `s_ok` no longer improving, below the goal.
    Converged,
    /// Step budget exhausted.
    Budget,
}

pub struct System {
    pub lo: [f64; 3],
    pub hi: [f64; 3],
    pub base_r: Vec<f64>,
    pub s: f64,
    pub r: Vec<f64>,
    pub x: Vec<[f64; 3]>,
    v: Vec<[f64; 3]>,
    f: Vec<[f64; 3]>,
    pairs: Vec<(u32, u32)>,
    x_ref: Vec<[f64; 3]>,
    skin: f64,
    list_valid: bool,
    /// FIRE steps taken so far (diagnostics).
    pub steps: u64,
    /// Neighbour-list builds so far (diagnostics).
    pub builds: u64,
}

impl System {
    pub fn new(lo: [f64; 3], hi: [f64; 3], base_r: Vec<f64>, x: Vec<[f64; 3]>, s: f64) -> Self {
        let n = base_r.len();
        let mut sys = System {
            lo,
            hi,
            r: vec![0.0; n],
            base_r,
            s,
            x,
            v: vec![[0.0; 3]; n],
            f: vec![[0.0; 3]; n],
            pairs: Vec::new(),
            x_ref: Vec::new(),
            skin: 0.2,
            list_valid: false,
            steps: 0,
            builds: 0,
        };
        sys.set_scale(s);
        sys
    }

    /// Sets the radius scale, projects the centres back into the box and zeroes the velocities.
    pub fn set_scale(&mut self, s: f64) {
        self.s = s;
        for (r, b) in self.r.iter_mut().zip(&self.base_r) {
            *r = s * b;
        }
        for i in 0..self.x.len() {
            let r = self.r[i];
            for k in 0..3 {
                self.x[i][k] = self.x[i][k].clamp(self.lo[k] + r, self.hi[k] - r);
            }
        }
        self.v.iter_mut().for_each(|v| *v = [0.0; 3]);
        self.list_valid = false;
    }

    fn build_list(&mut self) {
        let rmax = self.r.iter().cloned().fold(0.0, f64::max);
        let grid = Grid::new(&self.x, self.lo, self.hi, 2.0 * rmax + self.skin);
        self.pairs.clear();
        let (x, r, skin) = (&self.x, &self.r, self.skin);
        let pairs = &mut self.pairs;
        for (i, xi) in x.iter().enumerate() {
            let ri = r[i];
            grid.for_near(xi, |j| {
                if j > i {
                    let xj = &x[j];
                    let (dx, dy, dz) = (xi[0] - xj[0], xi[1] - xj[1], xi[2] - xj[2]);
                    let cut = ri + r[j] + skin;
                    if dx * dx + dy * dy + dz * dz < cut * cut {
                        pairs.push((i as u32, j as u32));
                    }
                }
            });
        }
        // for_near visits cells in a fixed order; sort anyway so the force sums have a canonical
        // order independent of the grid layout.
        self.pairs.sort_unstable();
        self.x_ref.clone_from(&self.x);
        self.list_valid = true;
        self.builds += 1;
    }

    fn list_stale(&self) -> bool {
        let lim = 0.25 * self.skin * self.skin;
        self.x.iter().zip(&self.x_ref).any(|(a, b)| {
            let (dx, dy, dz) = (a[0] - b[0], a[1] - b[1], a[2] - b[2]);
            dx * dx + dy * dy + dz * dz > lim
        })
    }

    /// Forces only (projected on the wall constraints), without the statistics.
    fn forces_fast(&mut self) {
        if !self.list_valid || self.list_stale() {
            self.build_list();
        }
        self.f.iter_mut().for_each(|f| *f = [0.0; 3]);
        let (x, r, f) = (&self.x, &self.r, &mut self.f);
        for &(i, j) in &self.pairs {
            let (i, j) = (i as usize, j as usize);
            let (xi, xj) = (x[i], x[j]);
            let d = [xi[0] - xj[0], xi[1] - xj[1], xi[2] - xj[2]];
            let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            let dist = d2.sqrt();
            let delta = (r[i] + r[j] - dist).max(0.0);
            let c = if dist > 0.0 { delta / dist } else { 0.0 };
            for k in 0..3 {
                f[i][k] += c * d[k];
                f[j][k] -= c * d[k];
            }
        }
        for (i, fi) in f.iter_mut().enumerate() {
            for k in 0..3 {
                let (lo, hi) = (self.lo[k] + r[i], self.hi[k] - r[i]);
                if (x[i][k] <= lo && fi[k] < 0.0) || (x[i][k] >= hi && fi[k] > 0.0) {
                    fi[k] = 0.0;
                }
            }
        }
    }

    /// Computes the forces (projected on the wall constraints) and the overlap statistics.
    pub fn forces(&mut self, tol: f64) -> Stats {
        if !self.list_valid || self.list_stale() {
            self.build_list();
        }
        self.f.iter_mut().for_each(|f| *f = [0.0; 3]);
        let (x, r, f) = (&self.x, &self.r, &mut self.f);
        let s = self.s;
        let mut s_ok = s;
        let (mut contacts, mut sum_d) = (0usize, 0.0);
        // Branch-free over the Verlet pairs (about half of them overlap: a branch would be
        // mispredicted half the time); non-overlapping pairs contribute exact zeros.
        for &(i, j) in &self.pairs {
            let (i, j) = (i as usize, j as usize);
            let (xi, xj) = (x[i], x[j]);
            let d = [xi[0] - xj[0], xi[1] - xj[1], xi[2] - xj[2]];
            let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            let sum = r[i] + r[j];
            let dist = d2.sqrt();
            let delta = (sum - dist).max(0.0);
            // Harmonic repulsion: F_i = δ n̂_ij, n̂_ij = (x_i − x_j)/|x_i − x_j|.
            let c = if dist > 0.0 { delta / dist } else { 0.0 };
            for k in 0..3 {
                f[i][k] += c * d[k];
                f[j][k] -= c * d[k];
            }
            contacts += (delta > 0.0) as usize;
            sum_d += delta;
            let rmin = r[i].min(r[j]);
            let cand = s * (sum - delta) / (sum - tol * rmin);
            s_ok = if delta > tol * rmin {
                s_ok.min(cand)
            } else {
                s_ok
            };
        }
        let mut max_f2: f64 = 0.0;
        for (i, fi) in f.iter_mut().enumerate() {
            for k in 0..3 {
                let (lo, hi) = (self.lo[k] + r[i], self.hi[k] - r[i]);
                if (x[i][k] <= lo && fi[k] < 0.0) || (x[i][k] >= hi && fi[k] > 0.0) {
                    fi[k] = 0.0;
                }
            }
            max_f2 = max_f2.max(fi[0] * fi[0] + fi[1] * fi[1] + fi[2] * fi[2]);
        }
        Stats {
            mean_force: if contacts > 0 {
                sum_d / contacts as f64
            } else {
                0.0
            },
            max_force: max_f2.sqrt(),
            s_ok,
        }
    }

    fn project(&mut self, i: usize) {
        let r = self.r[i];
        for k in 0..3 {
            let (lo, hi) = (self.lo[k] + r, self.hi[k] - r);
            let xk = &mut self.x[i][k];
            if *xk < lo {
                *xk = lo;
                self.v[i][k] = self.v[i][k].max(0.0);
            } else if *xk > hi {
                *xk = hi;
                self.v[i][k] = self.v[i][k].min(0.0);
            }
        }
    }

    /// FIRE minimisation until the feasible scale `s_ok` (see [`Stats`]) reaches `goal`, the
    /// forces balance, `s_ok` stalls, or `max_steps` have been taken. `tol` is the pair-overlap
    /// tolerance (fraction of the smaller radius).
    pub fn minimise(&mut self, goal: f64, tol: f64, max_steps: usize) -> (Outcome, Stats) {
        let n = self.x.len();
        let (mut dt, mut alpha, mut npos) = (DT_START, ALPHA_START, 0usize);
        self.v.iter_mut().for_each(|v| *v = [0.0; 3]);
        let mut st = self.forces(tol);
        let (mut best, mut checkpoint) = (st.s_ok, st.s_ok);
        for step in 0..max_steps {
            if step % STATS_EVERY != 0 {
                // Stopping tests only on steps with fresh statistics.
            } else if st.s_ok >= goal {
                return (Outcome::Reached, st);
            } else if st.max_force < JAM_FORCE_RATIO * st.mean_force {
                return (Outcome::Converged, st);
            } else {
                best = best.max(st.s_ok);
                if step > 0 && step % STALL_WINDOW == 0 {
                    if best - checkpoint < STALL_GAIN * self.s {
                        return (Outcome::Converged, st);
                    }
                    checkpoint = best;
                }
            }
            self.steps += 1;
            // Power P = F·v decides between acceleration and a restart (Bitzek et al. 2006).
            let mut p = 0.0;
            for (f, v) in self.f.iter().zip(&self.v) {
                p += f[0] * v[0] + f[1] * v[1] + f[2] * v[2];
            }
            if p > 0.0 {
                npos += 1;
                if npos > N_DELAY {
                    dt = (dt * F_INC).min(DT_MAX);
                    alpha *= F_ALPHA;
                }
            } else {
                npos = 0;
                dt = (dt * F_DEC).max(DT_MIN);
                alpha = ALPHA_START;
                // FIRE 2.0: step back half a step and stop.
                for i in 0..n {
                    for k in 0..3 {
                        self.x[i][k] -= 0.5 * dt * self.v[i][k];
                    }
                    self.v[i] = [0.0; 3];
                    self.project(i);
                }
            }
            // Semi-implicit Euler with velocity mixing.
            let (mut vv, mut ff) = (0.0, 0.0);
            for (v, f) in self.v.iter_mut().zip(&self.f) {
                for k in 0..3 {
                    v[k] += dt * f[k];
                    vv += v[k] * v[k];
                    ff += f[k] * f[k];
                }
            }
            let mix = if ff > 0.0 {
                alpha * (vv / ff).sqrt()
            } else {
                0.0
            };
            for i in 0..n {
                for k in 0..3 {
                    self.v[i][k] = (1.0 - alpha) * self.v[i][k] + mix * self.f[i][k];
                    self.x[i][k] += dt * self.v[i][k];
                }
                self.project(i);
            }
            // Statistics (for the stopping tests) every STATS_EVERY steps; the forces are the
            // same either way.
            if (step + 1) % STATS_EVERY == 0 {
                st = self.forces(tol);
            } else {
                self.forces_fast();
            }
        }
        st = self.forces(tol);
        let out = if st.s_ok >= goal {
            Outcome::Reached
        } else {
            Outcome::Budget
        };
        (out, st)
    }
}
