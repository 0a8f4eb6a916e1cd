//! Dense random packings at a target porosity.
//!
//! # Algorithm: soft-sphere jamming with FIRE
//!
//! 1. **Sizes.** `n` diameters from [`Psd::sample`] (stratified in the number CDF, so the mass
//!    fractions match the PSD). Internally lengths are in units of their number mean D̄.
//! 2. **Box.** For [`SampleSize::Count`] the box (edges L, H = aspect·L, L) is sized so that the
//!    spheres at full size fill it to the target box porosity; for [`SampleSize::Box`] the box is
//!    given and `n` is the count whose solid volume best matches the target.
//! 3. **Quench.** Centres uniformly at random in the box (a Poisson configuration, statistically
//!    homogeneous and isotropic, with large overlaps), radii scaled by s = goal·(1 + 0.01), then
//!    the harmonic overlap energy E = ½ Σ δ_ij² is minimised with FIRE (Bitzek et al., PRL 97,
//!    170201 (2006); FIRE 2.0 form, Guénolé et al., Comput. Mater. Sci. 175, 109584 (2020)),
//!    walls being hard constraints (projected gradient). This is the "jamming from a random
//!    quench" protocol of O'Hern, Silbert, Liu & Nagel, PRE 68, 011306 (2003).
//! 4. **Feasible scale and bracketing.** During the minimisation we track s_ok, the largest
//!    scale at which the current centres have every pair overlap within [`RELAX_TOLERANCE`]
//!    (shrinking all radii with the centres fixed only reduces overlaps). As soon as s_ok ≥ goal,
//!    the radii are set to the goal scale and we are done: the slow tail of the relaxation near
//!    jamming is never needed. If the minimisation converges or stalls with s_ok < goal, the
//!    jamming scale is bracketed between the best feasible s_ok (state saved) and the stuck s,
//!    and s moves to s_lo + 0.4 (s_hi − s_lo), re-minimising from the current state, until the
//!    bracket is narrower than 5·10⁻⁴ s. Near and above jamming FIRE converges fast, so the
//!    jamming point is approached from above (Chaudhuri, Berthier & Sastry, PRL 104, 165701
//!    (2010)). A goal above the final s_lo is unreachable; s_lo is the densest state of the
//!    method. [`PorosityTarget::Densest`] starts at box porosity [`DENSEST_START`] with no goal.
//!    When the quench at a box target jams looser than the target, the Densest protocol is run
//!    on a new random start and, if its densest state is denser than the target, the radii are
//!    shrunk to the target.
//!
//!    Below the method's jamming point frictionless spheres cannot form a stable contact
//!    network: the result is relaxed (overlaps ≤ 0.4 % of the smaller radius) with most
//!    contacts open by small gaps (≲ 1 % of D̄). At and near `Densest` it is jammed (Z ≈ 5.3).
//! 5. **Core targets.** The walls loosen the first layers, so the box porosity exceeds the core
//!    porosity. A [`PorosityTarget::Core`] run starts from a box porosity estimated with a wall
//!    layer of excess void thickness ≈ 0.1 D̄, measures the core porosity exactly
//!    ([`super::info::region_porosity`]) and re-scales the radii in secant steps (re-minimising
//!    each time) until the core porosity is within [`CORE_ITERATION_TOLERANCE`].
//! 6. **Output.** The state is rescaled by 1/s so that the spheres have exactly the sampled
//!    diameters (the box shrinks or grows with it); box porosity = 1 − s³ Σ v_i / V at scale s.
//!    For [`SampleSize::Box`] the count is adjusted (re-sampling) until the run ends at s = 1 in
//!    the requested box: a pre-pass in count mode gives the box porosity of a `Core` or
//!    `Densest` target, and `Core` targets take the closest of up to 8 (count, seed) trials.
//!
//! Parameters: overlap tolerance [`RELAX_TOLERANCE`] (0.4 % of the smaller radius, below the
//! guaranteed [`MAX_OVERLAP`] 0.5 %), Verlet skin 0.2 D̄, FIRE constants in `fire.rs`, porosity
//! tolerance [`POROSITY_TOLERANCE`] (±0.002). Everything runs on one thread in index order: the
//! same spec and seed give bit-identical packings.
//!
//! Measured (glass-beads PSD, cube, release, one core, shared machine): 10,000 spheres at box
//! porosity 0.368 in 3.2 s, 40,000 at 0.360 in 10.7 s; densest 0.361 (10,000) and 0.354
//! (40,000). See BENCHMARKS.md ("packing").

