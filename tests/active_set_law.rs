//! The active-set solver calls the contact law (issue 24, Deliver 1): its finite increment
//! ([`ContactLaw::fixed_frame`]) is the limit of the explicit law2 stepped along the same
//! straight path, for the linear law and Hertz–Mindlin; and the active set runs under
//! Hertz–Mindlin on a dense state: converged, in force balance (first-moment identity,
//! dem.md §11.3), its contact forces the law's, and its Δε that of the explicit solver. The
//! linear law's agreement with the explicit and frozen-network solvers is
//! tests/dem_qs.rs `explicit_and_quasi_static_agree`.
use porestudy::mechanics::dem::active_set::{ActiveSet, ActiveSetParams, Load, SolverUsed};
use porestudy::mechanics::dem::consolidate::{
    self, box_for_count, CloudSpec, ConsolidateParams, Protocol, Refd,
};
use porestudy::mechanics::dem::contact_law::{law2, ContactLaw, FixedFrame, Geom};
use porestudy::mechanics::dem::quasi_static::QuasiStatic;
use porestudy::mechanics::dem::stress::{applied_moment, contact_moment};
use porestudy::mechanics::dem::{Contact, DemState, Explicit, WallControl, V3};
use porestudy::packing::{Aabb, Psd};
use std::sync::OnceLock;

const HM: ContactLaw = ContactLaw::HertzMindlin;

fn rel(a: f64, b: f64) -> f64 {
    if a == b {
        0.0
    } else {
        (a - b).abs() / b.abs().max(a.abs())
    }
}

/// A finite increment of a link (normal y, overlap δ0 → δ0 + dδ, shear displacement `ut` along
/// x) against N explicit law2 steps along the same straight path with the normal fixed
/// (no rotation term): the normal force the law's at the end (to rounding), the shear force within
/// O(1/N) of the stepped one, for a real contact and for a candidate closing on the way.
#[test]
fn fixed_frame_is_the_limit_of_law2_steps() {
    let n = V3::y();
    let steps = 20_000;
    for law in ContactLaw::ALL {
        // Coefficients of the law's units (linear N/m; Hertz N·m^-3/2) for a δ of 1e-5 m.
        let (kn, ks) = match law {
            ContactLaw::Linear => (1e6, 4e5),
            ContactLaw::HertzMindlin => (3e10, 2.4e10),
        };
        for (delta0, ddelta, ut) in [(1e-5, 4e-6, 2e-7), (1e-5, -4e-6, 2e-7), (-2e-6, 6e-6, 3e-7)] {
            let real = delta0 > 0.0;
            let fs0 = if real {
                V3::new(0.0, 0.0, 0.1)
            } else {
                V3::zeros()
            };
            let frame = FixedFrame {
                kn,
                ks,
                tan_phi: 10.0, // no cap: compare the elastic paths
                delta0,
                fn0: law.normal_force(kn, delta0),
                fs0,
                real,
            };
            // Body 2 moves by −dδ along n (closing) and ut along x.
            let relx = V3::new(ut, -ddelta, 0.0);
            let inc = law
                .fixed_frame(&frame, &n, &relx)
                .expect("closed at the end");
            let d1 = delta0 + ddelta;
            assert!(rel(inc.delta, d1) < 1e-12, "{law}: δ {} vs {d1}", inc.delta);
            // The law at δ (the linear law steps from the stored force: equal up to rounding).
            assert!(rel(inc.fn_, law.normal_force(kn, inc.delta)) < 1e-12);
            assert!(inc.slip.is_none());
            // The explicit law: dt = 1, vrel = the increment / N, δ along the path.
            let mut c = Contact {
                id1: 6,
                id2: 7,
                kn,
                ks,
                tan_phi: 10.0,
                normal: n,
                delta: delta0,
                point: V3::zeros(),
                fn_: n * law.normal_force(kn, delta0),
                fs: fs0,
            };
            let mut touching = real;
            for k in 1..=steps {
                let d = delta0 + ddelta * k as f64 / steps as f64;
                let g = Geom {
                    normal: n,
                    delta: d,
                    point: V3::zeros(),
                    arm1: 1.0,
                    arm2: 1.0,
                };
                if d <= 0.0 {
                    continue;
                }
                let v = relx / steps as f64;
                law2(law, &mut c, &g, &v, &V3::zeros(), 1.0, !touching);
                touching = true;
            }
            assert!(rel(c.fn_.y, inc.fn_) < 1e-12, "{law}: normal force");
            let dfs = inc.fs - fs0;
            let err = (inc.fs - c.fs).norm() / dfs.norm();
            eprintln!(
                "{law} δ0 {delta0:e} dδ {ddelta:e}: Fs {:?} vs law2 {:?} (rel {err:.2e})",
                inc.fs, c.fs
            );
            assert!(err < 1e-3, "{law}: shear {:?} vs law2 {:?}", inc.fs, c.fs);
        }
    }
}

