//! Bridge life cycle on the drainage of a generated 400-sphere packing (glass-beads PSD,
//! radius ratio ≤ 2.33): conservation with trapping, step-size independence and agreement with
//! a memoryless brute-force recomputation without trapping, contact bridges never lost.

use porestudy::drainage::{self, DrainageSpec, Events, Schedule, Side, Trapping};
use porestudy::network::{self, NetworkOptions, PoreNetwork};
use porestudy::packing::{
    self, GenerateSpec, OnUnreachable, Packing, PorosityTarget, Psd, SampleSize,
};
use porestudy::pendular::cycle::{bridge_steps, BridgeSteps, Creation, PendularSpec};
use porestudy::pendular::table::{BridgeTables, TableSpec};
use porestudy::pendular::{solve_pc, Pair};
use std::sync::OnceLock;

struct Setup {
    packing: Packing,
    net: PoreNetwork,
    tables: BridgeTables,
}

fn setup() -> &'static Setup {
    static S: OnceLock<Setup> = OnceLock::new();
    S.get_or_init(|| {
        let spec = GenerateSpec {
            psd: Psd::glass_beads(),
            size: SampleSize::Count(400),
            aspect: 1.0,
            porosity: PorosityTarget::Box(0.42),
            on_unreachable: OnUnreachable::Fail,
        };
        let packing = packing::generate(&spec, 15).expect("packing");
        let net = network::build(&packing, &NetworkOptions::default()).expect("network");
        // Only the pc table is used here; a small volume table keeps the build short.
        let tables = BridgeTables::build(TableSpec {
            r_max: 2.4,
            n_r: 6,
            n_v: 4,
            v_min: 1e-3,
            v_max: 1e-2,
            ..TableSpec::default()
        })
        .expect("tables");
        Setup {
            packing,
            net,
            tables,
        }
    })
}

fn drain(s: &Setup, trapping: Trapping, schedule: Schedule) -> Events {
    let mut spec = DrainageSpec::yade(trapping, Side::Open, s.net.d_mean);
    spec.schedule = schedule;
    drainage::solve(&s.net, &spec).expect("drainage")
}

fn steps(s: &Setup, ev: &Events, creation: Creation) -> BridgeSteps {
    let spec = PendularSpec {
        creation,
        ..PendularSpec::default()
    };
    bridge_steps(&s.net, &s.packing, ev, &spec, Some(&s.tables)).expect("bridges")
}

fn gap(p: &Packing, i: usize, j: usize) -> f64 {
    let (a, b) = (p.centers[i], p.centers[j]);
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
        - p.radii[i]
        - p.radii[j]
}

#[test]
fn with_trapping_total_water_never_increases_and_bridges_persist() {
    let s = setup();
    let ev = drain(s, Trapping::With, Schedule::yade_fixture());
    let b = steps(s, &ev, Creation::Distant);
    let v_pores = b
        .volume
        .iter()
        .zip(&b.sw_pendular)
        .find(|(v, _)| **v > 0.0)
        .map(|(v, sp)| v / sp);
    let v_pores = v_pores.expect("some bridges form");
    let mut prev = f64::INFINITY;
    for k in 0..b.step.len() {
        let w = b.sw_total[k] * v_pores;
        assert!(w <= prev * (1.0 + 1e-12), "step {k}: W volume {w} > {prev}");
        prev = w;
        assert_eq!(
            b.ruptured[k], 0,
            "static geometry, constant volume: no rupture"
        );
        if k > 0 {
            assert_eq!(b.n_bridges[k], b.n_bridges[k - 1] + b.formed[k]);
        }
    }
    let last = b.step.len() - 1;
    eprintln!(
        "with trap: end s_fun {:.4} s_pen {:.4} N̄_m {:.3} bridges {} mean F {:.3e} N",
        b.sw_funicular[last],
        b.sw_pendular[last],
        b.menisci_per_particle[last],
        b.n_bridges[last],
        b.mean_force[last]
    );
    assert!(b.n_bridges[last] > 0 && b.sw_pendular[last] > 0.0);
}

