//! Quasi-static load increments with an active set for contact opening, Coulomb slip and new
//! contacts (dem.md §15.3 steps 1–5), on top of the fixed-pattern stiffness of
//! [`stiffness`](super::stiffness).
//!
//! **Model of one increment.** Every link (real contact or candidate pair within the skin) is
//! linearised in its *fixed* frame at the start of the step (normal n, torque arms a_i), with
//! Δ = G·Δq the relative displacement of its contact point (see
//! [`stiffness`](super::stiffness)). Its forces are the state's contact law for that
//! displacement, [`ContactLaw::fixed_frame`] (the finite-increment form of the law the
//! explicit pass steps with; linear or Hertz–Mindlin):
//! * normal force (scalar, on body 2 along n): Fn = law(δ0 − n·Δ), δ0 the overlap at the
//!   start (a real contact's from its stored force, so that F(0) is the state's force; a
//!   candidate's gap < 0); the linear law steps from the stored force, Fn = Fn0 − kn·n·Δ
//!   ([`super::contact_law::Law::normal_after`]); Fn ≤ 0 → the link is *open* (contact lost
//!   or not made, dem.md §2.3);
//! * shear: trial Fs = Fs0 − k̄s·PΔ (P = I − nnᵀ; thesis eq. 3.27, incremental, fixed frame;
//!   k̄s the law's shear stiffness averaged along the path, ks itself for the linear law);
//!   for a contact made during the step, Fs0 = 0 and only the displacement after closure
//!   counts, assuming a straight (proportional) path in Δq: Fs = −k̄s·PΔ·(1 − λ) with
//!   λ = δ0/(δ0 − δ) the fraction of the path at which δ crossed 0;
//! * Coulomb (thesis eq. 3.30): |Fs| > tan φ·Fn → *slip*, radial return Fs ← tan φ·Fn·Fs/|Fs|.
//!
//! **Iteration** (modified Newton). R = ΔF_ext + Σ_l G_lᵀ·(F2_l(Δq) − F2_l(0)) is the force
//! residual; δq solves K_s·δq = R with the tangent K_s of the current status: open links drop
//! out, stick links have D = kn·nnᵀ + ks·P, slip links D = kn·nnᵀ + ks·(P − ttᵀ) with t the
//! slip direction when the status was set (ks removed along the slip direction; the coupling
//! tan φ·kn·t·nᵀ is not symmetric and is left out, so slip converges linearly, not
//! quadratically); kn, ks are the law's tangent stiffnesses ([`ContactLaw::tangent_at`]):
//! constant for the linear law, at the current overlap for Hertz–Mindlin (refreshed every
//! iteration). Stop when the status is unchanged and |R| < tol·|ΔF_ext| (torques divided
//! by the mean radius). Linear solves are PCG on K_s preconditioned by the stored Cholesky
//! factor (exact when the status and geometry are those of the factor: one or two
//! applications); when PCG needs more than `pcg_max` iterations, K_s is refactorised
//! numerically on the same symbolic structure (the pattern holds every candidate pair).
//!
//! **Rattlers** (spheres without a real contact at the step's start; dem.md §15.3 "zero
//! modes"). An *unloaded* rattler (no permanent force, no load increment) carries no force
//! wherever it is: its links are kept open during the solve (otherwise a neighbour touching
//! it makes a one-contact sphere whose slip mode is singular, and the modified Newton stalls)
//! and afterwards it is pushed out of any overlap the step made. A *loaded* rattler is,
//! with `settle_rattlers` (default), first moved along its force into a pocket of the fixed
//! packing (dem.md §15.3 step 5 (i), frictionless, one body at a time, Gauss–Seidel passes);
//! its new contacts are then solved with the rest (they do not count as status changes).
//! Without settling, or when settling fails, it is a fallback (`LoadedRattler`).
//!
//! **Fallback** (dem.md §15.3 step 5 (ii)). When more than `max_change_fraction` of the
//! contacts change status (open, slip or new), a sphere with a load increment has no active
//! link (loaded rattler), a sphere moves more than skin/2 in the step, or the loop does not
//! converge, the step is handed to the explicit solver, started from the quasi-static state
//! (or from the step's start when the quasi-static displacements are not usable), and run to
//! the unbalanced force `fallback_unb` (tighter for small sphere loads, see `step`), also
//! until every loaded sphere touches something; the report says so ([`SolverUsed::ExplicitFallback`]).

use super::contact_law::{
    sphere_sphere_geom, tangent_matrix, wall_sphere_geom, ContactLaw, FixedFrame,
};
use super::detect::{candidate_keys, merge};
use super::explicit::{Explicit, ExplicitParams};
use super::state::{Contact, DemState, WallControl, N_WALLS};
use super::stiffness::{
    link_g, morton_order, nested_dissection, DofMap, Factor, FactorOrdering, Link, Pattern, SHIFT,
};
use super::{DemError, V3};
use faer::Par;
use nalgebra::Matrix3;

/// Parameters of the active-set solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActiveSetParams {
    /// Convergence: |R| < tol·|ΔF_ext| (dem.md §15.3 step 4).
    pub tol: f64,
    /// Maximum outer (status) iterations.
    pub max_iter: usize,
    /// Fallback when more than max(`max_change_fraction`·contacts, `min_changes`) real
    /// contacts change status ("a few %", dem.md §15.3 step 5; the floor keeps small systems
    /// from falling back on a single slip).
    pub max_change_fraction: f64,
    pub min_changes: usize,
    /// Candidate pairs: surface gap below `skin_factor`·r_min (dem.md §15.1: 1 %).
    pub skin_factor: f64,
    /// Renumber spheres along a Morton curve before assembly (dem.md §15.1).
    pub renumber: bool,
    /// Fill-reducing ordering of the factor.
    pub ordering: FactorOrdering,
    /// Trust region: an iteration moves no sphere by more than this fraction of the skin
    /// (the modified Newton step of a slipping or barely constrained sphere can be huge).
    pub max_step_fraction: f64,
    /// PCG iterations per linear solve before refactorising.
    pub pcg_max: usize,
    /// Relative PCG tolerance of an inner linear solve.
    pub pcg_tol: f64,
    /// Hand failed steps to the explicit solver (otherwise return the failure as an error).
    pub fallback: bool,
    /// Settle loaded rattlers before the solve (dem.md §15.3 step 5 (i)): each sphere with a
    /// force and no contact is moved along its force, frictionless, against the fixed rest
    /// of the packing until it rests in a pocket; its new contacts are then solved with the
    /// rest. Off: a loaded rattler is a fallback (step 5 (ii)).
    pub settle_rattlers: bool,
    /// Furthest a rattler may travel while settling, in units of its radius (beyond it the
    /// step falls back as a loaded rattler).
    pub settle_reach: f64,
    /// A sphere without contacts whose total force is at most this fraction of the largest
    /// sphere force counts as unloaded (its force is rounding, e.g. the net fluid force of a
    /// rattler inside one saturated region): it stays free and its force is left unbalanced
    /// (the quasi-static oedometer's seat tolerance, `oedometer::SEAT_TOL`).
    pub rattler_load_tol: f64,
    /// Explicit fallback: parameters, unbalanced-force target, chunk and iteration cap.
    pub explicit: ExplicitParams,
    pub fallback_unb: f64,
    pub fallback_chunk: u64,
    pub fallback_max_iter: u64,
}

