//! The records of a step (module docs of [`super`]): ε11, σ^c and its change (thesis eqs.
//! 6.5–6.6), the per-layer Δσ^c_11, χ^M (eq. 6.4), χ^m (eq. 6.7) and χ^m from the first-moment
//! identity (dem.md §11.3), measured the same way for every solver: on the state a
//! path-following solver reached, or on the elastic increment of the reference network.

use super::quasi_static::Seated;
use super::reciprocity::{Reciprocal, Reciprocity};
use super::reference::{LayerGrid, Reference};
use super::solver::Solved;
use super::windows::{Response, StepLoad};
use super::{MechStep, TOP, Y};
use crate::drainage::Events;
use crate::mechanics::dem::stress::contact_moment;
use crate::mechanics::dem::{Contact, DemState, N_WALLS, V3};
use nalgebra::Matrix3;

/// The record of step `k` from what the solver reached under the step's loads `f` (bodies in
/// vertex order: walls 0–5, then spheres).
pub(super) fn record(
    events: &Events,
    r: &Reference,
    e_oed: f64,
    k: usize,
    f: &[[f64; 3]],
    solved: Solved,
    recip: Option<&Reciprocity>,
) -> MechStep {
    match solved {
        Solved::Path {
            state,
            top_stress,
            unbalanced,
            iterations,
            seated,
            fallback,
        } => {
            let eps = -(state.box_size()[Y] - r.h0) / r.h0;
            let change = state_change(r, state, f);
            let pc = events.schedule.pc[k];
            let resp = Response::path(&r.state, state);
            let (windows, budget) = r.windows.step(&r.state, &resp, &step_load(r, f, pc));
            let (chi_macro, chi_micro, chi_micro_identity) = chi(
                pc,
                e_oed,
                eps,
                change.dsig_c[(Y, Y)],
                change.dsig_id[(Y, Y)],
            );
            MechStep {
                step: k,
                pc,
                pc_norm: events.schedule.pc_norm[k],
                eps11: eps,
                sigma_c: change.sigma_c,
                top_stress,
                chi_macro,
                chi_micro,
                chi_micro_identity,
                unbalanced,
                iterations,
                seated,
                unseated: 0,
                fallback,
                over_coulomb: 0,
                in_tension: 0,
                fluid_sum: sum_spheres(f),
                layer_dsig_yy: change.layer_dsig_yy,
                windows,
                budget,
                reciprocal: Reciprocal::nan(r.grid.n),
            }
        }
        Solved::Elastic(seated) => elastic_step(events, r, e_oed, k, f, &seated, recip),
    }
}

