//! Explicit DEM solver with YADE's engine order (dem.md §§4–8): contact law on every candidate
//! pair → force sums per body → time step (GlobalStiffnessTimeStepper) → wall control
//! (TriaxialStressController) → leap-frog with non-viscous damping (NewtonIntegrator).
//!
//! Determinism: per-pair work runs in parallel into the pair array; every body sums its pairs
//! in the fixed pair order of a CSR adjacency; reductions (time step, unbalanced force) are
//! minima or sequential sums. Results are bit-identical for any rayon thread count.

use super::contact_law::lanes::{self, LANES};
use super::contact_law::{
    law2, sphere_sphere_geom, sphere_sphere_relvel, wall_sphere_geom, wall_sphere_overlap,
    wall_sphere_relvel, Kin,
};
use super::detect::{adjacency, candidate_keys, merge, Pair};
use super::state::{Contact, DemState, Spheres, Wall, WallControl, N_WALLS};
use super::{DemError, V3};
use rayon::prelude::*;

/// Parameters of the explicit solver. Defaults are the thesis script's (dem.md §13.1) except
/// `max_vel` (YADE default 1; the script sets 10).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExplicitParams {
    /// Non-viscous local damping λ (NewtonIntegrator.damping; dem.md §5).
    pub damping: f64,
    /// GlobalStiffnessTimeStepper.timestepSafetyCoefficient (dem.md §6).
    pub timestep_safety: f64,
    /// Iterations between time-step updates (timeStepUpdateInterval).
    pub dt_interval: u64,
    /// Upper bound of the time step (maxDt).
    pub max_dt: f64,
    /// Use this time step instead of the stiffness-based one.
    pub fixed_dt: Option<f64>,
    /// TriaxialStressController.stressDamping (dem.md §8.3).
    pub stress_damping: f64,
    /// TriaxialStressController.max_vel (m/s; dem.md §8.3).
    pub max_vel: f64,
    /// Iterations between wall-stiffness updates (stiffnessUpdateInterval; every iteration
    /// below 100 as in YADE).
    pub stiffness_interval: u64,
    /// Verlet skin as a fraction of the smallest radius. Default 0.5, the length of YADE's
    /// InsertionSortCollider.verletDist default (−0.5 = 0.5 × the smallest radius). The skin
    /// only sets which pairs are tested: results do not depend on it (pairs are kept in
    /// (id1, id2) order and only real contacts add forces); a larger skin means fewer rebuilds
    /// and more candidates per step (BENCHMARKS.md "Explicit DEM, fused pass").
    pub skin_factor: f64,
    /// Blow-up threshold on the overlap δ / min(r1, r2).
    pub max_overlap: f64,
    /// Candidate pairs from which, with more than one rayon thread, the contact law and the
    /// force sums run as two parallel passes; below it (or on one thread) as one fused
    /// sequential pass. Both give bit-identical results; default [`PAR_MIN_PAIRS`].
    pub par_min_pairs: usize,
}

/// TriaxialStressController internal compaction (dem.md §8.4): every `interval` iterations the
/// radii of all spheres are multiplied by
/// m = 1 + (σ_iso − σ_mean)/σ_iso·(maxMultiplier − 1) (m = maxMultiplier while σ_mean = 0),
/// σ_iso the mean of the goals, σ_mean the mean wall stress; once |σ_iso| ≤ |σ_mean| the
/// maxMultiplier becomes finalMaxMultiplier for good. Walls are held at rest meanwhile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InternalCompaction {
    /// Stress goals per axis (Pa, YADE sign: −1e5 compresses): goal1, goal2, goal3.
    pub goal: [f64; 3],
    /// maxMultiplier (YADE default 1.001); switched to `final_max_multiplier` as above.
    pub max_multiplier: f64,
    /// finalMaxMultiplier (YADE default 1.00001).
    pub final_max_multiplier: f64,
    /// radiusControlInterval (YADE default 10).
    pub interval: u64,
}

impl Default for InternalCompaction {
    fn default() -> Self {
        InternalCompaction {
            goal: [-1e5; 3],
            max_multiplier: 1.001,
            final_max_multiplier: 1.00001,
            interval: 10,
        }
    }
}

impl Default for ExplicitParams {
    fn default() -> Self {
        ExplicitParams {
            damping: 0.4,
            timestep_safety: 0.8,
            dt_interval: 100,
            max_dt: f64::INFINITY,
            fixed_dt: None,
            stress_damping: 0.25,
            max_vel: 1.0,
            stiffness_interval: 10,
            skin_factor: 0.5,
            max_overlap: 0.2,
            par_min_pairs: PAR_MIN_PAIRS,
        }
    }
}

/// YADE's Mathr::Sign: sign(0) = 0 (dem.md §5); sign(NaN) = 0; branch-free.
#[inline]
fn sign(x: f64) -> f64 {
    f64::from(u8::from(x > 0.0)) - f64::from(u8::from(x < 0.0))
}

/// The explicit solver; it owns the state while running ([`Explicit::snapshot`] returns it with
/// its contacts).
pub struct Explicit {
    st: DemState,
    pub params: ExplicitParams,
    pairs: Vec<Pair>,
    adj_start: Vec<u32>,
    adj: Vec<u32>,
    ref_pos: Vec<V3>,
    ref_wall: [f64; N_WALLS],
    skin: f64,
    force: Vec<V3>,
    torque: Vec<V3>,
    wall_force: [V3; N_WALLS],
    wall_stiff: [f64; N_WALLS],
    prev_trans: [f64; N_WALLS],
    dt: f64,
    prev_dt: f64,
    iter: u64,
    time: f64,
    rebuilds: u64,
    /// Radii at the last Verlet rebuild (radius growth shrinks gaps, dem.md §8.4).
    ref_radius: Vec<f64>,
    compaction: Option<InternalCompaction>,
    /// Pendular bridges (thesis eq. 7.7): pair forces evaluated at the current gaps every
    /// iteration (`pendular::bank`), ruptured bridges dropped.
    bridges: Option<crate::pendular::bank::BridgeBank>,
    bridge_buf: Vec<[f64; 3]>,
    center_buf: Vec<[f64; 3]>,
    /// max_k |x_k − x_k(rebuild)|² and max_k (r_k − r_k(rebuild)) as of the last Newton step
    /// or radius growth (the Verlet test without a pass over the spheres); recomputed when
    /// `moved` says the spheres were changed from outside.
    max_disp2: f64,
    max_dr: f64,
    moved: bool,
    /// First pair whose overlap exceeds `max_overlap` (found by the contact-law pass).
    overlap_bad: Option<usize>,
    /// First sphere whose step is a blow-up (found by the Newton pass).
    step_bad: Option<usize>,
    /// The smallest radius (updated by radius growth).
    rmin: f64,
    /// The fused pass's split of `pairs` (indices in pair order): real contacts, and the
    /// wall candidates that are not (the sphere ones: `cand_ss`); `touching` holds this step's candidates that touch. Valid
    /// while `split_valid`; any change of a pair's `real` flag outside the fused pass, or
    /// of the list, clears it.
    real_idx: Vec<u32>,
    cand_idx: Vec<u32>,
    /// The sphere–sphere candidates that are not contacts: (pair index, k1, k2); `cand_idx`
    /// holds the wall–sphere ones. `slots`: scratch of the touching test (only grown).
    cand_ss: Vec<[u32; 3]>,
    slots: Vec<u32>,
    touching: Vec<u32>,
    split_valid: bool,
    /// The fused pass's pairs that can carry a force (real or touching), in pair order, and
    /// the forces f1, T1, T2 of its sphere pairs on their bodies.
    act: Vec<u32>,
    lane_out: Vec<[V3; 3]>,
}

