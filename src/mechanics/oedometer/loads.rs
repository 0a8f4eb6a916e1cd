//! The loads of a run (issue 15, thesis eq. 7.7: F = F^fun + F^pen), each evaluated once per
//! step and shared by every solver and by the stress measurements:
//! * the funicular (2PFV) fluid forces of every pore (thesis eqs. 3.11–3.19), incrementally
//!   over the schedule ([`crate::mechanics::for_each_step`]); left out in the "Pen" model;
//! * the pendular bridge forces ([`BridgeForces`], a [`LoadField`]): at the reference gaps as
//!   permanent loads for the solvers on the frozen geometry, or handed to the explicit solver
//!   as gap-dependent pair forces (`pendular::bank`) where it has their curves
//!   ([`StepLoads::bank`]);
//! * the permanent load of a step: their sum on every body (walls 0–5, then sphere k at
//!   6 + k), what the solvers apply and the first-moment identity and σ^fun measure.

use super::records::v3;
use super::{OedometerError, OedometerOptions};
use crate::drainage::Events;
use crate::mechanics::dem::{DemState, N_WALLS, V3};
use crate::mechanics::{for_each_step, ForceVectors};
use crate::network::PoreNetwork;
use crate::packing::Packing;
use nalgebra::Matrix3;
use std::sync::Arc;

/// Loads beside the funicular fluid forces (issue 15, thesis eq. 7.7: F = F^fun + F^pen).
#[derive(Debug, Clone, Default)]
pub struct ExtraLoads {
    /// Leave out the funicular (2PFV) forces (the "Pen" model).
    pub no_funicular: bool,
    /// Pendular bridges of every step.
    pub bridges: Option<StepBridges>,
    /// The funicular forces of the run, when already computed for the same state, network,
    /// events and force options (e.g. by the "fun" run of a study, shared with its "pen" and
    /// "fun+pen" runs: [`LoadedRun::funicular`](super::LoadedRun)); computed when `None`.
    pub funicular: Option<Arc<FunicularForces>>,
}

/// The funicular (2PFV) fluid forces of every step of a schedule (thesis eqs. 3.11–3.19) on
/// the bodies of a state, in vertex order (walls 0–5, then sphere j at 6 + j); computed
/// incrementally over the schedule ([`crate::mechanics::for_each_step`]).
pub struct FunicularForces {
    steps: Vec<Vec<[f64; 3]>>,
    /// The options they were computed with (fluid areas; non-wetting pressure p_n, bits).
    forces: crate::mechanics::ForceOptions,
    p_n: u64,
}

impl std::fmt::Debug for FunicularForces {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FunicularForces")
            .field("steps", &self.steps.len())
            .field("bodies", &self.steps.first().map_or(0, Vec::len))
            .finish()
    }
}

impl FunicularForces {
    /// The pore forces of `network` (with `events`' invasion) on the bodies of `state` at every
    /// step, with the fluid-force options of `opts` (`forces`, `p_n`).
    pub fn new(
        state: &DemState,
        network: &PoreNetwork,
        events: &Events,
        opts: &OedometerOptions,
    ) -> Result<Self, OedometerError> {
        let centers: Vec<[f64; 3]> = state.spheres.pos.iter().map(|p| [p.x, p.y, p.z]).collect();
        let fv = ForceVectors::new(network, &centers, &state.spheres.radius, opts.forces)?;
        let mut steps: Vec<Vec<[f64; 3]>> = Vec::with_capacity(events.schedule.pc.len());
        for_each_step(&fv, network, events, opts.p_n, |_, f| {
            steps.push(f.to_vec())
        })?;
        Ok(FunicularForces {
            steps,
            forces: opts.forces,
            p_n: opts.p_n.to_bits(),
        })
    }

    /// Number of steps.
    pub fn len(&self) -> usize {
        self.steps.len()
    }

    pub fn is_empty(&self) -> bool {
        self.steps.is_empty()
    }

    /// The forces of step `k` on every body (vertex order).
    pub fn step(&self, k: usize) -> &[[f64; 3]] {
        &self.steps[k]
    }

    /// Whether these are the forces of a run with `opts` on a state of `n` spheres and a
    /// schedule of `n_steps` steps.
    pub(super) fn fits(&self, opts: &OedometerOptions, n: usize, n_steps: usize) -> bool {
        self.forces == opts.forces
            && self.p_n == opts.p_n.to_bits()
            && self.steps.len() == n_steps
            && self.steps.iter().all(|s| s.len() == N_WALLS + n)
    }
}

