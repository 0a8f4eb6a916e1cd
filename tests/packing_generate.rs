//! Dense random packing generation: porosity targets, overlaps, walls, PSD, determinism, errors.

use porestudy::packing::{
    self, grid, info, GenerateSpec, OnUnreachable, Packing, PackingError, PorosityTarget, Psd,
    SampleSize,
};

fn spec(n: usize, target: PorosityTarget) -> GenerateSpec {
    GenerateSpec {
        psd: Psd::glass_beads(),
        size: SampleSize::Count(n),
        aspect: 1.0,
        porosity: target,
        on_unreachable: OnUnreachable::Fail,
    }
}

/// Every sphere inside the box (to rounding) and pair overlaps within the 0.5 % bound.
fn assert_valid(p: &Packing) {
    let size = p.bbox.size();
    let eps = 1e-12 * size.iter().cloned().fold(0.0, f64::max);
    for (c, r) in p.centers.iter().zip(&p.radii) {
        for k in 0..3 {
            assert!(
                c[k] - r >= p.bbox.min[k] - eps && c[k] + r <= p.bbox.max[k] + eps,
                "sphere {c:?} r={r} leaves {:?}",
                p.bbox
            );
        }
    }
    let i = info::describe(p, 2.0);
    assert!(
        i.max_overlap <= packing::generate::MAX_OVERLAP,
        "max overlap {}",
        i.max_overlap
    );
}

#[test]
fn box_target_met_with_small_overlaps_inside_the_walls() {
    let p = packing::generate(&spec(1500, PorosityTarget::Box(0.40)), 3).unwrap();
    assert_eq!(p.len(), 1500);
    assert!(
        (p.box_porosity() - 0.40).abs() <= 0.002,
        "{}",
        p.box_porosity()
    );
    assert_valid(&p);
    // Below jamming the frictionless spheres need not touch, but the packing is dense: the mean
    // number of neighbours within a surface gap of 0.1 D̄ is well above 3.
    let mut near = 0usize;
    grid::for_pairs_within(&p.centers, &p.radii, 0.1 * p.mean_diameter(), |_, _, _| {
        near += 1
    });
    let z_near = 2.0 * near as f64 / p.len() as f64;
    assert!(z_near > 3.0, "neighbours within 0.1 D̄: {z_near}");
}

#[test]
fn core_target_met_and_wall_layers_are_looser() {
    let (value, margin) = (0.365, 1.5);
    let p = packing::generate(&spec(2000, PorosityTarget::Core { value, margin }), 5).unwrap();
    let i = info::describe(&p, margin);
    let core = i.core_porosity.unwrap();
    assert!((core - value).abs() <= 0.002, "core {core}");
    // Wall effect: the box (with its loose wall layers) is more porous than the core.
    assert!(
        i.box_porosity > core + 0.005,
        "box {} core {core}",
        i.box_porosity
    );
    assert_valid(&p);
}

#[test]
fn psd_mass_fractions_match_and_diameters_are_the_sampled_ones() {
    let s = spec(2000, PorosityTarget::Box(0.42));
    let p = packing::generate(&s, 11).unwrap();
    for (label, target, got) in info::psd_comparison(&p, &s.psd) {
        assert!(
            (target - got).abs() < 0.01,
            "{label}: target {target}, got {got}"
        );
    }
    // The spheres have the PSD's diameters (not rescaled): the point masses are exact.
    let n06 = p
        .radii
        .iter()
        .filter(|r| (2.0 * *r - 0.6e-3).abs() < 1e-15)
        .count();
    let n085 = p
        .radii
        .iter()
        .filter(|r| (2.0 * *r - 0.85e-3).abs() < 1e-15)
        .count();
    assert!(n06 > 0 && n085 > 0);
    let (lo, hi) = s.psd.range();
    assert!(p
        .radii
        .iter()
        .all(|r| 2.0 * r >= lo * (1.0 - 1e-12) && 2.0 * r <= hi * (1.0 + 1e-12)));
}

fn bits(p: &Packing) -> Vec<u64> {
    let mut v: Vec<u64> = p
        .bbox
        .min
        .iter()
        .chain(&p.bbox.max)
        .map(|x| x.to_bits())
        .collect();
    for (c, r) in p.centers.iter().zip(&p.radii) {
        v.extend(c.iter().map(|x| x.to_bits()));
        v.push(r.to_bits());
    }
    v
}

#[test]
fn same_seed_same_bits_other_seed_other_packing() {
    let s = spec(400, PorosityTarget::Box(0.43));
    let a = packing::generate(&s, 42).unwrap();
    let b = packing::generate(&s, 42).unwrap();
    assert_eq!(bits(&a), bits(&b));
    let c = packing::generate(&s, 43).unwrap();
    assert_ne!(bits(&a), bits(&c));
    assert!((c.box_porosity() - 0.43).abs() <= 0.002);
}

