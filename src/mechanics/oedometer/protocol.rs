//! The oedometer protocol, written once for every solver (module docs of [`super`]): the
//! loads of every step, the reference state (h0, volume, σ^c_0, σ0, the modulus probe), then
//! for each step: loads → equilibrium ([`Equilibrium`]) → records.

use super::active_set::ActiveSetSolver;
use super::explicit::ExplicitSolver;
use super::loads::{loaded_chain_spheres, ExtraLoads, FunicularForces, StepLoads};
use super::quasi_static::QuasiStaticSolver;
use super::reciprocity::Reciprocity;
use super::records::record;
use super::reference::{power_cells, LayerGrid, Reference};
use super::solver::Equilibrium;
use super::windows;
use super::{
    packing_of, MechSolver, MechStep, OedometerError, OedometerOptions, OedometerRun, WindowRun,
};
use crate::drainage::Events;
use crate::mechanics::dem::DemState;
use crate::network::PoreNetwork;
use nalgebra::Matrix3;
use std::borrow::Cow;

/// Runs the oedometer drainage of `state` on `network` with the drainage `events`
/// (module docs). The fluid forces of the whole schedule are computed first (incrementally).
pub fn run(
    state: &DemState,
    network: &PoreNetwork,
    events: &Events,
    opts: &OedometerOptions,
) -> Result<OedometerRun, OedometerError> {
    run_loaded(state, network, events, opts, &ExtraLoads::default()).map(|r| r.run)
}

/// A run with its funicular fluid stress.
#[derive(Debug, Clone)]
pub struct LoadedRun {
    pub run: OedometerRun,
    /// σ^fun per step (Pa; research/dem.md §12.5, decision D13): the first moment of the
    /// funicular forces, −(1/V)(Σ_p x_p ⊗ F_p + Σ_w x_w ⊗ F_w), x_w the centre of wall w's
    /// face of the box, V the box volume; pc·I for a uniform suction in a box (divergence
    /// theorem with centre-applied sphere forces). Zero without funicular forces.
    pub sigma_fun: Vec<Matrix3<f64>>,
    /// The funicular forces of every step (computed, or [`ExtraLoads::funicular`] as given;
    /// also when the run left them out), for further runs on the same state, network, events
    /// and force options.
    pub funicular: std::sync::Arc<FunicularForces>,
}

/// [`run`] with extra loads (module docs; issue 15).
pub fn run_loaded(
    state: &DemState,
    network: &PoreNetwork,
    events: &Events,
    opts: &OedometerOptions,
    extra: &ExtraLoads,
) -> Result<LoadedRun, OedometerError> {
    validate(state, network, events, opts, extra)?;
    let n = state.spheres.len();
    let packing = packing_of(state);
    let mut loads = StepLoads::new(state, network, events, opts, extra, &packing)?;
    let loaded_chains = loaded_chain_spheres(state, &loads.load_max);
    let solver = match opts.solver {
        MechSolver::Auto if loaded_chains as f64 > opts.auto_chain_fraction * n as f64 => {
            MechSolver::Explicit
        }
        MechSolver::Auto => MechSolver::QuasiStatic,
        s => s,
    };
    // The explicit solver evaluates the bridges itself when it has their curves.
    loads.hand_bridges(solver == MechSolver::Explicit);
    let cells = power_cells(network, &packing);
    let grid = LayerGrid::new(network, state, &cells, opts.layers);
    let (mut eq, reference): (Box<dyn Equilibrium + '_>, Cow<DemState>) = match solver {
        MechSolver::QuasiStatic | MechSolver::Auto => (
            Box::new(QuasiStaticSolver::new(state)?),
            Cow::Borrowed(state),
        ),
        MechSolver::ActiveSet => (
            Box::new(ActiveSetSolver::new(state, opts)?),
            Cow::Borrowed(state),
        ),
        MechSolver::Explicit => {
            let (s, reference) = ExplicitSolver::new(state, events, opts)?;
            (Box::new(s), Cow::Owned(reference))
        }
    };
    let r = Reference::new(reference, grid, eq.top_stress0(), &cells);
    // The modulus three ways (issue 25, Deliver 2): the loading probe (the χ^M of eq. 6.4
    // since issue 14), an unloading probe, and the saturated branch (after the steps).
    let (e_oed, probe) = eq.probe(&r, opts.modulus_increment)?;
    let (e_oed_unload, _) = eq.probe(&r, -opts.modulus_increment)?;
    let window_moduli = match &probe {
        Some(p) => windows::moduli(&r, p),
        None => vec![f64::NAN; r.windows.list.len()],
    };
    // Reciprocity needs a linear response on the frozen network (Deliver 3).
    let recip = match (&probe, solver) {
        (Some(p), MechSolver::QuasiStatic | MechSolver::Auto) => Some(Reciprocity {
            u: p.du.clone(),
            u_wall: p.du_wall,
            load: r.sigma0 * opts.modulus_increment * r.state.wall_area(super::TOP),
        }),
        _ => None,
    };
    let mut steps = Vec::with_capacity(loads.len());
    for k in 0..loads.len() {
        let solved = eq.solve(k, &loads)?;
        steps.push(record(
            events,
            &r,
            e_oed,
            k,
            loads.step(k),
            solved,
            recip.as_ref(),
        ));
    }
    let saturated = saturated_steps(events);
    let e_oed_sat = saturated_modulus(&steps, &saturated, |m| m.eps11);
    let windows = r
        .windows
        .list
        .iter()
        .enumerate()
        .map(|(i, w)| WindowRun {
            k: w.k,
            y_lo: w.y_lo,
            y_hi: w.y_hi,
            volume: w.volume,
            e_oed: window_moduli[i],
            e_oed_sat: saturated_modulus(&steps, &saturated, |m| m.windows[i].eps),
        })
        .collect();
    Ok(LoadedRun {
        run: OedometerRun {
            solver,
            requested: opts.solver,
            loaded_chains,
            e_oed,
            e_oed_unload,
            e_oed_sat,
            sigma0: r.sigma0,
            h0: r.h0,
            volume: r.volume,
            sigma_c0: r.sigma_c0,
            porosity: packing.box_porosity(),
            layers: r.grid,
            windows,
            steps,
        },
        sigma_fun: loads.sigma_fun,
        funicular: loads.funicular,
    })
}