/// Default of [`ExplicitParams::par_min_pairs`] (BENCHMARKS.md "Explicit DEM, fused pass").
pub const PAR_MIN_PAIRS: usize = 40_000;

impl Explicit {
    /// Takes a state (its contacts keep their stiffness and shear history) and prepares the
    /// candidate list, forces of the current configuration and the first time step.
    pub fn new(mut state: DemState, params: ExplicitParams) -> Result<Self, DemError> {
        state.validate()?;
        check_params(&params)?;
        let contacts = std::mem::take(&mut state.contacts);
        let n = state.spheres.len();
        let rmin = min_radius(&state.spheres.radius);
        let skin = if n > 0 {
            params.skin_factor * rmin
        } else {
            0.0
        };
        let mut s = Explicit {
            st: state,
            params,
            pairs: Vec::new(),
            adj_start: Vec::new(),
            adj: Vec::new(),
            ref_pos: Vec::new(),
            ref_wall: [0.0; N_WALLS],
            skin,
            force: vec![V3::zeros(); n],
            torque: vec![V3::zeros(); n],
            wall_force: [V3::zeros(); N_WALLS],
            wall_stiff: [0.0; N_WALLS],
            prev_trans: [0.0; N_WALLS],
            dt: 0.0,
            prev_dt: f64::INFINITY,
            iter: 0,
            time: 0.0,
            rebuilds: 0,
            ref_radius: Vec::new(),
            compaction: None,
            bridges: None,
            bridge_buf: Vec::new(),
            center_buf: Vec::new(),
            max_disp2: 0.0,
            max_dr: 0.0,
            moved: false,
            overlap_bad: None,
            step_bad: None,
            rmin,
            real_idx: Vec::new(),
            cand_idx: Vec::new(),
            cand_ss: Vec::new(),
            slots: Vec::new(),
            touching: Vec::new(),
            split_valid: false,
            act: Vec::new(),
            lane_out: Vec::new(),
        };
        s.rebuild_from(contacts.into_iter());
        s.sum_forces();
        s.dt = match params.fixed_dt {
            Some(dt) => dt,
            None => s.stiffness_dt().unwrap_or_else(|| s.pwave_dt()),
        };
        s.prev_dt = s.dt;
        s.update_wall_stiffness();
        Ok(s)
    }

    /// Current state (walls, spheres, materials); `contacts` is empty — use [`Self::snapshot`].
    pub fn state(&self) -> &DemState {
        &self.st
    }
    /// Mutable spheres (e.g. to block DOFs or set velocities); positions changed by more than
    /// the skin need [`Self::rebuild`].
    pub fn spheres_mut(&mut self) -> &mut Spheres {
        self.moved = true;
        &mut self.st.spheres
    }
    /// The state with its real contacts (sorted by (id1, id2)).
    pub fn snapshot(&self) -> DemState {
        let mut st = self.st.clone();
        st.contacts = self.contacts().copied().collect();
        st
    }
    /// Real contacts in (id1, id2) order.
    pub fn contacts(&self) -> impl Iterator<Item = &Contact> {
        self.pairs.iter().filter(|p| p.real).map(|p| &p.c)
    }
    /// Candidate pairs of the Verlet list (real contacts included).
    pub fn n_candidates(&self) -> usize {
        self.pairs.len()
    }
    pub fn n_contacts(&self) -> usize {
        self.pairs.iter().filter(|p| p.real).count()
    }
    pub fn dt(&self) -> f64 {
        self.dt
    }
    pub fn iter(&self) -> u64 {
        self.iter
    }
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Number of Verlet-list rebuilds so far.
    pub fn rebuilds(&self) -> u64 {
        self.rebuilds
    }
    /// Total force on sphere k (contacts + permanent) of the last step.
    pub fn sphere_force(&self, k: usize) -> V3 {
        self.force[k]
    }
    /// Total force on wall w (contacts + permanent) of the last step.
    pub fn wall_force(&self, w: usize) -> V3 {
        self.wall_force[w]
    }
    /// Wall stress n_w·F_w / A_w (tension > 0; TriaxialStressController.stress, dem.md §8.1).
    pub fn wall_stress(&self, w: usize) -> f64 {
        self.st.walls[w].inward_normal().dot(&self.wall_force[w]) / self.st.wall_area(w)
    }
    pub fn set_wall_control(&mut self, w: usize, control: WallControl) {
        self.st.walls[w].control = control;
        if !matches!(control, WallControl::Stress(_)) {
            self.prev_trans[w] = 0.0;
        }
    }
    /// Replaces the permanent force of sphere k (YADE setPermF, dem.md §9).
    pub fn set_perm_force(&mut self, k: usize, f: V3) {
        self.st.spheres.perm_force[k] = f;
    }
    /// Replaces the permanent force of wall w.
    /// Liquid bridges acting from the next iteration on (None: none). Their forces are added
    /// to the sphere forces after the contact forces, at the current gaps; bridges beyond
    /// their rupture distance are removed from the bank.
    pub fn set_bridges(&mut self, bank: Option<crate::pendular::bank::BridgeBank>) {
        self.bridges = bank;
    }

    /// The live bridges.
    pub fn bridges(&self) -> Option<&crate::pendular::bank::BridgeBank> {
        self.bridges.as_ref()
    }

    /// Adds the bridge forces to `force` (eq. 7.7; bank order, deterministic).
    fn add_bridge_forces(&mut self) {
        let Some(bank) = self.bridges.as_mut() else {
            return;
        };
        let n = self.st.spheres.len();
        self.center_buf.clear();
        self.center_buf
            .extend(self.st.spheres.pos.iter().map(|p| [p.x, p.y, p.z]));
        self.bridge_buf.clear();
        self.bridge_buf.resize(n, [0.0; 3]);
        // A non-finite gap means non-finite positions, which check_blowup reports.
        if bank.step(&self.center_buf, &mut self.bridge_buf).is_ok() {
            for (f, b) in self.force.iter_mut().zip(&self.bridge_buf) {
                *f += V3::new(b[0], b[1], b[2]);
            }
        }
    }

    pub fn set_wall_perm_force(&mut self, w: usize, f: V3) {
        self.st.walls[w].perm_force = f;
    }
    /// YADE setContactFriction (dem.md §3): material and every existing contact.
    pub fn set_friction(&mut self, friction_deg: f64) {
        self.st.sphere_mat.friction_deg = friction_deg;
        let ts = friction_deg.to_radians().tan();
        let tw = friction_deg
            .min(self.st.wall_mat.friction_deg)
            .to_radians()
            .tan();
        for p in self.pairs.iter_mut().filter(|p| p.real) {
            p.c.tan_phi = if (p.c.id1 as usize) < N_WALLS { tw } else { ts };
        }
    }

