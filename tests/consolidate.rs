//! Consolidation protocols (mechanics::dem::consolidate; issue 13 Deliver 4): target stress,
//! determinism over thread counts, state round trip, fixed friction looser than REFD, the
//! makeCloud rules and the errors. Small N (≤ 200) so that each test takes seconds in release.

use porestudy::mechanics::dem::consolidate::{
    self, box_for_count, cloud, make_cloud, CloudSpec, ConsolidateParams, Consolidated, Protocol,
    Refd,
};
use porestudy::mechanics::dem::{io, DemError, N_WALLS};
use porestudy::packing::{self, Aabb, Psd};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn cube_spec(n: usize) -> CloudSpec {
    let psd = Psd::glass_beads();
    let edges = box_for_count(&psd, n, 1.0, 0.39);
    CloudSpec {
        psd,
        n,
        bbox: Aabb::new([0.0; 3], edges),
        porosity: 0.65,
        max_try: 1000,
    }
}

fn run(n: usize, seed: u64, p: &ConsolidateParams) -> Consolidated {
    consolidate::consolidate_cloud(&cube_spec(n), seed, p).expect("consolidation")
}

fn refd() -> ConsolidateParams {
    ConsolidateParams {
        protocol: Protocol::Refd(Refd::default()),
        ..Default::default()
    }
}

#[test]
fn fixed_friction_reaches_the_confining_stress_in_equilibrium() {
    let p = ConsolidateParams::default();
    let r = run(200, 3, &p);
    // Final criteria of dem.md §8.5 step 2.
    assert!(r.unbalanced < 1e-3, "unbalanced {}", r.unbalanced);
    assert!(
        (r.mean_stress + 1e5).abs() < 1e2,
        "mean stress {}",
        r.mean_stress
    );
    // Every servoed wall is near the goal too (the servo acts per wall).
    for (w, s) in r.wall_stress.iter().enumerate() {
        assert!((s + 1e5).abs() < 2e3, "wall {w} stress {s}");
    }
    assert_eq!(r.state.sphere_mat.friction_deg, 30.0);
    assert!(r.state.contacts.iter().all(|c| {
        let t = if (c.id1 as usize) < N_WALLS {
            0.0
        } else {
            30f64.to_radians().tan()
        };
        c.tan_phi == t
    }));
    // Growth did happen: porosity from the cloud's ≥ 0.65 down to a packing.
    assert!(
        (0.38..0.48).contains(&r.porosity),
        "porosity {} outside a plausible window for 15° growth",
        r.porosity
    );
    assert!(r.coordination.z > 3.0 && r.coordination.z < 6.5);
    assert!(r.coordination.z_mechanical >= r.coordination.z);
    // The Love–Weber check of equilibrium: each wall force balances its spheres: the sum of
    // the sphere forces is ~0 relative to the wall load.
    let load = 1e5 * r.state.wall_area(2);
    let mut f = porestudy::mechanics::dem::V3::zeros();
    for c in &r.state.contacts {
        if (c.id1 as usize) < N_WALLS {
            f += c.force();
        }
    }
    assert!(
        f.norm() < 2e-2 * load,
        "net wall force {f:?} vs load {load}"
    );
}

#[test]
fn bit_identical_for_one_and_two_threads() {
    let p = ConsolidateParams {
        protocol: Protocol::Refd(Refd {
            stage_iter: 200,
            min_friction_deg: 5.0,
            ..Refd::default()
        }),
        ..Default::default()
    };
    let go = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        pool.install(|| run(120, 7, &p))
    };
    let a = go(1);
    let b = go(2);
    assert_eq!(io::to_string(&a.state), io::to_string(&b.state));
    assert_eq!(a.history, b.history);
    assert_eq!(a.iterations(), b.iterations());
    // And a different seed gives another state.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("pool");
    let c = pool.install(|| run(120, 8, &p));
    assert_ne!(io::to_string(&a.state), io::to_string(&c.state));
}

#[test]
fn state_and_packing_round_trip() {
    let r = run(80, 11, &ConsolidateParams::default());
    let text = io::to_string(&r.state);
    let back = io::parse(&text, "mem").expect("own format reads back");
    assert_eq!(back, r.state);
    assert_eq!(back.contacts.len(), r.state.contacts.len());
    assert!(!back.contacts.is_empty());
    // The packing text (walls = final box) reads back with the same porosity.
    let pk = consolidate::to_packing(&r.state);
    let s = packing::io::to_string(&pk, packing::io::Format::Text);
    let pk2 = packing::io::parse(&s, "mem", packing::io::Format::Text).expect("packing reads");
    assert_eq!(pk2.radii, pk.radii);
    assert!((pk2.box_porosity() - r.porosity).abs() < 1e-12);
    // Re-consolidating the consolidated packing (spheres kept, walls at its box) is at the
    // goal at once: the growth shrinks or grows the radii by < 1 %.
    let st = consolidate::state_from_packing(&pk2, &ConsolidateParams::default()).unwrap();
    let again = consolidate::consolidate(st, &ConsolidateParams::default()).unwrap();
    let ratio = again.state.spheres.radius[0] / r.state.spheres.radius[0];
    assert!((ratio - 1.0).abs() < 1e-2, "radius ratio {ratio}");
    assert!((again.porosity - r.porosity).abs() < 0.01);
}

