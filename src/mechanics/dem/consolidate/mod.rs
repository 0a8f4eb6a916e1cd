//! Consolidation protocols: from a loose cloud (or a given packing) inside six rigid walls to
//! a state in equilibrium under an isotropic confining stress (dem.md §8.4–8.5; thesis §4.2.3,
//! §6.1).
//!
//! 1. **Growth** ([`Stage::Growth`]). Walls at rest, YADE's internal compaction (radius growth
//!    every 10 iterations, [`InternalCompaction`], dem.md §8.4) at the compaction friction,
//!    checked every `check_interval` (1000) iterations until unbalanced force < `growth_unb`
//!    and |goal − σ_mean|/|goal| < `growth_stress_tol` (thesis script: 0.01 and 10⁻³,
//!    dem.md §8.5 step 1).
//! 2. **REFD** ([`Protocol::Refd`], optional; thesis §4.2.3 "radius expansion with friction
//!    decrease"). The growth stays on and the friction of the material and of every contact
//!    is multiplied by `factor` (0.9) every `stage_iter` (500) iterations until the friction
//!    is below `min_friction_deg` (0.05°) or the box porosity reaches `target_porosity`
//!    (0.34). This is the rule of YADE's REFD run recorded in
//!    tests/fixtures/yade/packing_N1000.txt.json (`settings`, `history`): growth at 15° until
//!    unb < 0.02 with the mean stress within 1 % (inferred from its history: it stopped at
//!    5000 iterations with 0.65 % but not at 4000 with 1.26 %), then 55 stages of 500
//!    iterations, 15° → 0.0456°. Those looser confinement tolerances are the REFD defaults.
//! 3. **Final** ([`Stage::Final`]). Growth off, the final friction (30°) on the material and
//!    every contact (YADE `setContactFriction`), all six walls servo-controlled at the goal
//!    (dem.md §8.3), run until unb < `final_unb` (10⁻³) and the mean-stress test (dem.md §8.5
//!    step 2).
//!
//! YADE's REFD fixtures (tests/fixtures/yade/packing_N*.txt.json) stop after the last stage
//! (friction kept at 0.0456°, ≤ 2000 relaxation iterations); [`Consolidated::porosity_compacted`]
//! is the number comparable with them. The 30° final stage here changes the porosity by
//! < 0.001.
//!
//! **Measured against YADE 2023.02a** (release CLI `porestudy packing consolidate`, one
//! thread, seeds 1–8; YADE: one seed each, its own RNG, so only statistics can agree):
//!
//! | protocol | ours: box porosity, Z, rattlers (< 2 contacts) | YADE |
//! |---|---|---|
//! | fixed 15°, 1000 in 10³ (thesis script) | 0.4306 ± 0.0029, 3.83, 0.153 | 0.4328, 3.83, 0.158 |
//! | REFD, 1000 in the 7.124 mm cube | 0.3926 ± 0.0015 (0.3930 before 30°), 4.94, 0.068 | 0.3943, 4.88, 0.077 |
//! | REFD, 408 in 5 × 6 × 5 mm | 0.4114 ± 0.0025, 4.62, 0.067 | 0.4113, 4.69, 0.054 |
//!
//! Core porosity (box shrunk by 1 D̄): 0.384 / 0.347 / 0.351 against YADE's 0.382 / 0.348 /
//! 0.355. YADE's Z and rattlers counted from its packings' overlaps (all its contacts are
//! overlaps).
//!
//! Box porosity = 1 − Σ 4/3 π r³ / V_box with the final wall positions (YADE convention,
//! overlaps not subtracted). Everything is deterministic from the seed (ChaCha8 as in
//! `packing::generate`) and bit-identical for any thread count (the explicit solver is).

pub mod cloud;
pub mod coordination;

pub use cloud::{box_for_count, make_cloud, yade_psd, CloudSpec};
pub use coordination::{coordination, Coordination};