mod fire;

use super::{info, sphere_volume, Aabb, Packing, PackingError, Psd};
use fire::{Outcome, Stats, System};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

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

/// What to do when the target porosity cannot be reached (study `on_unreachable`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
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

/// Guaranteed bound on pair overlaps, as a fraction of the smaller radius.
pub const MAX_OVERLAP: f64 = 0.005;
/// Overlap at which a minimisation counts as relaxed (fraction of the smaller radius).
pub const RELAX_TOLERANCE: f64 = 0.004;
/// A reachable target is met within ± this porosity.
pub const POROSITY_TOLERANCE: f64 = 0.002;
/// Core-porosity iterations stop within ± this of the target.
pub const CORE_ITERATION_TOLERANCE: f64 = 0.0007;
/// Porosity targets accepted by the validation (random sphere packings never reach < 0.25).
pub const POROSITY_RANGE: (f64, f64) = (0.25, 0.9);
/// Largest sphere count accepted.
pub const MAX_SPHERES: usize = 5_000_000;
/// Box porosity of the over-compressed quench of [`PorosityTarget::Densest`].
pub const DENSEST_START: f64 = 0.30;
/// Aspect ratios accepted.
pub const ASPECT_RANGE: (f64, f64) = (0.05, 20.0);

/// FIRE step budget of one minimisation.
const MAX_STEPS: usize = 60_000;
/// Densest state: stop decompressing when s − s_ok < DENSEST_GAP·s (Δφ ≈ 3·0.64·gap).
const DENSEST_GAP: f64 = 5e-4;
/// Decompression step: s ← s_ok + DECOMPRESS_KEEP (s − s_ok).
const DECOMPRESS_KEEP: f64 = 0.4;
/// Quench at goal·(1 + QUENCH_OVERSHOOT): the slack lets overlaps above the tolerance be
/// removed by the final radius shrink instead of by the slow relaxation near jamming.
const QUENCH_OVERSHOOT: f64 = 0.01;
/// Excess void thickness of a wall layer, in D̄ (first guess of the wall effect; from YADE's
/// N4000: box 0.374 vs core ≈ 0.35 at L ≈ 15 D̄).
const WALL_LAYER: f64 = 0.1;

/// Generates a packing for `spec` with random seed `seed`.
pub fn generate(spec: &GenerateSpec, seed: u64) -> Result<Packing, PackingError> {
    validate(spec)?;
    match &spec.size {
        SampleSize::Count(n) => {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let d = spec.psd.sample(*n, &mut rng);
            let run = count_mode(
                d,
                [1.0, spec.aspect, 1.0],
                &spec.porosity,
                spec.on_unreachable,
                &mut rng,
            )?;
            Ok(run.finish())
        }
        SampleSize::Box(edges) => box_mode(spec, *edges, seed),
    }
}

fn spec_err(field: &str, value: impl std::fmt::Display, reason: impl Into<String>) -> PackingError {
    PackingError::Spec {
        field: field.into(),
        value: value.to_string(),
        reason: reason.into(),
    }
}

fn check_porosity(field: &str, p: f64) -> Result<(), PackingError> {
    if !p.is_finite() || p <= 0.0 || p >= 1.0 {
        return Err(spec_err(
            field,
            p,
            "porosity must be a finite number in (0, 1)",
        ));
    }
    let (lo, hi) = POROSITY_RANGE;
    if p < lo {
        return Err(spec_err(
            field,
            p,
            format!("random sphere packings cannot be denser than porosity ≈ 0.26; targets below {lo} are rejected"),
        ));
    }
    if p > hi {
        return Err(spec_err(
            field,
            p,
            format!("porosity above {hi} does not make a packing of touching spheres"),
        ));
    }
    Ok(())
}