impl Default for ActiveSetParams {
    fn default() -> Self {
        ActiveSetParams {
            tol: 1e-8,
            max_iter: 50,
            max_change_fraction: 0.05,
            min_changes: 8,
            skin_factor: 0.01,
            renumber: true,
            ordering: FactorOrdering::Amd,
            max_step_fraction: 0.25,
            pcg_max: 30,
            pcg_tol: 1e-10,
            fallback: true,
            settle_rattlers: true,
            settle_reach: 3.0,
            rattler_load_tol: 1e-7,
            explicit: ExplicitParams {
                max_vel: 10.0,
                ..ExplicitParams::default()
            },
            fallback_unb: 1e-4,
            fallback_chunk: 1000,
            fallback_max_iter: 200_000,
        }
    }
}

/// A load increment: force changes on the sphere centres (e.g. fluid forces, dem.md §9), the
/// change Δσ of the stress wall's goal (Pa, tension > 0 as in [`WallControl::Stress`]) and of
/// its permanent force along its axis (N).
#[derive(Debug, Clone, PartialEq)]
pub struct Load {
    pub sphere_force: Vec<V3>,
    pub wall_goal: f64,
    pub wall_force: f64,
}

impl Load {
    pub fn zeros(n_spheres: usize) -> Self {
        Load {
            sphere_force: vec![V3::zeros(); n_spheres],
            wall_goal: 0.0,
            wall_force: 0.0,
        }
    }
}

/// Why a step was handed to the explicit solver.
#[derive(Debug, Clone, PartialEq)]
pub enum FallbackReason {
    TooManyChanges {
        changed: usize,
        contacts: usize,
    },
    LoadedRattler {
        sphere: usize,
    },
    DisplacementBeyondSkin {
        sphere: usize,
        displacement: f64,
        skin: f64,
    },
    NotConverged {
        iterations: usize,
        residual: f64,
    },
}

impl std::fmt::Display for FallbackReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FallbackReason::TooManyChanges { changed, contacts } => {
                write!(f, "{changed} of {contacts} contacts changed status")
            }
            FallbackReason::LoadedRattler { sphere } => {
                write!(f, "sphere {sphere} is loaded but has no contact")
            }
            FallbackReason::DisplacementBeyondSkin {
                sphere,
                displacement,
                skin,
            } => write!(
                f,
                "sphere {sphere} moved {displacement:.3e} m, beyond half the skin {skin:.3e} m"
            ),
            FallbackReason::NotConverged {
                iterations,
                residual,
            } => write!(
                f,
                "no convergence in {iterations} iterations (relative residual {residual:.3e})"
            ),
        }
    }
}

/// Which solver produced a step.
#[derive(Debug, Clone, PartialEq)]
pub enum SolverUsed {
    QuasiStatic,
    ExplicitFallback {
        reason: FallbackReason,
        /// Explicit iterations run and the final unbalanced force (dem.md §7).
        iterations: u64,
        unbalanced: f64,
        /// Started from the quasi-static state (else from the step's start).
        from_quasi_static: bool,
    },
}

/// Outcome of one increment.
#[derive(Debug, Clone, PartialEq)]
pub struct StepReport {
    pub solver: SolverUsed,
    /// Outer (status) iterations, PCG iterations, numeric factorisations in this step.
    pub iterations: usize,
    pub pcg_iterations: usize,
    pub factorizations: usize,
    /// Contacts of the start that opened, contacts that slip at the end, contacts made.
    pub opened: usize,
    pub slipping: usize,
    pub added: usize,
    /// Loaded rattlers settled into a pocket before the solve.
    pub settled: usize,
    /// Real contacts at the end.
    pub contacts: usize,
    /// Final |R|/|ΔF_ext| (quasi-static only; NaN after a fallback).
    pub residual: f64,
    /// Displacement of the stress wall along its axis (m).
    pub du_wall: f64,
    /// Strain increment of the wall axis, ln(h0/h1) (compression > 0; dem.md §10, D1).
    pub strain: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Status {
    Open,
    Stick,
    Slip,
}

/// A link at the step's start: its state for the contact law
/// ([`ContactLaw::fixed_frame`]) and the solver's marks.
#[derive(Debug, Clone, Copy)]
struct LinkRef {
    /// Coefficients (ks = 0 for frictionless links, dem.md §4.3), overlap (a real
    /// contact's from its stored force, [`ContactLaw::overlap`]; a candidate's gap < 0) and
    /// shear force at the start.
    frame: FixedFrame,
    /// Force on body 2 at the start (0 for candidates).
    f0: V3,
    /// Link of an unloaded rattler: kept open (see [`ActiveSet::step`]).
    excluded: bool,
    /// Link of a rattler settled in this step: its closing is planned, not a status change
    /// of the packing (not counted against `max_change_fraction`).
    settled: bool,
    src: Option<Contact>,
}

/// Evaluation of all links at a Δq.
struct Eval {
    status: Vec<Status>,
    /// Slip direction (unit, along the trial shear force) where slipping.
    tdir: Vec<V3>,
    /// Overlap where not open (the start's elsewhere), |Fn| and Fs.
    delta: Vec<f64>,
    fn_: Vec<f64>,
    fs: Vec<V3>,
    resid: Vec<f64>,
}

/// Quasi-static solver with an active set; keeps the candidate pattern, the symbolic and the
/// last numeric factor across steps.
pub struct ActiveSet {
    pub params: ActiveSetParams,
    wall: usize,
    keys: Vec<(u32, u32)>,
    map: DofMap,
    pattern: Pattern,
    factor: Factor,
    factored: bool,
    /// The numeric factor is that of the current tangent (then solves are direct).
    current: bool,
    ref_pos: Vec<V3>,
    ref_wall: f64,
    skin: f64,
    shift: Vec<f64>,
    rbar: f64,
    /// Pattern rebuilds and numeric factorisations so far.
    pub rebuilds: usize,
    pub factorizations: usize,
}

impl ActiveSet {
    /// Prepares the solver for `state` with `wall` the stress-controlled wall (a DOF); all
    /// other walls must be fixed.
    pub fn new(state: &DemState, wall: usize, params: ActiveSetParams) -> Result<Self, DemError> {
        state.validate()?;
        check(state, wall)?;
        if !(params.tol > 0.0 && params.skin_factor > 0.0 && params.max_change_fraction >= 0.0) {
            return Err(DemError::Invalid {
                field: "active_set.tol / skin_factor / max_change_fraction".into(),
                value: format!(
                    "{} / {} / {}",
                    params.tol, params.skin_factor, params.max_change_fraction
                ),
                reason: "must be > 0, > 0, ≥ 0".into(),
            });
        }
        let map = DofMap::new(&state.spheres, Some(wall), None);
        let pattern = Pattern::new(&[], &map);
        let factor = Factor::analyse(&pattern, None, Par::Seq)?;
        let mut s = ActiveSet {
            params,
            wall,
            keys: Vec::new(),
            map,
            pattern,
            factor,
            factored: false,
            current: false,
            ref_pos: Vec::new(),
            ref_wall: 0.0,
            skin: 0.0,
            shift: Vec::new(),
            rbar: 1.0,
            rebuilds: 0,
            factorizations: 0,
        };
        s.rebuild(state)?;
        Ok(s)
    }

    /// Stored entries of K (lower triangle) and of its Cholesky factor.
    pub fn nnz(&self) -> (usize, usize) {
        (self.pattern.nnz(), self.factor.len_l())
    }