    /// Switches YADE's internal compaction (radius growth, dem.md §8.4) on or off. While on,
    /// every wall is held at rest (TriaxialStressController with internalCompaction=True).
    pub fn set_internal_compaction(&mut self, c: Option<InternalCompaction>) {
        self.compaction = c;
        if c.is_some() {
            self.prev_trans = [0.0; N_WALLS];
        }
    }
    /// The internal-compaction settings (its maxMultiplier as switched so far).
    pub fn internal_compaction(&self) -> Option<InternalCompaction> {
        self.compaction
    }
    /// TriaxialStressController.meanStress (dem.md §8.1): mean of the six wall stresses
    /// n_w·F_w/A_w (tension > 0) of the last step.
    pub fn mean_stress(&self) -> f64 {
        let mut s = 0.0;
        for w in 0..N_WALLS {
            s += self.wall_stress(w);
        }
        s / N_WALLS as f64
    }
    /// Shop::growParticles (dem.md §8.4): r ← m·r, mass ← m³·mass, inertia ← m⁵·inertia for
    /// every sphere, and the law's [`super::contact_law::ContactLaw::grow`] on every real
    /// contact (linear: kn, ks ← m·kn, m·ks, kn ∝ R, thesis eq. 3.28; Hertz–Mindlin: kno, kso
    /// kept);
    /// shear forces are kept.
    pub fn grow_particles(&mut self, m: f64) {
        let sp = &mut self.st.spheres;
        let (m3, m5) = (m * m * m, m * m * m * m * m);
        for k in 0..sp.len() {
            sp.radius[k] *= m;
            sp.mass[k] *= m3;
            sp.inertia[k] *= m5;
        }
        let law = self.st.law;
        for p in self.pairs.iter_mut().filter(|p| p.real) {
            law.grow(&mut p.c, m);
        }
        self.max_dr = max_growth(&self.st.spheres.radius, &self.ref_radius);
        self.rmin = min_radius(&self.st.spheres.radius);
    }

    /// One radius-control event of the internal compaction (dem.md §8.4).
    fn compaction_event(&mut self) {
        let Some(mut c) = self.compaction else {
            return;
        };
        let sigma_iso = (c.goal[0] + c.goal[1] + c.goal[2]) / 3.0;
        let mean = self.mean_stress();
        if sigma_iso.abs() <= mean.abs() {
            c.max_multiplier = c.final_max_multiplier;
        }
        let m = if mean == 0.0 {
            c.max_multiplier
        } else {
            1.0 + (sigma_iso - mean) / sigma_iso * (c.max_multiplier - 1.0)
        };
        self.compaction = Some(c);
        self.grow_particles(m);
    }

    /// Rebuilds the Verlet list (keeps every real contact).
    pub fn rebuild(&mut self) {
        let real: Vec<Contact> = self.contacts().copied().collect();
        self.rebuild_from(real.into_iter());
    }

    fn rebuild_from(&mut self, real: impl Iterator<Item = Contact>) {
        let keys = candidate_keys(&self.st.walls, &self.st.spheres, self.skin);
        self.pairs = merge(&keys, real);
        let (s, l) = adjacency(&self.pairs, self.st.spheres.len() + N_WALLS);
        self.adj_start = s;
        self.adj = l;
        self.ref_pos = self.st.spheres.pos.clone();
        self.ref_radius = self.st.spheres.radius.clone();
        (self.max_disp2, self.max_dr, self.moved) = (0.0, 0.0, false);
        self.split_valid = false;
        for w in 0..N_WALLS {
            self.ref_wall[w] = self.st.walls[w].pos;
        }
        self.rebuilds += 1;
    }

    /// Verlet test 2·max|Δx| + max|Δwall| + 2·max Δr > skin since the last rebuild.
    fn needs_rebuild(&mut self) -> bool {
        if self.moved {
            self.max_disp2 = max_disp2(&self.st.spheres.pos, &self.ref_pos);
            self.max_dr = max_growth(&self.st.spheres.radius, &self.ref_radius);
            self.rmin = min_radius(&self.st.spheres.radius);
            self.moved = false;
        }
        let ds = self.max_disp2.sqrt();
        let dw = (0..N_WALLS)
            .map(|w| (self.st.walls[w].pos - self.ref_wall[w]).abs())
            .fold(0.0, f64::max);
        2.0 * ds + dw + 2.0 * self.max_dr > self.skin
    }

    /// Runs `n` iterations.
    pub fn run(&mut self, n: u64) -> Result<(), DemError> {
        for _ in 0..n {
            self.step()?;
        }
        Ok(())
    }

    /// Runs chunks of `chunk` iterations until the unbalanced force is below `unb_tol` (YADE's
    /// "O.run(1000) until unbalancedForce() < 0.01", dem.md §7) or `max_iter` is reached.
    /// Returns the iterations run.
    pub fn relax(&mut self, unb_tol: f64, chunk: u64, max_iter: u64) -> Result<u64, DemError> {
        let mut done = 0;
        while done < max_iter {
            let n = chunk.min(max_iter - done);
            self.run(n)?;
            done += n;
            if self.unbalanced_force() < unb_tol {
                break;
            }
        }
        Ok(done)
    }

    /// One DEM iteration in YADE's engine order.
    pub fn step(&mut self) -> Result<(), DemError> {
        if self.needs_rebuild() {
            self.rebuild();
        }
        if rayon::current_num_threads() <= 1 || self.pairs.len() < self.params.par_min_pairs {
            self.fused_forces();
        } else {
            self.contact_law();
            self.sum_forces();
        }
        self.add_bridge_forces();
        if self.params.fixed_dt.is_none()
            && (self.iter.is_multiple_of(self.params.dt_interval.max(1)) || self.iter < 2)
        {
            // dt = min(dt_b, maxDt, 1.05·dt_prev); kept when no body has a loaded contact.
            if let Some(dt) = self.stiffness_dt() {
                self.dt = dt.min(self.params.max_dt).min(1.05 * self.prev_dt);
                self.prev_dt = self.dt;
            }
        }
        if self
            .iter
            .is_multiple_of(self.params.stiffness_interval.max(1))
            || self.iter < 100
        {
            self.update_wall_stiffness();
        }
        if let Some(c) = self.compaction {
            if self.iter.is_multiple_of(c.interval.max(1)) {
                self.compaction_event();
            }
        }
        self.control_walls();
        self.newton();
        self.iter += 1;
        self.time += self.dt;
        self.check_blowup()
    }

    /// Contact law on every candidate pair (parallel, each pair independent); records the
    /// first pair beyond `max_overlap`.
    fn contact_law(&mut self) {
        let dt = self.dt;
        let st = &self.st;
        let lim = self.params.max_overlap;
        let bad = self
            .pairs
            .par_iter_mut()
            .enumerate()
            .map(|(i, p)| {
                pair_law(p, st, dt);
                if overlap_beyond(p, &st.spheres, lim) {
                    i
                } else {
                    usize::MAX
                }
            })
            .min()
            .unwrap_or(usize::MAX);
        self.overlap_bad = (bad != usize::MAX).then_some(bad);
        self.split_valid = false;
    }