use super::contact_law::ContactLaw;
use super::explicit::{Explicit, ExplicitParams, InternalCompaction};
use super::state::{DemState, Material, WallControl, N_WALLS};
use super::{DemError, V3};
use crate::packing::{sphere_volume, Aabb, Packing};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// How the compaction friction evolves during growth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Protocol {
    /// Kept at the compaction friction (the thesis script, dem.md §8.5).
    Fixed,
    /// Decreased stage by stage (REFD, thesis §4.2.3).
    Refd(Refd),
}

/// REFD settings (defaults: YADE's REFD of tests/fixtures/yade, see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Refd {
    /// Friction multiplier per stage.
    pub factor: f64,
    /// Iterations per stage.
    pub stage_iter: u64,
    /// Stop once the friction is below this (degrees).
    pub min_friction_deg: f64,
    /// Stop once the box porosity is at or below this.
    pub target_porosity: f64,
    /// Unbalanced-force threshold of the growth before the first stage.
    pub confine_unb: f64,
    /// Relative mean-stress tolerance of the growth before the first stage.
    pub confine_stress_tol: f64,
}

impl Default for Refd {
    fn default() -> Self {
        Refd {
            factor: 0.9,
            stage_iter: 500,
            min_friction_deg: 0.05,
            target_porosity: 0.34,
            confine_unb: 0.02,
            confine_stress_tol: 0.01,
        }
    }
}

/// Everything that defines a consolidation (besides the initial spheres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConsolidateParams {
    /// Confining stress on every axis (Pa, compression > 0; YADE goal = −stress).
    pub stress: f64,
    /// Young's modulus of the contact law (Pa; thesis eq. 3.28).
    pub young: f64,
    /// ks/kn of the linear law (YADE "poisson" under FrictPhys; thesis eq. 3.29).
    pub ks_kn: f64,
    /// The contact law (Ip2 + Law2) of the packing.
    pub law: ContactLaw,
    /// Poisson's ratio of the Hertz–Mindlin law (YADE "poisson" under MindlinPhys,
    /// hertz-mindlin.md §1); unused by the linear law.
    pub poisson: f64,
    /// Sphere density (kg/m³).
    pub density: f64,
    /// Wall friction (degrees; the thesis script's walls are frictionless).
    pub wall_friction_deg: f64,
    /// Friction during growth (degrees).
    pub friction_compaction_deg: f64,
    /// Friction of the final state (degrees).
    pub friction_deg: f64,
    pub protocol: Protocol,
    /// Explicit solver (damping 0.4, safety 0.8, max_vel 10 as in the thesis script).
    pub explicit: ExplicitParams,
    /// Radius growth (maxMultiplier, finalMaxMultiplier, interval; goals are set from
    /// `stress`).
    pub growth: InternalCompaction,
    /// Growth stops when unb < this (fixed-friction protocol).
    pub growth_unb: f64,
    /// … and |goal − σ_mean|/|goal| < this.
    pub growth_stress_tol: f64,
    /// Final relaxation stops when unb < this …
    pub final_unb: f64,
    /// … and |goal − σ_mean|/|goal| < this.
    pub final_stress_tol: f64,
    /// Iterations between convergence checks (YADE: O.run(1000) chunks).
    pub check_interval: u64,
    /// Iteration cap of the growth (error beyond).
    pub max_iter_growth: u64,
    /// Iteration cap of the final relaxation (error beyond).
    pub max_iter_final: u64,
}

impl Default for ConsolidateParams {
    fn default() -> Self {
        ConsolidateParams {
            stress: 1e5,
            young: 15e7,
            ks_kn: 0.4,
            law: ContactLaw::Linear,
            poisson: 0.4,
            density: 2600.0,
            wall_friction_deg: 0.0,
            friction_compaction_deg: 15.0,
            friction_deg: 30.0,
            protocol: Protocol::Fixed,
            explicit: ExplicitParams {
                max_vel: 10.0,
                ..Default::default()
            },
            growth: InternalCompaction::default(),
            growth_unb: 0.01,
            growth_stress_tol: 1e-3,
            final_unb: 1e-3,
            final_stress_tol: 1e-3,
            check_interval: 1000,
            max_iter_growth: 400_000,
            max_iter_final: 200_000,
        }
    }
}