    /// Candidate list, DOF numbering, pattern and symbolic factorisation for `state`.
    fn rebuild(&mut self, state: &DemState) -> Result<(), DemError> {
        let sp = &state.spheres;
        let rmin = sp.radius.iter().cloned().fold(f64::INFINITY, f64::min);
        self.skin = if rmin.is_finite() {
            self.params.skin_factor * rmin
        } else {
            0.0
        };
        let cand = candidate_keys(&state.walls, sp, self.skin);
        self.keys = merge(&cand, state.contacts.iter().copied())
            .iter()
            .map(|p| (p.c.id1, p.c.id2))
            .collect();
        let order = self.params.renumber.then(|| morton_order(&sp.pos));
        self.map = DofMap::new(sp, Some(self.wall), order.as_deref());
        let links: Vec<Link> = self
            .keys
            .iter()
            .map(|&(a, b)| Link {
                id1: a,
                id2: b,
                normal: V3::x(),
                arm1: 1.0,
                arm2: 1.0,
            })
            .collect();
        self.pattern = Pattern::new(&links, &self.map);
        let perm = match self.params.ordering {
            FactorOrdering::Amd => None,
            FactorOrdering::NestedDissection => {
                Some(nested_dissection(&sp.pos, &links, &self.map, 64))
            }
        };
        self.factor = Factor::analyse(&self.pattern, perm.as_deref(), Par::Seq)?;
        self.factored = false;
        self.ref_pos = sp.pos.clone();
        self.ref_wall = state.walls[self.wall].pos;
        // Shift: SHIFT·k̄ on translations and the wall, SHIFT·k̄·r̄² on rotations (decision D6);
        // blocked DOFs get k̄ (resp. k̄·r̄²) with a zero right-hand side.
        let n = sp.len();
        let kbar = if state.contacts.is_empty() {
            state.sphere_mat.young * sp.radius.iter().sum::<f64>() / n.max(1) as f64
        } else {
            // The law's normal tangent stiffness (kn itself for the linear law).
            state
                .contacts
                .iter()
                .map(|c| state.law.tangent(c).0)
                .sum::<f64>()
                / state.contacts.len() as f64
        };
        let r2 = if n > 0 {
            sp.radius.iter().map(|r| r * r).sum::<f64>() / n as f64
        } else {
            1.0
        };
        self.rbar = r2.sqrt();
        self.shift = vec![SHIFT * kbar; self.map.ndof()];
        for k in 0..n {
            let d = self.map.dof(k);
            for j in 0..6 {
                let scale = if j < 3 { kbar } else { kbar * r2 };
                self.shift[d + j] = if self.map.is_blocked(k, j) {
                    scale
                } else {
                    SHIFT * scale
                };
            }
        }
        self.rebuilds += 1;
        Ok(())
    }

    fn needs_rebuild(&self, state: &DemState) -> bool {
        if state.spheres.len() != self.ref_pos.len() {
            return true;
        }
        let ds = state
            .spheres
            .pos
            .iter()
            .zip(&self.ref_pos)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        let dw = (state.walls[self.wall].pos - self.ref_wall).abs();
        if 2.0 * ds + dw > 0.5 * self.skin {
            return true;
        }
        // Every real contact must be a link of the pattern.
        let mut i = 0;
        for c in &state.contacts {
            while i < self.keys.len() && self.keys[i] < (c.id1, c.id2) {
                i += 1;
            }
            if i == self.keys.len() || self.keys[i] != (c.id1, c.id2) {
                return true;
            }
        }
        false
    }

    /// Links (geometry frozen at the step's start) and their states for the law
    /// ([`LinkRef`]), in key order.
    fn links(&self, state: &DemState) -> (Vec<Link>, Vec<LinkRef>) {
        let sp = &state.spheres;
        let mut links = Vec::with_capacity(self.keys.len());
        let mut refs = Vec::with_capacity(self.keys.len());
        let mut ci = state.contacts.iter().peekable();
        for &(a, b) in &self.keys {
            let real = match ci.peek() {
                Some(c) if (c.id1, c.id2) == (a, b) => ci.next().copied(),
                _ => None,
            };
            let k2 = b as usize - N_WALLS;
            let (x2, r2) = (sp.pos[k2], sp.radius[k2]);
            let wall = (a as usize) < N_WALLS;
            let r1 = if wall {
                r2
            } else {
                sp.radius[a as usize - N_WALLS]
            };
            let (link, lref) = match real {
                Some(c) => {
                    let fn0 = c.normal.dot(&c.fn_);
                    let frame = FixedFrame {
                        kn: c.kn,
                        ks: if c.tan_phi > 0.0 { c.ks } else { 0.0 },
                        tan_phi: c.tan_phi,
                        delta0: state.law.overlap(c.kn, fn0),
                        fn0,
                        fs0: c.fs,
                        real: true,
                    };
                    (
                        Link {
                            id1: a,
                            id2: b,
                            normal: c.normal,
                            arm1: r1 - 0.5 * c.delta,
                            arm2: r2 - 0.5 * c.delta,
                        },
                        LinkRef {
                            frame,
                            f0: c.fn_ + c.fs,
                            excluded: false,
                            settled: false,
                            src: Some(c),
                        },
                    )
                }
                None => {
                    let g = if wall {
                        wall_sphere_geom(&state.walls[a as usize], &x2, r2)
                    } else {
                        let k1 = a as usize - N_WALLS;
                        sphere_sphere_geom(&sp.pos[k1], r1, &x2, r2)
                    };
                    // Ip2 of the pair (a wall–sphere pair has Ra = Rb = r, dem.md §3).
                    let p = state.law.ip2(
                        if wall {
                            &state.wall_mat
                        } else {
                            &state.sphere_mat
                        },
                        r1,
                        &state.sphere_mat,
                        r2,
                    );
                    let frame = FixedFrame {
                        kn: p.kn,
                        ks: if p.tan_phi > 0.0 { p.ks } else { 0.0 },
                        tan_phi: p.tan_phi,
                        delta0: g.delta,
                        fn0: 0.0,
                        fs0: V3::zeros(),
                        real: false,
                    };
                    (
                        Link {
                            id1: a,
                            id2: b,
                            normal: g.normal,
                            arm1: r1 - 0.5 * g.delta.max(0.0),
                            arm2: r2 - 0.5 * g.delta.max(0.0),
                        },
                        LinkRef {
                            frame,
                            f0: V3::zeros(),
                            excluded: false,
                            settled: false,
                            src: None,
                        },
                    )
                }
            };
            links.push(link);
            refs.push(lref);
        }
        (links, refs)
    }

    /// Tangent D of every link for a status (slip direction t where slipping) with the
    /// law's tangent stiffnesses at the overlaps `delta`, floored at `floor` (a contact
    /// closing under a law stiffening with δ, e.g. Hertz–Mindlin, keeps some stiffness;
    /// the linear law's are constant). The tangent only steers the modified Newton: the
    /// residual is the law's.
    fn tangents(
        law: ContactLaw,
        links: &[Link],
        refs: &[LinkRef],
        status: &[Status],
        t: &[V3],
        delta: &[f64],
        floor: f64,
    ) -> Vec<Matrix3<f64>> {
        links
            .iter()
            .zip(refs)
            .zip(status.iter().zip(t).zip(delta))
            .map(|((l, w), ((s, t), &d))| {
                let (kn, ks) = law.tangent_at(w.frame.kn, w.frame.ks, d.max(floor));
                match s {
                    Status::Open => Matrix3::zeros(),
                    Status::Stick => tangent_matrix(&l.normal, kn, ks, None),
                    Status::Slip => tangent_matrix(&l.normal, kn, ks, Some(t)),
                }
            })
            .collect()
    }

    /// Overlap below which a candidate counts as touching (closed in the initial tangent)
    /// and the floor of the tangent's overlap.
    fn touch(&self) -> f64 {
        1e-3 * self.skin
    }