/// The record of an elastic (quasi-static) step: the increment acts on the reference
/// geometry, the top wall stays at σ0 (its servo goal).
fn elastic_step(
    events: &Events,
    r: &Reference,
    e_oed: f64,
    k: usize,
    f: &[[f64; 3]],
    seated: &Seated,
    recip: Option<&Reciprocity>,
) -> MechStep {
    let state: &DemState = &r.state;
    let sol = &seated.sol;
    let eps = -sol.du_wall / r.h0;
    let (over_coulomb, in_tension) = elastic_violations(&state.contacts, &sol.dforce);
    // Δσ^c from the contact force changes on the reference geometry (eqs. 6.5–6.6 summed:
    // Σ f ⊗ (x_c − x_p)), seat contacts included.
    let mut dm = Matrix3::zeros();
    let mut wall_df = Vec::new();
    for (c, d) in state.contacts.iter().zip(&sol.dforce) {
        let k2 = c.id2 as usize - N_WALLS;
        dm += d * (c.point - state.spheres.pos[k2]).transpose();
        if (c.id1 as usize) >= N_WALLS {
            let k1 = c.id1 as usize - N_WALLS;
            dm -= d * (c.point - state.spheres.pos[k1]).transpose();
        } else {
            // force on the sphere from the wall contact
            wall_df.push((*d, c.point));
        }
    }
    let pos = &state.spheres.pos;
    let mut m_yy = moments_yy(state.contacts.iter().zip(sol.dforce.iter().copied()), pos);
    for st in &seated.seats {
        let f_body = st.lambda * st.normal;
        m_yy[st.sphere] -= f_body.y * (st.point.y - pos[st.sphere].y);
        if (st.body as usize) >= N_WALLS {
            let j = st.body as usize - N_WALLS;
            m_yy[j] += f_body.y * (st.point.y - pos[j].y);
        }
    }
    let layer_dsig_yy = r.grid.stress(&m_yy, pos);
    for st in &seated.seats {
        let xp = state.spheres.pos[st.sphere];
        let f_body = st.lambda * st.normal; // on the seat body; −f_body on the sphere
        if (st.body as usize) < N_WALLS {
            dm -= f_body * (st.point - xp).transpose();
            wall_df.push((-f_body, st.point));
        } else {
            let xj = state.spheres.pos[st.body as usize - N_WALLS];
            dm += f_body * (xp - xj).transpose();
        }
    }
    let dsig_c = dm / r.volume;
    let dsig_id = identity_moment(wall_df.into_iter(), f, &state.spheres.pos) / r.volume;
    let pc = events.schedule.pc[k];
    let (chi_macro, chi_micro, chi_micro_identity) =
        chi(pc, e_oed, eps, dsig_c[(Y, Y)], dsig_id[(Y, Y)]);
    let resp = Response::elastic(state, &sol.dforce, &sol.du, sol.du_wall, &seated.seats);
    let recip = recip
        .map(|x| x.step(r, e_oed, pc, f, &seated.seats))
        .unwrap_or_else(|| Reciprocal::nan(r.grid.n));
    let (windows, budget) = r.windows.step(state, &resp, &step_load(r, f, pc));
    MechStep {
        step: k,
        pc,
        pc_norm: events.schedule.pc_norm[k],
        eps11: eps,
        sigma_c: r.sigma_c0 + dsig_c,
        top_stress: r.sigma0,
        chi_macro,
        chi_micro,
        chi_micro_identity,
        unbalanced: seated.residual,
        iterations: seated.solves,
        seated: seated.seats.len() / 3,
        unseated: seated.unseated,
        fallback: false,
        over_coulomb,
        in_tension,
        fluid_sum: sum_spheres(f),
        layer_dsig_yy,
        windows,
        budget,
        reciprocal: recip,
    }
}

/// The load of a step as the windows read it.
fn step_load<'a>(r: &Reference, f: &'a [[f64; 3]], pc: f64) -> StepLoad<'a> {
    StepLoad {
        f,
        pc,
        area: r.windows.area,
    }
}

/// Contacts of the elastic solution beyond the Coulomb limit (|Fs| > tan φ·Fn, thesis eq.
/// 3.30, relative slack 1e-9 for contacts sliding at the reference) and in tension (Fn < 0):
/// reference force plus increment, split along the reference normal.
pub(super) fn elastic_violations(contacts: &[Contact], dforce: &[V3]) -> (usize, usize) {
    let (mut over, mut tension) = (0, 0);
    for (c, d) in contacts.iter().zip(dforce) {
        let f = c.fn_ + c.fs + d;
        let fnorm = c.normal.dot(&f);
        if fnorm < 0.0 {
            tension += 1;
        } else if (f - fnorm * c.normal).norm() > c.tan_phi * fnorm * (1.0 + 1e-9) {
            over += 1;
        }
    }
    (over, tension)
}

fn chi(pc: f64, e_oed: f64, eps: f64, dsig_c: f64, dsig_id: f64) -> (f64, f64, f64) {
    // eq. 6.4 (Δσ^net_11 = 0, module docs) and eq. 6.7 (compression positive)
    (e_oed * eps / pc, -dsig_c / pc, -dsig_id / pc)
}

/// Per-sphere yy component of S_p = Σ_c f ⊗ (x_c − x_p) (eq. 6.5 numerator) for contact
/// forces `force` (on body 2) of `contacts` at positions `pos`.
pub(super) fn moments_yy<'a>(
    contacts: impl Iterator<Item = (&'a Contact, V3)>,
    pos: &[V3],
) -> Vec<f64> {
    let mut m = vec![0.0; pos.len()];
    for (c, f) in contacts {
        let k2 = c.id2 as usize - N_WALLS;
        m[k2] += f.y * (c.point.y - pos[k2].y);
        if (c.id1 as usize) >= N_WALLS {
            let k1 = c.id1 as usize - N_WALLS;
            m[k1] -= f.y * (c.point.y - pos[k1].y);
        }
    }
    m
}