/// Stage of a history row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    Growth,
    Refd,
    Final,
}

impl Stage {
    pub fn name(&self) -> &'static str {
        match self {
            Stage::Growth => "growth",
            Stage::Refd => "refd",
            Stage::Final => "final",
        }
    }
}

/// One check point (every `check_interval` iterations, and at the end of every REFD stage).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HistoryRow {
    pub stage: Stage,
    pub iter: u64,
    pub friction_deg: f64,
    pub porosity: f64,
    pub unbalanced: f64,
    /// YADE sign (tension > 0).
    pub mean_stress: f64,
}

/// The result: the final state (with every contact) and what happened.
#[derive(Debug, Clone, PartialEq)]
pub struct Consolidated {
    pub state: DemState,
    pub iterations_growth: u64,
    pub iterations_refd: u64,
    pub refd_stages: u32,
    pub iterations_final: u64,
    /// Friction at the end of the growth/REFD (degrees).
    pub friction_compaction_end_deg: f64,
    /// Box porosity at the end of the growth/REFD (walls of the initial box).
    pub porosity_compacted: f64,
    /// Box porosity of the final state.
    pub porosity: f64,
    /// Mean wall stress of the final state (YADE sign).
    pub mean_stress: f64,
    /// Wall stresses n·F/A (YADE sign), ids 0–5.
    pub wall_stress: [f64; N_WALLS],
    pub unbalanced: f64,
    pub dt: f64,
    pub coordination: Coordination,
    pub history: Vec<HistoryRow>,
}

impl Consolidated {
    pub fn iterations(&self) -> u64 {
        self.iterations_growth + self.iterations_refd + self.iterations_final
    }
}

/// Box porosity 1 − Σ 4/3 π r³ / V_box of a state (walls at their positions).
pub fn box_porosity(st: &DemState) -> f64 {
    let vs: f64 = st.spheres.radius.iter().map(|r| sphere_volume(*r)).sum();
    1.0 - vs / st.box_volume()
}

/// The packing (centres, radii, box = wall inner faces) of a state.
pub fn to_packing(st: &DemState) -> Packing {
    let w = &st.walls;
    Packing {
        bbox: Aabb::new(
            [w[0].pos, w[2].pos, w[4].pos],
            [w[1].pos, w[3].pos, w[5].pos],
        ),
        centers: st.spheres.pos.iter().map(|p| [p.x, p.y, p.z]).collect(),
        radii: st.spheres.radius.clone(),
    }
}

fn materials(p: &ConsolidateParams) -> (Material, Material) {
    // One material attribute, YADE's `poisson`, read by each law's Ip2 as its own quantity.
    let poisson = match p.law {
        ContactLaw::Linear => p.ks_kn,
        _ => p.poisson,
    };
    let sphere = Material {
        young: p.young,
        ks_kn: poisson,
        friction_deg: p.friction_compaction_deg,
        density: p.density,
    };
    let wall = Material {
        friction_deg: p.wall_friction_deg,
        ..sphere
    };
    (sphere, wall)
}

/// A DEM state of `p`'s spheres at rest between fixed walls on its box, no contacts, with
/// the compaction friction.
pub fn state_from_packing(p: &Packing, params: &ConsolidateParams) -> Result<DemState, DemError> {
    let (sm, wm) = materials(params);
    let mut st = DemState::new_box(p.bbox.min, p.bbox.max, sm, wm);
    st.law = params.law;
    for (c, &r) in p.centers.iter().zip(&p.radii) {
        st.spheres.push(V3::new(c[0], c[1], c[2]), r, sm.density);
    }
    st.validate()?;
    Ok(st)
}