    /// y = (Σ GᵀDG + diag(shift))·x, links in order (deterministic).
    fn apply(&self, links: &[Link], d: &[Matrix3<f64>], x: &[f64], y: &mut [f64]) {
        for (yi, (xi, s)) in y.iter_mut().zip(x.iter().zip(&self.shift)) {
            *yi = s * xi;
        }
        for (l, dl) in links.iter().zip(d) {
            if dl.iter().all(|&v| v == 0.0) {
                continue;
            }
            let (dofs, g, nd) = link_g(l, &self.map);
            let mut rel = V3::zeros();
            for a in 0..nd {
                rel += g.column(a) * x[dofs[a]];
            }
            let f = dl * rel;
            for a in 0..nd {
                y[dofs[a]] += g.column(a).dot(&f);
            }
        }
    }

    fn refactor(&mut self, links: &[Link], d: &[Matrix3<f64>]) -> Result<(), DemError> {
        let vals = self.pattern.assemble(links, d, &self.map, &self.shift);
        self.factor.factor(&self.pattern, &vals)?;
        self.factored = true;
        self.current = true;
        self.factorizations += 1;
        Ok(())
    }

    /// Solves K_s·x = r: PCG preconditioned by the stored factor; refactorises K_s when PCG
    /// does not converge within `pcg_max` iterations. Returns (x, PCG iterations, refactored).
    fn lin_solve(
        &mut self,
        links: &[Link],
        d: &[Matrix3<f64>],
        r: &[f64],
    ) -> Result<(Vec<f64>, usize, bool), DemError> {
        if !self.factored || self.current {
            let refactored = !self.factored;
            if refactored {
                self.refactor(links, d)?;
            }
            let mut x = r.to_vec();
            self.factor.solve(&mut x);
            return Ok((x, 0, refactored));
        }
        let (x, it, ok) = self.pcg(links, d, r);
        if ok {
            return Ok((x, it, false));
        }
        self.refactor(links, d)?;
        let mut x = r.to_vec();
        self.factor.solve(&mut x);
        Ok((x, it, true))
    }

    fn pcg(&self, links: &[Link], d: &[Matrix3<f64>], b: &[f64]) -> (Vec<f64>, usize, bool) {
        let n = b.len();
        let bn = dot(b, b).sqrt();
        let mut x = vec![0.0; n];
        if bn == 0.0 {
            return (x, 0, true);
        }
        let mut r = b.to_vec();
        let mut z = r.clone();
        self.factor.solve(&mut z);
        let mut p = z.clone();
        let mut rz = dot(&r, &z);
        let mut q = vec![0.0; n];
        for it in 1..=self.params.pcg_max {
            self.apply(links, d, &p, &mut q);
            let pq = dot(&p, &q);
            if pq.is_nan() || pq <= 0.0 {
                return (x, it, false);
            }
            let alpha = rz / pq;
            for i in 0..n {
                x[i] += alpha * p[i];
                r[i] -= alpha * q[i];
            }
            if dot(&r, &r).sqrt() <= self.params.pcg_tol * bn {
                return (x, it, true);
            }
            z.copy_from_slice(&r);
            self.factor.solve(&mut z);
            let rz1 = dot(&r, &z);
            let beta = rz1 / rz;
            rz = rz1;
            for i in 0..n {
                p[i] = z[i] + beta * p[i];
            }
        }
        (x, self.params.pcg_max, false)
    }

    /// Link forces, status and residual R = ΔF_ext + Σ Gᵀ(F2 − F2_0) at Δq (blocked rows 0).
    fn evaluate(
        &self,
        law: ContactLaw,
        links: &[Link],
        refs: &[LinkRef],
        dq: &[f64],
        fext: &[f64],
    ) -> Eval {
        let m = links.len();
        let mut e = Eval {
            status: Vec::with_capacity(m),
            tdir: Vec::with_capacity(m),
            delta: Vec::with_capacity(m),
            fn_: Vec::with_capacity(m),
            fs: Vec::with_capacity(m),
            resid: fext.to_vec(),
        };
        for (l, w) in links.iter().zip(refs) {
            let (dofs, g, nd) = link_g(l, &self.map);
            let mut rel = V3::zeros();
            for a in 0..nd {
                rel += g.column(a) * dq[dofs[a]];
            }
            let n = l.normal;
            let inc = if w.excluded {
                None
            } else {
                law.fixed_frame(&w.frame, &n, &rel)
            };
            let (st, t, delta, fnew, fs) = match inc {
                None => (Status::Open, V3::zeros(), w.frame.delta0, 0.0, V3::zeros()),
                Some(i) => match i.slip {
                    Some(t) => (Status::Slip, t, i.delta, i.fn_, i.fs),
                    None => (Status::Stick, V3::zeros(), i.delta, i.fn_, i.fs),
                },
            };
            let f2 = if st == Status::Open {
                V3::zeros()
            } else {
                n * fnew + fs
            };
            let df = f2 - w.f0;
            if df != V3::zeros() {
                for (a, &dof) in dofs.iter().enumerate().take(nd) {
                    e.resid[dof] += g.column(a).dot(&df);
                }
            }
            e.status.push(st);
            e.tdir.push(t);
            e.delta.push(delta);
            e.fn_.push(fnew);
            e.fs.push(fs);
        }
        for k in 0..self.map.n_spheres() {
            let d = self.map.dof(k);
            for j in 0..6 {
                if self.map.is_blocked(k, j) {
                    e.resid[d + j] = 0.0;
                }
            }
        }
        e
    }

    /// Norm of a generalized force vector: forces, and torques divided by the r.m.s. radius.
    fn fnorm(&self, v: &[f64]) -> f64 {
        let mut s = 0.0;
        for k in 0..self.map.n_spheres() {
            let d = self.map.dof(k);
            for j in 0..6 {
                let x = if j < 3 {
                    v[d + j]
                } else {
                    v[d + j] / self.rbar
                };
                s += x * x;
            }
        }
        let w = v[self.map.wall_dof()];
        (s + w * w).sqrt()
    }

    /// Numeric factorisation of the elastic tangent of `state` (every real contact sticking),
    /// e.g. to time it or before [`Self::wall_influence`]; [`Self::step`] does it on demand.
    pub fn factorize(&mut self, state: &DemState) -> Result<(), DemError> {
        if self.needs_rebuild(state) {
            self.rebuild(state)?;
        }
        let (links, refs) = self.links(state);
        let status: Vec<Status> = refs
            .iter()
            .map(|w| {
                if w.frame.real {
                    Status::Stick
                } else {
                    Status::Open
                }
            })
            .collect();
        let t = vec![V3::zeros(); links.len()];
        let delta: Vec<f64> = refs.iter().map(|w| w.frame.delta0).collect();
        let d = Self::tangents(state.law, &links, &refs, &status, &t, &delta, self.touch());
        self.refactor(&links, &d)
    }

    /// Adjoint shortcut (dem.md §15.3): w = K⁻¹·e_wall with the stored factor, so that for a
    /// step with no status change du_wall = wᵀ·ΔF. Returns w in the layout of
    /// [`Self::load_vector`].
    pub fn wall_influence(&mut self, state: &DemState) -> Result<Vec<f64>, DemError> {
        if !self.factored || self.needs_rebuild(state) {
            self.factorize(state)?;
        }
        let mut e = vec![0.0; self.map.ndof()];
        e[self.map.wall_dof()] = 1.0;
        self.factor.solve(&mut e);
        Ok(e)
    }

    /// The generalized load vector of an increment: sphere forces on translation DOFs, and on
    /// the wall DOF ΔF_perm\[axis\] − Δσ·A·n_w\[axis\] (the servo keeps n·(F − σ·A·n) = 0,
    /// dem.md §8.3).
    pub fn load_vector(&self, state: &DemState, load: &Load) -> Vec<f64> {
        let mut f = vec![0.0; self.map.ndof()];
        for (k, df) in load.sphere_force.iter().enumerate() {
            let d = self.map.dof(k);
            for j in 0..3 {
                if !self.map.is_blocked(k, j) {
                    f[d + j] = df[j];
                }
            }
        }
        let w = &state.walls[self.wall];
        f[self.map.wall_dof()] = load.wall_force
            - load.wall_goal * state.wall_area(self.wall) * w.inward_normal()[w.axis];
        f
    }

