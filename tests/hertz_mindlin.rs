//! The Hertz–Mindlin contact law (no damping) replayed against YADE 2023.02a's two-body data
//! (tests/fixtures/yade-hm, vendored from shared/fixtures/yade-hm; the law is specified in
//! research/hertz-mindlin.md): the Ip2 cases and the normal law to 1e-10 relative, the shear
//! paths to 1e-9 of the Coulomb cap, the time step to 1e-10; and the law recorded in the DEM
//! state file.
use porestudy::mechanics::dem::contact_law::{
    law2, sphere_sphere_geom, sphere_sphere_relvel, ContactLaw, Kin,
};
use porestudy::mechanics::dem::{io, Contact, DemState, Explicit, ExplicitParams, Material, V3};
use std::collections::HashMap;
use std::path::Path;

const HM: ContactLaw = ContactLaw::HertzMindlin;

/// Rows of a fixture CSV as column → text.
fn rows(name: &str) -> Vec<HashMap<String, String>> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/yade-hm")
        .join(name);
    let text = std::fs::read_to_string(&p).unwrap();
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            head.iter()
                .cloned()
                .zip(l.split(',').map(String::from))
                .collect()
        })
        .collect()
}

fn f(r: &HashMap<String, String>, k: &str) -> f64 {
    r[k].parse()
        .unwrap_or_else(|_| panic!("column {k}: {}", r[k]))
}

fn rel(a: f64, b: f64) -> f64 {
    if a == b {
        0.0
    } else {
        (a - b).abs() / b.abs().max(a.abs())
    }
}

/// The thesis script's materials of the fixture (spheres 15°, frictionless walls).
fn mat(young: f64, nu: f64, phi: f64, density: f64) -> Material {
    Material {
        young,
        ks_kn: nu,
        friction_deg: phi,
        density,
    }
}

fn sphere_mat() -> Material {
    mat(15e7, 0.4, 15.0, 2600.0)
}

fn wall_mat() -> Material {
    mat(15e7, 0.4, 0.0, 0.0)
}

/// Ip2_FrictMat_FrictMat_MindlinPhys on the 7 cases (a box as body 1: refR1 = refR2 = r,
/// R* = r/2), and Fn, kn, ks at the case's overlap.
#[test]
fn ip2_cases_match_yade() {
    let cases = rows("ip2_cases.csv");
    assert_eq!(cases.len(), 7);
    for r in &cases {
        let m1 = mat(f(r, "E1"), f(r, "nu1"), f(r, "phi1_deg"), 2600.0);
        let m2 = mat(f(r, "E2"), f(r, "nu2"), f(r, "phi2_deg"), 2600.0);
        let (ra, rb) = (f(r, "refR1"), f(r, "refR2"));
        if r["body1"] == "box" {
            assert_eq!(ra, rb, "a wall contact has refR1 = refR2 = r");
        }
        let p = HM.ip2(&m1, ra, &m2, rb);
        let case = &r["case"];
        for (name, got) in [("kno", p.kn), ("kso", p.ks), ("tan_phi", p.tan_phi)] {
            let want = f(r, name);
            assert!(rel(got, want) < 1e-10, "{case} {name}: {got} vs {want}");
        }
        let d = f(r, "overlap");
        let (kn, ks) = HM.tangent_at(p.kn, p.ks, d);
        for (name, got) in [("fn", HM.normal_force(p.kn, d)), ("kn", kn), ("ks", ks)] {
            let want = f(r, name);
            assert!(rel(got, want) < 1e-10, "{case} {name}: {got} vs {want}");
        }
    }
}

/// Fn = kno·δ^{3/2}, kn = (3/2)kno·√δ, ks = kso·√δ on loading and unloading (the same curve),
/// sphere–sphere (equal, unequal) and sphere–wall.
#[test]
fn normal_law_matches_yade() {
    let rs = rows("normal.csv");
    assert!(rs.len() > 200);
    let (sm, wm) = (sphere_mat(), wall_mat());
    for r in &rs {
        let (r1, r2) = (f(r, "r1"), f(r, "r2"));
        let p = if r1 == 0.0 {
            HM.ip2(&wm, r2, &sm, r2)
        } else {
            HM.ip2(&sm, r1, &sm, r2)
        };
        let d = f(r, "overlap");
        let (kn, ks) = HM.tangent_at(p.kn, p.ks, d);
        let fn_ = HM.normal_force(p.kn, d);
        for (name, got) in [("fn", fn_), ("kn", kn), ("ks", ks), ("f_body2_z", fn_)] {
            let want = f(r, name);
            assert!(
                rel(got, want) < 1e-10,
                "{} {} δ = {d}: {name} {got} vs {want}",
                r["case"],
                r["phase"]
            );
        }
    }
}