/// Whether each schedule step is saturated: no pore has been invaded yet (the NW reservoir's
/// own pores, invaded at −∞, do not count).
fn saturated_steps(events: &Events) -> Vec<bool> {
    let first = events
        .invaded_at
        .iter()
        .copied()
        .filter(|a| a.is_finite())
        .fold(f64::INFINITY, f64::min);
    events
        .schedule
        .pc
        .iter()
        .map(|&pc| !events.happened(first, pc))
        .collect()
}

/// The saturated-branch modulus (issue 25, Deliver 2): E_sat = Σ pc² / Σ pc·ε over the
/// saturated steps with pc > 0 — the least-squares fit ε = pc/E through the origin, which
/// makes χ^M = E_sat·ε/pc equal to 1 on average over the saturated branch by construction.
/// NaN without a saturated step.
fn saturated_modulus(steps: &[MechStep], sat: &[bool], eps: impl Fn(&MechStep) -> f64) -> f64 {
    let (mut pp, mut pe) = (0.0, 0.0);
    for (m, _) in steps.iter().zip(sat).filter(|(m, s)| **s && m.pc > 0.0) {
        pp += m.pc * m.pc;
        pe += m.pc * eps(m);
    }
    if pe != 0.0 {
        pp / pe
    } else {
        f64::NAN
    }
}

/// The options and loads of a run against its state and network.
fn validate(
    state: &DemState,
    network: &PoreNetwork,
    events: &Events,
    opts: &OedometerOptions,
    extra: &ExtraLoads,
) -> Result<(), OedometerError> {
    let n = state.spheres.len();
    if network.n_spheres != n {
        return Err(OedometerError::Mismatch {
            state: n,
            network: network.n_spheres,
        });
    }
    let inc = opts.modulus_increment;
    if !(inc.is_finite() && inc > 0.0 && inc < 0.5) {
        return Err(OedometerError::Invalid {
            field: "modulus_increment",
            value: format!("{inc}"),
            reason: "a small positive fraction of the top stress (e.g. 0.01)",
        });
    }
    if opts.layers == 0 {
        return Err(OedometerError::Invalid {
            field: "layers",
            value: "0".into(),
            reason: "at least one layer",
        });
    }
    if let Some(f) = &extra.funicular {
        if !f.fits(opts, n, events.schedule.pc.len()) {
            return Err(OedometerError::Invalid {
                field: "funicular",
                value: format!("{f:?}"),
                reason: "the funicular forces of this state and schedule, with these force options",
            });
        }
    }
    if let Some(b) = &extra.bridges {
        let n_steps = events.schedule.pc.len();
        if b.steps.len() != n_steps {
            return Err(OedometerError::Invalid {
                field: "bridges.steps",
                value: format!("{} steps", b.steps.len()),
                reason: "one bridge list per schedule step",
            });
        }
        if let Some(x) = b
            .steps
            .iter()
            .flatten()
            .find(|x| x.i.max(x.j) >= n || x.i == x.j)
        {
            return Err(OedometerError::Invalid {
                field: "bridges.steps",
                value: format!("bridge ({}, {})", x.i, x.j),
                reason: "two distinct spheres of the state",
            });
        }
    }
    Ok(())
}