    /// Applies a load increment to `state` and brings it to the new equilibrium: positions,
    /// the stress wall, permanent forces, the wall goal and the contact list (with forces) are
    /// updated in place. Velocities are set to zero.
    pub fn step(&mut self, state: &mut DemState, load: &Load) -> Result<StepReport, DemError> {
        check(state, self.wall)?;
        let n = state.spheres.len();
        if load.sphere_force.len() != n {
            return Err(DemError::Invalid {
                field: "load.sphere_force".into(),
                value: load.sphere_force.len().to_string(),
                reason: format!("needs one force per sphere ({n})"),
            });
        }
        if !(load.wall_goal.is_finite()
            && load.wall_force.is_finite()
            && load
                .sphere_force
                .iter()
                .all(|f| f.iter().all(|v| v.is_finite())))
        {
            return Err(DemError::Invalid {
                field: "load".into(),
                value: format!(
                    "wall_goal {} wall_force {}",
                    load.wall_goal, load.wall_force
                ),
                reason: "forces and goal change must be finite".into(),
            });
        }
        // Rattlers (no real contact, dem.md §15.3 "zero modes"). A loaded one (force on it
        // now or after the increment) has no load path: settle it (step 5 (i)) or fall back.
        let mut ncont = vec![0usize; n];
        for c in &state.contacts {
            ncont[c.id2 as usize - N_WALLS] += 1;
            if c.id1 as usize >= N_WALLS {
                ncont[c.id1 as usize - N_WALLS] += 1;
            }
        }
        let total: Vec<V3> = (0..n)
            .map(|k| state.spheres.perm_force[k] + load.sphere_force[k])
            .collect();
        let thr = self.params.rattler_load_tol * total.iter().map(|f| f.norm()).fold(0.0, f64::max);
        let loaded: Vec<usize> = (0..n)
            .filter(|&k| ncont[k] == 0 && total[k].norm() > thr)
            .collect();
        let mut settled = 0;
        let mut early = None;
        // The step's start: a fallback that cannot use the quasi-static displacements starts
        // here, before any settling.
        let pos_start = state.spheres.pos.clone();
        let mut was_rattler = vec![false; n];
        if !loaded.is_empty() {
            if self.params.settle_rattlers {
                match settle(state, &loaded, &ncont, &total, self.params.settle_reach) {
                    Ok(pos) => {
                        for &k in &loaded {
                            was_rattler[k] = true;
                        }
                        state.spheres.pos = pos;
                        settled = loaded.len();
                        // New neighbours: new candidate list and pattern.
                        self.ref_pos.clear();
                    }
                    Err(k) => early = Some(FallbackReason::LoadedRattler { sphere: k }),
                }
            } else {
                early = Some(FallbackReason::LoadedRattler { sphere: loaded[0] });
            }
        }
        // An unloaded rattler carries no force whatever its position (it is free): its links
        // stay open, and after the step it is pushed out of any overlap (`push_out`).
        // Otherwise a neighbour touching it makes a one-contact sphere, singular under slip.
        let free: Vec<bool> = (0..n)
            .map(|k| ncont[k] == 0 && total[k].norm() <= thr)
            .collect();
        if self.needs_rebuild(state) {
            self.rebuild(state)?;
        }
        let (links, mut refs) = self.links(state);
        let is_free = |id: u32| (id as usize) >= N_WALLS && free[id as usize - N_WALLS];
        let is_settled = |id: u32| (id as usize) >= N_WALLS && was_rattler[id as usize - N_WALLS];
        for (l, w) in links.iter().zip(refs.iter_mut()) {
            w.excluded = !w.frame.real && (is_free(l.id1) || is_free(l.id2));
            w.settled = !w.frame.real && (is_settled(l.id1) || is_settled(l.id2));
        }
        let m = links.len();
        let mut fext = self.load_vector(state, load);
        // A free sphere's rounding-level force is left unbalanced (`rattler_load_tol`).
        for k in (0..n).filter(|&k| free[k]) {
            let d = self.map.dof(k);
            fext[d..d + 3].fill(0.0);
        }
        let fref = self.fnorm(&fext);
        let n_real = refs.iter().filter(|w| w.frame.real).count();
        // Initial tangent: real contacts stick; candidates touching within 1e-3 of the skin
        // (e.g. settled rattlers) are taken as closed, else their sphere has no stiffness.
        let law = state.law;
        let touch = self.touch();
        let mut status: Vec<Status> = refs
            .iter()
            .map(|w| {
                // δ0 ≥ −touch, compared on kn·δ (kn > 0) as the active set always has.
                let f = &w.frame;
                if f.real || (!w.excluded && f.kn * f.delta0 >= -f.kn * touch) {
                    Status::Stick
                } else {
                    Status::Open
                }
            })
            .collect();
        let mut tdir = vec![V3::zeros(); m];
        let delta0: Vec<f64> = refs.iter().map(|w| w.frame.delta0).collect();
        let mut d = Self::tangents(law, &links, &refs, &status, &tdir, &delta0, touch);
        self.current = false;
        let mut dq = vec![0.0; self.map.ndof()];
        let mut r = fext.clone();
        let (mut iters, mut pcg_it, mut facts) = (0, 0, 0);
        let mut resid = if fref > 0.0 { 1.0 } else { 0.0 };
        let mut failure = early;
        let mut last: Option<Eval> = None;
        let max_changes = ((self.params.max_change_fraction * n_real as f64).floor() as usize)
            .max(self.params.min_changes);
        while fref > 0.0 && failure.is_none() {
            if iters == self.params.max_iter {
                failure = Some(FallbackReason::NotConverged {
                    iterations: iters,
                    residual: resid,
                });
                break;
            }
            iters += 1;
            let (dx, it, refac) = self.lin_solve(&links, &d, &r)?;
            pcg_it += it;
            facts += usize::from(refac);
            // Trust region on sphere displacements.
            let mut umax: f64 = 0.0;
            for k in 0..n {
                let dd = self.map.dof(k);
                umax = umax.max(V3::new(dx[dd], dx[dd + 1], dx[dd + 2]).norm());
            }
            let lim = self.params.max_step_fraction * self.skin;
            let scale = if umax > lim { lim / umax } else { 1.0 };
            for (a, b) in dq.iter_mut().zip(&dx) {
                *a += scale * b;
            }
            let e = self.evaluate(law, &links, &refs, &dq, &fext);
            resid = self.fnorm(&e.resid) / fref;
            r.copy_from_slice(&e.resid);
            let changed = e.status != status;
            if log::log_enabled!(log::Level::Debug) {
                let nch = e.status.iter().zip(&status).filter(|(a, b)| a != b).count();
                log::debug!("qs it {iters}: resid {resid:.3e}, PCG {it}, refactor {refac}, step scale {scale:.3e}, {nch} status changes");
            }
            if let Some(f) =
                self.check_step(state, &links, &refs, &e, &dq, load, &free, max_changes)
            {
                failure = Some(f);
                last = Some(e);
                break;
            }
            if changed {
                self.current = false;
                status.clone_from(&e.status);
                tdir.clone_from(&e.tdir);
                d = Self::tangents(law, &links, &refs, &status, &tdir, &e.delta, touch);
            } else {
                // Same status: a law whose tangent moves with the overlap (Hertz–Mindlin)
                // gets it at the new overlaps; the linear law's stays (constant).
                let d_new = Self::tangents(law, &links, &refs, &status, &tdir, &e.delta, touch);
                if d_new != d {
                    self.current = false;
                    d = d_new;
                }
            }
            last = Some(e);
            if !changed && resid < self.params.tol {
                // Converged: the displacements must stay within half the skin (dem.md §15.1).
                if let Some(f) = self.beyond_skin(state, &dq, 0.5) {
                    failure = Some(f);
                }
                break;
            }
        }
        let e = match last {
            Some(e) => e,
            None => self.evaluate(law, &links, &refs, &dq, &fext),
        };
        let (opened, slipping, added, _) = counts(&refs, &e.status);
        let h0 = state.box_size()[state.walls[self.wall].axis];
        match failure {
            None => {
                self.update_state(state, &links, &refs, &e, &dq, load, &free);
                let du_wall = dq[self.map.wall_dof()];
                let h1 = state.box_size()[state.walls[self.wall].axis];
                Ok(StepReport {
                    solver: SolverUsed::QuasiStatic,
                    iterations: iters,
                    pcg_iterations: pcg_it,
                    factorizations: facts,
                    opened,
                    slipping,
                    added,
                    settled,
                    contacts: state.contacts.len(),
                    residual: resid,
                    du_wall,
                    strain: (h0 / h1).ln(),
                })
            }
            Some(reason) if !self.params.fallback => Err(DemError::Invalid {
                field: "active_set step".into(),
                value: reason.to_string(),
                reason: "the quasi-static increment failed and the explicit fallback is off".into(),
            }),
            Some(reason) => {
                if log::log_enabled!(log::Level::Debug) {
                    log::debug!("qs fallback: {reason}");
                }
                let usable = !matches!(
                    reason,
                    FallbackReason::LoadedRattler { .. }
                        | FallbackReason::DisplacementBeyondSkin { .. }
                );
                // Target: `fallback_unb`, but at most 1 % of the unbalanced force the sphere
                // loads alone would make (dem.md §7 measure), floored at 1e-8: the mean-based
                // measure is met at once by a small increment that has not propagated yet.
                let fc = state.contacts.iter().map(|c| c.force().norm()).sum::<f64>()
                    / state.contacts.len().max(1) as f64;
                let fl = load.sphere_force.iter().map(|f| f.norm()).sum::<f64>() / n.max(1) as f64;
                let target = if fl > 0.0 && fc > 0.0 {
                    (0.01 * fl / fc).max(1e-8).min(self.params.fallback_unb)
                } else {
                    self.params.fallback_unb
                };
                let wall0 = state.walls[self.wall].pos;
                if usable {
                    self.update_state(state, &links, &refs, &e, &dq, load, &free);
                } else {
                    state.spheres.pos.clone_from(&pos_start);
                    apply_load(state, self.wall, load);
                }
                let (iterations, unbalanced) = self.explicit(state, target)?;
                let h1 = state.box_size()[state.walls[self.wall].axis];
                Ok(StepReport {
                    solver: SolverUsed::ExplicitFallback {
                        reason,
                        iterations,
                        unbalanced,
                        from_quasi_static: usable,
                    },
                    iterations: iters,
                    pcg_iterations: pcg_it,
                    factorizations: facts,
                    opened,
                    slipping,
                    added,
                    settled,
                    contacts: state.contacts.len(),
                    residual: f64::NAN,
                    du_wall: state.walls[self.wall].pos - wall0,
                    strain: (h0 / h1).ln(),
                })
            }
        }
    }