    /// The contact law and the force sums, sequential. The candidates that are not contacts
    /// are tested first (the creation test of the contact law); the real contacts and the
    /// candidates that touch — the pairs that can carry a force — are merged in pair order
    /// (two lists: a branch on `real` inside one mixed loop mispredicts about half the
    /// time). The law runs on them two pairs at a time in SSE2 lanes (bit-identical to
    /// [`pair_law`], `contact_law::lanes`) and stores each pair's body forces; a second loop
    /// adds those in pair order, the order and operations of [`Self::sum_forces`], so the
    /// result is the same to the bit.
    fn fused_forces(&mut self) {
        let dt = self.dt;
        let lim = self.params.max_overlap;
        let lim_rmin = lim * self.rmin;
        if !self.split_valid {
            self.real_idx.clear();
            self.cand_idx.clear();
            self.cand_ss.clear();
            for (i, p) in self.pairs.iter().enumerate() {
                let (i1, i2) = (p.c.id1, p.c.id2);
                if p.real {
                    self.real_idx.push(i as u32);
                } else if (i1 as usize) < N_WALLS {
                    self.cand_idx.push(i as u32);
                } else {
                    let w = N_WALLS as u32;
                    self.cand_ss.push([i as u32, i1 - w, i2 - w]);
                }
            }
            self.split_valid = true;
        }
        let st = &self.st;
        let sp = &st.spheres;
        let pairs = &mut self.pairs;
        self.touching.clear();
        for &i in &self.cand_idx {
            if touches(&pairs[i as usize], &st.walls, sp) {
                self.touching.push(i);
            }
        }
        // Sphere candidates (after the wall ones in pair order): δ ≥ 0 without a square root,
        // as `touches`, appended without a branch (a slot is written, kept if touching).
        {
            let b = Bodies::new(sp);
            if self.slots.len() < self.cand_ss.len() {
                self.slots.resize(self.cand_ss.len(), 0);
            }
            let slots = &mut self.slots[..];
            let mut m = 0;
            for &[i, k1, k2] in &self.cand_ss {
                let (k1, k2) = (k1 as usize, k2 as usize);
                let reach = b.radius[k1] + b.radius[k2];
                #[allow(clippy::neg_cmp_op_on_partial_ord)]
                let touch = !((b.pos[k2] - b.pos[k1]).norm_squared() > reach * reach);
                slots[m] = i;
                m += usize::from(touch);
            }
            self.touching.extend_from_slice(&slots[..m]);
        }
        // The pairs that can carry a force: the real contacts and the touching candidates,
        // merged in pair order (wall pairs first: pairs are sorted by (id1, id2)).
        let act = &mut self.act;
        act.clear();
        {
            let (real, touching) = (&self.real_idx, &self.touching);
            let (mut a, mut b) = (0, 0);
            loop {
                let i = match (real.get(a), touching.get(b)) {
                    (Some(&x), Some(&y)) if x < y => {
                        a += 1;
                        x
                    }
                    (_, Some(&y)) => {
                        b += 1;
                        y
                    }
                    (Some(&x), None) => {
                        a += 1;
                        x
                    }
                    (None, None) => break,
                };
                act.push(i);
            }
        }
        let n_wall = act.partition_point(|&i| (pairs[i as usize].c.id1 as usize) < N_WALLS);
        // The contact law of every such pair (each pair on its own, so in any order):
        // `LANES` pairs at a time (bit-identical to one by one, see `contact_law::lanes`),
        // the odd one with `pair_law`; each pair's forces on its bodies go to `out`.
        // Stiffnesses of the new contacts first (as pair_law does before the geometry; they
        // depend on the radii only): keeps the call to tan out of the lanes.
        for &i in &self.touching {
            create(&mut pairs[i as usize], st);
        }
        // Only grown: the entries of pairs that are not real after the law are not read.
        if self.lane_out.len() < act.len() {
            self.lane_out.resize(act.len(), [V3::zeros(); 3]);
        }
        let (out_w, out) = self.lane_out[..act.len()].split_at_mut(n_wall);
        let bodies = Bodies::new(sp);
        // Wall pairs: [f1, Fn + Fs, torque on the sphere].
        // A law without lanes: every pair on the scalar path (one chunk longer than any list,
        // so that all pairs are the remainder).
        let lanes = if st.law.has_lanes() {
            LANES
        } else {
            usize::MAX
        };
        let mut chunks = act[..n_wall].chunks_exact(lanes);
        let mut outs = out_w.chunks_exact_mut(lanes);
        for (c, o) in (&mut chunks).zip(&mut outs) {
            lane_wall(c, o, pairs, &bodies, &st.walls, dt);
        }
        for (&i, o) in chunks.remainder().iter().zip(outs.into_remainder()) {
            let p = &mut pairs[i as usize];
            pair_law(p, st, dt);
            if p.real {
                let fnfs = p.c.fn_ + p.c.fs;
                let f1 = -fnfs;
                let nf = p.c.normal.cross(&f1);
                let k2 = p.c.id2 as usize - N_WALLS;
                *o = [f1, fnfs, nf * (sp.radius[k2] - 0.5 * p.c.delta)];
            }
        }
        // Sphere pairs: [f1, torque on body 1, torque on body 2].
        let ss = &act[n_wall..];
        let mut chunks = ss.chunks_exact(lanes);
        let mut outs = out.chunks_exact_mut(lanes);
        for (c, o) in (&mut chunks).zip(&mut outs) {
            lane_law(c, o, pairs, &bodies, dt);
        }
        for (&i, o) in chunks.remainder().iter().zip(outs.into_remainder()) {
            let p = &mut pairs[i as usize];
            pair_law(p, st, dt);
            if p.real {
                let f1 = -(p.c.fn_ + p.c.fs);
                let nf = p.c.normal.cross(&f1);
                let (k1, k2) = (p.c.id1 as usize - N_WALLS, p.c.id2 as usize - N_WALLS);
                *o = [
                    f1,
                    nf * (sp.radius[k1] - 0.5 * p.c.delta),
                    nf * (sp.radius[k2] - 0.5 * p.c.delta),
                ];
            }
        }
        // The force sums, in pair order: the order and operations of `sum_forces`.
        let (force, torque, wall_force) = (&mut self.force, &mut self.torque, &mut self.wall_force);
        force.iter_mut().for_each(|f| *f = V3::zeros());
        torque.iter_mut().for_each(|t| *t = V3::zeros());
        *wall_force = [V3::zeros(); N_WALLS];
        let mut bad = None;
        let mut changed = !self.touching.is_empty();
        for (&i, o) in act[..n_wall].iter().zip(out_w.iter()) {
            let p = &pairs[i as usize];
            if !p.real {
                changed = true;
                continue;
            }
            // δ > lim·min(r1, r2) needs δ > lim·r_min: one comparison for almost every pair.
            if p.c.delta > lim_rmin && bad.is_none() && overlap_beyond(p, sp, lim) {
                bad = Some(i as usize);
            }
            // As in sum_forces: −(Fn + Fs) on the wall, f1 = −(Fn + Fs) the other way on
            // the sphere, T = (r − δ/2)·n × f1 (computed by the law pass).
            let k2 = p.c.id2 as usize - N_WALLS;
            wall_force[p.c.id1 as usize] -= o[1];
            force[k2] -= o[0];
            torque[k2] += o[2];
        }
        let n = force.len();
        let (force, torque) = (&mut force[..n], &mut torque[..n]);
        for (&i, o) in ss.iter().zip(out.iter()) {
            let p = &pairs[i as usize];
            if !p.real {
                changed = true;
                continue;
            }
            if p.c.delta > lim_rmin && bad.is_none() && overlap_beyond(p, sp, lim) {
                bad = Some(i as usize);
            }
            let (k1, k2) = (p.c.id1 as usize - N_WALLS, p.c.id2 as usize - N_WALLS);
            force[k1] += o[0];
            torque[k1] += o[1];
            force[k2] -= o[0];
            torque[k2] += o[2];
        }
        for (f, pf) in force.iter_mut().zip(&sp.perm_force) {
            *f += pf;
        }
        for (f, wall) in wall_force.iter_mut().zip(&st.walls) {
            *f += wall.perm_force;
        }
        self.overlap_bad = bad;
        if changed {
            self.split_valid = false;
        }
    }

