//! The DEM against YADE 2023.02a on the thesis script's consolidated 1000-sphere state
//! (tests/fixtures/yade-mech, a copy of the YADE 2023.02a mechanics fixtures; README there).

mod common;
use porestudy::mechanics::dem::contact_law::{sphere_sphere_geom, wall_sphere_geom};
use porestudy::mechanics::dem::quasi_static::QuasiStatic;
use porestudy::mechanics::dem::stress::{applied_moment, contact_moment};
use porestudy::mechanics::dem::{
    io, DemState, Explicit, ExplicitParams, InternalCompaction, WallControl, N_WALLS, V3,
};

/// meta.json `goal_top`: the top stress at the reference state (YADE, tension > 0).
const GOAL_TOP: f64 = -99999.45200949117;
/// meta.json `dt`.
const YADE_DT: f64 = 1.6514533169568826e-3;

fn load() -> DemState {
    common::yade_oedometer_state()
}

/// YADE's oedometer (README §2): top wall servo at its current stress, the others fixed;
/// TriaxialStressController max_vel = 10 as in the script.
fn oedometer(st: DemState) -> Explicit {
    let p = ExplicitParams {
        max_vel: 10.0,
        ..Default::default()
    };
    let mut s = Explicit::new(st, p).unwrap();
    s.set_wall_control(3, WallControl::Stress(GOAL_TOP));
    s
}

fn height(s: &Explicit) -> f64 {
    s.state().walls[3].pos - s.state().walls[2].pos
}

/// The loaded state reproduces YADE's geometry and stress: every overlap recomputed from the
/// positions equals YADE's penetration depth (to 1e-6 m; measured 1.15e-7), the normals are
/// parallel to YADE's normal forces, the contact-point Love–Weber stress over the box volume is
/// meta.json `contact_stress_boxvol_init`, and the first time step is YADE's dt.
#[test]
fn loaded_state_matches_yade() {
    let st = load();
    assert_eq!(st.spheres.len(), 1000);
    assert_eq!(st.contacts.len(), 2250);
    assert_eq!(
        st.contacts
            .iter()
            .filter(|c| (c.id1 as usize) < N_WALLS)
            .count(),
        336
    );
    let mut worst_d: f64 = 0.0;
    let mut worst_n: f64 = 0.0;
    for c in &st.contacts {
        let k2 = c.id2 as usize - N_WALLS;
        let (x2, r2) = (st.spheres.pos[k2], st.spheres.radius[k2]);
        let g = if (c.id1 as usize) < N_WALLS {
            wall_sphere_geom(&st.walls[c.id1 as usize], &x2, r2)
        } else {
            let k1 = c.id1 as usize - N_WALLS;
            sphere_sphere_geom(&st.spheres.pos[k1], st.spheres.radius[k1], &x2, r2)
        };
        worst_d = worst_d.max((g.delta - c.delta).abs());
        worst_n = worst_n.max((g.normal - c.fn_.normalize()).norm());
        // Fn = kn·δ·n (dem.md §4 item 2).
        assert!(((c.kn * c.delta) - c.fn_.norm()).abs() <= 1e-9 * c.fn_.norm() + 1e-9);
    }
    // Measured: overlaps differ by ≤ 1.15e-7 m (δ up to 7e-3 m), normals by ≤ 1.1e-5; likely
    // YADE's penetration depth is from its last geometry update and the positions from after
    // the following Newton step (not checked).
    eprintln!("worst overlap difference {worst_d:e} m, normal difference {worst_n:e}");
    assert!(worst_d < 1e-6, "overlap differs from YADE by {worst_d:e}");
    assert!(worst_n < 1e-4, "normal differs from YADE by {worst_n:e}");
    let v = st.box_volume();
    // The header box has 12 significant digits; meta.json box_volume is full precision.
    assert!((v - 1000.0046717746684).abs() < 1e-8 * v, "V {v}");
    let cs = contact_moment(st.contacts.iter(), &st.spheres) / v;
    let want_diag = [
        -100046.80678084976,
        -100035.77699524445,
        -100047.78055965484,
    ];
    for i in 0..3 {
        let e = (cs[(i, i)] - want_diag[i]).abs() / want_diag[i].abs();
        assert!(
            e < 1e-7,
            "σ_{i}{i} = {} vs YADE {}",
            cs[(i, i)],
            want_diag[i]
        );
    }
    // Off-diagonals (xy, xz, yz), symmetrised: to 1e-6 of the diagonal (measured ≈ 0.04 Pa
    // on 1484 Pa; the fixture does not say how YADE's `cs_*` was symmetrised).
    let want_off = [
        ((0, 1), 1484.4343028393573),
        ((0, 2), -3236.6609210429892),
        ((1, 2), 3031.51324135716),
    ];
    for ((i, j), w) in want_off {
        let sym = 0.5 * (cs[(i, j)] + cs[(j, i)]);
        assert!((sym - w).abs() < 0.1, "σ_{i}{j} = {sym} vs YADE {w}");
    }
    let s = oedometer(st);
    let e = (s.dt() - YADE_DT).abs() / YADE_DT;
    assert!(e < 1e-3, "dt {} vs YADE {YADE_DT}", s.dt());
    // The state starts in YADE's equilibrium (meta.json unb_init 2.7e-5).
    assert!(s.unbalanced_force() < 1e-3, "unb {}", s.unbalanced_force());
}

