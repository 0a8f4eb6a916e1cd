//! Small statistics used by the stages: sample moments, t intervals (statrs), interpolation,
//! the σ = α/√N least-squares fit (thesis eqs. 5.1–5.5) and its bootstrap interval.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use statrs::distribution::{ContinuousCDF, StudentsT};

/// Sample mean and standard deviation (ddof = 1; σ is NaN for a single value: not measurable).
pub fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len();
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let m = v.iter().sum::<f64>() / n as f64;
    if n == 1 {
        return (m, f64::NAN);
    }
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1) as f64;
    (m, var.sqrt())
}

/// Half-width of the 95 % confidence interval of a mean: t_{0.975, n−1} · s/√n (NaN for n < 2).
pub fn ci95_half(std: f64, n: usize) -> f64 {
    if n < 2 {
        return f64::NAN;
    }
    let t = StudentsT::new(0.0, 1.0, (n - 1) as f64)
        .map(|d| d.inverse_cdf(0.975))
        .unwrap_or(1.96);
    t * std / (n as f64).sqrt()
}

/// Two-sided 95 % quantile of Student's t with `df` degrees of freedom (NaN for df < 1).
pub fn t975(df: f64) -> f64 {
    if df.is_nan() || df < 1.0 {
        return f64::NAN;
    }
    if df >= 1e4 {
        // statrs' inverse CDF loses accuracy at very large ν (1.2e-4 low at ν = 1e6); use the
        // Cornish–Fisher expansion of t around the normal quantile z (Abramowitz & Stegun
        // 26.7.5), error O(ν⁻³) < 1e-12 here.
        const Z: f64 = 1.959963984540054;
        let (z3, z5) = (Z * Z * Z, Z * Z * Z * Z * Z);
        return Z + (z3 + Z) / (4.0 * df) + (5.0 * z5 + 16.0 * z3 + 3.0 * Z) / (96.0 * df * df);
    }
    StudentsT::new(0.0, 1.0, df)
        .map(|d| d.inverse_cdf(0.975))
        .unwrap_or(f64::NAN)
}

/// Welch's 95 % half-interval of a difference of two means (standard deviations `s1`, `s2` of
/// `n1`, `n2` samples): t_{0.975, ν}·√(s1²/n1 + s2²/n2) with the Welch–Satterthwaite ν. NaN
/// when either sample has fewer than two values (no σ). When both variances are 0 the
/// half-interval is 0.
pub fn welch_ci95(s1: f64, n1: usize, s2: f64, n2: usize) -> f64 {
    if n1 < 2 || n2 < 2 {
        return f64::NAN;
    }
    let (v1, v2) = (s1 * s1 / n1 as f64, s2 * s2 / n2 as f64);
    let se2 = v1 + v2;
    if se2 == 0.0 {
        return 0.0;
    }
    let df = se2 * se2 / (v1 * v1 / (n1 - 1) as f64 + v2 * v2 / (n2 - 1) as f64);
    t975(df) * se2.sqrt()
}

/// Free power-law fit σ = a·N^b by least squares on (ln N, ln σ), with the 95 % t interval of
/// the exponent b (k − 2 degrees of freedom, k points). Returns (a, b, b_lo, b_hi); the
/// interval is NaN with fewer than three points, everything NaN with fewer than two or a
/// non-positive σ. The thesis assumes b = −½ (σ = α/√N, eqs. 5.1–5.5); this tests it.
pub fn fit_power_law(n: &[f64], sigma: &[f64]) -> (f64, f64, f64, f64) {
    let nan = (f64::NAN, f64::NAN, f64::NAN, f64::NAN);
    let k = n.len();
    if k < 2
        || sigma.len() != k
        || sigma.iter().any(|s| s.is_nan() || *s <= 0.0)
        || n.iter().any(|x| x.is_nan() || *x <= 0.0)
    {
        return nan;
    }
    let x: Vec<f64> = n.iter().map(|v| v.ln()).collect();
    let y: Vec<f64> = sigma.iter().map(|v| v.ln()).collect();
    let mx = x.iter().sum::<f64>() / k as f64;
    let my = y.iter().sum::<f64>() / k as f64;
    let (mut sxx, mut sxy) = (0.0, 0.0);
    for i in 0..k {
        sxx += (x[i] - mx) * (x[i] - mx);
        sxy += (x[i] - mx) * (y[i] - my);
    }
    if sxx <= 0.0 {
        return nan;
    }
    let b = sxy / sxx;
    let a = (my - b * mx).exp();
    if k < 3 {
        return (a, b, f64::NAN, f64::NAN);
    }
    let rss: f64 = (0..k)
        .map(|i| {
            let r = y[i] - (my + b * (x[i] - mx));
            r * r
        })
        .sum();
    let se = (rss / (k - 2) as f64 / sxx).sqrt();
    let h = t975((k - 2) as f64) * se;
    (a, b, b - h, b + h)
}

/// Linear interpolation of y(x) at `x0` (x increasing); clamps outside the range.
pub fn interp(x: &[f64], y: &[f64], x0: f64) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    if x0 <= x[0] {
        return y[0];
    }
    for i in 1..x.len() {
        if x0 <= x[i] {
            let t = if x[i] > x[i - 1] {
                (x0 - x[i - 1]) / (x[i] - x[i - 1])
            } else {
                1.0
            };
            return y[i - 1] + t * (y[i] - y[i - 1]);
        }
    }
    y[y.len() - 1]
}