#[test]
fn unreachable_target_names_the_densest_reached() {
    let s = spec(800, PorosityTarget::Box(0.30));
    match packing::generate(&s, 7) {
        Err(PackingError::Unreachable {
            kind,
            target,
            reached,
        }) => {
            assert_eq!(kind, "box");
            assert_eq!(target, 0.30);
            // Frictionless jamming with rigid walls at N = 800: well above 0.30, below 0.40.
            assert!(reached > 0.33 && reached < 0.40, "reached {reached}");
            let e = packing::generate(&s, 7).unwrap_err().to_string();
            assert!(e.contains(&format!("{reached:.4}")), "{e}");
            // on_unreachable = Densest returns exactly that state.
            let mut d = s.clone();
            d.on_unreachable = OnUnreachable::Densest;
            let p = packing::generate(&d, 7).unwrap();
            assert!(
                (p.box_porosity() - reached).abs() < 1e-12,
                "{} vs {reached}",
                p.box_porosity()
            );
            assert_valid(&p);
        }
        other => panic!("expected Unreachable, got {other:?}"),
    }
}

#[test]
fn densest_is_denser_than_a_loose_target() {
    let mut s = spec(1000, PorosityTarget::Densest);
    s.on_unreachable = OnUnreachable::Densest;
    let dense = packing::generate(&s, 2).unwrap();
    let loose = packing::generate(&spec(1000, PorosityTarget::Box(0.42)), 2).unwrap();
    assert!(
        dense.box_porosity() < loose.box_porosity() - 0.02,
        "{} vs {}",
        dense.box_porosity(),
        loose.box_porosity()
    );
    assert!(
        dense.box_porosity() < 0.40 && dense.box_porosity() > 0.33,
        "{}",
        dense.box_porosity()
    );
    assert_valid(&dense);
    // Jammed: nearly every non-rattler has at least 4 contacts; mean contact number near 6
    // (isostatic frictionless spheres, Z = 2·3 = 6, minus wall and rattler losses).
    let i = info::describe(&dense, 2.0);
    assert!(
        i.coordination_non_rattlers > 5.0,
        "{}",
        i.coordination_non_rattlers
    );
}

#[test]
fn aspect_ratio_and_given_box() {
    let mut s = spec(800, PorosityTarget::Box(0.41));
    s.aspect = 2.0;
    let p = packing::generate(&s, 1).unwrap();
    let e = p.bbox.size();
    assert!(
        (e[1] / e[0] - 2.0).abs() < 1e-12 && (e[2] / e[0] - 1.0).abs() < 1e-12,
        "{e:?}"
    );
    assert!((p.box_porosity() - 0.41).abs() <= 0.002);
    assert_valid(&p);

    let edges = [8e-3, 6e-3, 7e-3];
    let mut s = spec(1, PorosityTarget::Box(0.40));
    s.size = SampleSize::Box(edges);
    let p = packing::generate(&s, 1).unwrap();
    assert_eq!(p.bbox.size(), edges);
    assert!(
        (p.box_porosity() - 0.40).abs() <= 0.002,
        "{}",
        p.box_porosity()
    );
    assert_valid(&p);
}

/// Contact fabric ⟨n n⟩ of the interior contacts is isotropic (diagonal ≈ 1/3) and the two
/// halves of the box along each axis hold the same solid fraction: no preferred direction.
#[test]
fn packing_is_isotropic_and_homogeneous() {
    let p = packing::generate(&spec(2000, PorosityTarget::Box(0.39)), 9).unwrap();
    let d_mean = p.mean_diameter();
    let mut fab = [0.0; 3];
    let mut count = 0.0;
    grid::for_pairs_within(&p.centers, &p.radii, 1e-3 * d_mean, |i, j, _| {
        let (a, b) = (p.centers[i], p.centers[j]);
        let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let l2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        for k in 0..3 {
            fab[k] += d[k] * d[k] / l2;
        }
        count += 1.0;
    });
    for (k, f) in fab.iter().enumerate() {
        assert!(
            (f / count - 1.0 / 3.0).abs() < 0.03,
            "fabric[{k}] = {}",
            f / count
        );
    }
    let size = p.bbox.size();
    for (k, edge) in size.iter().enumerate() {
        let mid = p.bbox.min[k] + 0.5 * edge;
        let mut lo = p.bbox;
        lo.max[k] = mid;
        let mut hi = p.bbox;
        hi.min[k] = mid;
        let (a, b) = (
            info::region_porosity(&p, &lo),
            info::region_porosity(&p, &hi),
        );
        assert!((a - b).abs() < 0.02, "axis {k}: halves {a} vs {b}");
    }
}