    /// Fallback conditions after an evaluation.
    #[allow(clippy::too_many_arguments)]
    fn check_step(
        &self,
        state: &DemState,
        links: &[Link],
        refs: &[LinkRef],
        e: &Eval,
        dq: &[f64],
        load: &Load,
        free: &[bool],
        max_changes: usize,
    ) -> Option<FallbackReason> {
        let (_, _, _, changed) = counts(refs, &e.status);
        if changed > max_changes {
            return Some(FallbackReason::TooManyChanges {
                changed,
                contacts: refs.iter().filter(|w| w.frame.real).count(),
            });
        }
        let n = state.spheres.len();
        let mut active = vec![false; n];
        for (l, s) in links.iter().zip(&e.status) {
            if *s != Status::Open {
                active[l.id2 as usize - N_WALLS] = true;
                if l.id1 as usize >= N_WALLS {
                    active[l.id1 as usize - N_WALLS] = true;
                }
            }
        }
        for (k, f) in load.sphere_force.iter().enumerate() {
            if !active[k] && !free[k] && *f != V3::zeros() {
                return Some(FallbackReason::LoadedRattler { sphere: k });
            }
        }
        // During the iterations a sphere may pass the skin/2 guard but not the skin itself.
        self.beyond_skin(state, dq, 1.0)
    }

    /// First sphere displaced by more than `frac`·skin since the candidate list was built
    /// (the Verlet guard, dem.md §15.1).
    fn beyond_skin(&self, state: &DemState, dq: &[f64], frac: f64) -> Option<FallbackReason> {
        for k in 0..state.spheres.len() {
            let dd = self.map.dof(k);
            let x = state.spheres.pos[k] + V3::new(dq[dd], dq[dd + 1], dq[dd + 2]);
            let u = (x - self.ref_pos[k]).norm();
            if u > frac * self.skin {
                return Some(FallbackReason::DisplacementBeyondSkin {
                    sphere: k,
                    displacement: u,
                    skin: self.skin,
                });
            }
        }
        None
    }

    /// Writes the converged increment into the state.
    #[allow(clippy::too_many_arguments)]
    fn update_state(
        &self,
        state: &mut DemState,
        links: &[Link],
        refs: &[LinkRef],
        e: &Eval,
        dq: &[f64],
        load: &Load,
        free: &[bool],
    ) {
        let n = state.spheres.len();
        for k in 0..n {
            let d = self.map.dof(k);
            state.spheres.pos[k] += V3::new(dq[d], dq[d + 1], dq[d + 2]);
        }
        state.walls[self.wall].pos += dq[self.map.wall_dof()];
        push_out(state, links, free);
        apply_load(state, self.wall, load);
        let sp = &state.spheres;
        let mut contacts = Vec::with_capacity(state.contacts.len());
        for (i, (l, w)) in links.iter().zip(refs).enumerate() {
            if e.status[i] == Status::Open {
                continue;
            }
            let k2 = l.id2 as usize - N_WALLS;
            let delta = state.law.overlap(w.frame.kn, e.fn_[i]);
            // Contact point on the fixed normal (Ig2 conventions, dem.md §2.1–2.2).
            let point = if (l.id1 as usize) < N_WALLS {
                sp.pos[k2] - l.normal * (sp.radius[k2] - 0.5 * delta)
            } else {
                let k1 = l.id1 as usize - N_WALLS;
                sp.pos[k1] + l.normal * (sp.radius[k1] - 0.5 * delta)
            };
            let f = &w.frame;
            let (ks, tan_phi) = match w.src {
                Some(c) => (c.ks, c.tan_phi),
                None => (
                    if f.tan_phi > 0.0 {
                        f.ks
                    } else {
                        // Frictionless: keep the Ip2 value for the state (unused by the law).
                        let r2 = sp.radius[k2];
                        if (l.id1 as usize) < N_WALLS {
                            state.law.ip2(&state.wall_mat, r2, &state.sphere_mat, r2).ks
                        } else {
                            let r1 = sp.radius[l.id1 as usize - N_WALLS];
                            state
                                .law
                                .ip2(&state.sphere_mat, r1, &state.sphere_mat, r2)
                                .ks
                        }
                    },
                    f.tan_phi,
                ),
            };
            contacts.push(Contact {
                id1: l.id1,
                id2: l.id2,
                kn: f.kn,
                ks,
                tan_phi,
                normal: l.normal,
                delta,
                point,
                fn_: l.normal * e.fn_[i],
                fs: e.fs[i],
            });
        }
        state.contacts = contacts;
    }

