//! Analytic checks of the DEM core (dem.md §16.1): static overlaps, a column in series, the
//! simple cubic oedometer, Coulomb sliding on a wall, energy of the undamped leap-frog, state
//! round trip.

use porestudy::mechanics::dem::contact_law::ip2_stiffness;
use porestudy::mechanics::dem::quasi_static::QuasiStatic;
use porestudy::mechanics::dem::{
    io, DemState, Explicit, ExplicitParams, Material, WallControl, V3,
};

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

/// Two spheres pushed together by ±F settle at the overlap δ = F/kn,
/// kn = 2E·r1r2/(r1 + r2) (thesis eq. 3.28; dem.md §16.1 item 1).
#[test]
fn two_spheres_overlap_is_force_over_kn() {
    let (r1, r2, f) = (0.5, 0.8, 2.0e4);
    let mut st = DemState::new_box([-10.0; 3], [10.0; 3], mat(30.0), mat(0.0));
    st.spheres.push(V3::new(0.0, 0.0, 0.0), r1, 2600.0);
    st.spheres
        .push(V3::new(r1 + r2 - 1e-9, 0.0, 0.0), r2, 2600.0);
    st.spheres.perm_force[0] = V3::new(f, 0.0, 0.0);
    st.spheres.perm_force[1] = V3::new(-f, 0.0, 0.0);
    let mut s = Explicit::new(st, ExplicitParams::default()).unwrap();
    s.relax(1e-12, 100, 100_000).unwrap();
    let c: Vec<_> = s.contacts().copied().collect();
    assert_eq!(c.len(), 1);
    let kn = 2.0 * 15e7 * r1 * r2 / (r1 + r2);
    assert!(rel(c[0].kn, kn) < 1e-15, "kn {} vs {kn}", c[0].kn);
    assert!(rel(c[0].ks, 0.4 * kn) < 1e-15);
    assert!(
        rel(c[0].delta, f / kn) < 1e-9,
        "δ {} vs F/kn {}",
        c[0].delta,
        f / kn
    );
    assert!(s.unbalanced_force() < 1e-12);
}

/// A column of spheres of different radii between the fixed bottom wall and a servo top wall
/// (lateral DOFs blocked): every contact carries F = σ·A, so δ_i = F/k_i and the height is
/// Σ 2r − Σ F/k_i (dem.md §16.1 item 5; wall contacts kn = E·r, D2).
#[test]
fn column_in_series() {
    let radii = [0.5, 0.7, 0.4, 0.6];
    let sigma = -2.0e5;
    let mut st = DemState::new_box([-1.0, 0.0, -1.0], [1.0, 10.0, 1.0], mat(30.0), mat(0.0));
    let mut y = 0.0;
    for &r in &radii {
        st.spheres.push(V3::new(0.0, y + r - 1e-9, 0.0), r, 2600.0);
        y += 2.0 * r;
    }
    st.walls[3].pos = y - 1e-9;
    for b in &mut st.spheres.blocked {
        *b = 0b000101; // x and z translations blocked
    }
    st.walls[3].control = WallControl::Stress(sigma);
    let mut s = Explicit::new(st, ExplicitParams::default()).unwrap();
    s.relax(1e-11, 1000, 400_000).unwrap();
    let area = 4.0;
    let f = -sigma * area;
    let e = 15e7;
    let m = mat(30.0);
    let mut compliance = 0.0;
    let mut want_k = vec![e * radii[0]];
    for i in 0..radii.len() - 1 {
        want_k.push(ip2_stiffness(&m, radii[i], &m, radii[i + 1]).0);
    }
    want_k.push(e * radii[radii.len() - 1]);
    for k in &want_k {
        compliance += 1.0 / k;
    }
    let c: Vec<_> = s.contacts().copied().collect();
    assert_eq!(c.len(), radii.len() + 1);
    // Contacts sorted by (id1, id2): bottom wall (2)–sphere 0, top wall (3)–last sphere, then
    // sphere pairs.
    let order = [0usize, 4, 1, 2, 3];
    for (ci, &ki) in c.iter().zip(&order) {
        assert!(
            rel(ci.kn, want_k[ki]) < 1e-14,
            "kn {} vs {}",
            ci.kn,
            want_k[ki]
        );
        assert!(
            rel(ci.delta, f / want_k[ki]) < 1e-6,
            "δ {} vs {}",
            ci.delta,
            f / want_k[ki]
        );
    }
    let h = s.state().walls[3].pos - s.state().walls[2].pos;
    let h_want = 2.0 * radii.iter().sum::<f64>() - f * compliance;
    assert!(
        (h - h_want).abs() < 1e-6 * f * compliance,
        "h {h} vs {h_want}"
    );
    assert!(rel(s.wall_stress(3), sigma) < 1e-6);
}