    /// Force and torque per body, summed in pair order (deterministic).
    fn sum_forces(&mut self) {
        let pairs = &self.pairs;
        let (start, adj) = (&self.adj_start, &self.adj);
        let sp = &self.st.spheres;
        self.force
            .par_iter_mut()
            .zip(self.torque.par_iter_mut())
            .enumerate()
            .for_each(|(k, (f, t))| {
                let b = k + N_WALLS;
                let mut fs = V3::zeros();
                let mut ts = V3::zeros();
                let r = sp.radius[k];
                for &i in &adj[start[b] as usize..start[b + 1] as usize] {
                    let p = &pairs[i as usize];
                    if !p.real {
                        continue;
                    }
                    // f1 = −(Fn + Fs) on body 1, −f1 on body 2; T = (r − δ/2)·n × f1 on both
                    // (dem.md §4 item 6).
                    let f1 = -(p.c.fn_ + p.c.fs);
                    if p.c.id2 as usize == b {
                        fs -= f1;
                    } else {
                        fs += f1;
                    }
                    ts += p.c.normal.cross(&f1) * (r - 0.5 * p.c.delta);
                }
                *f = fs + sp.perm_force[k];
                *t = ts;
            });
        for w in 0..N_WALLS {
            let mut f = V3::zeros();
            for &i in &adj[start[w] as usize..start[w + 1] as usize] {
                let p = &pairs[i as usize];
                if p.real {
                    f -= p.c.fn_ + p.c.fs;
                }
            }
            self.wall_force[w] = f + self.st.walls[w].perm_force;
        }
    }

    /// GlobalStiffnessTimeStepper (dem.md §6): per sphere over contacts with Fn ≠ 0, with
    /// the tangent stiffnesses kn, ks of the law (hertz-mindlin.md §4),
    /// K_t,i = Σ (kn − ks)·n_i² + ks, K_r,i = Σ ks·(n_j² + n_k²)·r², then
    /// dt = 1.41044·safety·sqrt(min(m / max_i K_t,i, min_i I / K_r,i)) over spheres.
    /// `None` when no sphere has a loaded contact.
    fn stiffness_dt(&self) -> Option<f64> {
        let pairs = &self.pairs;
        let (start, adj) = (&self.adj_start, &self.adj);
        let sp = &self.st.spheres;
        let safety = self.params.timestep_safety;
        let law = self.st.law;
        let best = (0..sp.len())
            .into_par_iter()
            .map(|k| {
                let b = k + N_WALLS;
                let r = sp.radius[k];
                let mut kt = V3::zeros();
                let mut kr = V3::zeros();
                let mut any = false;
                for &i in &adj[start[b] as usize..start[b + 1] as usize] {
                    let p = &pairs[i as usize];
                    if !p.real || p.c.fn_.norm_squared() == 0.0 {
                        continue;
                    }
                    any = true;
                    // The law's tangent stiffnesses (YADE stores them in kn, ks each step).
                    let (kn, ks) = law.tangent(&p.c);
                    let n2 = p.c.normal.component_mul(&p.c.normal);
                    kt += n2 * (kn - ks) + V3::repeat(ks);
                    kr += V3::new(n2.y + n2.z, n2.x + n2.z, n2.x + n2.y) * (ks * r * r);
                }
                if !any {
                    return f64::INFINITY;
                }
                let mut t2 = sp.mass[k] / kt.max();
                for i in 0..3 {
                    if kr[i] != 0.0 {
                        t2 = t2.min(sp.inertia[k] / kr[i]);
                    }
                }
                1.41044 * safety * t2.sqrt()
            })
            .reduce(|| f64::INFINITY, f64::min);
        best.is_finite().then_some(best)
    }

    /// 0.8 × the P-wave time step min r/sqrt(E/ρ) (YADE defaultDt), used before any contact.
    fn pwave_dt(&self) -> f64 {
        let c = (self.st.sphere_mat.young / self.st.sphere_mat.density.max(1e-300)).sqrt();
        let rmin = min_radius(&self.st.spheres.radius);
        if rmin.is_finite() {
            0.8 * rmin / c
        } else {
            1.0
        }
    }

    /// Wall stiffness K_w = Σ kn over the wall's contacts with Fn ≠ 0 (dem.md §8.2), kn the
    /// law's tangent normal stiffness.
    fn update_wall_stiffness(&mut self) {
        let law = self.st.law;
        for w in 0..N_WALLS {
            let mut k = 0.0;
            for &i in &self.adj[self.adj_start[w] as usize..self.adj_start[w + 1] as usize] {
                let p = &self.pairs[i as usize];
                if p.real && p.c.fn_.norm_squared() != 0.0 {
                    k += law.tangent(&p.c).0;
                }
            }
            self.wall_stiff[w] = k;
        }
    }

    /// Wall velocities (TriaxialStressController, dem.md §8.3): the stress servo
    /// s = n·(F − R), R = σ_goal·A·n; s ← sign(s)·min(|s|/K_w, vmax·dt);
    /// prevTrans ← (1 − stressDamping)·s + 0.8·prevTrans; v = prevTrans/dt along n,
    /// vmax = 3·L_axis/(Lx + Ly + Lz)·max_vel.
    fn control_walls(&mut self) {
        let size = self.st.box_size();
        let dt = self.dt;
        for w in 0..N_WALLS {
            let wall = self.st.walls[w];
            let vel = match wall.control {
                _ if self.compaction.is_some() => 0.0,
                WallControl::Fixed => 0.0,
                WallControl::Velocity(v) => v,
                WallControl::Stress(goal) => {
                    let n = wall.inward_normal();
                    let r = n * (goal * self.st.wall_area(w));
                    let vmax =
                        3.0 * size[wall.axis] / (size.x + size.y + size.z) * self.params.max_vel;
                    let mut s = n.dot(&(self.wall_force[w] - r));
                    if s != 0.0 {
                        s = if self.wall_stiff[w] != 0.0 {
                            sign(s) * (s.abs() / self.wall_stiff[w]).min(vmax * dt)
                        } else {
                            sign(s) * vmax * dt
                        };
                    }
                    self.prev_trans[w] =
                        (1.0 - self.params.stress_damping) * s + 0.8 * self.prev_trans[w];
                    self.prev_trans[w] * n[wall.axis] / dt
                }
            };
            self.st.walls[w].vel = vel;
        }
    }