/// Checks the specification (independent of the seed).
pub fn validate(spec: &GenerateSpec) -> Result<(), PackingError> {
    Psd::new(
        &spec.psd.name,
        spec.psd.sizes.clone(),
        spec.psd.cumm.clone(),
    )?;
    let (_, dmax) = spec.psd.range();
    let dmean = spec.psd.mean_diameter();
    match &spec.porosity {
        PorosityTarget::Box(p) => check_porosity("porosity", *p)?,
        PorosityTarget::Core { value, margin } => {
            check_porosity("porosity.core", *value)?;
            if !margin.is_finite() || *margin < 0.0 {
                return Err(spec_err(
                    "porosity.margin",
                    margin,
                    "margin must be finite and ≥ 0 (in mean diameters)",
                ));
            }
        }
        PorosityTarget::Densest => {}
    }
    // Box edges (m) at the target (or, for Densest / Core, at a typical dense porosity 0.36).
    let edges = match &spec.size {
        SampleSize::Count(n) => {
            if *n == 0 || *n > MAX_SPHERES {
                return Err(spec_err(
                    "n",
                    n,
                    format!("the sphere count must be in 1..={MAX_SPHERES}"),
                ));
            }
            let a = spec.aspect;
            if !a.is_finite() || a <= 0.0 {
                return Err(spec_err(
                    "aspect",
                    a,
                    "the aspect ratio H/L must be a positive finite number",
                ));
            }
            if a < ASPECT_RANGE.0 || a > ASPECT_RANGE.1 {
                return Err(spec_err(
                    "aspect",
                    a,
                    format!(
                        "the aspect ratio H/L must lie in [{}, {}]",
                        ASPECT_RANGE.0, ASPECT_RANGE.1
                    ),
                ));
            }
            let phi = match spec.porosity {
                PorosityTarget::Box(p) => p,
                _ => 0.36,
            };
            let vol = *n as f64 * spec.psd.mean_sphere_volume() / (1.0 - phi);
            let l = (vol / a).cbrt();
            [l, a * l, l]
        }
        SampleSize::Box(e) => {
            for (k, v) in e.iter().enumerate() {
                if !v.is_finite() || *v <= 0.0 {
                    return Err(spec_err(
                        ["box.x", "box.y", "box.z"][k],
                        v,
                        "box edges must be positive finite lengths (m)",
                    ));
                }
            }
            let phi = match spec.porosity {
                PorosityTarget::Box(p) => p,
                _ => 0.36,
            };
            let n = (1.0 - phi) * e[0] * e[1] * e[2] / spec.psd.mean_sphere_volume();
            if n > MAX_SPHERES as f64 {
                return Err(spec_err(
                    "box",
                    format!("{e:?}"),
                    format!("the box would hold {n:.0} spheres, more than {MAX_SPHERES}"),
                ));
            }
            *e
        }
    };
    for (k, &l) in edges.iter().enumerate() {
        if l < 2.0 * dmax {
            let field = ["box.x", "box.y", "box.z"][k];
            return Err(spec_err(
                field,
                format!("{l:.4e} m"),
                format!("the box edge must be at least two largest diameters ({:.4e} m): use more spheres", 2.0 * dmax),
            ));
        }
    }
    if let PorosityTarget::Core { margin, .. } = spec.porosity {
        let core_min = edges.iter().cloned().fold(f64::INFINITY, f64::min) - 2.0 * margin * dmean;
        if core_min < 2.0 * dmax {
            return Err(spec_err(
                "porosity.margin",
                margin,
                format!(
                    "the core region (box minus {margin} D̄ on each side) must be at least two largest diameters wide; it is {core_min:.3e} m"
                ),
            ));
        }
    }
    Ok(())
}

/// A running compaction: the soft-sphere system and the true sizes.
struct Run {
    sys: System,
    /// True diameters (m) in system order.
    d: Vec<f64>,
    /// Unit of length (m): the number-mean diameter.
    dbar: f64,
    /// Σ 4/3 π r³ at s = 1 (units of D̄³).
    vs: f64,
    /// The requested box (m) of [`SampleSize::Box`], returned as is when s = 1.
    exact_box: Option<[f64; 3]>,
}

