//! Quasi-static primary drainage as **event pressures per pore** (BENCHMARKS.md design record §5).
//!
//! [`solve`] returns, per pore, the capillary pressure at which it turns non-wetting
//! (`invaded_at`) and, for wetting pores cut off from the W reservoir, the pressure at which their
//! W cluster lost its last link to it (`trapped_at`; thesis §3.2.2 "with-trap", fig. 4.5: that is
//! the local capillary pressure frozen in the cluster). Every observable at every imposed pc
//! follows from these two columns ([`crate::observe`]).
//!
//! Algorithms (survey.md §4.1; Masson 2016):
//! - invasion: bottleneck (minimax) paths from the NW reservoir over the invadable throats —
//!   Dijkstra with `max` instead of `+`. `Continuous`: a binary-heap Prim pass giving the
//!   pore-by-pore invasion-percolation order and bottleneck pressures, O((n + t) log t).
//!   `PerStep`: throats keyed by their first passable step (a table-guided lookup, exact
//!   `partition_point`); without pore-body criterion the key is the same both ways and the
//!   minimax step is found by Kruskal's algorithm — throats grouped by step, unioned in
//!   ascending step into a disjoint-set forest whose NW-reservoir pores are linked from the
//!   start — O(n α(n) + t); with it (asymmetric keys) a bucket queue over the K steps (Dial's
//!   algorithm), O(n + t + K) ([`invasion`]);
//! - trapping: the W throats, bucketed by the level from which both their pores are W, are
//!   unioned in reverse level order into a disjoint-set forest that contains the W reservoir as
//!   one node; a W cluster is trapped from the level after the one at which (going backwards)
//!   it first joins the reservoir, O(n α(n) + t) ([`trapping`]).
//!
//! Both are exact (tests/drainage.rs checks them pore for pore against brute-force references)
//! because a trapped cluster is enclosed by NW pores: paths through it are never needed by later
//! invasions, so the invasion of untrapped pores is that of the no-trap problem (Masson 2016;
//! yade-2pfv.md §4 "key property"), in both the per-step and the pore-by-pore semantics. The
//! cost hardly depends on the number of pressure steps (O(K) tables and buckets).
//!
//! The event pressures on the YADE fixtures' own networks (fixtures/yade/cells_*.csv) and on our
//! `network::build` of the fixture packings reproduce YADE 2023.02a's curves within 0.002 in s_w
//! at every one of the 201 steps (N400, N1000 in all four trap/side combinations, N4000).
//!
//! YADE's pore-body criterion (drain pore n only if also pc > γ/R_body(n), yade-2pfv.md §4) is
//! **off by default**: R_body > r_t almost always, and the network contract has no R_body
//! column. On YADE's own N400/N1000 networks (tests/drainage.rs, all five fixture runs) leaving
//! it out changes a few pores: worst |Δs_w| over the 201 steps 1.5e-3 (N400, s_w with side
//! pores; one side pore at step 30) and 6.4e-4 (N1000), inside the 0.002 tolerance; with it
//! ([`DrainageSpec::pore_body_pressure`] = γ/R_body from YADE's cells) the curves equal YADE's
//! to print precision at every step.

mod graph;
pub mod invasion;
mod schedule;
pub mod trapping;

pub(crate) use schedule::StepLookup;
pub use schedule::{PcSchedule, Schedule, PC_NORM_FLOOR};

use crate::network::{PoreClass, PoreNetwork};

/// Whether disconnected wetting clusters are frozen (thesis §3.2.2). Also the study-file value
/// (`trapping = "with" | "without"`, serde) and the CLI value (`--trapping`, clap).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Trapping {
    /// "with-trap": a W cluster that loses its last link to the W reservoir keeps its water and
    /// its local capillary pressure forever (YADE `isPhaseTrapped=True`, `invasion1`).
    #[default]
    #[value(help = "with-trap: disconnected W clusters keep their water (YADE isPhaseTrapped)")]
    With,
    /// "without-trap": every W pore is treated as connected to the W reservoir (films), so
    /// everything the NW phase can reach drains (YADE `isPhaseTrapped=False`, `invasion2`).
    #[value(help = "without-trap: every W pore stays connected (films); all reachable W drains")]
    Without,
}