/// Simple cubic lattice (m × m columns of n spheres, d = 2r) in the oedometer: lateral walls
/// and bottom fixed, top servo. Columns are n + 1 springs kn = E·r in series, so
/// E_oed = Δσ·h/Δh = E·h/(4r(n + 1)) → E·n/(2(n + 1)) → kn/d for n → ∞ (dem.md §16.1 item 4).
#[test]
fn simple_cubic_oedometer_modulus() {
    let (m, n, r) = (3usize, 4usize, 0.5);
    let d = 2.0 * r;
    let e = 15e7;
    let mut st = DemState::new_box(
        [0.0; 3],
        [m as f64 * d, n as f64 * d, m as f64 * d],
        mat(30.0),
        mat(0.0),
    );
    for i in 0..m {
        for j in 0..n {
            for k in 0..m {
                st.spheres.push(
                    V3::new(r + i as f64 * d, r + j as f64 * d, r + k as f64 * d),
                    r,
                    2600.0,
                );
            }
        }
    }
    let s0 = -1.0e5;
    st.walls[3].control = WallControl::Stress(s0);
    let mut s = Explicit::new(st, ExplicitParams::default()).unwrap();
    s.relax(1e-10, 1000, 500_000).unwrap();
    let h0 = s.state().walls[3].pos - s.state().walls[2].pos;
    let sig0 = s.wall_stress(3);
    s.set_wall_control(3, WallControl::Stress(s0 * 1.001));
    s.relax(1e-10, 1000, 500_000).unwrap();
    let h1 = s.state().walls[3].pos - s.state().walls[2].pos;
    let sig1 = s.wall_stress(3);
    let e_oed = -(sig1 - sig0) * h0 / (h0 - h1);
    let want = e * h0 / (4.0 * r * (n as f64 + 1.0));
    assert!(rel(e_oed, want) < 1e-5, "E_oed {e_oed} vs {want}");
    // The n → ∞ limit kn/d = E/2 is approached as n/(n + 1).
    assert!(rel(e_oed, e * n as f64 / (2.0 * (n as f64 + 1.0))) < 3e-3);
    // Quasi-static solver on the same contact state: exact up to the zero-mode shift.
    let snap = s.snapshot();
    let qs = QuasiStatic::new(&snap, Some(3)).unwrap();
    let ds = -1e3; // Δσ (tension > 0): more compression; top n_w = −e_y: df_wall = Δσ·A
    let area = snap.wall_area(3);
    let inc = qs.solve(&vec![V3::zeros(); snap.spheres.len()], ds * area);
    let h = snap.walls[3].pos - snap.walls[2].pos;
    let e_qs = -ds * h / (-inc.du_wall);
    let want = e * h / (4.0 * r * (n as f64 + 1.0));
    assert!(rel(e_qs, want) < 1e-8, "E_qs {e_qs} vs {want}");
}

/// One sphere (rotations blocked) pressed on a frictional wall by N with a tangential force T:
/// below the Coulomb limit it sticks with shear displacement T/ks; above it slides with
/// |Fs| = tan φ·|Fn| and acceleration (T − tan φ·N)/m (thesis eq. 3.30; dem.md §16.1 item 6).
#[test]
fn coulomb_sliding_on_a_wall() {
    let phi = 20.0f64;
    let mu = phi.to_radians().tan();
    let r = 0.5;
    let nforce = 1.0e4;
    let kn = 15e7 * r; // kn_wall = E·r
    let ks = 0.4 * kn;
    let build = |t: f64, damping: f64| {
        let mut st = DemState::new_box([-1e3, 0.0, -5.0], [1e3, 5.0, 5.0], mat(phi), mat(phi));
        st.spheres
            .push(V3::new(0.0, r - nforce / kn, 0.0), r, 2600.0);
        st.spheres.perm_force[0] = V3::new(t, -nforce, 0.0);
        st.spheres.blocked[0] = 0b111000;
        let p = ExplicitParams {
            damping,
            ..Default::default()
        };
        Explicit::new(st, p).unwrap()
    };
    // Stick: T = 0.45 μN (the dynamic overshoot, < 2T, stays below the limit: no slip).
    let t = 0.45 * mu * nforce;
    let mut s = build(t, 0.4);
    s.relax(1e-12, 1000, 200_000).unwrap();
    let c = *s.contacts().next().unwrap();
    assert!(rel(c.fs.x, -t) < 1e-9, "Fs {} vs {}", c.fs.x, -t);
    let ux = s.state().spheres.pos[0].x;
    assert!(rel(ux, t / ks) < 1e-6, "u {ux} vs T/ks {}", t / ks);
    // Slide: T = 1.2 μN, undamped: constant acceleration at the Coulomb limit.
    let t = 1.2 * mu * nforce;
    let mut s = build(t, 0.0);
    let mass = s.state().spheres.mass[0];
    s.run(1000).unwrap();
    let (v1, t1) = (s.state().spheres.vel[0].x, s.time());
    s.run(1000).unwrap();
    let c = *s.contacts().next().unwrap();
    assert!(
        rel(c.fs.norm(), mu * c.fn_.norm()) < 1e-12,
        "Fs {:?} Fn {:?}",
        c.fs,
        c.fn_
    );
    assert!(rel(c.fn_.norm(), nforce) < 1e-9);
    let (v2, t2) = (s.state().spheres.vel[0].x, s.time());
    let a = (t - mu * nforce) / mass;
    let a_meas = (v2 - v1) / (t2 - t1);
    assert!(rel(a_meas, a) < 1e-9, "a {a_meas} vs {a}");
}