#[test]
fn invalid_specs_are_rejected() {
    let field = |s: &GenerateSpec| match packing::generate(s, 1) {
        Err(PackingError::Spec { field, .. }) => field,
        Err(PackingError::Psd { .. }) => "psd".to_string(),
        other => panic!("expected a spec error, got {other:?}"),
    };
    let base = spec(1000, PorosityTarget::Box(0.4));
    let with = |f: &dyn Fn(&mut GenerateSpec)| {
        let mut s = base.clone();
        f(&mut s);
        s
    };
    assert_eq!(field(&with(&|s| s.size = SampleSize::Count(0))), "n");
    assert_eq!(
        field(&with(&|s| s.size = SampleSize::Count(100_000_000))),
        "n"
    );
    assert_eq!(field(&with(&|s| s.size = SampleSize::Count(3))), "box.x");
    assert_eq!(field(&with(&|s| s.aspect = 0.0)), "aspect");
    assert_eq!(field(&with(&|s| s.aspect = f64::NAN)), "aspect");
    assert_eq!(field(&with(&|s| s.aspect = f64::INFINITY)), "aspect");
    assert_eq!(
        field(&with(&|s| s.porosity = PorosityTarget::Box(0.0))),
        "porosity"
    );
    assert_eq!(
        field(&with(&|s| s.porosity = PorosityTarget::Box(1.0))),
        "porosity"
    );
    assert_eq!(
        field(&with(&|s| s.porosity = PorosityTarget::Box(f64::NAN))),
        "porosity"
    );
    assert_eq!(
        field(&with(&|s| s.porosity = PorosityTarget::Box(0.2))),
        "porosity"
    );
    assert_eq!(
        field(&with(&|s| s.porosity = PorosityTarget::Core {
            value: 0.1,
            margin: 1.0
        })),
        "porosity.core"
    );
    assert_eq!(
        field(&with(&|s| s.porosity = PorosityTarget::Core {
            value: 0.36,
            margin: -1.0
        })),
        "porosity.margin"
    );
    assert_eq!(
        field(&with(&|s| s.porosity = PorosityTarget::Core {
            value: 0.36,
            margin: 20.0
        })),
        "porosity.margin"
    );
    assert_eq!(
        field(&with(&|s| s.size = SampleSize::Box([-1e-2, 1e-2, 1e-2]))),
        "box.x"
    );
    assert_eq!(
        field(&with(&|s| s.size = SampleSize::Box([1e-2, f64::NAN, 1e-2]))),
        "box.y"
    );
    assert_eq!(
        field(&with(&|s| s.size = SampleSize::Box([1e-2, 1e-2, 2e-3]))),
        "box.z"
    );
    assert_eq!(field(&with(&|s| s.psd.cumm[5] = 0.9)), "psd");
}

#[test]
fn given_box_with_core_and_densest_targets() {
    let edges = [7e-3, 7e-3, 7e-3];
    let mut s = spec(
        1,
        PorosityTarget::Core {
            value: 0.37,
            margin: 1.0,
        },
    );
    s.size = SampleSize::Box(edges);
    let p = packing::generate(&s, 4).unwrap();
    assert_eq!(p.bbox.size(), edges);
    let core = info::describe(&p, 1.0).core_porosity.unwrap();
    assert!((core - 0.37).abs() <= 0.002, "core {core}");
    assert_valid(&p);

    s.porosity = PorosityTarget::Densest;
    s.on_unreachable = OnUnreachable::Densest;
    let p = packing::generate(&s, 4).unwrap();
    assert_eq!(p.bbox.size(), edges);
    // YADE reaches 0.394 in its 7.124 mm cube (N1000 fixture) with friction.
    assert!(p.box_porosity() < 0.40, "{}", p.box_porosity());
    assert_valid(&p);
}

#[test]
fn unreachable_core_target_names_the_core_porosity_reached() {
    let s = spec(
        1000,
        PorosityTarget::Core {
            value: 0.30,
            margin: 1.0,
        },
    );
    match packing::generate(&s, 3) {
        Err(PackingError::Unreachable {
            kind,
            target,
            reached,
        }) => {
            assert_eq!((kind, target), ("core", 0.30));
            // Frictionless random packings: core porosity ≈ 0.33–0.36 at their densest.
            assert!(reached > 0.32 && reached < 0.37, "reached {reached}");
        }
        other => panic!("expected Unreachable, got {other:?}"),
    }
}