/// Δσ^c · V from the first-moment identity (dem.md §11.3): wall-contact force changes at the
/// contact points plus the fluid forces at the sphere centres (reference geometry).
fn identity_moment(
    wall_dforce: impl Iterator<Item = (V3, V3)>,
    fluid: &[[f64; 3]],
    pos: &[V3],
) -> Matrix3<f64> {
    let mut m = Matrix3::zeros();
    for (df, x) in wall_dforce {
        m += df * x.transpose();
    }
    for (f, x) in fluid[N_WALLS..].iter().zip(pos) {
        m += V3::new(f[0], f[1], f[2]) * x.transpose();
    }
    m
}

/// Top-wall stress of a state from its contacts (inward normal · contact force / area).
pub(super) fn top_stress_of(state: &DemState) -> f64 {
    let n_in = state.walls[TOP].inward_normal();
    let mut f = V3::zeros();
    for c in state.contacts.iter().filter(|c| c.id1 as usize == TOP) {
        f -= c.fn_ + c.fs; // the contact applies f to the sphere and −f to the wall
    }
    n_in.dot(&f) / state.wall_area(TOP)
}

fn sum_spheres(f: &[[f64; 3]]) -> V3 {
    f[N_WALLS..]
        .iter()
        .fold(V3::zeros(), |a, v| a + V3::new(v[0], v[1], v[2]))
}

/// Force on the body from the step's fluid forces (vertex order: walls 0–5, then spheres).
pub(super) fn v3(v: &[f64; 3]) -> V3 {
    V3::new(v[0], v[1], v[2])
}

/// Per-layer contact stress σ^c_11 of `st` (moments at its positions, layers by `layer_pos`).
pub(super) fn contact_layers(grid: &LayerGrid, st: &DemState, layer_pos: &[V3]) -> Vec<f64> {
    grid.stress(
        &moments_yy(
            st.contacts.iter().map(|c| (c, c.fn_ + c.fs)),
            &st.spheres.pos,
        ),
        layer_pos,
    )
}

/// A path-following step's stresses against the reference (explicit and active-set modes).
struct StateChange {
    sigma_c: Matrix3<f64>,
    dsig_c: Matrix3<f64>,
    layer_dsig_yy: Vec<f64>,
    dsig_id: Matrix3<f64>,
}

/// Love–Weber σ^c of `now` and its change from the reference (eqs. 6.5–6.6); per layer by the
/// reference heights (as the network) with the moments at the current positions; and Δσ^c
/// from the first-moment identity (dem.md §11.3) as a difference from the reference (no
/// permanent forces there): Δ Σ_wall contacts f_{w→s} ⊗ x_c + Σ_p F_p ⊗ x_p.
fn state_change(r: &Reference, now: &DemState, f: &[[f64; 3]]) -> StateChange {
    let (reference, volume) = (&*r.state, r.volume);
    let sigma_c = contact_moment(now.contacts.iter(), &now.spheres) / volume;
    let dsig_c = sigma_c - r.sigma_c0;
    let layer_dsig_yy = contact_layers(&r.grid, now, &reference.spheres.pos)
        .iter()
        .zip(&r.layers)
        .map(|(a, b)| a - b)
        .collect();
    let wall = |c: &&Contact| (c.id1 as usize) < N_WALLS;
    let walls_now = now
        .contacts
        .iter()
        .filter(wall)
        .map(|c| (c.fn_ + c.fs, c.point));
    let walls_ref = reference
        .contacts
        .iter()
        .filter(wall)
        .map(|c| (-(c.fn_ + c.fs), c.point));
    let dsig_id = identity_moment(walls_now.chain(walls_ref), f, &now.spheres.pos) / volume;
    StateChange {
        sigma_c,
        dsig_c,
        layer_dsig_yy,
        dsig_id,
    }
}