/// A dense REFD state (200 spheres) consolidated under Hertz–Mindlin to 1e5 Pa, top wall
/// servoed at −1e5 Pa, the others fixed, relaxed to unb < 1e-5 (as tests/hertz_mindlin.rs
/// `explicit_and_quasi_static_agree_under_hertz_mindlin`).
fn hm_dense() -> &'static DemState {
    static ST: OnceLock<DemState> = OnceLock::new();
    ST.get_or_init(|| {
        let n = 200;
        let spec = CloudSpec {
            psd: consolidate::yade_psd(),
            n,
            bbox: Aabb::new([0.0; 3], box_for_count(&Psd::glass_beads(), n, 1.0, 0.39)),
            porosity: 0.65,
            max_try: 1000,
        };
        let p = ConsolidateParams {
            law: HM,
            protocol: Protocol::Refd(Refd::default()),
            ..Default::default()
        };
        let r = consolidate::consolidate_cloud(&spec, 1, &p).unwrap();
        assert_eq!(r.state.law, HM);
        let mut st = r.state;
        for w in 0..6 {
            st.walls[w].control = WallControl::Fixed;
            st.walls[w].vel = 0.0;
        }
        st.walls[3].control = WallControl::Stress(GOAL);
        let mut s = Explicit::new(st, ActiveSetParams::default().explicit).unwrap();
        s.relax(1e-5, 1000, 200_000).unwrap();
        let mut st0 = s.snapshot();
        for v in st0
            .spheres
            .vel
            .iter_mut()
            .chain(st0.spheres.angvel.iter_mut())
        {
            *v = V3::zeros();
        }
        st0
    })
}

const GOAL: f64 = -1e5;

/// Δε of the explicit solver for the top goal × (1 + `inc`): loaded − unloaded over the same
/// iterations (cancels the drift), run until the loaded run's unbalanced force is below 1e-4.
fn explicit_de(st0: &DemState, inc: f64) -> f64 {
    let ep = ActiveSetParams::default().explicit;
    let h = |s: &Explicit| s.state().walls[3].pos - s.state().walls[2].pos;
    let mut unl = Explicit::new(st0.clone(), ep).unwrap();
    let mut lod = Explicit::new(st0.clone(), ep).unwrap();
    lod.set_wall_control(3, WallControl::Stress(GOAL * (1.0 + inc)));
    let mut iters = 0;
    loop {
        lod.run(1000).unwrap();
        unl.run(1000).unwrap();
        iters += 1000;
        if lod.unbalanced_force() < 1e-4 && iters >= 2000 || iters >= 100_000 {
            break;
        }
    }
    assert!(lod.unbalanced_force() < 1e-4, "explicit did not relax");
    (h(&unl) / h(&lod)).ln()
}