impl Run {
    /// Random (Poisson) start in a box of edges `edges` (units of D̄), spheres at scale 1,
    /// relabelled in cell order for memory locality.
    fn start<R: Rng>(d: Vec<f64>, edges: [f64; 3], rng: &mut R) -> Run {
        let n = d.len();
        let dbar = d.iter().sum::<f64>() / n as f64;
        let base_r: Vec<f64> = d.iter().map(|x| 0.5 * x / dbar).collect();
        let mut x: Vec<[f64; 3]> = Vec::with_capacity(n);
        for r in &base_r {
            let mut c = [0.0; 3];
            for k in 0..3 {
                let span = (edges[k] - 2.0 * r).max(0.0);
                c[k] = r + span * rng.random::<f64>();
            }
            x.push(c);
        }
        // Relabel in the order of 2-D̄ cells (x fastest): the neighbours of a sphere are then
        // close in memory. The permutation is a deterministic function of the positions.
        let dims: Vec<usize> = edges
            .iter()
            .map(|e| ((e / 2.0).ceil() as usize).max(1))
            .collect();
        let key = |c: &[f64; 3]| {
            let ijk: Vec<usize> = (0..3)
                .map(|k| ((c[k] / 2.0) as usize).min(dims[k] - 1))
                .collect();
            (ijk[2] * dims[1] + ijk[1]) * dims[0] + ijk[0]
        };
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by_key(|&i| key(&x[i]));
        let d: Vec<f64> = order.iter().map(|&i| d[i]).collect();
        let base_r: Vec<f64> = order.iter().map(|&i| base_r[i]).collect();
        let x: Vec<[f64; 3]> = order.iter().map(|&i| x[i]).collect();
        let vs = base_r.iter().map(|r| sphere_volume(*r)).sum();
        Run {
            sys: System::new([0.0; 3], edges, base_r, x, 1.0),
            d,
            dbar,
            vs,
            exact_box: None,
        }
    }

    fn box_volume(&self) -> f64 {
        (0..3).map(|k| self.sys.hi[k] - self.sys.lo[k]).product()
    }

    /// Box porosity at the current scale.
    fn box_porosity(&self) -> f64 {
        1.0 - self.sys.s.powi(3) * self.vs / self.box_volume()
    }

    /// Core porosity (region farther than margin·D̄ from the walls) at the current scale.
    fn core_porosity(&self, margin: f64) -> f64 {
        let p = Packing {
            bbox: Aabb::new(self.sys.lo, self.sys.hi),
            centers: self.sys.x.clone(),
            radii: self.sys.r.clone(),
        };
        match info::core_box(&p.bbox, margin * self.sys.s) {
            Some(c) => info::region_porosity(&p, &c),
            None => p.box_porosity(),
        }
    }

    /// The packing in SI units with the true diameters; the box follows the scale.
    fn finish(self) -> Packing {
        let f = self.dbar / self.sys.s;
        let mut size: Vec<f64> = (0..3)
            .map(|k| (self.sys.hi[k] - self.sys.lo[k]) * f)
            .collect();
        if let (Some(e), true) = (self.exact_box, self.sys.s == 1.0) {
            // A requested box is returned exactly (not through the D̄ units).
            size = e.to_vec();
        }
        let radii: Vec<f64> = self.d.iter().map(|d| 0.5 * d).collect();
        let centers = self
            .sys
            .x
            .iter()
            .zip(&radii)
            .map(|(c, &r)| {
                let mut o = [0.0; 3];
                for k in 0..3 {
                    // Clamp against rounding: every sphere stays inside the box.
                    o[k] = ((c[k] - self.sys.lo[k]) * f).clamp(r, (size[k] - r).max(r));
                }
                o
            })
            .collect();
        Packing {
            bbox: Aabb::new([0.0; 3], [size[0], size[1], size[2]]),
            centers,
            radii,
        }
    }

    /// Minimises at the current scale towards the feasible scale `goal`.
    fn relax(&mut self, goal: f64) -> (Outcome, Stats) {
        self.sys.minimise(goal, RELAX_TOLERANCE, MAX_STEPS)
    }

