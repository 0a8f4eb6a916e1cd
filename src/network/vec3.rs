//! Tiny `[f64; 3]` helpers (kept local so the hot loops stay allocation- and dependency-free).

pub type V3 = [f64; 3];

#[inline]
pub fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline]
pub fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
#[inline]
pub fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
#[inline]
pub fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline]
pub fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
#[inline]
pub fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}
#[inline]
pub fn det3(a: V3, b: V3, c: V3) -> f64 {
    dot(a, cross(b, c))
}
/// acos with the argument clamped to [−1, 1].
#[inline]
pub fn acos_clamped(c: f64) -> f64 {
    c.clamp(-1.0, 1.0).acos()
}

/// atan(n/d) for n ≥ 0, d > 0 without forming n/d first: Cephes `atan` (S. L. Moshier, Cephes
/// Math Library 2.8, atan.c: range reduction to |x| ≤ 0.66 and a (4, 5) rational minimax
/// approximation, relative error ≈ 1e-16), with the reduction done on the pair (n, d).
/// Only +, −, ×, ÷: the same bits on every IEEE-754 machine, unlike libm's `atan`.
#[inline]
pub fn atan_ratio(n: f64, d: f64) -> f64 {
    const P: [f64; 5] = [
        -8.750_608_600_031_904e-1,
        -1.615_753_718_733_365e1,
        -7.500_855_792_314_705e1,
        -1.228_866_684_490_136e2,
        -6.485_021_904_942_025e1,
    ];
    const Q: [f64; 5] = [
        2.485_846_490_142_306e1,
        1.650_270_098_316_988e2,
        4.328_810_604_912_903e2,
        4.853_903_996_359_137e2,
        1.945_506_571_482_614e2,
    ];
    const T3P8: f64 = 2.414_213_562_373_095; // tan(3π/8)
    const MOREBITS: f64 = 6.123_233_995_736_766e-17; // π/2 − fl(π/2)
    let (y, x, more) = if n > T3P8 * d {
        (std::f64::consts::FRAC_PI_2, -d / n, MOREBITS)
    } else if n <= 0.66 * d {
        (0.0, n / d, 0.0)
    } else {
        (
            std::f64::consts::FRAC_PI_4,
            (n - d) / (n + d),
            0.5 * MOREBITS,
        )
    };
    let z = x * x;
    let p = (((P[0] * z + P[1]) * z + P[2]) * z + P[3]) * z + P[4];
    let q = ((((z + Q[0]) * z + Q[1]) * z + Q[2]) * z + Q[3]) * z + Q[4];
    y + ((x * (z * p / q) + x) + more)
}

/// The angle in [0, π] whose sine and cosine are proportional (same positive factor) to
/// `sin_num` ≥ 0 and `cos_num`: atan2(sin_num, cos_num) with the portable [`atan_ratio`];
/// 0 when both are 0 (as atan2).
#[inline]
pub fn angle(sin_num: f64, cos_num: f64) -> f64 {
    if sin_num == 0.0 && cos_num == 0.0 {
        0.0
    } else if cos_num >= 0.0 {
        atan_ratio(sin_num, cos_num)
    } else {
        std::f64::consts::PI - atan_ratio(sin_num, -cos_num)
    }
}

#[cfg(test)]
mod tests {
    use super::{angle, atan_ratio};

    #[test]
    fn angle_matches_atan2_on_the_upper_half_plane() {
        let mut worst = 0.0f64;
        for i in 0..=2000 {
            let t = std::f64::consts::PI * i as f64 / 2000.0;
            for r in [1e-9, 1.0, 1e6] {
                let (y, x) = (r * t.sin().abs(), r * t.cos());
                worst = worst.max((angle(y, x) - y.atan2(x)).abs());
            }
        }
        assert!(worst < 4e-16 * std::f64::consts::PI, "worst {worst:e}");
        assert_eq!(angle(0.0, 0.0), 0.0);
        assert_eq!(angle(0.0, -1.0), std::f64::consts::PI);
    }

    #[test]
    fn atan_ratio_matches_libm_to_a_few_ulp() {
        let mut worst = 0.0f64;
        let mut x = 1e-12f64;
        while x < 1e12 {
            for d in [1.0, 3.7e-4, 2.5e3] {
                let (a, b) = (atan_ratio(x * d, d), x.atan());
                worst = worst.max((a - b).abs() / b);
            }
            x *= 1.0 + 1.0 / 1024.0;
        }
        assert!(worst < 4.0 * f64::EPSILON, "worst relative error {worst:e}");
        assert_eq!(atan_ratio(0.0, 1.0), 0.0);
        assert!((atan_ratio(1.0, 0.0) - std::f64::consts::FRAC_PI_2).abs() < 1e-16);
    }
}