    /// Explicit fallback: relax `state` (loads already applied) to the unbalanced force
    /// `target` (≤ `fallback_unb`).
    fn explicit(&mut self, state: &mut DemState, target: f64) -> Result<(u64, f64), DemError> {
        for v in state
            .spheres
            .vel
            .iter_mut()
            .chain(state.spheres.angvel.iter_mut())
        {
            *v = V3::zeros();
        }
        let p = &self.params;
        let mut ex = Explicit::new(state.clone(), p.explicit)?;
        let mut it = ex.relax(target, p.fallback_chunk, p.fallback_max_iter)?;
        // The unbalanced force (dem.md §7) is a mean over the packing: a loaded rattler still
        // falling barely moves it. Keep running until every sphere with a force has a contact
        // (and the target still holds), within the iteration cap.
        let pf = &state.spheres.perm_force;
        let thr = p.rattler_load_tol * pf.iter().map(|f| f.norm()).fold(0.0, f64::max);
        let loaded: Vec<u32> = (0..state.spheres.len())
            .filter(|&k| pf[k].norm() > thr)
            .map(|k| (k + N_WALLS) as u32)
            .collect();
        while it < p.fallback_max_iter {
            let mut touched = vec![false; state.spheres.len() + N_WALLS];
            for c in ex.contacts() {
                touched[c.id1 as usize] = true;
                touched[c.id2 as usize] = true;
            }
            if loaded.iter().all(|&b| touched[b as usize]) && ex.unbalanced_force() < target {
                break;
            }
            let chunk = p.fallback_chunk.min(p.fallback_max_iter - it);
            ex.run(chunk)?;
            it += chunk;
        }
        let unb = ex.unbalanced_force();
        *state = ex.snapshot();
        for v in state
            .spheres
            .vel
            .iter_mut()
            .chain(state.spheres.angvel.iter_mut())
        {
            *v = V3::zeros();
        }
        // Contacts and positions changed beyond the increment: new pattern next step.
        self.ref_pos.clear();
        self.factored = false;
        Ok((it, unb))
    }
}

fn apply_load(state: &mut DemState, wall: usize, load: &Load) {
    for (f, df) in state.spheres.perm_force.iter_mut().zip(&load.sphere_force) {
        *f += df;
    }
    let w = &mut state.walls[wall];
    w.perm_force[w.axis] += load.wall_force;
    if let WallControl::Stress(g) = w.control {
        w.control = WallControl::Stress(g + load.wall_goal);
    }
    for v in state
        .spheres
        .vel
        .iter_mut()
        .chain(state.spheres.angvel.iter_mut())
    {
        *v = V3::zeros();
    }
    for w in &mut state.walls {
        w.vel = 0.0;
    }
}

/// (opened, slipping, added, changed): `changed` counts each link once.
fn counts(refs: &[LinkRef], status: &[Status]) -> (usize, usize, usize, usize) {
    let (mut opened, mut slipping, mut added) = (0, 0, 0);
    let mut both = 0;
    let mut planned = 0;
    for (w, s) in refs.iter().zip(status) {
        if w.settled && *s != Status::Open {
            planned += 1;
        }
        match (w.frame.real, s) {
            (true, Status::Open) => opened += 1,
            (false, Status::Stick) => added += 1,
            (false, Status::Slip) => {
                added += 1;
                slipping += 1;
                both += 1;
            }
            (true, Status::Slip) => slipping += 1,
            _ => {}
        }
    }
    (
        opened,
        slipping,
        added,
        opened + slipping + added - both - planned,
    )
}

fn check(state: &DemState, wall: usize) -> Result<(), DemError> {
    if wall >= N_WALLS {
        return Err(DemError::Invalid {
            field: "active_set.wall".into(),
            value: wall.to_string(),
            reason: format!("must be a wall id 0..{N_WALLS}"),
        });
    }
    for (w, wl) in state.walls.iter().enumerate() {
        let ok = if w == wall {
            matches!(wl.control, WallControl::Stress(_))
        } else {
            wl.control == WallControl::Fixed
        };
        if !ok {
            return Err(DemError::Invalid {
                field: format!("wall {w} control"),
                value: format!("{:?}", wl.control),
                reason: format!(
                    "the quasi-static solver needs wall {wall} under stress control and the \
                     other walls fixed"
                ),
            });
        }
    }
    Ok(())
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut s = 0.0;
    for (x, y) in a.iter().zip(b) {
        s += x * y;
    }
    s
}

/// Moves unloaded rattlers (`free`) out of the overlaps the step made with their link
/// partners: along the normal by the overlap (half each when both are free), a few
/// Gauss–Seidel sweeps. They carry no force (dem.md §15.3: a rattler's position is
/// indeterminate; only non-penetration constrains it).
fn push_out(state: &mut DemState, links: &[Link], free: &[bool]) {
    let is_free = |id: u32| (id as usize) >= N_WALLS && free[id as usize - N_WALLS];
    let mine: Vec<&Link> = links
        .iter()
        .filter(|l| is_free(l.id1) || is_free(l.id2))
        .collect();
    for _ in 0..20 {
        let mut moved = false;
        for l in &mine {
            let k2 = l.id2 as usize - N_WALLS;
            let sp = &state.spheres;
            let (g, k1) = if (l.id1 as usize) < N_WALLS {
                let w = &state.walls[l.id1 as usize];
                (wall_sphere_geom(w, &sp.pos[k2], sp.radius[k2]), None)
            } else {
                let k1 = l.id1 as usize - N_WALLS;
                (
                    sphere_sphere_geom(&sp.pos[k1], sp.radius[k1], &sp.pos[k2], sp.radius[k2]),
                    Some(k1),
                )
            };
            if g.delta <= 0.0 {
                continue;
            }
            moved = true;
            let f1 = k1.is_some_and(|k| free[k]);
            let f2 = free[k2];
            let share = if f1 && f2 { 0.5 } else { 1.0 };
            if f2 {
                state.spheres.pos[k2] += g.normal * (share * g.delta);
            }
            if let (Some(k1), true) = (k1, f1) {
                state.spheres.pos[k1] -= g.normal * (share * g.delta);
            }
        }
        if !moved {
            break;
        }
    }
}

/// Obstacle of a settling rattler: a wall (inward normal, plane point) or a sphere.
enum Obstacle {
    Wall { n: V3, p: V3 },
    Sphere { x: V3, r: f64 },
}

impl Obstacle {
    /// Surface gap to a sphere (x, r) and the unit normal from the obstacle to it.
    fn gap(&self, x: &V3, r: f64) -> (f64, V3) {
        match self {
            Obstacle::Wall { n, p } => (n.dot(&(x - p)) - r, *n),
            Obstacle::Sphere { x: y, r: ry } => {
                let d = x - y;
                let l = d.norm();
                (l - r - ry, d / l)
            }
        }
    }
    /// Distance along the unit direction `dir` at which a sphere (x, r) outside touches it.
    fn hit(&self, x: &V3, r: f64, dir: &V3) -> Option<f64> {
        match self {
            Obstacle::Wall { n, p } => {
                let rate = n.dot(dir);
                (rate < 0.0).then(|| ((n.dot(&(x - p)) - r) / -rate).max(0.0))
            }
            Obstacle::Sphere { x: y, r: ry } => {
                let rr = r + ry;
                let d = x - y;
                let b = d.dot(dir);
                let c = d.norm_squared() - rr * rr;
                let disc = b * b - c;
                (b < 0.0 && disc >= 0.0).then(|| (-b - disc.sqrt()).max(0.0))
            }
        }
    }
}

/// Euclidean projection of `f` onto the cone {d : d·n_j ≥ 0} of the active contact normals
/// (KKT by enumeration of active subsets of size ≤ 3: d = f + Σ_S μ_j n_j, μ ≥ 0).
fn cone_projection(f: &V3, normals: &[V3]) -> V3 {
    let feasible = |d: &V3| normals.iter().all(|n| n.dot(d) >= -1e-12);
    if feasible(f) {
        return *f;
    }
    let m = normals.len();
    let mut best: Option<(f64, V3)> = None;
    let mut consider = |s: &[usize]| {
        let k = s.len();
        let mut g = nalgebra::DMatrix::<f64>::zeros(k, k);
        let mut b = nalgebra::DVector::<f64>::zeros(k);
        for (i, &a) in s.iter().enumerate() {
            b[i] = -normals[a].dot(f);
            for (j, &c) in s.iter().enumerate() {
                g[(i, j)] = normals[a].dot(&normals[c]);
            }
        }
        let Some(mu) = g.lu().solve(&b) else { return };
        if mu.iter().any(|&v| v.is_nan() || v < -1e-12) {
            return;
        }
        let mut d = *f;
        for (i, &a) in s.iter().enumerate() {
            d += normals[a] * mu[i];
        }
        if feasible(&d) {
            let dist = (d - f).norm();
            if best.is_none_or(|(b, _)| dist < b) {
                best = Some((dist, d));
            }
        }
    };
    for a in 0..m {
        consider(&[a]);
        for b in a + 1..m {
            consider(&[a, b]);
            for c in b + 1..m {
                consider(&[a, b, c]);
            }
        }
    }
    best.map_or(V3::zeros(), |(_, d)| d)
}

/// Settles the loaded rattlers (dem.md §15.3 step 5 (i)), most advanced along its force
/// first: each moves, frictionless and quasi-statically, along the projection of its force on
/// the cone allowed by its contacts (falls, slides on one or two neighbours) until the force
/// lies in the cone of its contact normals, i.e. a pocket that can carry it with normal
/// forces alone. The rest of the packing is fixed; walls and spheres with contacts (and
/// rattlers already settled) are obstacles. Returns the new positions, or the first rattler
/// that travels beyond `reach`·r or finds no pocket.
fn settle(
    state: &DemState,
    rattlers: &[usize],
    ncont: &[usize],
    force: &[V3],
    reach: f64,
) -> Result<Vec<V3>, usize> {
    let sp = &state.spheres;
    let mut pos = sp.pos.clone();
    // Obstacles: spheres with contacts and the loaded rattlers (at their current positions).
    let mut solid: Vec<bool> = ncont.iter().map(|&c| c > 0).collect();
    for &k in rattlers {
        solid[k] = true;
    }
    let mut order: Vec<usize> = rattlers.to_vec();
    let key = |k: usize| {
        let f = force[k];
        -f.dot(&sp.pos[k]) / f.norm()
    };
    order.sort_by(|&a, &b| key(a).total_cmp(&key(b)).then(a.cmp(&b)));
    let rmax = sp.radius.iter().cloned().fold(0.0, f64::max);
    // Gauss–Seidel passes: a rattler resting on another that settles later is settled again.
    for _pass in 0..10 {
        let mut moved = false;
        for &k in &order {
            let r = sp.radius[k];
            let f = force[k] / force[k].norm();
            let x0 = pos[k];
            let mut obs: Vec<Obstacle> = state
                .walls
                .iter()
                .map(|w| {
                    let mut p = V3::zeros();
                    p[w.axis] = w.pos;
                    Obstacle::Wall {
                        n: w.inward_normal(),
                        p,
                    }
                })
                .collect();
            let range = r + rmax + reach * r;
            for j in 0..sp.len() {
                if j != k && solid[j] && (pos[j] - x0).norm() < range + sp.radius[j] - rmax {
                    obs.push(Obstacle::Sphere {
                        x: pos[j],
                        r: sp.radius[j],
                    });
                }
            }
            // Sub-steps of at most h; contacts within `tol` are active. h shrinks when the
            // rattler stops (pocket found at that resolution) down to 1e-7·r.
            // Gauss–Seidel push-back out of overlaps; the worst remaining gap.
            let resolve = |x: &mut V3| -> f64 {
                let mut worst = 0.0;
                for _ in 0..50 {
                    worst = 0.0;
                    for o in &obs {
                        let (g, n) = o.gap(x, r);
                        if g < 0.0 {
                            *x -= n * g;
                            worst = f64::min(worst, g);
                        }
                    }
                    if worst == 0.0 {
                        break;
                    }
                }
                obs.iter()
                    .map(|o| o.gap(x, r).0)
                    .fold(0.0, f64::min)
                    .min(worst.min(0.0))
            };
            let mut x = x0;
            let g0 = resolve(&mut x);
            if g0 < -1e-9 * r {
                if log::log_enabled!(log::Level::Debug) {
                    let gaps: Vec<f64> = obs
                        .iter()
                        .map(|o| o.gap(&x0, r).0)
                        .filter(|g| *g < 0.0)
                        .collect();
                    log::debug!("settle {k}: overlaps at the start {gaps:?}, after resolve {g0:e}");
                }
                return Err(k);
            }
            let mut h = 0.02 * r;
            let mut done = false;
            for _ in 0..20_000 {
                let tol = 1e-3 * h;
                let normals: Vec<V3> = obs
                    .iter()
                    .map(|o| o.gap(&x, r))
                    .filter(|(g, _)| *g <= tol)
                    .map(|(_, n)| n)
                    .collect();
                let d = cone_projection(&f, &normals);
                let dn = d.norm();
                if dn < 1e-9 {
                    if h < 1e-7 * r {
                        done = true;
                        break;
                    }
                    h *= 0.1;
                    continue;
                }
                let dir = d / dn;
                let mut t = h;
                for o in &obs {
                    let (g, _) = o.gap(&x, r);
                    if g > tol {
                        if let Some(th) = o.hit(&x, r, &dir) {
                            t = t.min(th);
                        }
                    }
                }
                // Sliding on a curved neighbour may overlap another slightly: push back; if that
                // does not resolve it (a gap narrower than the rattler), retry with a shorter step.
                let xold = x;
                x += dir * t;
                if resolve(&mut x) < -1e-9 * r {
                    x = xold;
                    h *= 0.5;
                    if h < 1e-7 * r {
                        done = true;
                        break;
                    }
                    continue;
                }
                if (x - x0).norm() > reach * r {
                    if log::log_enabled!(log::Level::Debug) {
                        log::debug!(
                            "settle {k}: beyond reach, at {:?} from {x0:?}, f {f:?}",
                            x - x0
                        );
                    }
                    return Err(k);
                }
            }
            if !done {
                if log::log_enabled!(log::Level::Debug) {
                    let act: Vec<_> = obs
                        .iter()
                        .map(|o| o.gap(&x, r))
                        .filter(|(g, _)| *g < 1e-3 * r)
                        .collect();
                    log::debug!(
                        "settle {k}: no pocket, moved {:?}, h {h:e}, near {act:?}",
                        x - x0
                    );
                }
                return Err(k);
            }
            moved |= (x - pos[k]).norm() > 1e-9 * r;
            pos[k] = x;
        }
        if !moved {
            break;
        }
    }
    Ok(pos)
}
