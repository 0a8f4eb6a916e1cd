//! The oedometer protocol, written once for every solver (module docs of [`super`]): the
//! loads of every step, the reference state (h0, volume, σ^c_0, σ0, the modulus probe), then
//! for each step: loads → equilibrium ([`Equilibrium`]) → records.

use super::active_set::ActiveSetSolver;
use super::explicit::ExplicitSolver;
use super::loads::{loaded_chain_spheres, ExtraLoads, FunicularForces, StepLoads};
use super::quasi_static::QuasiStaticSolver;
use super::records::record;
use super::reference::{LayerGrid, Reference};
use super::solver::Equilibrium;
use super::{packing_of, MechSolver, OedometerError, OedometerOptions, OedometerRun};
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
    let grid = LayerGrid::new(network, state, &packing, opts.layers);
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
    let r = Reference::new(reference, grid, eq.top_stress0());
    let e_oed = eq.modulus(&r, opts.modulus_increment)?;
    let mut steps = Vec::with_capacity(loads.len());
    for k in 0..loads.len() {
        let solved = eq.solve(k, &loads)?;
        steps.push(record(events, &r, e_oed, k, loads.step(k), solved));
    }
    Ok(LoadedRun {
        run: OedometerRun {
            solver,
            requested: opts.solver,
            loaded_chains,
            e_oed,
            sigma0: r.sigma0,
            h0: r.h0,
            volume: r.volume,
            sigma_c0: r.sigma_c0,
            porosity: packing.box_porosity(),
            layers: r.grid,
            steps,
        },
        sigma_fun: loads.sigma_fun,
        funicular: loads.funicular,
    })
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