    /// Leap-frog with non-viscous damping (dem.md §5, thesis eqs. 3.23–3.24):
    /// a_i ← a_i·(1 − λ·sign(a_i·(v_i + a_i·dt/2))), v ← v + a·dt, x ← x + v·dt; same for
    /// rotations with ε = T/I. Walls move by v·dt. The same pass gives the largest squared
    /// displacement since the last rebuild (the Verlet test) and the first sphere whose step
    /// is a blow-up (|v|·dt > r/2 or a non-finite position).
    fn newton(&mut self) {
        let dt = self.dt;
        let lam = self.params.damping;
        // 1 − λ·sign(s) for s > 0, s < 0 and otherwise (0 or NaN), each exactly as that
        // product rounds: λ·(±1) and λ·0 are exact.
        let (f_pos, f_neg) = (1.0 - lam, 1.0 + lam);
        // Looked up without a branch (the sign is data-dependent and a branch mispredicts
        // about half the time): index 1 for s > 0, 2 for s < 0, 0 otherwise.
        let table = [1.0, f_pos, f_neg, 1.0];
        let damp = |s: f64| table[(usize::from(s > 0.0) | usize::from(s < 0.0) << 1) & 3];
        // (0.5·dt)·a as the left-to-right product 0.5 * dt * a rounds.
        let hdt = 0.5 * dt;
        let sp = &mut self.st.spheres;
        // All arrays cut to one length: one bounds check per sphere.
        let n = sp.pos.len();
        let (force, torque) = (&self.force[..n], &self.torque[..n]);
        let (mass, inertia) = (&sp.mass[..n], &sp.inertia[..n]);
        let (blocked, radius) = (&sp.blocked[..n], &sp.radius[..n]);
        let ref_pos = &self.ref_pos;
        let one = |k: usize, x: &mut V3, v: &mut V3, w: &mut V3| -> (f64, usize) {
            let bl = blocked[k];
            let mut a = force[k] / mass[k];
            let mut e = torque[k] / inertia[k];
            if bl != 0 {
                for i in 0..3 {
                    if bl & (1 << i) != 0 {
                        a[i] = 0.0;
                    }
                    if bl & (1 << (3 + i)) != 0 {
                        e[i] = 0.0;
                    }
                }
            }
            for i in 0..3 {
                a[i] *= damp(a[i] * (v[i] + hdt * a[i]));
                e[i] *= damp(e[i] * (w[i] + hdt * e[i]));
            }
            *v += a * dt;
            *x += *v * dt;
            *w += e * dt;
            // |v|·dt > r/2 without a square root, NaN counting as bad; a non-finite position
            // makes c − c NaN (it is +0 for finite c).
            let step2 = v.norm_squared() * dt * dt;
            #[allow(clippy::eq_op)] // c − c on purpose: NaN exactly when c is not finite
            let fin = (x.x - x.x) + (x.y - x.y) + (x.z - x.z);
            #[allow(clippy::neg_cmp_op_on_partial_ord)]
            let bad = !(step2 <= 0.25 * radius[k] * radius[k]) || fin.is_nan();
            let d2 = ref_pos.get(k).map_or(0.0, |r| (*x - r).norm_squared());
            (d2, if bad { k } else { usize::MAX })
        };
        // `one` on LANES spheres k, k+1, … without blocked DOFs, each lane the same IEEE
        // operations in the same order (contact_law::lanes): the damping factor is picked
        // by masks instead of the table, with the same three values.
        let two = |k: usize, x: &mut [V3], v: &mut [V3], w: &mut [V3]| {
            use lanes::{L, V};
            let (mut a, mut e, mut xv, mut vv, mut wv, mut rp) =
                (V::ZERO, V::ZERO, V::ZERO, V::ZERO, V::ZERO, V::ZERO);
            let (mut m, mut inr, mut r) = (L::splat(0.0), L::splat(0.0), L::splat(0.0));
            for j in 0..LANES {
                a.set(j, &force[k + j]);
                e.set(j, &torque[k + j]);
                m.set_lane(j, mass[k + j]);
                inr.set_lane(j, inertia[k + j]);
                r.set_lane(j, radius[k + j]);
                xv.set(j, &x[j]);
                vv.set(j, &v[j]);
                wv.set(j, &w[j]);
                rp.set(j, &ref_pos[k + j]);
            }
            let (zero, one_l) = (L::splat(0.0), L::splat(1.0));
            let (fp, fm, h, d) = (
                L::splat(f_pos),
                L::splat(f_neg),
                L::splat(hdt),
                L::splat(dt),
            );
            let damp = |a: L, v: L| {
                let s = a * (v + h * a);
                a * L::select(s.gt(zero), fp, L::select(s.lt(zero), fm, one_l))
            };
            let a = a.div(m);
            let e = e.div(inr);
            let a = V {
                x: damp(a.x, vv.x),
                y: damp(a.y, vv.y),
                z: damp(a.z, vv.z),
            };
            let e = V {
                x: damp(e.x, wv.x),
                y: damp(e.y, wv.y),
                z: damp(e.z, wv.z),
            };
            let vv = vv + a.scale(d);
            let xv = xv + vv.scale(d);
            let wv = wv + e.scale(d);
            let step2 = vv.dot(&vv) * d * d;
            #[allow(clippy::eq_op)] // as in `one`
            let fin = (xv.x - xv.x) + (xv.y - xv.y) + (xv.z - xv.z);
            let lim = L::splat(0.25) * r * r;
            let dx = xv - rp;
            let d2 = dx.dot(&dx);
            let mut bad = [false; LANES];
            for j in 0..LANES {
                x[j] = xv.get(j);
                v[j] = vv.get(j);
                w[j] = wv.get(j);
                #[allow(clippy::neg_cmp_op_on_partial_ord)]
                let b = !(step2.lane(j) <= lim.lane(j)) || fin.lane(j).is_nan();
                bad[j] = b;
            }
            (std::array::from_fn::<f64, LANES, _>(|j| d2.lane(j)), bad)
        };
        let fold = |a: (f64, usize), b: (f64, usize)| (a.0.max(b.0), a.1.min(b.1));
        let (d2, bad) =
            if rayon::current_num_threads() <= 1 || sp.len() * 8 < self.params.par_min_pairs {
                let mut acc = (0.0, usize::MAX);
                let (pos, vel, angvel) = (&mut sp.pos[..n], &mut sp.vel[..n], &mut sp.angvel[..n]);
                let mut k = 0;
                if ref_pos.len() == n {
                    // Two spheres at a time in SSE2 lanes when neither has a blocked DOF.
                    while k + LANES <= n {
                        let (x, v, w) = (
                            &mut pos[k..k + LANES],
                            &mut vel[k..k + LANES],
                            &mut angvel[k..k + LANES],
                        );
                        if blocked[k..k + LANES].iter().all(|&b| b == 0) {
                            let (d2, bad) = two(k, x, v, w);
                            for j in 0..LANES {
                                acc = fold(acc, (d2[j], if bad[j] { k + j } else { usize::MAX }));
                            }
                        } else {
                            for j in 0..LANES {
                                acc = fold(acc, one(k + j, &mut x[j], &mut v[j], &mut w[j]));
                            }
                        }
                        k += LANES;
                    }
                }
                while k < n {
                    acc = fold(acc, one(k, &mut pos[k], &mut vel[k], &mut angvel[k]));
                    k += 1;
                }
                acc
            } else {
                sp.pos
                    .par_iter_mut()
                    .zip(sp.vel.par_iter_mut())
                    .zip(sp.angvel.par_iter_mut())
                    .enumerate()
                    .map(|(k, ((x, v), w))| one(k, x, v, w))
                    .reduce(|| (0.0, usize::MAX), fold)
            };
        self.max_disp2 = d2;
        self.step_bad = (bad != usize::MAX).then_some(bad);
        for wall in &mut self.st.walls {
            wall.pos += wall.vel * dt;
        }
    }