/// The shear tests replayed with porestudy's own geometry (Ig2_Sphere_Sphere_ScGeom), relative
/// velocity (α-scaled, avoidGranularRatcheting) and Law2 step: every row's shear force to
/// 1e-9 of the Coulomb cap, its normal force to 1e-10; both tests slip somewhere.
#[test]
fn shear_paths_match_yade() {
    let sm = sphere_mat();
    let r = 1e-3;
    let dt = 1e-6;
    let all = rows("shear.csv");
    for test in ["cyclic_d2e-5", "path"] {
        let rs: Vec<_> = all.iter().filter(|x| x["test"] == test).collect();
        assert!(rs.len() > 100, "{test}: {} rows", rs.len());
        let p = HM.ip2(&sm, r, &sm, r);
        let mut c = Contact {
            id1: 6,
            id2: 7,
            kn: p.kn,
            ks: p.ks,
            tan_phi: p.tan_phi,
            normal: V3::z(),
            delta: 0.0,
            point: V3::zeros(),
            fn_: V3::zeros(),
            fs: V3::zeros(),
        };
        let (mut worst, mut slid) = (0.0f64, 0);
        let k1 = Kin {
            pos: V3::zeros(),
            vel: V3::zeros(),
            angvel: V3::zeros(),
        };
        for (k, row) in rs.iter().enumerate() {
            let x2 = V3::new(f(row, "x2"), 0.0, f(row, "z2"));
            let k2 = Kin {
                pos: x2,
                vel: V3::new(f(row, "vx2"), 0.0, f(row, "vz2")),
                angvel: V3::zeros(),
            };
            let g = sphere_sphere_geom(&k1.pos, r, &x2, r);
            assert!(rel(g.delta, f(row, "overlap")) < 1e-12);
            let vrel = sphere_sphere_relvel(&g, r, &k1, r, &k2);
            law2(HM, &mut c, &g, &vrel, &V3::zeros(), dt, k == 0);
            let cap = f(row, "cap");
            assert!(
                rel(c.fn_.z / c.normal.z, f(row, "fn")) < 1e-10,
                "{test} {k}"
            );
            assert!(rel(c.fn_.norm() * c.tan_phi, cap) < 1e-10, "{test} {k}");
            assert!(rel(HM.tangent(&c).1, f(row, "ks")) < 1e-10, "{test} {k}");
            let err = (c.fs.x - f(row, "fs_x"))
                .abs()
                .max((c.fs.z - f(row, "fs_z")).abs())
                .max(c.fs.y.abs());
            worst = worst.max(err / cap);
            assert!(
                err <= 1e-9 * cap,
                "{test} step {k}: Fs {:?} err {err:e} cap {cap}",
                c.fs
            );
            let sliding = row["sliding"] == "1";
            slid += usize::from(sliding);
            if sliding {
                assert!(c.is_sliding(1e-9), "{test} step {k}: YADE slides");
            }
        }
        assert!(slid > 10, "{test}: {slid} sliding steps");
        eprintln!("{test}: {} steps, worst |ΔFs|/cap {worst:.2e}", rs.len());
    }
}

/// A box of the sphere's material around two touching spheres (or a sphere on the z_min
/// wall), with the contact of overlap δ as YADE forms it, under Hertz–Mindlin.
fn two_body(case: &str, delta: f64) -> DemState {
    let r = 1e-3;
    let mut st = DemState::new_box(
        [-5e-3, -5e-3, 0.0],
        [5e-3, 5e-3, 10e-3],
        sphere_mat(),
        wall_mat(),
    );
    st.law = HM;
    let (id1, p) = if case == "ss" {
        st.spheres.push(V3::new(0.0, 0.0, 3e-3), r, 2600.0);
        st.spheres
            .push(V3::new(0.0, 0.0, 3e-3 + 2.0 * r - delta), r, 2600.0);
        (6, HM.ip2(&st.sphere_mat, r, &st.sphere_mat, r))
    } else {
        st.spheres.push(V3::new(0.0, 0.0, r - delta), r, 2600.0);
        (4, HM.ip2(&st.wall_mat, r, &st.sphere_mat, r))
    };
    let id2 = if case == "ss" { 7 } else { 6 };
    st.contacts.push(Contact {
        id1,
        id2,
        kn: p.kn,
        ks: p.ks,
        tan_phi: p.tan_phi,
        normal: V3::z(),
        delta,
        point: V3::zeros(),
        fn_: V3::z() * HM.normal_force(p.kn, delta),
        fs: V3::zeros(),
    });
    st
}