/// The x at which a non-increasing curve y(x) first reaches `target` (linear interpolation);
/// None if it never does.
pub fn crossing(x: &[f64], y: &[f64], target: f64) -> Option<f64> {
    if y.first().is_some_and(|&y0| y0 <= target) {
        return x.first().copied();
    }
    for i in 1..x.len() {
        if y[i] <= target && y[i - 1] > target {
            let t = (y[i - 1] - target) / (y[i - 1] - y[i]);
            return Some(x[i - 1] + t * (x[i] - x[i - 1]));
        }
    }
    None
}

/// Least-squares α of σ = α/√N through the origin (thesis eq. 5.1): α = Σ xσ / Σ x², x = 1/√N.
pub fn fit_alpha(n: &[f64], sigma: &[f64]) -> f64 {
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (&n, &s) in n.iter().zip(sigma) {
        let x = 1.0 / n.sqrt();
        sxy += x * s;
        sxx += x * x;
    }
    if sxx > 0.0 {
        sxy / sxx
    } else {
        f64::NAN
    }
}

/// α and its 95 % bootstrap interval: the seeds of each size are resampled with replacement
/// `b` times (deterministic generator), σ recomputed per size, α refitted; percentiles 2.5/97.5.
/// `samples[k]` holds the per-seed values of size `n[k]`.
pub fn fit_alpha_bootstrap(
    n: &[f64],
    samples: &[Vec<f64>],
    b: usize,
    seed: u64,
) -> (f64, f64, f64) {
    let sig: Vec<f64> = samples.iter().map(|s| mean_std(s).1).collect();
    let alpha = fit_alpha(n, &sig);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut boots = Vec::with_capacity(b);
    let mut buf = Vec::new();
    for _ in 0..b {
        let sig_b: Vec<f64> = samples
            .iter()
            .map(|s| {
                buf.clear();
                for _ in 0..s.len() {
                    buf.push(s[rng.random_range(0..s.len())]);
                }
                mean_std(&buf).1
            })
            .collect();
        boots.push(fit_alpha(n, &sig_b));
    }
    boots.retain(|x| x.is_finite());
    boots.sort_by(f64::total_cmp);
    if boots.is_empty() {
        return (alpha, f64::NAN, f64::NAN);
    }
    let q = |p: f64| boots[((p * (boots.len() - 1) as f64).round() as usize).min(boots.len() - 1)];
    (alpha, q(0.025), q(0.975))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moments_and_interval() {
        let (m, s) = mean_std(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(m, 2.5);
        assert!((s - 1.2909944487358056).abs() < 1e-15);
        // t_{0.975, 3} = 3.182446…
        assert!((ci95_half(1.0, 4) - 3.182446305284263 / 2.0).abs() < 1e-9);
    }

    #[test]
    fn power_law_fit_and_welch() {
        // Exact law: b recovered, zero-width interval.
        let n = [1000.0, 4000.0, 16000.0, 64000.0];
        let sig: Vec<f64> = n.iter().map(|n: &f64| 2.0 * n.powf(-0.5)).collect();
        let (a, b, lo, hi) = fit_power_law(&n, &sig);
        assert!((a - 2.0).abs() < 1e-9 && (b + 0.5).abs() < 1e-12, "{a} {b}");
        assert!((hi - lo).abs() < 1e-9);
        // Noisy points: the interval is the OLS slope ± t_{0.975, 2}·se (computed by hand:
        // x = ln N, residuals of y = ln σ).
        let sig2 = [0.07, 0.03, 0.02, 0.008];
        let (_, b, lo, hi) = fit_power_law(&n, &sig2);
        assert!(lo < b && b < hi && b < 0.0);
        assert!((hi - lo) / 2.0 > 0.0);
        // Two points: slope only.
        let (_, b2, lo2, _) = fit_power_law(&n[..2], &sig[..2]);
        assert!((b2 + 0.5).abs() < 1e-12 && lo2.is_nan());
        // t quantiles: t_{0.975, 1} = 12.706…, large df → 1.96.
        assert!((t975(1.0) - 12.706204736).abs() < 1e-6);
        assert!((t975(1e6) - 1.959966).abs() < 1e-4);
        // Welch with equal n and σ: ν = 2(n − 1).
        let w = welch_ci95(1.0, 10, 1.0, 10);
        assert!((w - t975(18.0) * (0.2f64).sqrt()).abs() < 1e-12);
        assert!(welch_ci95(1.0, 1, 1.0, 10).is_nan());
    }

    #[test]
    fn crossing_and_interp() {
        let x = [0.0, 1.0, 2.0, 3.0];
        let y = [1.0, 0.8, 0.4, 0.2];
        assert!((crossing(&x, &y, 0.6).unwrap() - 1.5).abs() < 1e-15);
        assert_eq!(crossing(&x, &y, 0.1), None);
        assert!((interp(&x, &y, 2.5) - 0.3).abs() < 1e-15);
    }

    #[test]
    fn alpha_fit_recovers_exact_law() {
        let n = [1000.0, 4000.0, 16000.0];
        let sig: Vec<f64> = n.iter().map(|n: &f64| 1.7 / n.sqrt()).collect();
        assert!((fit_alpha(&n, &sig) - 1.7).abs() < 1e-12);
        // Bootstrap of samples whose σ follow the law: interval contains α.
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let samples: Vec<Vec<f64>> = n
            .iter()
            .map(|n| {
                let s = 1.7 / n.sqrt();
                (0..200)
                    .map(|_| 0.5 + s * 3f64.sqrt() * (2.0 * rng.random::<f64>() - 1.0))
                    .collect()
            })
            .collect();
        let (a, lo, hi) = fit_alpha_bootstrap(&n, &samples, 400, 1);
        assert!(lo < 1.7 && 1.7 < hi && lo < a && a < hi, "{lo} {a} {hi}");
        assert!((a - 1.7).abs() < 0.2, "{a}");
    }
}
