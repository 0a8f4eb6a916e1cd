//! Quasi-static DEM with an active set (dem.md §15.3): analytic slip, opening and contact
//! creation; the first-moment identity (dem.md §11.3); agreement with the explicit solver on
//! the elastic response of YADE's consolidated 1000-sphere state (dem.md §15.5;
//! tests/fixtures/yade-mech); fallback to the explicit solver; determinism.

mod common;
use porestudy::mechanics::dem::active_set::{
    ActiveSet, ActiveSetParams, FallbackReason, Load, SolverUsed,
};
use porestudy::mechanics::dem::contact_law::{ip2_stiffness, wall_sphere_geom};
use porestudy::mechanics::dem::quasi_static::QuasiStatic;
use porestudy::mechanics::dem::stress::{applied_moment, contact_moment};
use porestudy::mechanics::dem::{
    io, Contact, DemState, Explicit, Material, WallControl, N_WALLS, V3,
};

/// meta.json `goal_top` (YADE, tension > 0).
const GOAL_TOP: f64 = -99999.45200949117;

fn mat(friction_deg: f64) -> Material {
    Material {
        young: 15e7,
        ks_kn: 0.4,
        friction_deg,
        density: 2600.0,
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// YADE's consolidated state of the thesis script (README there): spheres 30°, walls
/// frictionless; top wall servo at its current stress, the other walls fixed.
fn yade_1k() -> DemState {
    let mut st = common::yade_oedometer_state();
    st.walls[3].control = WallControl::Stress(GOAL_TOP);
    st
}

/// Wall–sphere contact in equilibrium with a normal force `f` on the sphere (Ip2 with
/// refR1 = refR2 = r, Ig2 box–sphere geometry; dem.md §2.2, §3).
fn wall_contact(st: &DemState, w: usize, k: usize, f: f64) -> Contact {
    let r = st.spheres.radius[k];
    let (kn, ks, tan_phi) = ip2_stiffness(&st.wall_mat, r, &st.sphere_mat, r);
    let g = wall_sphere_geom(&st.walls[w], &st.spheres.pos[k], r);
    assert!(rel(kn * g.delta, f) < 1e-12);
    Contact {
        id1: w as u32,
        id2: (k + N_WALLS) as u32,
        kn,
        ks,
        tan_phi,
        normal: g.normal,
        delta: g.delta,
        point: g.point,
        fn_: g.normal * f,
        fs: V3::zeros(),
    }
}

/// One sphere (rotations blocked) pressed by N on a frictional floor, the x_max wall a gap g
/// away. A tangential force T below tan φ·N sticks with u_x = T/ks, Fs = −T (thesis eq. 3.27).
/// Above it the floor contact slips with |Fs| = tan φ·N (eq. 3.30, radial return), the sphere
/// slides over the gap and a new contact with the side wall (kn = E·r) carries the rest:
/// u_x = g + (T − tan φ·N)/kn.
#[test]
fn slip_on_a_frictional_wall_and_new_contact() {
    let phi = 20.0f64;
    let mu = phi.to_radians().tan();
    let (r, nf, gap) = (0.5, 1.0e4, 1e-3);
    let kn = 15e7 * r;
    let build = || {
        let mut st = DemState::new_box([-5.0, 0.0, -5.0], [r + gap, 5.0, 5.0], mat(phi), mat(phi));
        st.spheres.push(V3::new(0.0, r - nf / kn, 0.0), r, 2600.0);
        st.spheres.perm_force[0] = V3::new(0.0, -nf, 0.0);
        st.spheres.blocked[0] = 0b111000;
        st.walls[3].control = WallControl::Stress(-1.0);
        st.contacts = vec![wall_contact(&st, 2, 0, nf)];
        st
    };
    // Stick.
    let mut st = build();
    let mut qs = ActiveSet::new(&st, 3, ActiveSetParams::default()).unwrap();
    let t = 0.5 * mu * nf;
    let mut load = Load::zeros(1);
    load.sphere_force[0] = V3::new(t, 0.0, 0.0);
    let rep = qs.step(&mut st, &load).unwrap();
    assert_eq!(rep.solver, SolverUsed::QuasiStatic);
    assert_eq!((rep.slipping, rep.opened, rep.added), (0, 0, 0));
    let ux = st.spheres.pos[0].x;
    assert!(
        rel(ux, t / (0.4 * kn)) < 1e-9,
        "u {ux} vs T/ks {}",
        t / (0.4 * kn)
    );
    assert!(rel(st.contacts[0].fs.x, -t) < 1e-9);
    assert!(rep.residual < 1e-8);
    // Slip and contact creation. The side force is a third of the load, so checking it to
    // 1e-9 needs the residual well below the default 1e-8·|ΔF|: tol 1e-12.
    let mut st = build();
    let tight = ActiveSetParams {
        tol: 1e-12,
        ..Default::default()
    };
    let mut qs = ActiveSet::new(&st, 3, tight).unwrap();
    let t = 1.5 * mu * nf;
    load.sphere_force[0] = V3::new(t, 0.0, 0.0);
    let rep = qs.step(&mut st, &load).unwrap();
    eprintln!("slip: {rep:?}");
    assert_eq!(rep.solver, SolverUsed::QuasiStatic);
    assert_eq!((rep.slipping, rep.opened, rep.added), (1, 0, 1));
    assert_eq!(st.contacts.len(), 2);
    // The contact list is sorted by (id1, id2) (detect::merge), so the side wall (id 1)
    // comes before the floor (id 2).
    let floor = st
        .contacts
        .iter()
        .find(|c| c.id1 == 2)
        .expect("floor contact");
    let side = st
        .contacts
        .iter()
        .find(|c| c.id1 == 1)
        .expect("side-wall contact");
    assert!(rel(floor.fs.norm(), mu * nf) < 1e-9, "Fs {:?}", floor.fs);
    assert!(floor.fs.x < 0.0 && floor.fs.y == 0.0);
    assert!(rel(floor.fn_.y, nf) < 1e-9);
    assert!(rel(-side.fn_.x, t - mu * nf) < 1e-9, "side {:?}", side.fn_);
    let want = gap + (t - mu * nf) / kn;
    assert!(
        rel(st.spheres.pos[0].x, want) < 1e-9,
        "u {} vs {want}",
        st.spheres.pos[0].x
    );
    // The Coulomb cap holds on every contact of the result.
    for c in &st.contacts {
        assert!(c.fs.norm() <= c.tan_phi * c.fn_.norm() * (1.0 + 1e-12));
    }
}

/// One sphere held between the x walls with prestress Q (only x free, frictionless): a push
/// F = 3Q toward x_max opens the x_min contact (its trial force Q − F/2 < 0), and the x_max
/// contact carries F alone: u = (F − Q)/kn (dem.md §15.3 step 3, opening).
#[test]
fn contact_pulled_apart_opens() {
    let (r, q) = (0.5, 2.0e3);
    let kn = 15e7 * r;
    let d = q / kn;
    let mut st = DemState::new_box([-r + d, -5.0, -5.0], [r - d, 5.0, 5.0], mat(0.0), mat(0.0));
    st.spheres.push(V3::zeros(), r, 2600.0);
    st.spheres.blocked[0] = 0b111110;
    st.walls[3].control = WallControl::Stress(-1.0);
    st.contacts = vec![wall_contact(&st, 0, 0, q), wall_contact(&st, 1, 0, q)];
    let mut qs = ActiveSet::new(&st, 3, ActiveSetParams::default()).unwrap();
    // Below the limit (F = Q): both stay, each changes by F/2.
    let mut s1 = st.clone();
    let mut load = Load::zeros(1);
    load.sphere_force[0] = V3::new(q, 0.0, 0.0);
    let rep = qs.step(&mut s1, &load).unwrap();
    assert_eq!((rep.opened, s1.contacts.len()), (0, 2));
    assert!(rel(s1.contacts[0].fn_.x, 0.5 * q) < 1e-9);
    assert!(rel(s1.spheres.pos[0].x, 0.5 * q / kn) < 1e-9);
    // Beyond: the x_min contact opens.
    let mut s2 = st.clone();
    let mut qs = ActiveSet::new(&st, 3, ActiveSetParams::default()).unwrap();
    load.sphere_force[0] = V3::new(3.0 * q, 0.0, 0.0);
    let rep = qs.step(&mut s2, &load).unwrap();
    eprintln!("open: {rep:?}");
    assert_eq!(rep.solver, SolverUsed::QuasiStatic);
    assert_eq!((rep.opened, rep.added, s2.contacts.len()), (1, 0, 1));
    assert_eq!(s2.contacts[0].id1, 1);
    assert!(rel(-s2.contacts[0].fn_.x, 3.0 * q) < 1e-9);
    assert!(rel(s2.spheres.pos[0].x, 2.0 * q / kn) < 1e-9);
    // The opening changed the tangent: the second solve is not the direct one with the first
    // factor. With the default PCG-on-the-old-factor design (module doc) this 1-DOF system is
    // solved by one PCG iteration, not a second factorisation, so require either.
    assert!(rep.iterations >= 2, "one solve per status");
    assert!(
        rep.factorizations >= 2 || rep.pcg_iterations >= 1,
        "the opening changed the tangent"
    );
}

/// Spheres with at least 4 contacts (the load-carrying skeleton; fewer can be mechanisms).
fn loaded_spheres(st: &DemState) -> Vec<usize> {
    let mut count = vec![0usize; st.spheres.len()];
    for c in &st.contacts {
        count[c.id2 as usize - N_WALLS] += 1;
        if c.id1 as usize >= N_WALLS {
            count[c.id1 as usize - N_WALLS] += 1;
        }
    }
    (0..count.len()).filter(|&k| count[k] >= 4).collect()
}

/// First-moment identity (dem.md §11.3) for a quasi-static increment on YADE's 1k state: a
/// fluid-like body-force field (downward, growing with height, 1e-3 of the mean contact force)
/// plus a 1e-3 change of the top goal. Δ(Σ_p S_p) = Δ(Σ_wall f_{w→s} ⊗ x_c + Σ_p F_p ⊗ x_p)
/// to 1e-6 of |Δ Σ_p S_p|; it holds only if every sphere is in force balance.
#[test]
fn first_moment_identity_quasi_static() {
    let mut st = yade_1k();
    let fmean = st.contacts.iter().map(|c| c.fn_.norm()).sum::<f64>() / st.contacts.len() as f64;
    let h = st.box_size().y;
    let mut load = Load::zeros(st.spheres.len());
    for k in loaded_spheres(&st) {
        let y = st.spheres.pos[k].y - st.walls[2].pos;
        load.sphere_force[k] = V3::new(0.0, -1e-3 * fmean * y / h, 0.0);
    }
    load.wall_goal = 1e-3 * GOAL_TOP;
    let lhs0 = contact_moment(st.contacts.iter(), &st.spheres);
    let rhs0 = applied_moment(st.contacts.iter(), &st.spheres);
    let top0 = -st
        .contacts
        .iter()
        .filter(|c| c.id1 == 3)
        .map(|c| c.fn_.y)
        .sum::<f64>();
    let mut qs = ActiveSet::new(&st, 3, ActiveSetParams::default()).unwrap();
    let rep = qs.step(&mut st, &load).unwrap();
    eprintln!("identity step: {rep:?}");
    assert_eq!(rep.solver, SolverUsed::QuasiStatic);
    let dl = contact_moment(st.contacts.iter(), &st.spheres) - lhs0;
    let dr = applied_moment(st.contacts.iter(), &st.spheres) - rhs0;
    let gap = (dl - dr).norm() / dl.norm();
    eprintln!("Δ moment {:.6e}, relative gap {gap:e}", dl.norm());
    assert!(gap < 1e-6, "first-moment identity off by {gap:e}");
    // The top-wall force balance (dem.md §16.2) of the increment: the contacts' force on the
    // top wall (−Σ fn_ of its contacts, fn_ being the force on the sphere) changes by
    // −Δgoal·A. Only the increment is exact: YADE's servo leaves the saved state off its goal
    // by ≈7e-6 (relative), and the quasi-static step balances increments.
    let top = |s: &DemState| -> f64 {
        -s.contacts
            .iter()
            .filter(|c| c.id1 == 3)
            .map(|c| c.fn_.y)
            .sum::<f64>()
    };
    let dtop = top(&st) - top0;
    let want = -(GOAL_TOP * 1e-3) * st.wall_area(3);
    assert!(
        rel(dtop, want) < 1e-6,
        "top wall force change {dtop} vs {want}"
    );
}

/// Explicit relaxation of the YADE state in the oedometer to unb < 1e-5.
fn relaxed() -> DemState {
    let p = ActiveSetParams::default().explicit;
    let mut s = Explicit::new(yade_1k(), p).unwrap();
    let it = s.relax(1e-5, 1000, 100_000).unwrap();
    eprintln!("relaxed in {it} iterations, unb {:e}", s.unbalanced_force());
    let mut st = s.snapshot();
    for v in st
        .spheres
        .vel
        .iter_mut()
        .chain(st.spheres.angvel.iter_mut())
    {
        *v = V3::zeros();
    }
    st
}

/// Explicit and quasi-static solvers agree on the elastic response (issue 13; dem.md §15.5):
/// on the relaxed YADE state, a 1e-3 increase of the top stress. The explicit response is
/// loaded − unloaded over the same iterations (cancels the residual drift), run until the
/// loaded run's unbalanced force is below 1e-4. Δε within 1 %, and the change of every
/// contact force within 1e-3 of the largest contact force.
#[test]
fn explicit_and_quasi_static_agree() {
    let st0 = relaxed();
    let h = |s: &Explicit| s.state().walls[3].pos - s.state().walls[2].pos;
    let p = ActiveSetParams::default().explicit;
    let mut unl = Explicit::new(st0.clone(), p).unwrap();
    let mut lod = Explicit::new(st0.clone(), p).unwrap();
    lod.set_wall_control(3, WallControl::Stress(GOAL_TOP * 1.001));
    let mut iters = 0;
    loop {
        lod.run(1000).unwrap();
        unl.run(1000).unwrap();
        iters += 1000;
        if lod.unbalanced_force() < 1e-4 && iters >= 2000 || iters >= 50_000 {
            break;
        }
    }
    let unb = lod.unbalanced_force();
    assert!(unb < 1e-4, "explicit did not relax: unb {unb:e}");
    let de_expl = (h(&unl) / h(&lod)).ln();
    let mut st = st0.clone();
    let mut qs = ActiveSet::new(&st, 3, ActiveSetParams::default()).unwrap();
    let mut load = Load::zeros(st.spheres.len());
    load.wall_goal = GOAL_TOP * 1e-3;
    let rep = qs.step(&mut st, &load).unwrap();
    let de_qs = rep.strain;
    eprintln!(
        "{iters} explicit iterations (unb {unb:e}); Δε explicit {de_expl:.6e}, quasi-static \
         {de_qs:.6e} (rel {:.2e}); {rep:?}",
        rel(de_qs, de_expl)
    );
    // Cross-check: the frozen-network solver (quasi_static.rs) on the same state and load.
    let frozen = QuasiStatic::new(&st0, Some(3)).unwrap();
    let zero = vec![V3::zeros(); st0.spheres.len()];
    let inc = frozen.solve(&zero, GOAL_TOP * 1e-3 * st0.wall_area(3));
    let h0 = st0.walls[3].pos - st0.walls[2].pos;
    let de_frozen = (h0 / (h0 + inc.du_wall)).ln();
    eprintln!(
        "frozen network Δε {de_frozen:.6e} (rel to active set {:.2e})",
        rel(de_frozen, de_qs)
    );
    assert_eq!(rep.solver, SolverUsed::QuasiStatic);
    assert!(
        rel(de_qs, de_expl) < 0.01,
        "Δε {de_qs} vs explicit {de_expl}"
    );
    // Contact-force field: change per contact on contacts present in all three states.
    let key = |c: &Contact| (c.id1, c.id2);
    let fmax = st0
        .contacts
        .iter()
        .map(|c| c.force().norm())
        .fold(0.0, f64::max);
    let e_unl: std::collections::HashMap<_, _> =
        unl.contacts().map(|c| (key(c), c.force())).collect();
    let e_lod: std::collections::HashMap<_, _> =
        lod.contacts().map(|c| (key(c), c.force())).collect();
    let q0: std::collections::HashMap<_, _> =
        st0.contacts.iter().map(|c| (key(c), c.force())).collect();
    let mut worst: f64 = 0.0;
    let mut dmax: f64 = 0.0;
    let mut n = 0;
    for c in &st.contacts {
        let k = key(c);
        if let (Some(a), Some(b), Some(f0)) = (e_unl.get(&k), e_lod.get(&k), q0.get(&k)) {
            let d_expl = b - a;
            let d_qs = c.force() - f0;
            worst = worst.max((d_qs - d_expl).norm());
            dmax = dmax.max(d_qs.norm());
            n += 1;
        }
    }
    eprintln!(
        "{n} common contacts: max |ΔF_qs − ΔF_expl| = {worst:.3e} N = {:.2e} of max |F| \
         ({fmax:.3e} N); max |ΔF_qs| = {dmax:.3e} N",
        worst / fmax
    );
    assert!(n > 2000);
    assert!(
        worst < 1e-3 * fmax,
        "contact forces differ by {:.2e} of max",
        worst / fmax
    );
}

/// A load on a rattler (no contact) cannot be carried quasi-statically: the step is handed to
/// the explicit solver and the report says so.
#[test]
fn loaded_rattler_falls_back_to_explicit() {
    let mut st = yade_1k();
    let mut count = vec![0usize; st.spheres.len()];
    for c in &st.contacts {
        count[c.id2 as usize - N_WALLS] += 1;
        if c.id1 as usize >= N_WALLS {
            count[c.id1 as usize - N_WALLS] += 1;
        }
    }
    let k = count
        .iter()
        .position(|&c| c == 0)
        .expect("the YADE state has rattlers");
    // Settling off: the documented fallback (dem.md §15.3 step 5 (ii)).
    let params = ActiveSetParams {
        fallback_unb: 1e-3,
        fallback_max_iter: 20_000,
        settle_rattlers: false,
        ..Default::default()
    };
    let mut qs = ActiveSet::new(&st, 3, params).unwrap();
    let mut load = Load::zeros(st.spheres.len());
    load.sphere_force[k] = V3::new(0.0, -1.0, 0.0);
    let y0 = st.spheres.pos[k].y;
    let rep = qs.step(&mut st, &load).unwrap();
    eprintln!("rattler: {rep:?}");
    match rep.solver {
        SolverUsed::ExplicitFallback {
            reason: FallbackReason::LoadedRattler { sphere },
            from_quasi_static,
            unbalanced,
            ..
        } => {
            assert_eq!(sphere, k);
            assert!(!from_quasi_static);
            assert!(unbalanced < 1e-3, "unb {unbalanced}");
        }
        other => panic!("expected a rattler fallback, got {other:?}"),
    }
    // The rattler fell onto the skeleton and now has contacts.
    assert!(st.spheres.pos[k].y < y0);
    assert!(st
        .contacts
        .iter()
        .any(|c| c.id2 as usize == k + N_WALLS || c.id1 as usize == k + N_WALLS));
    assert!(rel(st.spheres.perm_force[k].y, -1.0) < 1e-15);
    // Without the fallback the same step is an error naming the reason.
    let params = ActiveSetParams {
        fallback: false,
        settle_rattlers: false,
        ..Default::default()
    };
    let mut st = yade_1k();
    let mut qs = ActiveSet::new(&st, 3, params).unwrap();
    let err = qs.step(&mut st, &load).unwrap_err().to_string();
    assert!(
        err.contains(&format!("sphere {k} is loaded but has no contact")),
        "{err}"
    );
}

/// A rattler whose force is rounding (≤ `rattler_load_tol` = 1e-7 of the largest sphere force,
/// e.g. the net fluid force on a grain inside one saturated region) stays free: the step is
/// solved quasi-statically, the rattler does not move and its force is kept as a permanent
/// force. Ten times above the tolerance the same rattler is a loaded one (the fallback).
#[test]
fn rounding_level_force_on_a_rattler_is_left_free() {
    let st0 = yade_1k();
    let mut count = vec![0usize; st0.spheres.len()];
    for c in &st0.contacts {
        count[c.id2 as usize - N_WALLS] += 1;
        if c.id1 as usize >= N_WALLS {
            count[c.id1 as usize - N_WALLS] += 1;
        }
    }
    let k = count.iter().position(|&c| c == 0).expect("a rattler");
    let j = count
        .iter()
        .position(|&c| c >= 6)
        .expect("a well-connected sphere");
    let params = ActiveSetParams {
        settle_rattlers: false,
        fallback: false,
        ..Default::default()
    };
    // 1 N, as the rattler test above (a much smaller load meets the rounding floor of the
    // residual, a difference of contact forces ~1e3 larger, before the 1e-8 tolerance).
    let f = 1.0;
    let mut load = Load::zeros(st0.spheres.len());
    load.sphere_force[j] = V3::new(0.0, -f, 0.0);
    load.sphere_force[k] = V3::new(0.0, -0.5e-7 * f, 0.0);
    let mut st = st0.clone();
    let mut qs = ActiveSet::new(&st, 3, params).unwrap();
    let rep = qs.step(&mut st, &load).unwrap();
    assert_eq!(rep.solver, SolverUsed::QuasiStatic, "{rep:?}");
    assert_eq!(st.spheres.pos[k], st0.spheres.pos[k]);
    assert_eq!(st.spheres.perm_force[k], load.sphere_force[k]);
    assert!(st.spheres.pos[j].y < st0.spheres.pos[j].y);
    // Above the tolerance: a loaded rattler (an error with the fallback off).
    load.sphere_force[k] = V3::new(0.0, -1e-6 * f, 0.0);
    let mut st = st0.clone();
    let mut qs = ActiveSet::new(&st, 3, params).unwrap();
    let err = qs.step(&mut st, &load).unwrap_err().to_string();
    assert!(
        err.contains(&format!("sphere {k} is loaded but has no contact")),
        "{err}"
    );
}

/// More status changes than `max_change_fraction` allows also fall back (here 0: any slip).
#[test]
fn too_many_changes_fall_back() {
    let mut st = yade_1k();
    let params = ActiveSetParams {
        max_change_fraction: 0.0,
        min_changes: 0,
        fallback_unb: 1e-3,
        fallback_max_iter: 20_000,
        ..Default::default()
    };
    let mut qs = ActiveSet::new(&st, 3, params).unwrap();
    let mut load = Load::zeros(st.spheres.len());
    load.wall_goal = 0.05 * GOAL_TOP;
    let rep = qs.step(&mut st, &load).unwrap();
    eprintln!("5 % load step: {rep:?}");
    match rep.solver {
        SolverUsed::ExplicitFallback {
            reason: FallbackReason::TooManyChanges { .. },
            from_quasi_static,
            ..
        } => assert!(from_quasi_static),
        other => panic!("expected a fallback, got {other:?}"),
    }
    assert!(rep.strain > 0.0, "compressed: {}", rep.strain);
}

/// Same state and load give bit-identical results with 1 and 2 rayon threads (the explicit
/// fallback is parallel; the quasi-static solve is sequential).
#[test]
fn deterministic_across_threads() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut st = yade_1k();
            let mut qs = ActiveSet::new(&st, 3, ActiveSetParams::default()).unwrap();
            let mut load = Load::zeros(st.spheres.len());
            load.wall_goal = 1e-3 * GOAL_TOP;
            let a = qs.step(&mut st, &load).unwrap();
            let mut s2 = st.clone();
            let params = ActiveSetParams {
                max_change_fraction: 0.0,
                min_changes: 0,
                fallback_max_iter: 2000,
                ..Default::default()
            };
            let mut qs2 = ActiveSet::new(&s2, 3, params).unwrap();
            load.wall_goal = 0.05 * GOAL_TOP;
            let b = qs2.step(&mut s2, &load).unwrap();
            format!(
                "{a:?}\n{b:?}\n{}\n{}",
                io::to_string(&st),
                io::to_string(&s2)
            )
        })
    };
    assert!(run(1) == run(2), "1 and 2 threads differ");
}