/// Cloud from `spec` and `seed` (ChaCha8, `seed_from_u64`), then [`consolidate`].
pub fn consolidate_cloud(
    spec: &CloudSpec,
    seed: u64,
    params: &ConsolidateParams,
) -> Result<Consolidated, DemError> {
    validate(params)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let cloud = make_cloud(spec, &mut rng)?;
    consolidate(state_from_packing(&cloud, params)?, params)
}

/// Checks the parameters; errors name the field.
pub fn validate(p: &ConsolidateParams) -> Result<(), DemError> {
    let bad = |field: &str, value: f64, reason: &str| DemError::Invalid {
        field: format!("consolidate.{field}"),
        value: value.to_string(),
        reason: reason.into(),
    };
    let pos = |field: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(bad(field, v, "must be finite and > 0"))
        }
    };
    pos("stress", p.stress)?;
    pos("growth_unb", p.growth_unb)?;
    pos("growth_stress_tol", p.growth_stress_tol)?;
    pos("final_unb", p.final_unb)?;
    pos("final_stress_tol", p.final_stress_tol)?;
    let (sm, wm) = materials(p);
    sm.validate("consolidate.sphere")?;
    wm.validate("consolidate.wall")?;
    p.law.check_material(&sm, "consolidate")?;
    if !p.density.is_finite() || p.density <= 0.0 {
        return Err(bad("density", p.density, "must be finite and > 0"));
    }
    if !(0.0..90.0).contains(&p.friction_deg) {
        return Err(bad("friction_deg", p.friction_deg, "must be in [0, 90)"));
    }
    let g = &p.growth;
    if !(g.max_multiplier.is_finite() && g.max_multiplier > 1.0) {
        return Err(bad(
            "growth.max_multiplier",
            g.max_multiplier,
            "must be finite and > 1",
        ));
    }
    if !(g.final_max_multiplier.is_finite() && g.final_max_multiplier > 1.0) {
        return Err(bad(
            "growth.final_max_multiplier",
            g.final_max_multiplier,
            "must be finite and > 1",
        ));
    }
    if g.interval == 0 || p.check_interval == 0 {
        return Err(bad(
            "check_interval / growth.interval",
            0.0,
            "intervals must be ≥ 1",
        ));
    }
    if let Protocol::Refd(r) = p.protocol {
        if !(r.factor > 0.0 && r.factor < 1.0) {
            return Err(bad("refd.factor", r.factor, "must be in (0, 1)"));
        }
        if !(r.min_friction_deg.is_finite() && r.min_friction_deg > 0.0) {
            return Err(bad(
                "refd.min_friction_deg",
                r.min_friction_deg,
                "must be finite and > 0",
            ));
        }
        if r.stage_iter == 0 {
            return Err(bad("refd.stage_iter", 0.0, "must be ≥ 1"));
        }
        pos("refd.confine_unb", r.confine_unb)?;
        pos("refd.confine_stress_tol", r.confine_stress_tol)?;
    }
    Ok(())
}

fn row(s: &Explicit, stage: Stage) -> HistoryRow {
    HistoryRow {
        stage,
        iter: s.iter(),
        friction_deg: s.state().sphere_mat.friction_deg,
        porosity: box_porosity(s.state()),
        unbalanced: s.unbalanced_force(),
        mean_stress: s.mean_stress(),
    }
}