/// How invasion and trapping interleave (study `cascade = "per-step" | "continuous"`, CLI
/// `--cascade`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Cascade {
    /// YADE's semantics (yade-2pfv.md §4, `invasion1`): at each imposed pc_k of the schedule the
    /// cascade invades every W pore reachable from the NW phase through throats with
    /// p_e < pc_k (**strict**, as YADE's `p0 − p(n) > γ/r_t`), ignoring W disconnection during
    /// the cascade; trapping is decided once, after the cascade (W flood from the W reservoir,
    /// then every unreached W pore is trapped with trapCapP = pc_k). Results depend on the
    /// schedule. `invaded_at`/`trapped_at` are schedule values; a pore is NW at pc_k iff
    /// `invaded_at <= pc_k`.
    #[default]
    #[value(help = "YADE: at each imposed pc the cascade invades, then trapping is decided")]
    PerStep,
    /// The step-independent invasion-percolation limit (Wilkinson & Willemsen 1983): pores are
    /// invaded one at a time, always through the accessible throat of smallest p_e (ties: lowest
    /// pore id), and trapping is decided after every single invasion (and once before the
    /// first). `invaded_at` is the pore's bottleneck entry pressure, `trapped_at` the bottleneck
    /// pressure of the invasion that cut the cluster off (0 if it never had a link); a pore is
    /// NW at pc iff `invaded_at < pc`. Mid-burst trapping makes this differ from the fine-step
    /// limit of `PerStep` (which invades whole Haines bursts before checking): it traps at least
    /// as much.
    #[value(help = "step-independent invasion percolation; trapping after every invasion")]
    Continuous,
}

/// Treatment of the side (lateral-wall) boundary pores (thesis §3.2.2, §5.4.1); study
/// `side = "open" | "closed" | "closed-throats"`, CLI `--side`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Side {
    /// "open-side": side pores are invaded like any other (YADE `isInvadeBoundary=True`).
    #[default]
    #[value(help = "side pores are invaded like any other (YADE isInvadeBoundary=True)")]
    Open,
    /// "closed-side" as the thesis defines it (§3.2.2: side pores "disregarded and not
    /// participating"; YADE before 2015-06): `Side` pores are inert — never invaded, no throat
    /// to or from them carries NW or W connectivity — and are excluded from every saturation.
    #[value(help = "thesis closed-side: side pores inert, excluded from saturation")]
    Closed,
    /// YADE's code since 2015 (`isInvadeBoundary=False`, yade-2pfv.md §3): only throats between
    /// two pores that both have a wall vertex are closed to invasion; boundary pores stay
    /// invadable from interior pores; the W connectivity (trapping) ignores the closure.
    #[value(help = "YADE since 2015: only throats between two boundary pores closed")]
    ClosedThroats,
}

/// Everything [`solve`] needs besides the network.
#[derive(Debug, Clone, PartialEq)]
pub struct DrainageSpec {
    pub trapping: Trapping,
    pub cascade: Cascade,
    pub side: Side,
    /// Imposed capillary pressures.
    pub schedule: Schedule,
    /// Surface tension γ (N/m), for p̄c = pc·D̄/γ (thesis eq. 4.1).
    pub gamma: f64,
    /// Reference diameter D̄ (m), number-mean diameter unless a study says otherwise.
    pub d_mean: f64,
    /// Optional YADE pore-body criterion: per pore a pressure γ/R_body (Pa) that pc must also
    /// exceed (strictly) to invade it (yade-2pfv.md §4). `None` (default): pure throat control.
    pub pore_body_pressure: Option<Vec<f64>>,
}

impl DrainageSpec {
    /// YADE-fixture settings (fixtures/yade/README.md): PerStep, γ = 0.0728 N/m, 201 steps
    /// p̄c = max(25·k/200, 1e-5).
    pub fn yade(trapping: Trapping, side: Side, d_mean: f64) -> Self {
        Self {
            trapping,
            cascade: Cascade::PerStep,
            side,
            schedule: Schedule::yade_fixture(),
            gamma: 0.0728,
            d_mean,
            pore_body_pressure: None,
        }
    }
}