/// The coupled oedometer's case: a force on every sphere, rattlers included (fluid forces,
/// dem.md §9), on YADE's loose 1k state, three equal increments. With `settle_rattlers`
/// (dem.md §15.3 step 5 (i)) each loaded rattler is first moved along its force into a pocket
/// of the fixed packing (frictionless, one body at a time); the increment is then solved
/// quasi-statically with the new contacts, or, when the settled rattlers form a mechanism
/// (a rattler settled on another is not in the pocket of the pair), handed to the explicit
/// solver from the settled state (step 5 (ii)). Either way: every sphere ends with a contact,
/// and a quasi-static step satisfies the first-moment identity (dem.md §11.3), i.e. every
/// sphere is in force balance; later increments, with the rattlers now in contact, are
/// reported as they go.
#[test]
fn loaded_rattlers_settle() {
    let mut st = yade_1k();
    let fmean = st.contacts.iter().map(|c| c.fn_.norm()).sum::<f64>() / st.contacts.len() as f64;
    let n = st.spheres.len();
    let mut count = vec![0usize; n];
    for c in &st.contacts {
        count[c.id2 as usize - N_WALLS] += 1;
        if c.id1 as usize >= N_WALLS {
            count[c.id1 as usize - N_WALLS] += 1;
        }
    }
    let rattlers: Vec<usize> = (0..n).filter(|&k| count[k] == 0).collect();
    assert!(rattlers.len() > 10, "{} rattlers", rattlers.len());
    let mut load = Load::zeros(n);
    for f in load.sphere_force.iter_mut() {
        *f = V3::new(0.0, -1e-4 * fmean, 0.0);
    }
    let mut qs = ActiveSet::new(&st, 3, ActiveSetParams::default()).unwrap();
    for step in 0..3 {
        let lhs0 = contact_moment(st.contacts.iter(), &st.spheres);
        let rhs0 = applied_moment(st.contacts.iter(), &st.spheres);
        let t0 = std::time::Instant::now();
        let rep = qs.step(&mut st, &load).unwrap();
        eprintln!(
            "step {step} (all spheres loaded, {} rattlers at the start): {:.3} s, {rep:?}",
            rattlers.len(),
            t0.elapsed().as_secs_f64()
        );
        if step == 0 {
            assert_eq!(rep.settled, rattlers.len());
        }
        let mut touched = vec![false; n];
        for c in &st.contacts {
            touched[c.id2 as usize - N_WALLS] = true;
            if c.id1 as usize >= N_WALLS {
                touched[c.id1 as usize - N_WALLS] = true;
            }
        }
        assert!(touched.iter().all(|&t| t), "a loaded sphere has no contact");
        if rep.solver == SolverUsed::QuasiStatic {
            let dl = contact_moment(st.contacts.iter(), &st.spheres) - lhs0;
            let dr = applied_moment(st.contacts.iter(), &st.spheres) - rhs0;
            let gap = (dl - dr).norm() / dl.norm();
            eprintln!("Δ moment {:.6e}, relative gap {gap:e}", dl.norm());
            assert!(gap < 1e-6, "first-moment identity off by {gap:e}");
        }
        for c in &st.contacts {
            assert!(c.fs.norm() <= c.tan_phi * c.fn_.norm() * (1.0 + 1e-6) + 1e-9 * fmean);
        }
    }
}