/// Undamped frictionless leap-frog conserves the energy: ½m|v̄|² + Σ ½kn·δ² with v̄ the mean of
/// the half-step velocities, to 1e-6 over 10⁴ steps (dem.md §16.1 item 7). A 2×2×2 cluster in
/// a box, prestressed, with persistent contacts.
#[test]
fn energy_conserved_undamped() {
    let r = 0.5;
    let ov = 5e-4; // overlap of every contact at the start
    let d = 2.0 * r - ov;
    let side = d + 2.0 * (r - ov); // walls overlap the outer spheres by ov
    let lo = r - ov;
    let mut st = DemState::new_box([0.0; 3], [side; 3], mat(0.0), mat(0.0));
    let vel = [
        V3::new(0.1, -0.2, 0.05),
        V3::new(-0.15, 0.1, 0.2),
        V3::new(0.05, 0.05, -0.1),
        V3::new(0.2, -0.05, 0.0),
        V3::new(-0.1, 0.15, -0.05),
        V3::new(0.0, -0.1, 0.15),
        V3::new(0.1, 0.1, 0.1),
        V3::new(-0.2, 0.0, -0.15),
    ];
    let mut q = 0;
    for i in 0..2 {
        for j in 0..2 {
            for k in 0..2 {
                st.spheres.push(
                    V3::new(lo + i as f64 * d, lo + j as f64 * d, lo + k as f64 * d),
                    r,
                    2600.0,
                );
                st.spheres.vel[q] = vel[q] * 0.1;
                q += 1;
            }
        }
    }
    let probe = Explicit::new(st.clone(), ExplicitParams::default()).unwrap();
    // ω·dt ≈ 1.4e-3·(dt/dt_crit): run at 1/400 of the stable step.
    let dt = probe.dt() / 400.0;
    let p = ExplicitParams {
        damping: 0.0,
        fixed_dt: Some(dt),
        ..Default::default()
    };
    let mut s = Explicit::new(st, p).unwrap();
    let energy = |s: &Explicit, vprev: &[V3]| {
        let sp = &s.state().spheres;
        let mut ke = 0.0;
        for (k, vp) in vprev.iter().enumerate() {
            let v = (vp + sp.vel[k]) * 0.5;
            ke += 0.5 * sp.mass[k] * v.norm_squared();
        }
        ke + s.elastic_energy()
    };
    let mut e0 = None;
    let mut worst: f64 = 0.0;
    let mut ke_max: f64 = 0.0;
    let n_contacts = {
        s.step().unwrap();
        s.n_contacts()
    };
    assert_eq!(
        n_contacts,
        12 + 24,
        "8 spheres: 12 pair and 24 wall contacts"
    );
    for _ in 0..10_000 {
        let vprev = s.state().spheres.vel.clone();
        s.step().unwrap();
        let e = energy(&s, &vprev);
        let e0 = *e0.get_or_insert(e);
        worst = worst.max((e - e0).abs() / e0);
        ke_max = ke_max.max(s.kinetic_energy());
    }
    assert_eq!(s.n_contacts(), 36, "contacts persisted");
    assert!(worst < 1e-6, "energy drift {worst:e}");
    // The kinetic part is a real fraction of the total, and the drift is small against it too
    // (the test is not vacuous).
    let e_tot = s.kinetic_energy() + s.elastic_energy();
    assert!(ke_max > 1e-3 * e_tot, "KE {ke_max} vs total {e_tot}");
    assert!(
        worst * e_tot < 1e-4 * ke_max,
        "drift {} vs KE {ke_max}",
        worst * e_tot
    );
}