    /// Drives the packing to scale `goal` with every pair overlap within [`RELAX_TOLERANCE`]
    /// (`Ok`), or, when that is denser than the method reaches (or `goal` is `None`), to the
    /// densest such state (`Err(s)` with its scale; for `None` that is the result).
    ///
    /// Each round minimises at the current scale s (≥ goal) until the feasible scale s_ok (the
    /// largest s' at which the centres have overlaps within tolerance, see `fire::Stats`)
    /// reaches the goal or stops improving; then s moves down towards s_ok. Above jamming FIRE
    /// converges fast (the energy minimum is isolated), so the jamming point is approached from
    /// above (Chaudhuri, Berthier & Sastry, PRL 104, 165701 (2010)) and the final radius shrink
    /// s → s_ok needs no further minimisation.
    fn compact(&mut self, goal: Option<f64>) -> Result<(), f64> {
        // Bracket of the jamming scale: s_lo feasible (state saved), s_hi stuck.
        let (mut s_lo, mut s_hi) = (0.0, f64::INFINITY);
        let mut saved: Vec<[f64; 3]> = self.sys.x.clone();
        for _ in 0..60 {
            let s = self.sys.s;
            let local = goal.map_or(s, |g| g.min(s));
            let (out, st) = self.relax(local);
            if out == Outcome::Reached {
                if let Some(g) = goal {
                    if g <= s {
                        self.sys.set_scale(g);
                        return Ok(());
                    }
                }
                // Relaxed at s: feasible; compress again towards the stuck scale.
                s_lo = s;
                saved.clone_from(&self.sys.x);
            } else {
                if st.s_ok > s_lo {
                    s_lo = st.s_ok;
                    saved.clone_from(&self.sys.x);
                }
                s_hi = s_hi.min(s);
            }
            if s_hi - s_lo < DENSEST_GAP * s_lo {
                break;
            }
            let s_new = if s_hi.is_finite() {
                s_lo + DECOMPRESS_KEEP * (s_hi - s_lo)
            } else {
                s * 1.01
            };
            self.sys.set_scale(s_new);
        }
        self.sys.x.clone_from(&saved);
        self.sys.set_scale(s_lo);
        match goal {
            Some(g) if s_lo < g => Err(s_lo),
            _ => Ok(()),
        }
    }

    /// Brings the packing to scale `goal` from its current configuration: by shrinking when
    /// the current centres allow it, else by a quench slightly above `goal` and [`Run::compact`].
    fn reach(&mut self, goal: f64) -> Result<(), f64> {
        if goal <= self.sys.s {
            // Shrinking never creates overlaps.
            let st = self.sys.forces(RELAX_TOLERANCE);
            if st.s_ok >= goal {
                self.sys.set_scale(goal);
                return Ok(());
            }
        }
        self.sys.set_scale(goal * (1.0 + QUENCH_OVERSHOOT));
        self.compact(Some(goal))
    }
}

/// Brings a fresh run to scale 1. When the quench at the target jams (it can jam looser than
/// an over-compressed quench), retries from a new random start compressed to box porosity
/// [`DENSEST_START`] and decompressed to its densest state, as for [`PorosityTarget::Densest`],
/// then shrunk to the target. Returns the run that reached scale 1,
/// or the denser of the two with `false`.
fn reach_target<R: Rng>(mut run: Run, rng: &mut R) -> (Run, bool) {
    if run.reach(1.0).is_ok() {
        return (run, true);
    }
    let mut alt = densest_run(&run, rng);
    // Densest state first (jammed, contacts in place), then shrink to the target if it is looser.
    let ok = alt.sys.s >= 1.0 && alt.reach(1.0).is_ok();
    if ok || alt.box_porosity() < run.box_porosity() {
        run = alt;
    }
    (run, ok)
}

/// The Densest protocol on a new random start with the spheres and box of `run`.
fn densest_run<R: Rng>(run: &Run, rng: &mut R) -> Run {
    let mut alt = Run::start(run.d.clone(), run.sys.hi, rng);
    let s0 = ((1.0 - DENSEST_START) * alt.box_volume() / alt.vs).cbrt();
    alt.sys.set_scale(s0);
    let _ = alt.compact(None);
    alt
}