/// Per-pore event pressures (Pa) plus the options they were computed with.
#[derive(Debug, Clone, PartialEq)]
pub struct Events {
    /// Pressure at which the pore turns NW; +∞ if never (W reservoir, trapped, unreachable,
    /// inert); −∞ for NW-reservoir pores (NW from the start).
    pub invaded_at: Vec<f64>,
    /// Pressure at which the pore's W cluster lost its last link to the W reservoir (the
    /// cluster's local capillary pressure); +∞ if never.
    pub trapped_at: Vec<f64>,
    /// The resolved pc schedule (Pa and normalised).
    pub schedule: PcSchedule,
    pub trapping: Trapping,
    pub cascade: Cascade,
    pub side: Side,
}

/// Phase state of a pore at a given imposed pc.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum PoreState {
    /// Wetting, connected to the W reservoir (or without-trap).
    Wet = 0,
    /// Non-wetting (invaded, or NW reservoir).
    NonWet = 1,
    /// Wetting, trapped.
    Trapped = 2,
}

impl Events {
    /// Whether an event recorded at `at` has happened once pc = `pc` is imposed
    /// (PerStep: `at <= pc`; Continuous: `at < pc`, see [`Cascade`]).
    #[inline]
    pub fn happened(&self, at: f64, pc: f64) -> bool {
        match self.cascade {
            Cascade::PerStep => at <= pc,
            Cascade::Continuous => at < pc,
        }
    }
    /// State of pore `p` at imposed pc.
    pub fn state(&self, p: usize, pc: f64) -> PoreState {
        if self.happened(self.invaded_at[p], pc) {
            PoreState::NonWet
        } else if self.happened(self.trapped_at[p], pc) {
            PoreState::Trapped
        } else {
            PoreState::Wet
        }
    }
    pub fn n_pores(&self) -> usize {
        self.invaded_at.len()
    }
}

/// Errors of [`solve`] and of the observables.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum DrainageError {
    #[error("network column `{column}` has length {len}, expected {expected}")]
    ColumnLength {
        column: &'static str,
        len: usize,
        expected: usize,
    },
    #[error("throat {throat} refers to pore {pore}, but the network has {n_pores} pores")]
    ThroatPore {
        throat: usize,
        pore: u32,
        n_pores: usize,
    },
    #[error("the pc schedule is empty")]
    EmptySchedule,
    #[error("pc schedule value {index} ({value}) is not finite")]
    NonFiniteSchedule { index: usize, value: f64 },
    #[error("pc schedule decreases at step {index} ({value} after {previous}); primary drainage needs a non-decreasing schedule")]
    DecreasingSchedule {
        index: usize,
        previous: f64,
        value: f64,
    },
    #[error("{name} must be finite and > 0, got {value}")]
    NonPositive { name: &'static str, value: f64 },
    #[error("{0}")]
    Invalid(String),
    #[error("events have {events} pores but the network has {network}")]
    EventsMismatch { events: usize, network: usize },
}