/// Own state format: write, read back, bit-identical; bad input names the field.
#[test]
fn state_round_trip_and_errors() {
    let mut st = DemState::new_box([0.0; 3], [3.0; 3], mat(30.0), mat(0.0));
    st.spheres.push(V3::new(1.0, 1.0, 1.0), 0.5, 2600.0);
    st.spheres
        .push(V3::new(1.0 + 1.0 - 1.3e-4, 1.0, 1.0), 0.5, 2600.0);
    st.spheres.perm_force[0] = V3::new(1e4, -2e2, 1.0 / 3.0);
    st.spheres.perm_force[1] = V3::new(-1e4, 0.0, 0.0);
    st.walls[3].control = WallControl::Stress(-1e5);
    let mut s = Explicit::new(st, ExplicitParams::default()).unwrap();
    s.run(50).unwrap();
    let snap = s.snapshot();
    assert!(!snap.contacts.is_empty());
    let text = io::to_string(&snap);
    let back = io::parse(&text, "mem").unwrap();
    assert_eq!(back, snap);
    assert_eq!(io::to_string(&back), text);
    let broken = text.replacen("spheres 2", "spheres x", 1);
    let err = io::parse(&broken, "mem").unwrap_err().to_string();
    assert!(err.contains("mem:") && err.contains("field n"), "{err}");
    let broken = text.replacen("stress", "servo", 1);
    let err = io::parse(&broken, "mem").unwrap_err().to_string();
    assert!(err.contains("wall control = `servo`"), "{err}");
}

/// A far too large time step blows up with an error naming the parameter.
#[test]
fn blow_up_names_the_parameter() {
    let mut st = DemState::new_box([-5.0; 3], [5.0; 3], mat(30.0), mat(0.0));
    st.spheres.push(V3::new(0.0, 0.0, 0.0), 0.5, 2600.0);
    st.spheres.push(V3::new(0.999, 0.0, 0.0), 0.5, 2600.0);
    let probe = Explicit::new(st.clone(), ExplicitParams::default()).unwrap();
    let p = ExplicitParams {
        fixed_dt: Some(probe.dt() * 50.0),
        damping: 0.0,
        ..Default::default()
    };
    let mut s = Explicit::new(st, p).unwrap();
    let err = s.run(10_000).unwrap_err().to_string();
    assert!(
        err.contains("blow-up") && err.contains("timestep_safety"),
        "{err}"
    );
}

/// Both blow-up tests fire, in the fused sequential pass and in the parallel passes, and name
/// what happened: an overlap beyond `max_overlap` (two spheres pressed together by permanent
/// forces, stable time step), and a step longer than half a radius (a free sphere under a
/// large force).
#[test]
fn blow_up_tests_fire_in_both_passes() {
    for par_min_pairs in [usize::MAX, 0] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        pool.install(|| {
            // Overlap: δ grows under ±F until it passes 1 % of r (F/kn ≈ 4.7 % of r).
            let mut st = DemState::new_box([-5.0; 3], [5.0; 3], mat(30.0), mat(0.0));
            st.spheres.push(V3::new(0.0, 0.0, 0.0), 0.5, 2600.0);
            st.spheres.push(V3::new(0.9995, 0.0, 0.0), 0.5, 2600.0);
            let p = ExplicitParams {
                max_overlap: 0.01,
                par_min_pairs,
                ..Default::default()
            };
            let mut s = Explicit::new(st, p).unwrap();
            let f = 15e7 * 0.25 * 0.5 * 0.047;
            s.set_perm_force(0, V3::new(f, 0.0, 0.0));
            s.set_perm_force(1, V3::new(-f, 0.0, 0.0));
            let err = s.run(100_000).unwrap_err().to_string();
            assert!(
                err.contains("overlap of bodies 6 and 7") && err.contains("max_overlap = 0.01"),
                "par_min_pairs {par_min_pairs}: {err}"
            );
            // Step: a lone sphere, no contact, 1e12 N.
            let mut st = DemState::new_box([-50.0; 3], [50.0; 3], mat(30.0), mat(0.0));
            st.spheres.push(V3::new(0.0, 0.0, 0.0), 0.5, 2600.0);
            st.spheres.push(V3::new(10.0, 0.0, 0.0), 0.5, 2600.0);
            let p = ExplicitParams {
                par_min_pairs,
                ..Default::default()
            };
            let mut s = Explicit::new(st, p).unwrap();
            s.set_perm_force(1, V3::new(0.0, 1e12, 0.0));
            let err = s.run(1000).unwrap_err().to_string();
            assert!(
                err.contains("sphere 1 (body 7) moved") && err.contains("timestep_safety"),
                "par_min_pairs {par_min_pairs}: {err}"
            );
        });
    }
}