/// Generation with a fixed sphere set; the box (edge ratios `shape`) follows the target.
fn count_mode<R: Rng>(
    d: Vec<f64>,
    shape: [f64; 3],
    target: &PorosityTarget,
    on_unreachable: OnUnreachable,
    rng: &mut R,
) -> Result<Run, PackingError> {
    let n = d.len() as f64;
    let dbar = d.iter().sum::<f64>() / n;
    let vs: f64 = d.iter().map(|x| sphere_volume(0.5 * x / dbar)).sum();
    let edges_for = |phi: f64| {
        let unit = (vs / (1.0 - phi) / (shape[0] * shape[1] * shape[2])).cbrt();
        [shape[0] * unit, shape[1] * unit, shape[2] * unit]
    };
    match *target {
        PorosityTarget::Box(phi) => {
            let (run, ok) = reach_target(Run::start(d, edges_for(phi), rng), rng);
            if !ok {
                let reached = run.box_porosity();
                if reached - phi > 0.75 * POROSITY_TOLERANCE
                    && on_unreachable == OnUnreachable::Fail
                {
                    return Err(PackingError::Unreachable {
                        kind: "box",
                        target: phi,
                        reached,
                    });
                }
            }
            Ok(run)
        }
        PorosityTarget::Densest => {
            let mut run = Run::start(d, edges_for(DENSEST_START), rng);
            let _ = run.compact(None);
            Ok(run)
        }
        PorosityTarget::Core { value, margin } => {
            // First guess of the box porosity: wall layers of excess void WALL_LAYER·D̄.
            let e0 = edges_for(value);
            let area = 2.0 * (e0[0] * e0[1] + e0[1] * e0[2] + e0[0] * e0[2]);
            let vol = e0[0] * e0[1] * e0[2];
            let phi0 = 1.0 - (1.0 - value) * (1.0 - WALL_LAYER * area / vol).max(0.5);
            let mut run = Run::start(d, edges_for(phi0), rng);
            // Densest scale found so far (a cap on the secant steps).
            let mut s_max = f64::INFINITY;
            let mut tried_densest = false;
            if let Err(s) = run.reach(1.0) {
                s_max = s;
                tried_densest = true;
                let alt = densest_run(&run, rng);
                if alt.sys.s > s_max {
                    s_max = alt.sys.s;
                    run = alt;
                }
            }
            // Secant iteration on s ↦ core porosity.
            let mut prev: Option<(f64, f64)> = None;
            for _ in 0..20 {
                let s = run.sys.s;
                let c = run.core_porosity(margin);
                if (c - value).abs() < CORE_ITERATION_TOLERANCE {
                    return Ok(run);
                }
                if c > value && s >= s_max * (1.0 - 1e-12) {
                    // At the densest state and still too loose.
                    return match on_unreachable {
                        OnUnreachable::Fail => Err(PackingError::Unreachable {
                            kind: "core",
                            target: value,
                            reached: c,
                        }),
                        OnUnreachable::Densest => Ok(run),
                    };
                }
                // Solid fraction of the core ∝ s³ to first order.
                let guess = s * ((1.0 - value) / (1.0 - c)).cbrt();
                let mut s_new = match prev {
                    Some((s0, c0)) if (c0 - c).abs() > 1e-9 => {
                        s + (value - c) * (s - s0) / (c - c0)
                    }
                    _ => guess,
                };
                if !s_new.is_finite() || (s_new - s).abs() > 0.05 * s {
                    s_new = guess;
                }
                s_new = s_new.min(s_max);
                prev = Some((s, c));
                if let Err(sd) = run.reach(s_new) {
                    s_max = sd;
                    prev = None;
                    if !tried_densest {
                        // The quench may jam looser than the over-compressed Densest protocol.
                        tried_densest = true;
                        let alt = densest_run(&run, rng);
                        if alt.sys.s > s_max {
                            s_max = alt.sys.s;
                            run = alt;
                        }
                    }
                }
            }
            let c = run.core_porosity(margin);
            if (c - value).abs() <= POROSITY_TOLERANCE || on_unreachable == OnUnreachable::Densest {
                Ok(run)
            } else {
                Err(PackingError::Unreachable {
                    kind: "core",
                    target: value,
                    reached: c,
                })
            }
        }
    }
}

/// Diameters for `n` spheres and the generator state after sampling.
fn sample(psd: &Psd, n: usize, seed: u64) -> (Vec<f64>, ChaCha8Rng) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let d = psd.sample(n, &mut rng);
    (d, rng)
}

fn solid(d: &[f64]) -> f64 {
    d.iter().map(|x| sphere_volume(0.5 * x)).sum()
}

/// The count whose sampled solid volume gives the box porosity closest to `phi` in volume `vol`.
fn best_count(psd: &Psd, vol: f64, phi: f64, seed: u64) -> (Vec<f64>, ChaCha8Rng) {
    let por = |d: &[f64]| 1.0 - solid(d) / vol;
    let mut n = (((1.0 - phi) * vol / psd.mean_sphere_volume()).round() as usize).max(1);
    let mut best = sample(psd, n, seed);
    let mut err = por(&best.0) - phi;
    for _ in 0..200 {
        // Porosity too high → more spheres.
        let m = if err > 0.0 {
            n + 1
        } else if n > 1 {
            n - 1
        } else {
            break;
        };
        let cand = sample(psd, m, seed);
        let e = por(&cand.0) - phi;
        if e.abs() >= err.abs() {
            break;
        }
        (n, best, err) = (m, cand, e);
    }
    best
}