/// Oedometric modulus E = Δσ_top/Δε for a ±1 % change of the top goal, 1000 iterations each
/// (meta.json eoed_test: 25.495 MPa loading, 25.711 MPa unloading), within 5 %.
#[test]
fn oedometric_modulus_matches_yade() {
    for (factor, yade) in [(1.01, 25495205.38277594), (0.99, 25711247.90404573)] {
        let mut s = oedometer(load());
        // Settle (velocities are not in the fixture; YADE also ran 1000 iterations before
        // its reference).
        s.run(1000).unwrap();
        let (h0, sig0) = (height(&s), s.wall_stress(3));
        s.set_wall_control(3, WallControl::Stress(GOAL_TOP * factor));
        s.run(1000).unwrap();
        let (h1, sig1) = (height(&s), s.wall_stress(3));
        // Compression positive: Δσ = −(σ1 − σ0), Δε = ln(h0/h1) (dem.md §10, D1).
        let e = -(sig1 - sig0) / (h0 / h1).ln();
        let err = (e - yade).abs() / yade;
        eprintln!("factor {factor}: E_oed = {e:.6e} Pa, YADE {yade:.6e}, rel {err:.4}");
        assert!(err < 0.05, "E_oed {e} vs YADE {yade}");
    }
}

/// Bit-identical results for 1 and 2 threads (fixed-order force sums; dem.md §16.4), for the
/// fused sequential pass and the two parallel passes, and for any Verlet skin (the skin only
/// decides which pairs are tested). The run grows the radii for 150 iterations (YADE internal
/// compaction toward 200 kPa) so that contacts are created and the list is rebuilt, then
/// relaxes under the top servo.
#[test]
fn deterministic_across_threads_passes_and_skins() {
    let run = |threads: usize, par_min_pairs: usize, skin_factor: f64| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let p = ExplicitParams {
                max_vel: 10.0,
                par_min_pairs,
                skin_factor,
                ..Default::default()
            };
            let mut s = Explicit::new(load(), p).unwrap();
            let n0 = s.n_contacts();
            s.set_internal_compaction(Some(InternalCompaction {
                goal: [-2e5; 3],
                ..Default::default()
            }));
            s.run(150).unwrap();
            let n_grown = s.n_contacts();
            s.set_internal_compaction(None);
            s.set_wall_control(3, WallControl::Stress(GOAL_TOP * 1.01));
            s.run(150).unwrap();
            (io::to_string(&s.snapshot()), s.rebuilds(), n0, n_grown)
        })
    };
    let base = run(1, usize::MAX, 0.5);
    let (rebuilds, n0, n1) = (base.1, base.2, base.3);
    eprintln!("contacts {n0} → {n1} after growth, {rebuilds} rebuilds");
    assert!(n1 > n0 + 50, "the growth must create contacts: {n0} → {n1}");
    for (threads, par, skin) in [(2, usize::MAX, 0.5), (2, 0, 0.5), (1, usize::MAX, 0.1)] {
        let r = run(threads, par, skin);
        assert!(
            r.0 == base.0,
            "{threads} threads, par_min_pairs {par}, skin {skin} differ from 1 thread, fused, skin 0.5"
        );
        if skin < 0.5 {
            assert!(
                r.1 > rebuilds,
                "a smaller skin rebuilds more often: {} vs {rebuilds}",
                r.1
            );
        }
    }
}