/// Without trapping every bridge sits at the reservoir pc: the pendular state at a given pc
/// must not depend on the schedule that led there, and must equal a memoryless recomputation
/// (all potential pairs at that pc with D < D_rupt(pc), direct solver).
#[test]
fn without_trapping_the_pendular_state_depends_only_on_pc() {
    let s = setup();
    let unit = s.net.gamma / s.net.d_mean;
    let fine: Vec<f64> = (1..=120).map(|k| 0.125 * k as f64 * unit).collect();
    let coarse: Vec<f64> = fine.iter().step_by(8).cloned().collect();
    let ef = drain(s, Trapping::Without, Schedule::Pascal(fine.clone()));
    let ec = drain(s, Trapping::Without, Schedule::Pascal(coarse.clone()));
    let bf = steps(s, &ef, Creation::Distant);
    let bc = steps(s, &ec, Creation::Distant);
    let mut compared = 0;
    for (kc, pc) in coarse.iter().enumerate() {
        let kf = fine.iter().position(|p| p == pc).unwrap();
        assert_eq!(bf.n_bridges[kf], bc.n_bridges[kc], "pc = {pc}");
        assert!(
            (bf.volume[kf] - bc.volume[kc]).abs() <= 1e-12 * bf.volume[kf].abs(),
            "pc = {pc}: {} vs {}",
            bf.volume[kf],
            bc.volume[kc]
        );
        compared += (bf.n_bridges[kf] > 0) as usize;
    }
    assert!(compared >= 3, "only {compared} steps with bridges");
    // Brute force at three pressures with bridges, direct solver.
    let with: Vec<usize> = (0..coarse.len()).filter(|&k| bc.n_bridges[k] > 0).collect();
    for &kc in [with[0], with[with.len() / 2], *with.last().unwrap()].iter() {
        let pc = coarse[kc];
        let (mut n, mut v) = (0u32, 0.0);
        for e in 0..s.net.n_edges() {
            let [a, b] = s.net.edge_vertices[e];
            if a < 6 || b < 6 {
                continue;
            }
            let all_nw = s
                .net
                .edge_pores(e)
                .iter()
                .all(|&p| ec.happened(ec.invaded_at[p as usize], pc));
            if !all_nw {
                continue;
            }
            let (i, j) = (a as usize - 6, b as usize - 6);
            let pair = Pair {
                r1: s.packing.radii[i],
                r2: s.packing.radii[j],
                gap: gap(&s.packing, i, j),
                theta: 0.0,
                gamma: s.net.gamma,
            };
            if let Ok(br) = solve_pc(&pair, pc) {
                n += 1;
                v += br.volume;
            }
        }
        assert_eq!(n, bc.n_bridges[kc], "count at pc = {pc}");
        let e = (v - bc.volume[kc]).abs() / v;
        eprintln!(
            "without trap pc̄ = {:.2}: {n} bridges, table vs direct ΣV {e:.2e}",
            pc / unit
        );
        assert!(e < 1e-4, "ΣV table {} vs direct {v}", bc.volume[kc]);
    }
}

#[test]
fn contact_only_creation_is_a_subset_and_contacts_keep_their_bridge() {
    let s = setup();
    let ev = drain(s, Trapping::Without, Schedule::yade_fixture());
    let d = steps(s, &ev, Creation::Distant);
    let c = steps(s, &ev, Creation::Contact);
    for k in 0..d.step.len() {
        assert!(c.n_bridges[k] <= d.n_bridges[k]);
        // Touching pairs never rupture: contact-only bridges only accumulate.
        assert_eq!(c.ruptured[k], 0, "step {k}");
        if k > 0 {
            assert!(c.n_bridges[k] >= c.n_bridges[k - 1]);
        }
    }
    let last = d.step.len() - 1;
    eprintln!(
        "without trap end: distant {} bridges ({} ruptured in total), contact-only {}",
        d.n_bridges[last],
        d.ruptured.iter().sum::<u32>(),
        c.n_bridges[last]
    );
}