#[test]
fn fixed_friction_is_looser_than_refd() {
    let fixed = run(200, 5, &ConsolidateParams::default());
    let dense = run(200, 5, &refd());
    assert_eq!(
        dense.refd_stages, 55,
        "15° × 0.9^55 = 0.046° < 0.05° (YADE history)"
    );
    assert!(dense.friction_compaction_end_deg < 0.05);
    assert!(
        fixed.porosity > dense.porosity + 0.01,
        "fixed 15° {} vs REFD {}",
        fixed.porosity,
        dense.porosity
    );
    assert!(
        (0.37..0.43).contains(&dense.porosity),
        "REFD porosity {}",
        dense.porosity
    );
    assert!(dense.coordination.z > fixed.coordination.z);
}

#[test]
fn cloud_follows_make_cloud() {
    let psd = Psd::glass_beads();
    // The YADE fixture cube: 1000 nominal spheres at box porosity 0.39 (7.1241 mm).
    let e = box_for_count(&psd, 1000, 1.0, 0.39);
    assert!((e[0] / 7.1241289716e-3 - 1.0).abs() < 2e-3, "edge {}", e[0]);
    // The thesis script's 10 m box fits 1590 nominal spheres at porosity 0.65 (dem.md §13.1).
    let fit = cloud::nominal_fit(&psd, (10e-3f64).powi(3), 0.65);
    assert!((fit / 1590.26 - 1.0).abs() < 1e-3, "fit {fit}");
    let spec = cube_spec(300);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let c = make_cloud(&spec, &mut rng).unwrap();
    assert_eq!(c.len(), 300);
    // Radii in decreasing order, scaled to fill V·(1 − 0.65) (the PSD does not fit at 0.39).
    assert!(c.radii.windows(2).all(|w| w[0] >= w[1]));
    let phi = 1.0 - c.box_porosity();
    assert!((phi - 0.35).abs() < 0.01, "solid fraction {phi}");
    for i in 0..c.len() {
        for k in 0..3 {
            assert!(c.centers[i][k] - c.radii[i] >= 0.0);
            assert!(c.centers[i][k] + c.radii[i] <= spec.bbox.max[k]);
        }
        for j in 0..i {
            let d: f64 = (0..3)
                .map(|k| (c.centers[i][k] - c.centers[j][k]).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(d > c.radii[i] + c.radii[j], "spheres {i} and {j} overlap");
        }
    }
    // Same seed, same cloud.
    let mut rng2 = ChaCha8Rng::seed_from_u64(1);
    assert_eq!(make_cloud(&spec, &mut rng2).unwrap(), c);
    // A box that fits the nominal PSD keeps it unscaled (the thesis script at N = 1000).
    let big = CloudSpec {
        n: 50,
        bbox: Aabb::new([0.0; 3], [10e-3; 3]),
        ..spec.clone()
    };
    let r = cloud::cloud_radii(&big.psd, 50, big.bbox.volume(), 0.65);
    assert!(r[0] > 0.5e-3 && r[0] <= 0.7e-3, "largest {}", r[0]);
    assert!(r[49] >= 0.2995e-3 && r[49] <= 0.3e-3, "smallest {}", r[49]);
}

#[test]
fn errors_name_the_parameter() {
    let p = ConsolidateParams {
        max_iter_growth: 1000,
        ..Default::default()
    };
    match consolidate::consolidate_cloud(&cube_spec(60), 1, &p) {
        Err(DemError::NotConverged { parameter, .. }) => assert_eq!(parameter, "max_iter_growth"),
        other => panic!("expected NotConverged, got {other:?}"),
    }
    let p = ConsolidateParams {
        stress: -1.0,
        ..Default::default()
    };
    let e = consolidate::consolidate_cloud(&cube_spec(60), 1, &p).unwrap_err();
    assert!(e.to_string().contains("consolidate.stress"), "{e}");
    let p = ConsolidateParams {
        protocol: Protocol::Refd(Refd {
            factor: 1.0,
            ..Refd::default()
        }),
        ..Default::default()
    };
    let e = consolidate::consolidate_cloud(&cube_spec(60), 1, &p).unwrap_err();
    assert!(e.to_string().contains("refd.factor"), "{e}");
    let spec = CloudSpec {
        n: 0,
        ..cube_spec(10)
    };
    let e = consolidate::consolidate_cloud(&spec, 1, &ConsolidateParams::default()).unwrap_err();
    assert!(e.to_string().contains("cloud.n"), "{e}");
}