/// GlobalStiffnessTimeStepper with the tangent kn, ks (the rotational term sets dt).
#[test]
fn time_step_matches_yade() {
    for r in rows("timestep.csv") {
        let d = f(&r, "overlap");
        let st = two_body(&r["case"], d);
        assert!(rel(st.spheres.mass[0], f(&r, "mass")) < 1e-10);
        let e = Explicit::new(st, ExplicitParams::default()).unwrap();
        let want = f(&r, "dt_yade");
        assert!(
            rel(e.dt(), want) < 1e-10,
            "{} δ = {d}: {} vs {want}",
            r["case"],
            e.dt()
        );
    }
}

/// The explicit pass runs the law (its scalar path: the lanes are the linear law's): after
/// one step at rest the force is kno·δ^{3/2}; radius growth keeps kno (frozen at creation,
/// YADE's growParticles, contact_tests_info.json).
#[test]
fn explicit_pass_uses_the_law() {
    for case in ["ss", "sw"] {
        let st = two_body(case, 2e-5);
        let kno = st.contacts[0].kn;
        let mut e = Explicit::new(st, ExplicitParams::default()).unwrap();
        e.run(1).unwrap();
        let c = *e.contacts().next().unwrap();
        assert!(rel(c.fn_.norm(), kno * c.delta.powf(1.5)) < 1e-12, "{case}");
        e.grow_particles(1.1);
        e.run(1).unwrap();
        let c = *e.contacts().next().unwrap();
        assert_eq!(c.kn, kno, "{case}: kno frozen");
        assert!(rel(c.fn_.norm(), kno * c.delta.powf(1.5)) < 1e-12, "{case}");
    }
}

/// The state file records the law (a `law` line, read back); a linear state has none (the
/// files written before the line existed), and an unknown law is a parse error naming it.
#[test]
fn state_file_records_the_law() {
    let st = two_body("ss", 1e-5);
    let text = io::to_string(&st);
    assert!(text.starts_with("porestudy-dem-state 1\nlaw hertz-mindlin\nmaterial sphere"));
    let back = io::parse(&text, "hm.dem").unwrap();
    assert_eq!(back, st);
    let mut lin = st.clone();
    lin.law = ContactLaw::Linear;
    let text = io::to_string(&lin);
    assert!(text.starts_with("porestudy-dem-state 1\nmaterial sphere"));
    assert_eq!(io::parse(&text, "lin.dem").unwrap().law, ContactLaw::Linear);
    let bad = io::to_string(&st).replace("law hertz-mindlin", "law hertz");
    let e = io::parse(&bad, "bad.dem").unwrap_err().to_string();
    assert!(
        e.contains("hertz") && e.contains("linear | hertz-mindlin"),
        "{e}"
    );
    // ν outside [0, 0.5] is refused under Hertz–Mindlin (it is ks/kn under the linear law).
    let mut st = two_body("ss", 1e-5);
    st.sphere_mat.ks_kn = 0.7;
    assert!(st.validate().is_err());
    st.law = ContactLaw::Linear;
    assert!(st.validate().is_ok());
}

