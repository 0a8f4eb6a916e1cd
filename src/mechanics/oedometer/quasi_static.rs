//! [`MechSolver::QuasiStatic`](super::MechSolver) behind [`Equilibrium`]: the linear elastic
//! response of the frozen reference contact network (dem.md §15.3,
//! [`crate::mechanics::dem::quasi_static`]). The load of step k is its whole permanent load
//! F(k) (the reference state carries none), so each step is a solve against the factor built
//! once; steps are solved `BATCH` at a time as one block of right-hand sides; loads the
//! network cannot carry are seated on three neighbours ([`Seats`]).

use super::loads::StepLoads;
use super::records::top_stress_of;
use super::reference::Reference;
use super::solver::{Equilibrium, Solved};
use super::windows::Response;
use super::{OedometerError, TOP, Y};
use crate::mechanics::dem::quasi_static::{Increment, QuasiStatic};
use crate::mechanics::dem::seat::{residuals, Seat, Seats};
use crate::mechanics::dem::{DemState, N_WALLS, V3};

/// The quasi-static solver of a run on its reference `state`.
pub(super) struct QuasiStaticSolver<'a> {
    state: &'a DemState,
    qs: QuasiStatic,
    seats: Seats,
    /// Solutions of the current batch still to hand out, last step first.
    solved: Vec<Seated>,
}

impl<'a> QuasiStaticSolver<'a> {
    pub(super) fn new(state: &'a DemState) -> Result<Self, OedometerError> {
        Ok(QuasiStaticSolver {
            state,
            qs: QuasiStatic::new(state, Some(TOP))?,
            seats: Seats::new(state, seat_skin(state)),
            solved: Vec::new(),
        })
    }
}

impl Equilibrium for QuasiStaticSolver<'_> {
    fn top_stress0(&self) -> f64 {
        top_stress_of(self.state)
    }

    fn probe(
        &mut self,
        r: &Reference,
        increment: f64,
    ) -> Result<(f64, Option<Response>), OedometerError> {
        // E from a small increase of the top compression: the load on the wall DOF (along +y)
        // is Δσ·A for a goal change Δσ (tension positive; dem.md §8.3).
        let n = self.state.spheres.len();
        let dsig = r.sigma0 * increment;
        let probe = self
            .qs
            .solve(&vec![V3::zeros(); n], dsig * self.state.wall_area(TOP));
        let e = -dsig / (-probe.du_wall / r.h0);
        let resp = Response::elastic(self.state, &probe.dforce, &probe.du, probe.du_wall, &[]);
        Ok((e, Some(resp)))
    }

    fn solve(&mut self, k: usize, loads: &StepLoads) -> Result<Solved<'_>, OedometerError> {
        if k.is_multiple_of(BATCH) {
            // The steps are solved BATCH at a time (one block solve per seating round).
            let batch = (k..(k + BATCH).min(loads.len()))
                .map(|i| {
                    let f = loads.step(i);
                    let df: Vec<V3> = f[N_WALLS..]
                        .iter()
                        .map(|v| V3::new(v[0], v[1], v[2]))
                        .collect();
                    (df, f[TOP][Y])
                })
                .collect();
            self.solved = solve_seated(&self.qs, self.state, &self.seats, batch)
                .into_iter()
                .rev()
                .collect();
        }
        let seated = self.solved.pop().expect("a solution per step of the batch");
        Ok(Solved::Elastic(seated))
    }
}

/// Relative net force below which a sphere counts as carried by the network.
const SEAT_TOL: f64 = 1e-7;
/// Solves with new seats at most this many times per step.
const MAX_SOLVES: u64 = 8;

/// Seat candidates: bodies within a surface gap of three mean radii (the search widens from
/// one mean radius, [`Seats::seat`]).
fn seat_skin(state: &DemState) -> f64 {
    let r = &state.spheres.radius;
    3.0 * r.iter().sum::<f64>() / r.len().max(1) as f64
}

