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
    // Box sized as the YADE fixture cubes (point-mass glass beads at box porosity 0.39, which
    // gives their 7.124 mm for 1000), cloud from makeCloud's own PSD (as the CLI default).
    let edges = box_for_count(&Psd::glass_beads(), n, 1.0, 0.39);
    CloudSpec {
        psd: consolidate::yade_psd(),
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
    // 200 spheres in a 4.2 mm cube (≈ 6 mean diameters): the loose wall layers weigh heavily.
    // Expected REFD box porosity, from YADE's own REFD fixtures with the wall-layer model
    // φ = φ_core + a·S/V (tests/fixtures/yade: 0.3943 in the 7.124 mm cube, S/V = 0.842/mm;
    // 0.4113 in 5 × 6 × 5 mm, S/V = 1.133/mm → a = 0.058 mm, φ_core = 0.345, matching the
    // fixture README's core 0.342–0.355): here S/V = 1.44/mm → φ ≈ 0.429. The earlier window
    // 0.37–0.43 ignored the wall layers; the YADE value 0.394 is for 1000 spheres and is
    // checked with the CLI (report of issue 13). Window ±0.015 around 0.43: seed scatter at
    // N = 200.
    let seeds = [5u64, 6, 7];
    let mut sum = [0.0f64; 4];
    for &seed in &seeds {
        let fixed = run(200, seed, &ConsolidateParams::default());
        let dense = run(200, seed, &refd());
        assert_eq!(
            dense.refd_stages, 55,
            "15° × 0.9^55 = 0.046° < 0.05° (YADE history)"
        );
        // The friction sequence of YADE's REFD history (packing_N1000.txt.json: 13.5 at
        // iteration 5500, …, 0.045648790832556865 at 32500), one row per 500-iteration stage.
        let rows: Vec<_> = dense
            .history
            .iter()
            .filter(|r| r.stage == consolidate::Stage::Refd)
            .collect();
        assert_eq!(rows.len(), 55);
        for (k, r) in rows.iter().enumerate() {
            let f = 15.0 * 0.9f64.powi(k as i32 + 1);
            assert!((r.friction_deg - f).abs() < 1e-12 * 15.0, "stage {k}");
            assert_eq!(r.iter, dense.iterations_growth + 500 * (k as u64 + 1));
        }
        assert!((dense.friction_compaction_end_deg - 0.045648790832556865).abs() < 1e-12);
        assert!(
            fixed.porosity > dense.porosity + 0.01,
            "seed {seed}: fixed 15° {} vs REFD {}",
            fixed.porosity,
            dense.porosity
        );
        assert!(
            (0.415..0.445).contains(&dense.porosity),
            "seed {seed}: REFD porosity {}",
            dense.porosity
        );
        assert!(dense.coordination.z > fixed.coordination.z + 0.3);
        assert!(dense.coordination.rattler_fraction < fixed.coordination.rattler_fraction);
        // Away from the walls (box shrunk by one mean diameter) REFD is near YADE's dense core.
        let core = |r: &Consolidated| {
            let pk = consolidate::to_packing(&r.state);
            let d = 2.0 * pk.radii.iter().sum::<f64>() / pk.radii.len() as f64;
            let b = packing::info::core_box(&pk.bbox, d).expect("core box");
            packing::info::region_porosity(&pk, &b)
        };
        sum[0] += fixed.porosity;
        sum[1] += dense.porosity;
        sum[2] += core(&fixed);
        sum[3] += core(&dense);
    }
    let m: Vec<f64> = sum.iter().map(|s| s / seeds.len() as f64).collect();
    assert!(
        m[0] > m[1] + 0.015,
        "mean box porosity fixed {} REFD {}",
        m[0],
        m[1]
    );
    assert!(
        m[2] > m[3] + 0.01,
        "mean core porosity fixed {} REFD {}",
        m[2],
        m[3]
    );
    assert!(m[3] < 0.37, "mean REFD core porosity {}", m[3]);
}

#[test]
fn compaction_switches_to_the_final_multiplier_once_the_goal_is_reached() {
    // TriaxialStressController (dem.md §8.4): each radius event multiplies the radii by
    // m = 1 + (σ_iso − σ_mean)/σ_iso·(maxMultiplier − 1) ≤ maxMultiplier, and once
    // |σ_mean| ≥ |σ_iso| has been seen, maxMultiplier is finalMaxMultiplier for good.
    use porestudy::mechanics::dem::explicit::{Explicit, ExplicitParams, InternalCompaction};
    let p = ConsolidateParams::default();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let cloud = make_cloud(&cube_spec(100), &mut rng).unwrap();
    let st = consolidate::state_from_packing(&cloud, &p).unwrap();
    let mut s = Explicit::new(
        st,
        ExplicitParams {
            max_vel: 10.0,
            ..Default::default()
        },
    )
    .unwrap();
    let ic = InternalCompaction::default();
    s.set_internal_compaction(Some(ic));
    let mut switched_at = None;
    let mut r_prev = s.state().spheres.radius[0];
    for k in 0..1500u64 {
        // Iterations 10k … 10k + 9 hold exactly one radius event (at iteration 10k).
        s.run(10).unwrap();
        let r = s.state().spheres.radius[0];
        let m = r / r_prev;
        r_prev = r;
        let now = s.internal_compaction().unwrap().max_multiplier;
        assert!(m <= ic.max_multiplier * (1.0 + 1e-14), "event {k}: m = {m}");
        assert!(m > 1.0 - 1e-3, "event {k}: m = {m}");
        if switched_at.is_none() && now == ic.final_max_multiplier {
            switched_at = Some(k);
        } else if switched_at.is_some() {
            assert_eq!(now, ic.final_max_multiplier, "the switch is for good");
            assert!(
                m <= ic.final_max_multiplier * (1.0 + 1e-14),
                "event {k}: m = {m}"
            );
        }
    }
    let k = switched_at.expect("the goal stress is reached within 15000 iterations");
    assert!(k > 10, "switched at event {k}: too early");
}