/// Explicit and quasi-static solvers agree under Hertz–Mindlin, as for the linear law
/// (tests/dem_qs.rs `explicit_and_quasi_static_agree`): a dense REFD state (200 spheres,
/// consolidated under this law to 1e5 Pa), top wall servoed at its stress, the others fixed,
/// relaxed; then a 1e-3 increase of the top stress. The explicit Δε (loaded − unloaded over
/// the same iterations) and the frozen-network quasi-static Δε with the law's tangent
/// stiffnesses (kn = (3/2)kno√δ, ks = kso√δ) within 1 %.
#[test]
fn explicit_and_quasi_static_agree_under_hertz_mindlin() {
    use porestudy::mechanics::dem::consolidate::{
        self, box_for_count, CloudSpec, ConsolidateParams, Protocol, Refd,
    };
    use porestudy::mechanics::dem::quasi_static::QuasiStatic;
    use porestudy::mechanics::dem::WallControl;
    use porestudy::packing::{Aabb, Psd};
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
    eprintln!(
        "consolidated: porosity {:.4}, {} contacts, dt {:e}",
        r.porosity,
        r.state.contacts.len(),
        r.dt
    );
    let mut st = r.state;
    let goal = -1e5;
    for w in 0..6 {
        st.walls[w].control = WallControl::Fixed;
        st.walls[w].vel = 0.0;
    }
    st.walls[3].control = WallControl::Stress(goal);
    let ep = p.explicit;
    let mut s = Explicit::new(st, ep).unwrap();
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
    let h = |s: &Explicit| s.state().walls[3].pos - s.state().walls[2].pos;
    let mut unl = Explicit::new(st0.clone(), ep).unwrap();
    let mut lod = Explicit::new(st0.clone(), ep).unwrap();
    lod.set_wall_control(3, WallControl::Stress(goal * 1.001));
    let mut iters = 0;
    loop {
        lod.run(1000).unwrap();
        unl.run(1000).unwrap();
        iters += 1000;
        if lod.unbalanced_force() < 1e-4 && iters >= 2000 || iters >= 100_000 {
            break;
        }
    }
    let de_expl = (h(&unl) / h(&lod)).ln();
    let qs = QuasiStatic::new(&st0, Some(3)).unwrap();
    let zero = vec![V3::zeros(); st0.spheres.len()];
    let inc = qs.solve(&zero, goal * 1e-3 * st0.wall_area(3));
    let h0 = st0.walls[3].pos - st0.walls[2].pos;
    let de_qs = (h0 / (h0 + inc.du_wall)).ln();
    eprintln!(
        "{iters} explicit iterations (unb {:e}); Δε explicit {de_expl:.6e}, quasi-static \
         {de_qs:.6e} (rel {:.2e})",
        lod.unbalanced_force(),
        rel(de_qs, de_expl)
    );
    assert!(de_expl > 0.0 && de_qs > 0.0);
    assert!(
        rel(de_qs, de_expl) < 0.01,
        "Δε {de_qs} vs explicit {de_expl}"
    );
}

/// The study keys: `contact_law`/`poisson` in `[mechanics]` and in the consolidation spec
/// (unknown law and ν out of range are errors naming the value); a spec without the keys keeps
/// its label (so its configuration keys and datasets do not move).
#[test]
fn study_keys_select_the_law() {
    use porestudy::study::{ConsolidateSpec, Study};
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let head = "name = \"m\"\nseeds = 1\n[packing]\nn = 200\n";
    let parse = |tail: &str| Study::parse(&format!("{head}{tail}"), "hm.toml", dir);
    let s = parse(
        "porosity = { consolidate = \"fixed\" }\n[mechanics]\ncontact_law = \"hertz-mindlin\"\npoisson = 0.3\n",
    )
    .unwrap();
    let m = s.file.mechanics.unwrap();
    assert_eq!((m.contact_law, m.poisson), (HM, 0.3));
    let s = parse("porosity = { consolidate = \"fixed\" }\n[mechanics]\n").unwrap();
    assert_eq!(s.file.mechanics.unwrap().contact_law, ContactLaw::Linear);
    let e = parse("porosity = { consolidate = \"fixed\" }\n[mechanics]\ncontact_law = \"hertz\"\n")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("hertz") && e.contains("linear | hertz-mindlin"),
        "{e}"
    );
    let e = parse(
        "porosity = { consolidate = \"refd\", contact_law = \"hertz-mindlin\", poisson = 0.7 }\n[mechanics]\n",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("poisson") && e.contains("0.7"), "{e}");
    parse("porosity = { consolidate = \"refd\", contact_law = \"hertz-mindlin\", poisson = 0.3 }\n[mechanics]\n")
        .unwrap();
    let mut c = ConsolidateSpec {
        refd: true,
        stress: 1e5,
        friction_compaction: 15.0,
        friction: 30.0,
        contact_law: None,
        poisson: None,
    };
    assert_eq!(c.label(), "consolidate:refd@100000,15,30");
    c.contact_law = Some(HM);
    assert_eq!(c.label(), "consolidate:refd@100000,15,30,hertz-mindlin");
}
