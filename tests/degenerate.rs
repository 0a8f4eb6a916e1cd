//! Degenerate geometry through the whole chain (network → drainage → tables): lattices of equal
//! spheres (touching and separated), spheres touching walls, size ratio 10, coplanar centres
//! near a wall, slivers. Each passes the network invariants (`network::violations`), produces no
//! NaN and no negative volume, and drains; unsupported inputs are rejected with a message.
use porestudy::drainage::{self, DrainageSpec, Side, Trapping};
use porestudy::network::{self, NetworkOptions};
use porestudy::observe;
use porestudy::packing::{Aabb, Packing};

fn lattice(m: usize, d: f64, gap: f64, fcc: bool) -> Packing {
    let a = d + gap;
    let mut c = Vec::new();
    let basis: &[[f64; 3]] = if fcc {
        &[
            [0.0, 0.0, 0.0],
            [0.5, 0.5, 0.0],
            [0.5, 0.0, 0.5],
            [0.0, 0.5, 0.5],
        ]
    } else {
        &[[0.0, 0.0, 0.0]]
    };
    let cell = if fcc { a * std::f64::consts::SQRT_2 } else { a };
    for i in 0..m {
        for j in 0..m {
            for k in 0..m {
                for b in basis {
                    let p = [
                        (i as f64 + b[0]) * cell + 0.5 * d,
                        (j as f64 + b[1]) * cell + 0.5 * d,
                        (k as f64 + b[2]) * cell + 0.5 * d,
                    ];
                    c.push(p);
                }
            }
        }
    }
    let hi = (m as f64 - 1.0 + if fcc { 0.5 } else { 0.0 }) * cell + d;
    let n = c.len();
    Packing {
        bbox: Aabb::new([0.0; 3], [hi; 3]),
        centers: c,
        radii: vec![0.5 * d; n],
    }
}

fn check(name: &str, p: &Packing) {
    for wall_throat in [network::WallThroat::Inscribed, network::WallThroat::Msp] {
        let net = network::build(
            p,
            &NetworkOptions {
                wall_throat,
                ..Default::default()
            },
        )
        .unwrap_or_else(|e| panic!("{name}: {e}"));
        let v = network::violations(&net);
        assert!(v.is_empty(), "{name}: {v:?}");
        assert!(
            net.pore_total_volume
                .iter()
                .all(|x| x.is_finite() && *x >= 0.0),
            "{name}: total volumes"
        );
        assert!(
            net.pore_volume.iter().all(|x| x.is_finite()),
            "{name}: void volumes"
        );
        assert!(
            net.throat_entry_radius
                .iter()
                .all(|x| x.is_finite() && *x >= 0.0),
            "{name}: radii"
        );
        let box_v = p.bbox.volume();
        let tot: f64 = net.pore_total_volume.iter().sum();
        assert!(
            (tot / box_v - 1.0).abs() < 1e-9,
            "{name}: Σ cell volume {tot} vs box {box_v}"
        );
        for side in [Side::Open, Side::Closed, Side::ClosedThroats] {
            let ev = drainage::solve(
                &net,
                &DrainageSpec {
                    side,
                    ..DrainageSpec::yade(Trapping::With, side, p.mean_diameter())
                },
            )
            .unwrap();
            let cv = observe::curve(&net, &ev).unwrap();
            assert!(
                cv.sw
                    .iter()
                    .all(|s| s.is_finite() && (0.0..=1.0 + 1e-12).contains(s)),
                "{name}: sw"
            );
            assert!(cv.depth_norm.iter().all(|s| s.is_finite()), "{name}: depth");
        }
    }
}

#[test]
fn simple_cubic_touching_and_separated() {
    check("sc touching", &lattice(5, 1.0, 0.0, false));
    check("sc separated", &lattice(5, 1.0, 0.05, false));
}

#[test]
fn fcc_touching_and_separated() {
    check("fcc touching", &lattice(3, 1.0, 0.0, true));
    check("fcc separated", &lattice(3, 1.0, 0.02, true));
}

#[test]
fn ratio_ten_coplanar_and_slivers() {
    // Big spheres on a cubic lattice with small ones in the gaps (size ratio 10).
    let mut p = lattice(3, 1.0, 0.3, false);
    let n0 = p.len();
    for i in 0..n0 {
        let c = p.centers[i];
        if c.iter().all(|&x| x + 0.65 < p.bbox.max[0]) {
            p.centers.push([c[0] + 0.65, c[1] + 0.65, c[2] + 0.65]);
            p.radii.push(0.05);
        }
    }
    check("ratio 10", &p);
    // Coplanar centres on a plane near the y_min wall, touching it, plus a layer above.
    let mut c = Vec::new();
    for i in 0..5 {
        for k in 0..5 {
            c.push([0.5 + i as f64, 0.5, 0.5 + k as f64]);
            c.push([0.5 + i as f64 + 0.013 * k as f64, 1.6, 0.5 + k as f64]);
        }
    }
    let n = c.len();
    check(
        "coplanar near wall",
        &Packing {
            bbox: Aabb::new([0.0; 3], [5.0, 2.2, 5.0]),
            centers: c,
            radii: vec![0.5; n],
        },
    );
    // Slivers: four nearly co-circular spheres in a plane, slightly perturbed, inside a cloud.
    let mut c = vec![
        [1.0, 1.0, 1.0],
        [2.0, 1.0, 1.0],
        [2.0, 2.0, 1.0 + 1e-9],
        [1.0, 2.0, 1.0 - 1e-9],
        [1.5, 1.5, 1.7],
        [1.5, 1.5, 0.3],
    ];
    c.extend([
        [0.4, 0.4, 0.4],
        [2.6, 0.4, 0.4],
        [0.4, 2.6, 1.6],
        [2.6, 2.6, 1.6],
    ]);
    let n = c.len();
    check(
        "slivers",
        &Packing {
            bbox: Aabb::new([0.0; 3], [3.0, 3.0, 2.0]),
            centers: c,
            radii: vec![0.3; n],
        },
    );
}

#[test]
fn unsupported_inputs_are_rejected_with_a_message() {
    let base = lattice(3, 1.0, 0.1, false);
    let mut dup = base.clone();
    dup.centers.push(dup.centers[4]);
    dup.radii.push(dup.radii[4]);
    let e = network::build(&dup, &NetworkOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("same centre"), "{e}");
    let mut inside = base.clone();
    inside.centers.push([
        inside.centers[4][0] + 0.1,
        inside.centers[4][1],
        inside.centers[4][2],
    ]);
    inside.radii.push(0.2);
    let e = network::build(&inside, &NetworkOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("entirely inside"), "{e}");
    let mut nan = base;
    nan.centers[0][1] = f64::NAN;
    assert!(network::build(&nan, &NetworkOptions::default()).is_err());
}