/// The live bridges of every step and how the solvers evaluate their forces: the quasi-static
/// solver at the reference gaps (one-way coupling on the frozen network, as the fluid forces;
/// the bridge stiffness dF/dD ~ F/D_rupt ~ 1–10 N/m is 10⁻⁴ of the contact stiffness, so the
/// linear response does not see it); the explicit solver, with `tables`, at the current gaps
/// every iteration (`pendular::bank`; constant volume or the step's pc), bridges whose curve
/// leaves the tables keeping their reference force.
#[derive(Debug, Clone)]
pub struct StepBridges {
    /// Live bridges after each step (schedule order; sphere indices of the state).
    pub steps: Vec<Vec<crate::pendular::cycle::LiveBridge>>,
    pub tables: Option<std::sync::Arc<crate::pendular::table::BridgeTables>>,
    /// Constant-volume bridges (eq. 7.6; Fun+Pen with trapping), else the reservoir pc (eq. 7.5).
    pub constant_volume: bool,
    /// γ (N/m).
    pub gamma: f64,
}

/// A load field: forces it puts on the bodies at each step of the schedule.
pub trait LoadField {
    /// Adds the field's forces of step `k` to `bodies` (vertex order: walls 0–5, then sphere
    /// j at 6 + j).
    fn add_to(&self, k: usize, bodies: &mut [[f64; 3]]);
}

/// Pendular bridge forces at the reference gaps (`pendular::cycle::sphere_forces`: each
/// bridge's force along its centre line, attractive), evaluated once per step.
pub struct BridgeForces {
    /// Per step, the force on every sphere.
    steps: Vec<Vec<[f64; 3]>>,
}

impl BridgeForces {
    /// The bridge forces of every step of `b` on the spheres of `packing`.
    pub fn new(packing: &Packing, b: &StepBridges) -> Self {
        BridgeForces {
            steps: b
                .steps
                .iter()
                .map(|s| crate::pendular::cycle::sphere_forces(packing, s))
                .collect(),
        }
    }
    /// The force on sphere `j` at step `k`.
    fn on(&self, k: usize, j: usize) -> V3 {
        v3(&self.steps[k][j])
    }
}

impl LoadField for BridgeForces {
    fn add_to(&self, k: usize, bodies: &mut [[f64; 3]]) {
        for (v, x) in bodies[N_WALLS..].iter_mut().zip(&self.steps[k]) {
            for a in 0..3 {
                v[a] += x[a];
            }
        }
    }
}

/// Every step's loads (module docs), computed once before the protocol's steps.
pub(super) struct StepLoads<'a> {
    /// Permanent load of each step on every body (vertex order).
    bodies: Vec<Vec<[f64; 3]>>,
    /// The bridges at the reference gaps, until [`Self::hand_bridges`] places them.
    bridges: Option<BridgeForces>,
    /// The bridges the explicit solver evaluates at the current gaps.
    live: Option<&'a StepBridges>,
    /// The step bridges as given (for `live`).
    given: Option<&'a StepBridges>,
    /// σ^fun of each step ([`LoadedRun::sigma_fun`](super::LoadedRun)).
    pub(super) sigma_fun: Vec<Matrix3<f64>>,
    /// The funicular forces of every step, as computed (or given), before any leaving out.
    pub(super) funicular: Arc<FunicularForces>,
    /// Largest load on each sphere over the steps: the funicular forces (unless left out)
    /// plus the bridge forces at the reference gaps — what either solver applies.
    pub(super) load_max: Vec<f64>,
}

