//! Boundary-free estimators and the fluid-load budget (issue 25, Deliver 1;
//! `mechanics::oedometer::windows`), on the dense 1000-sphere state of the thesis script that
//! YADE 2023.02a consolidated (tests/fixtures/yade-mech-rerun, `oed_N1000_s1_c0`), drained
//! with trapping on its frozen network, quasi-static.
//!
//! * The window identity: for the spheres W of a window in equilibrium, Σ_{p∈W} S_p equals
//!   the moment of the links into W plus that of W's loads (research/dem.md §11.3 on a subset),
//!   so Δσ^c_k and its identity value agree to the solver's precision at every step.
//! * The budget: at saturation the shortfall of χ^m_k from Terzaghi's 1 is the lever term plus
//!   the load the window's spheres never receive (lateral walls, rattlers, spheres below it).
//! * The unloading probe of a linear elastic solver gives the loading probe's modulus.

mod common;

use porestudy::drainage::{self, Cascade, DrainageSpec, Schedule, Side, Trapping};
use porestudy::mechanics::oedometer::{self, MechSolver, OedometerOptions, OedometerRun};
use porestudy::mechanics::{FluidArea, ForceOptions};
use porestudy::network::{self, NetworkOptions, WallPlacement, WallThroat};
use std::path::Path;

const RERUN: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/fixtures/yade-mech-rerun"
);
/// The script's surface tension in its metre-sized box (fixture README).
const GAMMA: f64 = 10.0;

fn dense_run(forces: ForceOptions) -> OedometerRun {
    let st = common::yade_state(Path::new(RERUN), "oed_N1000_s1_c0");
    let p = oedometer::packing_of(&st);
    let net = network::build(
        &p,
        &NetworkOptions {
            wall_throat: WallThroat::Inscribed,
            walls: WallPlacement::SphereBounds,
            gamma: GAMMA,
            ..Default::default()
        },
    )
    .unwrap();
    let spec = DrainageSpec {
        trapping: Trapping::With,
        cascade: Cascade::PerStep,
        side: Side::Open,
        schedule: Schedule::Pascal(oedometer::script_schedule(&p.radii, GAMMA, 150)),
        gamma: GAMMA,
        d_mean: p.mean_diameter(),
        pore_body_pressure: None,
    };
    let ev = drainage::solve(&net, &spec).unwrap();
    let opts = OedometerOptions {
        solver: MechSolver::QuasiStatic,
        forces,
        ..Default::default()
    };
    oedometer::run(&st, &net, &ev, &opts).unwrap()
}

fn yade_forces() -> ForceOptions {
    ForceOptions {
        fluid_area: FluidArea::Network,
        ..Default::default()
    }
}

#[test]
fn window_stresses_obey_the_first_moment_identity_at_every_step() {
    let r = dense_run(yade_forces());
    for (i, w) in r.windows.iter().enumerate() {
        let scale = r
            .steps
            .iter()
            .map(|m| m.windows[i].dsig_yy.abs())
            .fold(0.0, f64::max);
        assert!(scale > 0.0, "window k = {} carries no stress", w.k);
        for m in &r.steps {
            let ws = &m.windows[i];
            assert!(
                (ws.dsig_yy - ws.dsig_yy_identity).abs() <= 1e-6 * scale,
                "k = {} step {}: Δσ {} vs identity {}",
                w.k,
                m.step,
                ws.dsig_yy,
                ws.dsig_yy_identity
            );
        }
    }
}

/// The saturated steps (pc > 0 before the first entry) of a run, by the budget's own
/// definition: no sphere load below the top layer yet.
fn saturated(r: &OedometerRun) -> Vec<usize> {
    // The saturated branch is where the saturated-branch modulus is fitted; here the steps
    // whose χ^M with it is defined and whose load sits at the top (depth < 1.5 D̄).
    r.steps
        .iter()
        .enumerate()
        .filter(|(_, m)| m.pc > 0.0 && m.budget.depth < 1.5)
        .map(|(i, _)| i)
        .take(5)
        .collect()
}

#[test]
fn at_saturation_the_budget_closes_for_every_window() {
    let r = dense_run(yade_forces());
    let sat = saturated(&r);
    assert!(!sat.is_empty());
    for &i in &sat {
        let m = &r.steps[i];
        let b = &m.budget;
        eprintln!(
            "step {i}: pc {:.3e} spheres {:.4} rattlers {:.4} lateral {:.4} top {:.4} bottom {:.4} depth {:.3} D  box: χm {:.4} φ {:.4} lever {:.4}",
            m.pc, b.spheres, b.rattlers, b.lateral, b.top, b.bottom, b.depth, m.chi_micro, b.phi, b.lever
        );
        // k = 0 (the box)
        let parts = b.lever + b.lateral + b.rattlers;
        assert!(
            (1.0 - m.chi_micro - parts).abs() < 0.005,
            "box: 1 − χ^m {} vs lever + lateral + rattlers {}",
            1.0 - m.chi_micro,
            parts
        );
        for (w, ws) in r.windows.iter().zip(&m.windows) {
            let chi = -ws.dsig_yy / m.pc;
            let parts = ws.lever + b.lateral + b.rattlers + ws.below;
            eprintln!(
                "   k {}: χm {:.4} χM {:.4} φ {:.4} lever {:.4} below {:.4} E {:.4e} ε {:.3e}",
                w.k,
                chi,
                w.e_oed * ws.eps / m.pc,
                ws.phi,
                ws.lever,
                ws.below,
                w.e_oed,
                ws.eps
            );
            assert!(
                (1.0 - chi - parts).abs() < 0.005,
                "k = {}: 1 − χ^m {} vs lever + lateral + rattlers + below {}",
                w.k,
                1.0 - chi,
                parts
            );
        }
    }
}