/// An elastic solve with the loads the network cannot carry seated ([`Seats`]).
pub(super) struct Seated {
    pub(super) sol: Increment,
    pub(super) seats: Vec<Seat>,
    pub(super) residual: f64,
    pub(super) unseated: usize,
    pub(super) solves: u64,
}

/// Steps solved together ([`QuasiStatic::solve_batch`]): the block of right-hand sides.
const BATCH: usize = 32;

/// One load of [`solve_seated`] on its way.
struct Job {
    load: Vec<V3>,
    load_w: f64,
    scale: f64,
    flagged: Vec<bool>,
    failed: Vec<bool>,
    seats: Vec<Seat>,
    solves: u64,
}

/// Solves every load (`df` on the spheres, `fw` on the top wall along y); a sphere whose net
/// force after the solve exceeds `SEAT_TOL` of the largest load has that residual moved onto
/// three seats (the seat bodies get +λ n̂, the top wall through its DOF), and the solve is
/// repeated until no new sphere is found (at most `MAX_SOLVES` solves). The loads are
/// independent: each round solves all loads still open as one block, so every load goes
/// through the same sequence of solves as alone (results equal to rounding).
fn solve_seated(
    qs: &QuasiStatic,
    state: &DemState,
    seats: &Seats,
    loads: Vec<(Vec<V3>, f64)>,
) -> Vec<Seated> {
    let n = state.spheres.len();
    let mut jobs: Vec<Job> = loads
        .into_iter()
        .map(|(df, fw)| Job {
            scale: df
                .iter()
                .map(|v| v.norm())
                .fold(0.0, f64::max)
                .max(f64::MIN_POSITIVE),
            load: df,
            load_w: fw,
            flagged: vec![false; n],
            failed: vec![false; n],
            seats: Vec::new(),
            solves: 0,
        })
        .collect();
    let mut out: Vec<Option<Seated>> = jobs.iter().map(|_| None).collect();
    let mut open: Vec<usize> = (0..jobs.len()).collect();
    while !open.is_empty() {
        let sols = {
            let rhs: Vec<(&[V3], f64)> = open
                .iter()
                .map(|&j| (jobs[j].load.as_slice(), jobs[j].load_w))
                .collect();
            qs.solve_batch(&rhs)
        };
        let mut still = Vec::new();
        for (&j, sol) in open.iter().zip(sols) {
            let job = &mut jobs[j];
            job.solves += 1;
            let tol = SEAT_TOL * job.scale;
            let r = residuals(state, &sol, &job.load);
            let mut todo = Vec::new();
            for (p, rp) in r.iter().enumerate() {
                if rp.norm() > tol && !job.failed[p] {
                    job.flagged[p] = true;
                    todo.push(p);
                }
            }
            if todo.is_empty() || job.solves >= MAX_SOLVES {
                let residual = r.iter().map(|v| v.norm()).fold(0.0, f64::max) / job.scale;
                let unseated = r.iter().filter(|v| v.norm() > tol).count();
                out[j] = Some(Seated {
                    sol,
                    seats: std::mem::take(&mut job.seats),
                    residual,
                    unseated,
                    solves: job.solves,
                });
                continue;
            }
            for p in todo {
                // The whole load of a sphere the network cannot hold goes onto its seats (for
                // a rattler that is its residual; for a sphere in a mechanism its residual has
                // torque parts that a force transfer cannot remove).
                let carry = if job.load[p].norm() > 0.0 {
                    job.load[p]
                } else {
                    r[p]
                };
                match seats.seat(state, p, &carry, &job.flagged) {
                    Some(three) => {
                        job.load[p] -= carry;
                        for st in three {
                            let f_body = st.lambda * st.normal;
                            match st.body as usize {
                                b if b == TOP => job.load_w += f_body[Y],
                                b if b < N_WALLS => {} // a fixed wall takes it as a reaction
                                b => job.load[b - N_WALLS] += f_body,
                            }
                            job.seats.push(st);
                        }
                    }
                    None => job.failed[p] = true,
                }
            }
            still.push(j);
        }
        open = still;
    }
    out.into_iter()
        .map(|s| s.expect("every load solved"))
        .collect()
}