/// Generation in a given box: the sphere count follows the target.
fn box_mode(spec: &GenerateSpec, edges_m: [f64; 3], seed: u64) -> Result<Packing, PackingError> {
    let vol = edges_m[0] * edges_m[1] * edges_m[2];
    let shape = [1.0, edges_m[1] / edges_m[0], edges_m[2] / edges_m[0]];
    // Box porosity to aim at: given, or from a pre-pass in count mode with a similar count.
    let (phi, core) = match spec.porosity {
        PorosityTarget::Box(p) => (p, None),
        ref t => {
            let (d, mut rng) = best_count(&spec.psd, vol, 0.36, seed ^ 0x9e37_79b9_7f4a_7c15);
            let pre = count_mode(d, shape, t, spec.on_unreachable, &mut rng)?;
            let phi = pre.box_porosity();
            let core = match *t {
                PorosityTarget::Core { value, margin } => Some((value, margin)),
                _ => None,
            };
            // Densest: aim a little looser than the pre-pass, which a new realisation may miss.
            (
                if core.is_none() {
                    phi + 0.5 * POROSITY_TOLERANCE
                } else {
                    phi
                },
                core,
            )
        }
    };
    let mut aim = phi;
    let mut last: Option<Run> = None;
    // Core targets: the core porosity of a given count fluctuates between realisations, so
    // several (count, seed) trials are made and the closest is kept.
    let mut best_core: Option<(f64, Run)> = None;
    let attempts = if core.is_some() { 8 } else { 4 };
    for attempt in 0..attempts {
        let trial_seed = if core.is_some() {
            seed.wrapping_add(attempt)
        } else {
            seed
        };
        let (d, mut rng) = best_count(&spec.psd, vol, aim, trial_seed);
        let dbar = d.iter().sum::<f64>() / d.len() as f64;
        let edges = [edges_m[0] / dbar, edges_m[1] / dbar, edges_m[2] / dbar];
        let mut first = Run::start(d, edges, &mut rng);
        first.exact_box = Some(edges_m);
        let (mut run, ok) = reach_target(first, &mut rng);
        run.exact_box = Some(edges_m);
        if ok {
            let got = run.box_porosity();
            if let Some((value, margin)) = core {
                let c = run.core_porosity(margin);
                let err = (c - value).abs();
                if err <= 0.9 * POROSITY_TOLERANCE {
                    return Ok(run.finish());
                }
                aim = got + 0.7 * (value - c);
                if best_core.as_ref().is_none_or(|(e, _)| err < *e) {
                    best_core = Some((err, run));
                }
                continue;
            } else if (got - phi).abs() > POROSITY_TOLERANCE
                && matches!(spec.porosity, PorosityTarget::Box(_))
            {
                // (A `Densest` target in a given box is met by the densest whole-sphere count:
                // in a small box one large sphere alone moves the porosity by ~0.01.)
                return Err(spec_err(
                    "box",
                    format!("{edges_m:?}"),
                    format!("the box is too small to reach porosity {phi} within ±{POROSITY_TOLERANCE} with whole spheres (best {got:.4})"),
                ));
            }
            return Ok(run.finish());
        }
        let reached = run.box_porosity();
        if matches!(spec.porosity, PorosityTarget::Box(_))
            && spec.on_unreachable == OnUnreachable::Fail
        {
            return Err(PackingError::Unreachable {
                kind: "box",
                target: phi,
                reached,
            });
        }
        // Fewer spheres: aim just looser than what this realisation reached.
        aim = reached + 0.5 * POROSITY_TOLERANCE;
        last = Some(run);
    }
    if let Some((_, run)) = best_core {
        return Ok(run.finish());
    }
    // Give back the densest state reached (its box is the requested one scaled by 1/s).
    match last {
        Some(run) => Ok(run.finish()),
        None => Err(spec_err(
            "box",
            format!("{edges_m:?}"),
            "no packing could be generated",
        )),
    }
}