impl<'a> StepLoads<'a> {
    /// The funicular forces of every step (pore forces of `network` on the bodies of `state`;
    /// `extra.funicular` when given, checked by the caller against the run) and the bridges
    /// of `extra`, each evaluated once per step; `packing`: `state`'s.
    pub(super) fn new(
        state: &DemState,
        network: &PoreNetwork,
        events: &Events,
        opts: &OedometerOptions,
        extra: &'a ExtraLoads,
        packing: &Packing,
    ) -> Result<Self, OedometerError> {
        let funicular = match &extra.funicular {
            Some(f) => f.clone(),
            None => Arc::new(FunicularForces::new(state, network, events, opts)?),
        };
        let mut bodies: Vec<Vec<[f64; 3]>> = Vec::with_capacity(funicular.len());
        let mut sigma_fun = Vec::with_capacity(funicular.len());
        for f in &funicular.steps {
            let mut f = f.clone();
            if extra.no_funicular {
                f.iter_mut().for_each(|v| *v = [0.0; 3]);
            }
            sigma_fun.push(fluid_stress(state, &f));
            bodies.push(f);
        }
        let bridges = extra
            .bridges
            .as_ref()
            .map(|b| BridgeForces::new(packing, b));
        let mut load_max = vec![0.0f64; state.spheres.len()];
        for (k, f) in bodies.iter().enumerate() {
            for (j, m) in load_max.iter_mut().enumerate() {
                let mut v = v3(&f[N_WALLS + j]);
                if let Some(b) = &bridges {
                    v += b.on(k, j);
                }
                *m = m.max(v.norm());
            }
        }
        Ok(StepLoads {
            bodies,
            bridges,
            live: None,
            given: extra.bridges.as_ref(),
            sigma_fun,
            funicular,
            load_max,
        })
    }

    /// Places the bridge forces: with `live`, the explicit solver evaluates them at the
    /// current gaps where it has their curves ([`Self::bank`]); else they are added at the
    /// reference gaps to the permanent loads.
    pub(super) fn hand_bridges(&mut self, live: bool) {
        let live = self.given.filter(|b| live && b.tables.is_some());
        if live.is_some() {
            self.live = live;
        } else if let Some(b) = &self.bridges {
            for (k, f) in self.bodies.iter_mut().enumerate() {
                b.add_to(k, f);
            }
        }
        self.bridges = None;
    }

    /// Number of steps.
    pub(super) fn len(&self) -> usize {
        self.bodies.len()
    }

    /// The permanent load of step `k` on every body (vertex order).
    pub(super) fn step(&self, k: usize) -> &[[f64; 3]] {
        &self.bodies[k]
    }

    /// The bank of step `k`'s bridges for the explicit solver, when it evaluates them
    /// ([`Self::hand_bridges`]); bridges without a table curve add their reference force to
    /// `fixed`. `None` when the bridges are permanent loads (or there are none).
    pub(super) fn bank(
        &self,
        k: usize,
        state: &DemState,
        pc: f64,
        fixed: &mut [V3],
    ) -> Result<Option<crate::pendular::bank::BridgeBank>, OedometerError> {
        self.live
            .map(|b| step_bank(b, k, state, pc, fixed))
            .transpose()
    }
}

/// σ^fun of one step's fluid forces (bodies in vertex order: walls 0–5, then spheres).
fn fluid_stress(state: &DemState, f: &[[f64; 3]]) -> Matrix3<f64> {
    let w = &state.walls;
    let centre = V3::new(
        0.5 * (w[0].pos + w[1].pos),
        0.5 * (w[2].pos + w[3].pos),
        0.5 * (w[4].pos + w[5].pos),
    );
    let mut m = Matrix3::zeros();
    for (k, fw) in f[..N_WALLS].iter().enumerate() {
        let mut x = centre;
        x[w[k].axis] = w[k].pos;
        m += x * V3::new(fw[0], fw[1], fw[2]).transpose();
    }
    for (fp, x) in f[N_WALLS..].iter().zip(&state.spheres.pos) {
        m += x * V3::new(fp[0], fp[1], fp[2]).transpose();
    }
    -m / state.box_volume()
}

/// Relative load below which a sphere counts as unloaded (rounding-level forces inside one
/// saturated region; as `ActiveSetParams::rattler_load_tol`).
const CHAIN_LOAD_TOL: f64 = 1e-7;