    fn check_blowup(&self) -> Result<(), DemError> {
        let sp = &self.st.spheres;
        let hint = "the time step is too large for the contact stiffness, or the load is \
                    beyond what the contacts carry (stiffer `young` or smaller forces)";
        if let Some(k) = self.step_bad {
            let step = sp.vel[k].norm() * self.dt;
            return Err(DemError::BlowUp {
                iter: self.iter,
                what: format!(
                    "sphere {k} (body {}) moved {step:.3e} m in one step (radius {:.3e})",
                    k + N_WALLS,
                    sp.radius[k]
                ),
                parameter: "timestep_safety",
                value: self.params.timestep_safety,
                hint,
            });
        }
        if let Some(i) = self.overlap_bad {
            let p = &self.pairs[i];
            return Err(DemError::BlowUp {
                iter: self.iter,
                what: format!(
                    "overlap of bodies {} and {} is {:.3} of the smaller radius (limit \
                     max_overlap = {})",
                    p.c.id1,
                    p.c.id2,
                    p.c.delta / smaller_radius(p, sp),
                    self.params.max_overlap
                ),
                parameter: "timestep_safety",
                value: self.params.timestep_safety,
                hint,
            });
        }
        Ok(())
    }

    /// YADE's unbalanced force (dem.md §7): mean |F| over spheres / mean |Fn + Fs| over real
    /// contacts (wall contacts included). 0 without contacts.
    pub fn unbalanced_force(&self) -> f64 {
        let n = self.force.len();
        let mut num = 0.0;
        for f in &self.force {
            num += f.norm();
        }
        let mut den = 0.0;
        let mut m = 0usize;
        for p in self.pairs.iter().filter(|p| p.real) {
            den += (p.c.fn_ + p.c.fs).norm();
            m += 1;
        }
        if n == 0 || m == 0 || den == 0.0 {
            return 0.0;
        }
        (num / n as f64) / (den / m as f64)
    }

    /// Kinetic energy Σ ½m|v|² + ½I|ω|² at the half-step velocities.
    pub fn kinetic_energy(&self) -> f64 {
        let sp = &self.st.spheres;
        let mut e = 0.0;
        for k in 0..sp.len() {
            e += 0.5 * sp.mass[k] * sp.vel[k].norm_squared()
                + 0.5 * sp.inertia[k] * sp.angvel[k].norm_squared();
        }
        e
    }

    /// Elastic energy of the contacts Σ ∫Fn dδ + ½|Fs|²/ks (linear: ½kn·δ² + ½|Fs|²/ks; ks
    /// the law's tangent) at the last force evaluation.
    pub fn elastic_energy(&self) -> f64 {
        let law = self.st.law;
        let mut e = 0.0;
        for c in self.contacts() {
            e += law.normal_energy(c);
            let ks = law.tangent(c).1;
            if ks > 0.0 {
                e += 0.5 * c.fs.norm_squared() / ks;
            }
        }
        e
    }
}

fn check_params(p: &ExplicitParams) -> Result<(), DemError> {
    let bad = |field: &str, value: f64, reason: &str| DemError::Invalid {
        field: format!("explicit.{field}"),
        value: value.to_string(),
        reason: reason.into(),
    };
    if !(0.0..1.0).contains(&p.damping) {
        return Err(bad("damping", p.damping, "must be in [0, 1)"));
    }
    if !(p.timestep_safety > 0.0 && p.timestep_safety <= 1.0) {
        return Err(bad(
            "timestep_safety",
            p.timestep_safety,
            "must be in (0, 1]",
        ));
    }
    if let Some(dt) = p.fixed_dt {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(bad("fixed_dt", dt, "must be finite and > 0"));
        }
    }
    if p.max_dt.is_nan() || p.max_dt <= 0.0 {
        return Err(bad("max_dt", p.max_dt, "must be > 0"));
    }
    if !(p.max_vel.is_finite() && p.max_vel > 0.0) {
        return Err(bad("max_vel", p.max_vel, "must be finite and > 0"));
    }
    if !(0.0..=1.0).contains(&p.stress_damping) {
        return Err(bad("stress_damping", p.stress_damping, "must be in [0, 1]"));
    }
    if !(p.skin_factor.is_finite() && p.skin_factor > 0.0) {
        return Err(bad("skin_factor", p.skin_factor, "must be finite and > 0"));
    }
    if p.max_overlap.is_nan() || p.max_overlap <= 0.0 {
        return Err(bad("max_overlap", p.max_overlap, "must be > 0"));
    }
    Ok(())
}

/// max_k |a_k − b_k|² (0 for none).
fn max_disp2(a: &[V3], b: &[V3]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(a, b)| (a - b).norm_squared())
        .fold(0.0, f64::max)
}

/// The smallest radius (∞ for none).
fn min_radius(r: &[f64]) -> f64 {
    r.iter().cloned().fold(f64::INFINITY, f64::min)
}

/// max_k (a_k − b_k), at least 0.
fn max_growth(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(a, b)| a - b).fold(0.0, f64::max)
}

/// The smaller radius of a pair (a wall counts as infinite).
fn smaller_radius(p: &Pair, sp: &Spheres) -> f64 {
    let r1 = if (p.c.id1 as usize) < N_WALLS {
        f64::INFINITY
    } else {
        sp.radius[p.c.id1 as usize - N_WALLS]
    };
    r1.min(sp.radius[p.c.id2 as usize - N_WALLS])
}

/// A real pair whose overlap exceeds `lim` × the smaller radius (the blow-up test).
fn overlap_beyond(p: &Pair, sp: &Spheres, lim: f64) -> bool {
    p.real && p.c.delta > lim * smaller_radius(p, sp)
}

/// The creation test of a candidate that is not a contact: the wall overlap r − dist, or
/// δ = r1 + r2 − |x2 − x1| (without a square root), is not negative. A NaN position counts
/// as touching, so that the contact law sees it and the blow-up test reports it.
#[inline]
fn touches(p: &Pair, walls: &[Wall; N_WALLS], sp: &Spheres) -> bool {
    let (i1, k2) = (p.c.id1 as usize, p.c.id2 as usize - N_WALLS);
    let (x2, r2) = (&sp.pos[k2], sp.radius[k2]);
    if i1 < N_WALLS {
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        let t = !(wall_sphere_overlap(&walls[i1], x2, r2) < 0.0);
        t
    } else {
        let k1 = i1 - N_WALLS;
        let reach = sp.radius[k1] + r2;
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        let t = !((x2 - sp.pos[k1]).norm_squared() > reach * reach);
        t
    }
}

/// The Ip2 of a new contact (dem.md §3): its coefficients and tan φ from the materials,
/// a wall contact with refR1 = refR2 = r.
#[inline(always)]
fn create(p: &mut Pair, st: &DemState) {
    let sp = &st.spheres;
    let r2 = sp.radius[p.c.id2 as usize - N_WALLS];
    let phys = if (p.c.id1 as usize) < N_WALLS {
        st.law.ip2(&st.wall_mat, r2, &st.sphere_mat, r2)
    } else {
        let r1 = sp.radius[p.c.id1 as usize - N_WALLS];
        st.law.ip2(&st.sphere_mat, r1, &st.sphere_mat, r2)
    };
    (p.c.kn, p.c.ks, p.c.tan_phi) = (phys.kn, phys.ks, phys.tan_phi);
}