#[test]
fn a_linear_solver_unloads_with_its_loading_modulus() {
    let r = dense_run(yade_forces());
    assert!(
        (r.e_oed_unload / r.e_oed - 1.0).abs() < 1e-9,
        "E {} vs unloading {}",
        r.e_oed,
        r.e_oed_unload
    );
    // The saturated-branch modulus makes χ^M average 1 over the saturated branch.
    assert!(r.e_oed_sat.is_finite() && r.e_oed_sat > 0.0);
    eprintln!(
        "E {:.4e} unload {:.4e} sat {:.4e}; windows {:?}",
        r.e_oed,
        r.e_oed_unload,
        r.e_oed_sat,
        r.windows
            .iter()
            .map(|w| (w.k, w.e_oed, w.e_oed_sat))
            .collect::<Vec<_>>()
    );
}

/// With flat frictionless walls (`WallForces::Normal`) the lateral walls take no vertical
/// force and each facet still transmits the same total force, so the grains receive the whole
/// of Terzaghi's load; the interior windows' saturated χ^m then approaches 1 (on this
/// 1000-sphere state the windows are 4–8 D̄ high, so the lever left is a few 0.01: the issue's
/// 1 % is asked of N ≥ 4000).
#[test]
fn normal_only_walls_hand_the_lateral_load_to_the_grains() {
    let yade = dense_run(yade_forces());
    let normal = dense_run(ForceOptions {
        fluid_area: FluidArea::Network,
        wall_forces: porestudy::mechanics::WallForces::Normal,
    });
    let sat = saturated(&normal);
    assert!(!sat.is_empty());
    for &i in &sat {
        let (a, b) = (&yade.steps[i], &normal.steps[i]);
        assert!(
            b.budget.lateral.abs() < 1e-12,
            "lateral {}",
            b.budget.lateral
        );
        // Total vertical fluid force on grains and walls unchanged (the facets' sums).
        let total = |m: &oedometer::MechStep| {
            let q = &m.budget;
            q.spheres + q.rattlers + q.lateral + q.top + q.bottom
        };
        assert!(
            (total(a) - total(b)).abs() < 1e-9,
            "{} vs {}",
            total(a),
            total(b)
        );
        assert!(b.chi_micro > a.chi_micro);
        for (ws, wa) in b.windows.iter().zip(&a.windows) {
            let (cb, ca) = (-ws.dsig_yy / b.pc, -wa.dsig_yy / a.pc);
            eprintln!("step {i} k {}: χm yade {ca:.4} normal {cb:.4}", ws.k);
            assert!(cb > ca);
        }
    }
}

/// Reciprocity (Betti) on the frozen network: the strain of every step is the dot product of
/// its loads with the probe's displacement field, so χ^M from it equals the solver's to the
/// solve's precision; its parts add up, and its non-affine part is set beside χ^M − χ^m.
#[test]
fn reciprocity_gives_chi_macro_and_splits_it_into_affine_and_non_affine_parts() {
    let r = dense_run(yade_forces());
    let scale = r
        .steps
        .iter()
        .map(|m| m.chi_macro.abs())
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let mut worst: f64 = 0.0;
    for m in r.steps.iter().filter(|m| m.pc > 1.0) {
        let q = &m.reciprocal;
        assert!(
            (q.chi_macro - m.chi_macro).abs() <= 1e-6 * scale,
            "step {}: χ^M {} vs reciprocity {}",
            m.step,
            m.chi_macro,
            q.chi_macro
        );
        assert!((q.chi_affine + q.chi_nonaffine - q.chi_macro).abs() < 1e-12 * scale);
        let layers: f64 = q.layers.iter().sum();
        assert!((layers - q.chi_nonaffine).abs() < 1e-9 * scale);
        // The hypothesis of issue 25: χ^M − χ^m is the non-affine part (what is left is
        // the affine part's difference from χ^m: the wall contact points' offsets).
        worst = worst.max((m.chi_macro - m.chi_micro - q.chi_nonaffine).abs());
        if m.step % 15 == 0 {
            eprintln!(
                "step {}: χM {:.4} χm {:.4} aff {:.4} na {:.4} gap-na {:.2e}",
                m.step,
                m.chi_macro,
                m.chi_micro,
                q.chi_affine,
                q.chi_nonaffine,
                m.chi_macro - m.chi_micro - q.chi_nonaffine
            );
        }
    }
    eprintln!("largest |χ^M − χ^m − χ_na| = {worst:.3e}");
}
