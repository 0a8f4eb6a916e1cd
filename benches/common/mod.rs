//! Shared by the benches: the YADE N4000 fixture packing and its periodic tiling.

use porestudy::packing::{Aabb, Packing};

/// The YADE 2023.02a N4000 packing of tests/fixtures/yade (cube, glass-beads PSD).
pub const FIX: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/fixtures/yade/packing_N4000.txt"
);

/// The fixture packing (panics with the path if it is missing).
pub fn fixture() -> Packing {
    porestudy::packing::io::read(std::path::Path::new(FIX)).expect(FIX)
}

/// The base packing tiled periodically (translations by the box size) and cropped to a box
/// holding ≈ `n_target` spheres.
pub fn tiled(base: &Packing, n_target: usize) -> Packing {
    let s = base.bbox.size();
    let reps = ((n_target as f64 / base.len() as f64).cbrt().ceil() as usize).max(1);
    // crop edge so that the crop holds ≈ n_target spheres
    let frac = (n_target as f64 / (base.len() * reps * reps * reps) as f64).cbrt();
    let max = [
        base.bbox.min[0] + frac * reps as f64 * s[0],
        base.bbox.min[1] + frac * reps as f64 * s[1],
        base.bbox.min[2] + frac * reps as f64 * s[2],
    ];
    let mut centers = Vec::new();
    let mut radii = Vec::new();
    for i in 0..reps {
        for j in 0..reps {
            for k in 0..reps {
                for (c, r) in base.centers.iter().zip(&base.radii) {
                    let p = [
                        c[0] + i as f64 * s[0],
                        c[1] + j as f64 * s[1],
                        c[2] + k as f64 * s[2],
                    ];
                    if (0..3).all(|a| p[a] < max[a]) {
                        centers.push(p);
                        radii.push(*r);
                    }
                }
            }
        }
    }
    Packing {
        bbox: Aabb::new(base.bbox.min, max),
        centers,
        radii,
    }
}