#[test]
fn cloud_follows_make_cloud() {
    let psd = Psd::glass_beads();
    // The YADE fixture cube: 1000 nominal spheres at box porosity 0.39 (7.1241 mm).
    let e = box_for_count(&psd, 1000, 1.0, 0.39);
    assert!((e[0] / 7.1241289716e-3 - 1.0).abs() < 2e-3, "edge {}", e[0]);
    // The thesis script's 10 m box fits 1590 nominal spheres at porosity 0.65 (dem.md §13.1)
    // with makeCloud's psdSizes (0.599–0.6, 0.849–0.85, 1.0–1.4 mm). YADE's psdCumm2 total
    // written out here (SpherePack.cpp): Σ 3V(1 − φ)/π·ΔP/ΔD·(D_{i−1}⁻² − D_i⁻²).
    let yade = consolidate::yade_psd();
    let v = (10e-3f64).powi(3);
    let mut cumm2 = 0.0;
    for i in 1..yade.sizes.len() {
        let (d0, d1) = (yade.sizes[i - 1], yade.sizes[i]);
        if d1 > d0 {
            cumm2 += 3.0 * v * 0.35 / std::f64::consts::PI * (yade.cumm[i] - yade.cumm[i - 1])
                / (d1 - d0)
                * (d0.powi(-2) - d1.powi(-2));
        }
    }
    let fit = cloud::nominal_fit(&yade, v, 0.65);
    assert!(
        (fit / cumm2 - 1.0).abs() < 1e-12,
        "fit {fit} vs psdCumm2 {cumm2}"
    );
    assert!((fit / 1590.26 - 1.0).abs() < 1e-5, "fit {fit}");
    // Psd::glass_beads puts the 35 % fractions at exactly 0.6 and 0.85 mm (point masses):
    // slightly larger spheres, 1586.88 fit. The earlier failure (1586.88 vs 1590.26) was the
    // test feeding that PSD to a YADE number computed with YADE's sizes.
    let fit_pm = cloud::nominal_fit(&psd, v, 0.65);
    assert!((fit_pm / 1586.88 - 1.0).abs() < 1e-5, "fit {fit_pm}");
    // makeCloud's radii: YADE's fixture cube (1000 spheres, 7.124 mm, cloud porosity 0.65,
    // scaled down since only 575 fit) after its uniform growth, so every fixture radius is
    // the same multiple of ours if the quantile rule (num − i + 0.5)/(num + 1) and the
    // per-segment inverse number CDF are YADE's.
    let fx = packing::io::read(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/yade/packing_N1000.txt"
    )))
    .expect("YADE fixture");
    let ours = cloud::cloud_radii(&yade, 1000, fx.bbox.volume(), 0.65);
    let k0 = fx.radii[0] / ours[0];
    for (i, (a, b)) in fx.radii.iter().zip(&ours).enumerate() {
        assert!(
            (a / b / k0 - 1.0).abs() < 1e-8,
            "sphere {i}: {a} vs {b}·{k0}"
        );
    }
    let spec = cube_spec(300);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let c = make_cloud(&spec, &mut rng).unwrap();
    assert_eq!(c.len(), 300);
    // Radii in decreasing order, scaled to fill V·(1 − φ_k) (the PSD does not fit at 0.39):
    // φ_0 = 0.65, and each failed placement restarts with φ ← φ + (1 − φ)/10 (makeCloud's
    // retry); this seed needs one retry (solid fraction 0.315), other seeds none.
    assert!(c.radii.windows(2).all(|w| w[0] >= w[1]));
    let mut phi_k = 0.65;
    let mut level = None;
    for k in 0..4 {
        if c.radii == cloud::cloud_radii(&spec.psd, 300, spec.bbox.volume(), phi_k) {
            level = Some(k);
            break;
        }
        phi_k += (1.0 - phi_k) / 10.0;
    }
    assert!(
        level.is_some(),
        "radii are not makeCloud's at any retry level"
    );
    let phi = 1.0 - c.box_porosity();
    assert!(
        (phi - (1.0 - phi_k)).abs() < 0.01,
        "solid fraction {phi} vs {}",
        1.0 - phi_k
    );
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