/// The active set under Hertz–Mindlin on the dense state, for a 1e-3 and a 2e-2 increase of
/// the top stress (the larger one moves spheres by about a third of the skin, near the most a
/// step takes without falling back): a quasi-static step (no fallback) converged to its
/// tolerance; every contact's force is the law's at its overlap (|Fn| = kno·δ^{3/2},
/// |Fs| ≤ tan φ·|Fn|); the first-moment identity holds to 1e-6 (every sphere in force
/// balance) and the top wall's force changes by the goal's change; Δε within 1 % of the
/// explicit solver's (as the frozen-network solver's, tests/hertz_mindlin.rs).
///
/// The active set follows the law along the step, the frozen-network solver extrapolates its
/// tangent at the start: for Hertz contacts at fixed fabric σ ∝ ε^{3/2}, so the linear
/// extrapolation overestimates Δε by x/6 for a relative stress increase x (ε ∝ σ^{2/3}:
/// (2/3)x against (2/3)x − x²/9). The frozen/active-set ratio − 1 is that, within a factor 2
/// (the fabric is not affine), at 2e-2 (3.3e-3 expected).
#[test]
fn active_set_runs_hertz_mindlin() {
    let st0 = hm_dense();
    let n = st0.spheres.len();
    let h0 = st0.walls[3].pos - st0.walls[2].pos;
    for inc in [1e-3, 2e-2] {
        let de_expl = explicit_de(st0, inc);
        let mut st = st0.clone();
        let mut qs = ActiveSet::new(&st, 3, ActiveSetParams::default()).unwrap();
        let mut load = Load::zeros(n);
        load.wall_goal = GOAL * inc;
        let lhs0 = contact_moment(st.contacts.iter(), &st.spheres);
        let rhs0 = applied_moment(st.contacts.iter(), &st.spheres);
        let rep = qs.step(&mut st, &load).unwrap();
        let frozen = QuasiStatic::new(st0, Some(3)).unwrap();
        let du = frozen
            .solve(&vec![V3::zeros(); n], GOAL * inc * st0.wall_area(3))
            .du_wall;
        let de_frozen = (h0 / (h0 + du)).ln();
        eprintln!(
            "inc {inc:e}: Δε explicit {de_expl:.6e}, active set {:.6e} (rel {:.2e}), frozen \
             {de_frozen:.6e} (rel {:.2e}); {rep:?}",
            rep.strain,
            rel(rep.strain, de_expl),
            rel(de_frozen, de_expl)
        );
        assert_eq!(rep.solver, SolverUsed::QuasiStatic);
        assert!(rep.residual < ActiveSetParams::default().tol);
        for c in &st.contacts {
            let fnn = c.normal.dot(&c.fn_);
            assert!(rel(fnn, HM.normal_force(c.kn, c.delta)) < 1e-12);
            assert!(c.fs.norm() <= c.tan_phi * fnn * (1.0 + 1e-12));
        }
        let dl = contact_moment(st.contacts.iter(), &st.spheres) - lhs0;
        let dr = applied_moment(st.contacts.iter(), &st.spheres) - rhs0;
        let gap = (dl - dr).norm() / dl.norm();
        assert!(gap < 1e-6, "first-moment identity off by {gap:e}");
        // The top wall's contact force changed by −Δgoal·A (its force balance).
        let top = |s: &DemState| -> f64 {
            -s.contacts
                .iter()
                .filter(|c| c.id1 == 3)
                .map(|c| c.fn_.y)
                .sum::<f64>()
        };
        let want = -(GOAL * inc) * st0.wall_area(3);
        assert!(rel(top(&st) - top(st0), want) < 1e-6);
        assert!(
            rel(rep.strain, de_expl) < 0.01,
            "Δε {} vs explicit {de_expl}",
            rep.strain
        );
        let over = de_frozen / rep.strain - 1.0;
        eprintln!(
            "frozen / active set − 1 = {over:.3e} (Hertz at fixed fabric: {:.3e})",
            inc / 6.0
        );
        if inc > 1e-2 {
            assert!(
                over > inc / 12.0 && over < inc / 3.0,
                "frozen over active set {over:e}"
            );
        }
    }
}