/// First-moment identity at equilibrium (dem.md §11.3): Σ_p S_p = Σ_wall f_{w→s} ⊗ x_c +
/// Σ_p F_p ⊗ x_p on the loaded packing with an extra body-force field, to 1e-6 relative.
#[test]
fn first_moment_identity_at_equilibrium() {
    let mut s = oedometer(load());
    // A fluid-like load on spheres that carry ≥ 4 contacts: downward, growing with height,
    // ≈ 1 % of the mean contact force.
    let mut count = vec![0usize; s.state().spheres.len()];
    let mut fmean = 0.0;
    let mut m = 0.0;
    for c in s.contacts() {
        count[c.id2 as usize - N_WALLS] += 1;
        if c.id1 as usize >= N_WALLS {
            count[c.id1 as usize - N_WALLS] += 1;
        }
        fmean += c.fn_.norm();
        m += 1.0;
    }
    fmean /= m;
    let h = height(&s);
    for (k, &nc) in count.iter().enumerate() {
        if nc >= 4 {
            let y = s.state().spheres.pos[k].y;
            s.set_perm_force(k, V3::new(0.0, -1e-2 * fmean * y / h, 0.0));
        }
    }
    let iters = s.relax(1e-8, 1000, 200_000).unwrap();
    let st = s.snapshot();
    let lhs = contact_moment(st.contacts.iter(), &st.spheres);
    let rhs = applied_moment(st.contacts.iter(), &st.spheres);
    // The exact residual is −Σ_p R_p ⊗ x_p with R_p the net force on p (algebra check).
    let mut resid = nalgebra::Matrix3::zeros();
    for k in 0..st.spheres.len() {
        resid -= s.sphere_force(k) * st.spheres.pos[k].transpose();
    }
    let scale = lhs.norm();
    let unb = s.unbalanced_force();
    let gap = (lhs - rhs).norm() / scale;
    eprintln!("identity after {iters} iterations: unb {unb:e}, relative gap {gap:e}");
    // Forces of the snapshot are those of the last law evaluation; positions moved one step
    // since, so the algebraic check is to the one-step motion (≪ 1e-9 here).
    assert!((lhs - rhs - resid).norm() / scale < 1e-9);
    assert!(
        gap < 1e-6,
        "first-moment identity off by {gap:e} (unb {unb:e})"
    );
}

/// Quasi-static elastic solve on YADE's frozen contact network: the oedometric modulus within
/// 5 % of YADE's (dem.md §14.4 measured −0.24 % against the converged explicit response).
#[test]
fn quasi_static_modulus_matches_yade() {
    let st = load();
    let qs = QuasiStatic::new(&st, Some(3)).unwrap();
    let ds = GOAL_TOP * 0.01; // 1 % more compression (tension > 0)
    let area = st.wall_area(3);
    // Top wall: n_w = −e_y, so df_wall = −Δσ·A·n_w[y] = Δσ·A.
    let inc = qs.solve(&vec![V3::zeros(); st.spheres.len()], ds * area);
    let h = st.walls[3].pos - st.walls[2].pos;
    let e = -ds * h / (-inc.du_wall);
    let yade = 0.5 * (25495205.38277594 + 25711247.90404573);
    let err = (e - yade).abs() / yade;
    eprintln!(
        "quasi-static E_oed = {e:.6e} Pa, YADE mean {yade:.6e}, rel {err:.4}; nnz {}",
        qs.nnz
    );
    assert!(err < 0.05, "E_qs {e} vs YADE {yade}");
}
