//! Bridge forces inside the explicit DEM (issue 15 Deliver 4; thesis eq. 7.7): two spheres
//! joined by a liquid bridge at imposed pc, starting apart within the rupture distance, are
//! pulled into contact and settle where the contact force balances the bridge force at contact:
//! F_n = F_bridge(D = 0) (the overlap is treated as contact, research/pendular.md D1), so the
//! overlap is δ = F_bridge(0)/kn (kn = 2E·r1r2/(r1 + r2), thesis eq. 3.28). The bridge force
//! is checked against the direct Young–Laplace solve. A pair beyond rupture gets no force and
//! the bridge is dropped.
use porestudy::mechanics::dem::{DemState, Explicit, ExplicitParams, Material, V3};
use porestudy::pendular::bank::BridgeBank;
use porestudy::pendular::table::{BridgeTables, TableSpec};
use porestudy::pendular::{solve_pc, Pair};

fn mat() -> Material {
    Material {
        young: 15e7,
        ks_kn: 0.4,
        friction_deg: 30.0,
        density: 2600.0,
    }
}

/// Built once for both tests; only the pc table is used, a small volume table keeps it short.
fn tables() -> &'static BridgeTables {
    static T: std::sync::OnceLock<BridgeTables> = std::sync::OnceLock::new();
    T.get_or_init(|| {
        BridgeTables::build(TableSpec {
            r_max: 2.0,
            n_r: 6,
            n_v: 4,
            v_min: 1e-3,
            v_max: 1e-2,
            ..TableSpec::default()
        })
        .expect("tables")
    })
}

/// Two spheres on the x axis at surface gap `gap` in a large box (walls far away).
fn pair_state(r1: f64, r2: f64, gap: f64) -> DemState {
    let mut st = DemState::new_box(
        [-5e-3; 3],
        [5e-3; 3],
        mat(),
        Material {
            friction_deg: 0.0,
            ..mat()
        },
    );
    st.spheres.push(V3::new(0.0, 0.0, 0.0), r1, 2600.0);
    st.spheres
        .push(V3::new(r1 + r2 + gap, 0.0, 0.0), r2, 2600.0);
    st
}

#[test]
fn a_bridge_pulls_two_spheres_into_contact_and_balances_it() {
    let t = tables();
    let (r1, r2, gamma, pc) = (0.3e-3, 0.45e-3, 0.0728, 2000.0);
    let curve = t.pc_curve(r1, r2, pc, gamma).expect("in range");
    let st = pair_state(r1, r2, 0.3 * curve.rupture_distance);
    let mut s = Explicit::new(st, ExplicitParams::default()).unwrap();
    let mut bank = BridgeBank::new();
    bank.push(0, 1, r1 + r2, 0.0, &curve).unwrap();
    s.set_bridges(Some(bank));
    s.relax(1e-9, 1000, 2_000_000).unwrap();
    let c: Vec<_> = s.contacts().copied().collect();
    assert_eq!(c.len(), 1, "in contact");
    assert_eq!(
        s.bridges().map(|b| b.len()),
        Some(1),
        "the bridge survives contact"
    );
    let f0 = curve.force(0.0).unwrap();
    let direct = solve_pc(
        &Pair {
            r1,
            r2,
            gap: 0.0,
            theta: 0.0,
            gamma,
        },
        pc,
    )
    .unwrap()
    .force;
    assert!(
        (f0 - direct).abs() <= 1e-3 * direct,
        "table {f0} vs direct {direct}"
    );
    let fn_ = c[0].fn_.norm();
    assert!(
        (fn_ - f0).abs() <= 1e-6 * f0,
        "contact {fn_} vs bridge {f0}"
    );
    let kn = 2.0 * 15e7 * r1 * r2 / (r1 + r2);
    assert!(
        (c[0].delta - f0 / kn).abs() <= 1e-6 * f0 / kn,
        "δ {} vs F/kn {}",
        c[0].delta,
        f0 / kn
    );
}

#[test]
fn a_pair_beyond_rupture_has_no_force() {
    let t = tables();
    let (r, gamma, pc) = (0.35e-3, 0.0728, 2000.0);
    let curve = t.pc_curve(r, r, pc, gamma).expect("in range");
    let st = pair_state(r, r, 1.01 * curve.rupture_distance);
    let mut s = Explicit::new(st, ExplicitParams::default()).unwrap();
    let mut bank = BridgeBank::new();
    bank.push(0, 1, 2.0 * r, 0.0, &curve).unwrap();
    s.set_bridges(Some(bank));
    s.run(10).unwrap();
    assert_eq!(
        s.bridges().map(|b| b.len()),
        Some(0),
        "ruptured bridge dropped"
    );
    assert_eq!(s.sphere_force(0), V3::zeros());
    assert_eq!(
        s.state().spheres.pos[1].x,
        2.0 * r + 1.01 * curve.rupture_distance
    );
}