/// Solve primary drainage: per-pore invasion and trapping pressures (module docs).
///
/// Reservoirs (thesis §3.2.2; yade-2pfv.md §3): `NwReservoir` pores are NW from the start and
/// are the only sources; `WReservoir` pores are never invaded and together form the W
/// reservoir; both are excluded from saturations by [`crate::observe`]. Throats with a NaN entry
/// pressure are closed to invasion (YADE: NaN radii are silently impermeable) but still carry W
/// connectivity.
pub fn solve(network: &PoreNetwork, spec: &DrainageSpec) -> Result<Events, DrainageError> {
    let schedule = spec.schedule.resolve(spec.gamma, spec.d_mean)?;
    let n = network.n_pores();
    let pc = &schedule.pc;
    let k_max = pc.len();
    let body = spec.pore_body_pressure.as_deref();
    // PerStep: throats keyed by step (first k with pc_k > threshold, strict as YADE); without
    // pore-body criterion the keys are symmetric and the throats, grouped by step, are unioned
    // in ascending step (Kruskal), otherwise a directed graph is invaded by bucket queue.
    // Continuous: keyed by threshold, invasion-percolation order by heap.
    let step_of = StepLookup::new(pc, true);
    let key = |x: f64| step_of.count(x);
    let (steps, inv, w_member, w_reservoir) = match (spec.cascade, body) {
        (Cascade::PerStep, None) => {
            graph::validate(network)?;
            let roles = graph::Roles::new(network, spec.side);
            let by_step = graph::step_edges(network, spec.side, &roles, k_max as u32, key);
            let steps = invasion::step_levels_by_edges(&by_step, &network.pore_class, k_max);
            let inv = invasion::Invasion::default();
            (steps, inv, roles.w_member, roles.w_reservoir)
        }
        (Cascade::PerStep, Some(_)) => {
            let g = graph::Graphs::build(network, spec.side, body, k_max as u32, key)?;
            let steps = invasion::step_levels(&g.adj, &network.pore_class, k_max);
            let inv = invasion::Invasion::default();
            (steps, inv, g.w_member, g.w_reservoir)
        }
        (Cascade::Continuous, _) => {
            let g = graph::Graphs::build(network, spec.side, body, f64::INFINITY, |x| x)?;
            let inv = invasion::bottleneck_order(&g.adj, &network.pore_class, n);
            (Vec::new(), inv, g.w_member, g.w_reservoir)
        }
    };
    let mut invaded_at = vec![f64::INFINITY; n];
    let mut trapped_at = vec![f64::INFINITY; n];
    for (p, class) in network.pore_class.iter().enumerate() {
        if *class == PoreClass::NwReservoir {
            invaded_at[p] = f64::NEG_INFINITY;
        }
    }
    let invadable = |p: usize| {
        matches!(network.pore_class[p], PoreClass::Interior | PoreClass::Side) && w_member[p]
    };
    match (spec.cascade, spec.trapping) {
        (Cascade::PerStep, Trapping::Without) => {
            for p in 0..n {
                let k = steps[p] as usize;
                if k < k_max && invadable(p) {
                    invaded_at[p] = pc[k];
                }
            }
        }
        (Cascade::Continuous, Trapping::Without) => {
            for &p in &inv.order {
                invaded_at[p as usize] = inv.bottleneck[p as usize];
            }
        }
        (Cascade::PerStep, Trapping::With) => {
            // Level ℓ+1 ∈ 0..=K ↔ the state after step ℓ (ℓ = −1: before the first step). A pore
            // invaded (no-trap) at step k is W at levels 0..=k, so it is added at level k.
            // add_level = the pore's invasion step (k_max if never) for W members.
            let add_level: Vec<u32> = (0..n)
                .map(|p| match (w_member[p], invadable(p)) {
                    (false, _) => trapping::ABSENT,
                    (true, true) => steps[p],
                    (true, false) => k_max as u32,
                })
                .collect();
            let conn = trapping::last_connected_level(
                &network.throat_pores,
                &add_level,
                &w_reservoir,
                k_max,
            );
            for p in 0..n {
                if !w_member[p] || w_reservoir[p] {
                    continue;
                }
                // Disconnected from level conn+1 on; that level ↔ step conn (YADE traps after
                // the cascade; a pore never linked is trapped after step 0).
                let trap_step = match conn[p] {
                    trapping::NEVER => 0,
                    l => l as usize,
                };
                let step = add_level[p] as usize;
                if trap_step < step {
                    trapped_at[p] = pc[trap_step];
                } else if step < k_max {
                    invaded_at[p] = pc[step];
                }
            }
        }
        (Cascade::Continuous, Trapping::With) => {
            // Level i+1 ↔ the state after the i-th invasion of the IP sequence (level 0: before
            // any). Pore at sequence position t is W at levels 0..=t.
            let m = inv.order.len();
            let mut add_level = vec![trapping::ABSENT; n];
            let mut pos = vec![m; n];
            for p in 0..n {
                if w_member[p] {
                    add_level[p] = m as u32;
                }
            }
            for (t, &p) in inv.order.iter().enumerate() {
                pos[p as usize] = t;
                add_level[p as usize] = t as u32;
            }
            let conn =
                trapping::last_connected_level(&network.throat_pores, &add_level, &w_reservoir, m);
            for p in 0..n {
                if !w_member[p] || w_reservoir[p] {
                    continue;
                }
                match conn[p] {
                    trapping::NEVER => trapped_at[p] = 0.0,
                    l if (l as usize) < pos[p] => {
                        // Cut off by the invasion at sequence position l.
                        trapped_at[p] = inv.bottleneck[inv.order[l as usize] as usize];
                    }
                    _ => {
                        if pos[p] < m {
                            invaded_at[p] = inv.bottleneck[p];
                        }
                    }
                }
            }
        }
    }
    Ok(Events {
        invaded_at,
        trapped_at,
        schedule,
        trapping: spec.trapping,
        cascade: spec.cascade,
        side: spec.side,
    })
}