/// Loaded chain spheres: spheres with one or two contacts in the reference state (links of a
/// force chain, or dangling) whose largest load over the steps exceeds `CHAIN_LOAD_TOL` of the
/// largest sphere load. On such spheres the elastic response of the frozen network does not
/// hold. Measured on YADE's loose 1000-sphere state (tests/oedometer_yade.rs, session 10): its
/// 23 two-contact spheres (all loaded at some step) carry chain forces of 1e3–3e5 N, move by up to
/// 0.35·r in the explicit run, and drive the swelling after breakthrough: the explicit run
/// without their fluid forces follows the elastic curve (ε11 +5.8e-7 against −3.2e-7 at
/// step 60; the quasi-static +6.3e-7), while leaving out the loads on the 158 rattlers or the
/// 76 three-contact spheres does not remove it. Rattlers (no contact) are not counted: their
/// load is seated ([`crate::mechanics::dem::seat`]) as in the explicit run.
pub fn loaded_chain_spheres(state: &DemState, load_max: &[f64]) -> usize {
    let n = state.spheres.len();
    let mut contacts = vec![0u32; n];
    for c in &state.contacts {
        for id in [c.id1, c.id2] {
            if let Some(k) = (id as usize).checked_sub(N_WALLS) {
                contacts[k] += 1;
            }
        }
    }
    let top = load_max.iter().copied().fold(0.0, f64::max);
    contacts
        .iter()
        .zip(load_max)
        .filter(|(&c, &f)| (1..=2).contains(&c) && f > CHAIN_LOAD_TOL * top)
        .count()
}

/// The bank of step `k`'s bridges for the explicit solver; bridges without a table curve add
/// their reference force (attractive, along the centre line) to `fixed`.
fn step_bank(
    b: &StepBridges,
    k: usize,
    state: &DemState,
    pc: f64,
    fixed: &mut [V3],
) -> Result<crate::pendular::bank::BridgeBank, OedometerError> {
    let mut bank = crate::pendular::bank::BridgeBank::new();
    let Some(t) = b.tables.as_deref() else {
        return Ok(bank);
    };
    let (pos, r) = (&state.spheres.pos, &state.spheres.radius);
    for x in &b.steps[k] {
        let curve = if b.constant_volume {
            t.volume_curve(r[x.i], r[x.j], x.volume, b.gamma)
        } else {
            t.pc_curve(r[x.i], r[x.j], pc, b.gamma)
        };
        match curve {
            Ok(c) => bank
                .push(x.i, x.j, r[x.i] + r[x.j], x.volume, &c)
                .map_err(|e| OedometerError::Invalid {
                    field: "bridges",
                    value: format!("({}, {})", x.i, x.j),
                    reason: if matches!(e, crate::pendular::bank::BankError::Axis { .. }) {
                        "bridge curves from different tables"
                    } else {
                        "not a valid sphere pair"
                    },
                })?,
            Err(_) => {
                let l = pos[x.j] - pos[x.i];
                let d = l / l.norm().max(f64::MIN_POSITIVE) * x.force;
                fixed[x.i] += d;
                fixed[x.j] -= d;
            }
        }
    }
    Ok(bank)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::packing::Aabb;
    use crate::pendular::cycle::LiveBridge;

    /// A bridge is an internal pair force (thesis eq. 7.7's F^pen): equal and opposite on its
    /// two spheres, attractive along the centre line, nothing on the walls; added on top of
    /// what the bodies carry already.
    #[test]
    fn bridge_forces_add_an_attractive_pair_force_to_the_spheres_only() {
        let packing = Packing {
            bbox: Aabb {
                min: [0.0; 3],
                max: [10.0; 3],
            },
            centers: vec![[2.0, 5.0, 5.0], [2.0, 5.0, 7.0], [8.0, 5.0, 5.0]],
            radii: vec![1.0; 3],
        };
        let bridge = LiveBridge {
            i: 0,
            j: 1,
            gap: 0.0,
            volume: 1e-3,
            force: 0.5,
        };
        let b = StepBridges {
            steps: vec![vec![], vec![bridge]],
            tables: None,
            constant_volume: false,
            gamma: 0.07,
        };
        let field = BridgeForces::new(&packing, &b);
        let mut bodies = vec![[1.0, 2.0, 3.0]; N_WALLS + 3];
        field.add_to(0, &mut bodies);
        assert!(
            bodies.iter().all(|v| *v == [1.0, 2.0, 3.0]),
            "no bridge at step 0"
        );
        field.add_to(1, &mut bodies);
        assert!(bodies[..N_WALLS].iter().all(|v| *v == [1.0, 2.0, 3.0]));
        // sphere 0 pulled toward sphere 1 (+z), sphere 1 toward sphere 0, sphere 2 untouched
        assert_eq!(bodies[N_WALLS], [1.0, 2.0, 3.5]);
        assert_eq!(bodies[N_WALLS + 1], [1.0, 2.0, 2.5]);
        assert_eq!(bodies[N_WALLS + 2], [1.0, 2.0, 3.0]);
    }
}