/// Runs growth (with REFD if asked) and the final relaxation on `state` (its walls, spheres;
/// the friction is set from `params`). See the module docs.
pub fn consolidate(
    mut state: DemState,
    params: &ConsolidateParams,
) -> Result<Consolidated, DemError> {
    validate(params)?;
    if !state.contacts.is_empty() && state.law != params.law {
        // The contacts' coefficients are in the units of their own law.
        return Err(DemError::Invalid {
            field: "consolidate.contact_law".into(),
            value: params.law.to_string(),
            reason: format!("the state's contacts are of the {} law", state.law),
        });
    }
    state.law = params.law;
    let (sm, wm) = materials(params);
    state.sphere_mat = sm;
    state.wall_mat = wm;
    state.set_friction(params.friction_compaction_deg);
    for w in &mut state.walls {
        w.control = WallControl::Fixed;
        w.vel = 0.0;
    }
    let goal = -params.stress;
    let mut s = Explicit::new(state, params.explicit)?;
    s.set_internal_compaction(Some(InternalCompaction {
        goal: [goal; 3],
        ..params.growth
    }));
    let mut history = Vec::new();
    let stress_err = |s: &Explicit| (goal - s.mean_stress()).abs() / goal.abs();

    // 1. Growth at the compaction friction.
    let (unb_tol, stress_tol) = match params.protocol {
        Protocol::Fixed => (params.growth_unb, params.growth_stress_tol),
        Protocol::Refd(r) => (r.confine_unb, r.confine_stress_tol),
    };
    let mut it_growth = 0;
    loop {
        s.run(params.check_interval)?;
        it_growth += params.check_interval;
        history.push(row(&s, Stage::Growth));
        if s.unbalanced_force() < unb_tol && stress_err(&s) < stress_tol {
            break;
        }
        if it_growth >= params.max_iter_growth {
            return Err(DemError::NotConverged {
                stage: "growth (radius expansion)",
                iterations: it_growth,
                detail: format!(
                    "unbalanced {:.3e} (goal < {unb_tol}), mean stress {:.6e} Pa (goal {goal:e})",
                    s.unbalanced_force(),
                    s.mean_stress()
                ),
                parameter: "max_iter_growth",
                value: params.max_iter_growth as f64,
            });
        }
    }

    // 2. REFD stages.
    let (mut it_refd, mut stages) = (0, 0u32);
    if let Protocol::Refd(r) = params.protocol {
        let mut f = params.friction_compaction_deg;
        loop {
            f *= r.factor;
            s.set_friction(f);
            s.run(r.stage_iter)?;
            it_refd += r.stage_iter;
            stages += 1;
            history.push(row(&s, Stage::Refd));
            if f < r.min_friction_deg || box_porosity(s.state()) <= r.target_porosity {
                break;
            }
        }
    }
    let friction_end = s.state().sphere_mat.friction_deg;
    let porosity_compacted = box_porosity(s.state());

    // 3. Final friction, six stress-servoed walls.
    s.set_internal_compaction(None);
    s.set_friction(params.friction_deg);
    for w in 0..N_WALLS {
        s.set_wall_control(w, WallControl::Stress(goal));
    }
    let mut it_final = 0;
    loop {
        s.run(params.check_interval)?;
        it_final += params.check_interval;
        history.push(row(&s, Stage::Final));
        if s.unbalanced_force() < params.final_unb && stress_err(&s) < params.final_stress_tol {
            break;
        }
        if it_final >= params.max_iter_final {
            return Err(DemError::NotConverged {
                stage: "final relaxation (stress-servoed walls)",
                iterations: it_final,
                detail: format!(
                    "unbalanced {:.3e} (goal < {}), mean stress {:.6e} Pa (goal {goal:e})",
                    s.unbalanced_force(),
                    params.final_unb,
                    s.mean_stress()
                ),
                parameter: "max_iter_final",
                value: params.max_iter_final as f64,
            });
        }
    }
    let state = s.snapshot();
    Ok(Consolidated {
        iterations_growth: it_growth,
        iterations_refd: it_refd,
        refd_stages: stages,
        iterations_final: it_final,
        friction_compaction_end_deg: friction_end,
        porosity_compacted,
        porosity: box_porosity(&state),
        mean_stress: s.mean_stress(),
        wall_stress: std::array::from_fn(|w| s.wall_stress(w)),
        unbalanced: s.unbalanced_force(),
        dt: s.dt(),
        coordination: coordination(&state),
        history,
        state,
    })
}