/// Geometry + creation/erasure + Law2 of one candidate pair (dem.md §2–§4).
#[inline(always)]
fn pair_law(p: &mut Pair, st: &DemState, dt: f64) {
    let (walls, sp) = (&st.walls, &st.spheres);
    let (i1, i2) = (p.c.id1 as usize, p.c.id2 as usize);
    let k2 = i2 - N_WALLS;
    let (x2, r2) = (&sp.pos[k2], sp.radius[k2]);
    let kin2 = Kin {
        pos: *x2,
        vel: sp.vel[k2],
        angvel: sp.angvel[k2],
    };
    if !p.real && !touches(p, walls, sp) {
        return;
    }
    let is_new = !p.real;
    if is_new {
        create(p, st);
    }
    let (g, vrel, wsum);
    if i1 < N_WALLS {
        let wall = &walls[i1];
        g = wall_sphere_geom(wall, x2, r2);
        vrel = wall_sphere_relvel(&g, wall, &kin2);
        wsum = kin2.angvel;
    } else {
        let k1 = i1 - N_WALLS;
        let (x1, r1) = (&sp.pos[k1], sp.radius[k1]);
        let kin1 = Kin {
            pos: *x1,
            vel: sp.vel[k1],
            angvel: sp.angvel[k1],
        };
        g = sphere_sphere_geom(x1, r1, x2, r2);
        vrel = sphere_sphere_relvel(&g, r1, &kin1, r2, &kin2);
        wsum = kin1.angvel + kin2.angvel;
    }
    if g.delta < 0.0 {
        // Law2 erases the interaction when apart (dem.md §2.3): history lost.
        p.real = false;
        p.c.fn_ = V3::zeros();
        p.c.fs = V3::zeros();
        p.c.delta = g.delta;
        return;
    }
    p.real = true;
    law2(st.law, &mut p.c, &g, &vrel, &wsum, dt, is_new);
}

/// The contact law of `LANES` sphere–sphere pairs `idx` (the fused pass; a new contact has
/// been given its stiffnesses already, see [`Explicit::fused_forces`]):
/// [`lanes::sphere_sphere_law`] on all lanes; a pair whose overlap is negative is erased (history lost, dem.md §2.3), any other
/// becomes real with its new geometry and forces, and its forces on the bodies go to `out`.
/// Each pair's result is the one of [`pair_law`] to the bit.
#[inline(always)]
fn lane_law(idx: &[u32], out: &mut [[V3; 3]], pairs: &mut [Pair], b: &Bodies, dt: f64) {
    let z = lanes::L::splat(0.0);
    let mut i = lanes::In {
        x1: lanes::V::ZERO,
        x2: lanes::V::ZERO,
        v1: lanes::V::ZERO,
        v2: lanes::V::ZERO,
        w1: lanes::V::ZERO,
        w2: lanes::V::ZERO,
        r1: z,
        r2: z,
        normal: lanes::V::ZERO,
        fs: lanes::V::ZERO,
        kn: z,
        ks: z,
        tan_phi: z,
        is_new: [false; LANES],
    };
    for (j, &q) in idx.iter().enumerate() {
        let p = &pairs[q as usize];
        let (k1, k2) = (p.c.id1 as usize - N_WALLS, p.c.id2 as usize - N_WALLS);
        i.is_new[j] = !p.real;
        i.x1.set(j, &b.pos[k1]);
        i.x2.set(j, &b.pos[k2]);
        i.v1.set(j, &b.vel[k1]);
        i.v2.set(j, &b.vel[k2]);
        i.w1.set(j, &b.angvel[k1]);
        i.w2.set(j, &b.angvel[k2]);
        i.r1.set_lane(j, b.radius[k1]);
        i.r2.set_lane(j, b.radius[k2]);
        i.normal.set(j, &p.c.normal);
        i.fs.set(j, &p.c.fs);
        i.kn.set_lane(j, p.c.kn);
        i.ks.set_lane(j, p.c.ks);
        i.tan_phi.set_lane(j, p.c.tan_phi);
    }
    let r = lanes::sphere_sphere_law(&i, dt);
    store_lanes(idx, out, pairs, &r);
}

/// The sphere arrays the fused pass reads, cut to one length (one bounds check per index).
struct Bodies<'a> {
    pos: &'a [V3],
    vel: &'a [V3],
    angvel: &'a [V3],
    radius: &'a [f64],
}

impl<'a> Bodies<'a> {
    fn new(sp: &'a Spheres) -> Self {
        let n = sp.radius.len();
        Bodies {
            pos: &sp.pos[..n],
            vel: &sp.vel[..n],
            angvel: &sp.angvel[..n],
            radius: &sp.radius[..n],
        }
    }
}

/// [`lane_law`] for `LANES` wall–sphere pairs (contact_law::lanes::wall_sphere_law); `out`
/// gets [f1, Fn + Fs, torque on the sphere]. Each pair's result is the one of [`pair_law`].
#[inline(always)]
fn lane_wall(
    idx: &[u32],
    out: &mut [[V3; 3]],
    pairs: &mut [Pair],
    b: &Bodies,
    walls: &[Wall; N_WALLS],
    dt: f64,
) {
    let z = lanes::L::splat(0.0);
    let mut i = lanes::InWall {
        x: lanes::V::ZERO,
        v: lanes::V::ZERO,
        w: lanes::V::ZERO,
        r: z,
        wall_normal: lanes::V::ZERO,
        proj: lanes::V::ZERO,
        vw: lanes::V::ZERO,
        normal: lanes::V::ZERO,
        fs: lanes::V::ZERO,
        kn: z,
        ks: z,
        tan_phi: z,
        is_new: [false; LANES],
    };
    for (j, &q) in idx.iter().enumerate() {
        let p = &pairs[q as usize];
        let wall = &walls[p.c.id1 as usize];
        let k2 = p.c.id2 as usize - N_WALLS;
        i.is_new[j] = !p.real;
        let x = b.pos[k2];
        // As wall_sphere_geom and wall_sphere_relvel build them.
        let mut proj = x;
        proj[wall.axis] = wall.pos;
        let mut vw = V3::zeros();
        vw[wall.axis] = wall.vel;
        i.x.set(j, &x);
        i.v.set(j, &b.vel[k2]);
        i.w.set(j, &b.angvel[k2]);
        i.r.set_lane(j, b.radius[k2]);
        i.wall_normal.set(j, &wall.inward_normal());
        i.proj.set(j, &proj);
        i.vw.set(j, &vw);
        i.normal.set(j, &p.c.normal);
        i.fs.set(j, &p.c.fs);
        i.kn.set_lane(j, p.c.kn);
        i.ks.set_lane(j, p.c.ks);
        i.tan_phi.set_lane(j, p.c.tan_phi);
    }
    let r = lanes::wall_sphere_law(&i, dt);
    store_lanes(idx, out, pairs, &r);
}

/// Writes the lane results back: a pair with a negative overlap is erased (history lost,
/// dem.md §2.3), any other becomes real with its new geometry and forces, and its forces on
/// the bodies go to `out`.
#[inline(always)]
fn store_lanes(idx: &[u32], out: &mut [[V3; 3]], pairs: &mut [Pair], r: &lanes::Out) {
    for (j, (&q, o)) in idx.iter().zip(out.iter_mut()).enumerate() {
        let p = &mut pairs[q as usize];
        let delta = r.delta.lane(j);
        if delta < 0.0 {
            p.real = false;
            p.c.fn_ = V3::zeros();
            p.c.fs = V3::zeros();
            p.c.delta = delta;
            continue;
        }
        p.real = true;
        p.c.normal = r.normal.get(j);
        p.c.delta = delta;
        p.c.point = r.point.get(j);
        p.c.fn_ = r.fn_.get(j);
        p.c.fs = r.fs.get(j);
        *o = [r.f1.get(j), r.t1.get(j), r.t2.get(j)];
    }
}
