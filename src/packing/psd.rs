//! Particle size distributions by **mass** fraction.
//!
//! Convention (YADE `makeCloud(psdSizes, psdCumm, distributeMass=True)`): the cumulative mass
//! fraction is piecewise linear in diameter between the points `(sizes[i], cumm[i])`, i.e. the
//! mass is uniform in diameter within each segment. A segment with equal end diameters is a
//! point mass (all its spheres have exactly that diameter).
//!
//! Number density within a segment [a, b] of mass fraction m: mass density m/(b−a) per unit
//! diameter, number density ∝ m / ((b−a) d³); integrating gives the segment's number weight
//! w = m (a+b) / (2 a² b²) (→ m/a³ for a point mass).

use super::PackingError;
use rand::Rng;
use std::path::Path;

/// A mass-fraction size distribution, diameters in metres.
#[derive(Debug, Clone, PartialEq)]
pub struct Psd {
    pub name: String,
    /// Diameters (m), non-decreasing.
    pub sizes: Vec<f64>,
    /// Cumulative mass fractions, non-decreasing from 0 to 1.
    pub cumm: Vec<f64>,
}

/// One positive-mass segment of a PSD.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    pub d_lo: f64,
    pub d_hi: f64,
    pub mass: f64,
}

impl Segment {
    /// Relative number weight m (a+b)/(2a²b²) (see module docs).
    fn number_weight(&self) -> f64 {
        let (a, b) = (self.d_lo, self.d_hi);
        self.mass * (a + b) / (2.0 * a * a * b * b)
    }
    /// E[d³] under the number density ∝ d⁻³ on [a, b]: 2a²b²/(a+b).
    fn mean_d3(&self) -> f64 {
        let (a, b) = (self.d_lo, self.d_hi);
        2.0 * a * a * b * b / (a + b)
    }
    /// E[d] under the number density ∝ d⁻³ on [a, b]: 2ab/(a+b).
    fn mean_d(&self) -> f64 {
        let (a, b) = (self.d_lo, self.d_hi);
        2.0 * a * b / (a + b)
    }
    /// Inverse CDF of the number density ∝ d⁻³ on [a, b]: d = (a⁻² − u(a⁻² − b⁻²))^(−1/2).
    fn quantile(&self, u: f64) -> f64 {
        let (a, b) = (self.d_lo, self.d_hi);
        if b <= a {
            return a;
        }
        let (ia, ib) = (1.0 / (a * a), 1.0 / (b * b));
        (ia - u * (ia - ib)).powf(-0.5).clamp(a, b)
    }
    /// Whether diameter `d` belongs to this segment (relative tolerance 1e-9).
    pub fn contains(&self, d: f64) -> bool {
        let tol = 1e-9 * self.d_hi;
        d >= self.d_lo - tol && d <= self.d_hi + tol
    }
}

impl Psd {
    /// Validated constructor.
    pub fn new(name: &str, sizes: Vec<f64>, cumm: Vec<f64>) -> Result<Self, PackingError> {
        let err = |reason: String| PackingError::Psd {
            name: name.to_string(),
            reason,
        };
        if sizes.len() < 2 || sizes.len() != cumm.len() {
            return Err(err(format!(
                "need at least 2 points and as many sizes as cumulative fractions (got {} sizes, {} fractions)",
                sizes.len(),
                cumm.len()
            )));
        }
        for (i, (d, c)) in sizes.iter().zip(&cumm).enumerate() {
            if !(d.is_finite() && *d > 0.0) {
                return Err(err(format!(
                    "size #{i} = {d} must be a positive finite diameter"
                )));
            }
            if !(c.is_finite() && (0.0..=1.0).contains(c)) {
                return Err(err(format!(
                    "cumulative fraction #{i} = {c} must lie in [0, 1]"
                )));
            }
            if i > 0 && (sizes[i] < sizes[i - 1] || cumm[i] < cumm[i - 1]) {
                return Err(err(format!(
                    "point #{i} ({d}, {c}) decreases: sizes and cumulative fractions must be non-decreasing"
                )));
            }
        }
        if cumm[0] != 0.0 || (cumm[cumm.len() - 1] - 1.0).abs() > 1e-12 {
            return Err(err(format!(
                "cumulative fractions must start at 0 and end at 1 (got {} … {})",
                cumm[0],
                cumm[cumm.len() - 1]
            )));
        }
        Ok(Self {
            name: name.to_string(),
            sizes,
            cumm,
        })
    }

    /// Thesis table 4.1 (Culligan et al. 2004 glass beads): 35 % of the mass at 0.6 mm, 35 % at
    /// 0.85 mm, 30 % uniform in 1.0–1.4 mm.
    pub fn glass_beads() -> Self {
        let mm = 1e-3;
        Self {
            name: "glass-beads".into(),
            sizes: vec![0.6 * mm, 0.6 * mm, 0.85 * mm, 0.85 * mm, 1.0 * mm, 1.4 * mm],
            cumm: vec![0.0, 0.35, 0.35, 0.70, 0.70, 1.0],
        }
    }

    /// Equal spheres of diameter `d` (m).
    pub fn mono(d: f64) -> Result<Self, PackingError> {
        Self::new("mono", vec![d, d], vec![0.0, 1.0])
    }

    /// A built-in PSD by name (`glass-beads`).
    pub fn builtin(name: &str) -> Option<Self> {
        match name {
            "glass-beads" => Some(Self::glass_beads()),
            _ => None,
        }
    }

    /// Names accepted by [`Psd::builtin`].
    pub const BUILTIN: &'static [&'static str] = &["glass-beads"];

    /// Reads a CSV with header `diameter_mm,cumulative_mass` (or `diameter_m,…`), one point per
    /// line; `#` starts a comment.
    pub fn from_csv(path: &Path) -> Result<Self, PackingError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| PackingError::Io {
            file: file.clone(),
            source,
        })?;
        Self::parse_csv(&text, &file)
    }

    /// Parses the CSV form of [`Psd::from_csv`]; `file` names the source in errors.
    pub fn parse_csv(text: &str, file: &str) -> Result<Self, PackingError> {
        let perr = |line: usize, reason: String| PackingError::Parse {
            file: file.to_string(),
            line,
            reason,
        };
        let mut scale = None;
        let (mut sizes, mut cumm) = (Vec::new(), Vec::new());
        for (i, raw) in text.lines().enumerate() {
            let line = raw.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let cols: Vec<&str> = line.split(',').map(str::trim).collect();
            if cols.len() != 2 {
                return Err(perr(
                    i + 1,
                    format!("expected 2 columns, found {}", cols.len()),
                ));
            }
            if scale.is_none() {
                scale = Some(match (cols[0], cols[1]) {
                    ("diameter_mm", "cumulative_mass") => 1e-3,
                    ("diameter_m", "cumulative_mass") => 1.0,
                    _ => {
                        return Err(perr(
                            i + 1,
                            format!(
                                "header must be `diameter_mm,cumulative_mass` or `diameter_m,cumulative_mass`, found `{line}`"
                            ),
                        ))
                    }
                });
                continue;
            }
            let num = |s: &str, what: &str| {
                s.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| perr(i + 1, format!("{what} `{s}` is not a finite number")))
            };
            sizes.push(num(cols[0], "diameter")? * scale.unwrap_or(1.0));
            cumm.push(num(cols[1], "cumulative mass fraction")?);
        }
        if scale.is_none() {
            return Err(perr(1, "empty PSD file (no header)".into()));
        }
        let name = Path::new(file)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| file.to_string());
        Self::new(&name, sizes, cumm)
    }

    /// Positive-mass segments.
    pub fn segments(&self) -> Vec<Segment> {
        self.sizes
            .windows(2)
            .zip(self.cumm.windows(2))
            .filter(|(_, c)| c[1] > c[0])
            .map(|(d, c)| Segment {
                d_lo: d[0],
                d_hi: d[1],
                mass: c[1] - c[0],
            })
            .collect()
    }

    fn number_fractions(&self) -> (Vec<Segment>, Vec<f64>) {
        let segs = self.segments();
        let w: Vec<f64> = segs.iter().map(Segment::number_weight).collect();
        let tot: f64 = w.iter().sum();
        (segs, w.into_iter().map(|x| x / tot).collect())
    }

    /// Number-mean diameter of the distribution.
    pub fn mean_diameter(&self) -> f64 {
        let (segs, f) = self.number_fractions();
        segs.iter().zip(&f).map(|(s, f)| f * s.mean_d()).sum()
    }

    /// Mean sphere volume π E[d³]/6.
    pub fn mean_sphere_volume(&self) -> f64 {
        let (segs, f) = self.number_fractions();
        std::f64::consts::PI / 6.0
            * segs
                .iter()
                .zip(&f)
                .map(|(s, f)| f * s.mean_d3())
                .sum::<f64>()
    }

    /// Smallest and largest diameter.
    pub fn range(&self) -> (f64, f64) {
        let s = self.segments();
        let lo = s.iter().map(|s| s.d_lo).fold(f64::INFINITY, f64::min);
        let hi = s.iter().map(|s| s.d_hi).fold(0.0, f64::max);
        (lo, hi)
    }

    /// Diameter at number-distribution quantile `u` ∈ [0, 1] (inverse of the number CDF).
    pub fn number_quantile(&self, u: f64) -> f64 {
        let (segs, f) = self.number_fractions();
        self.quantile(&segs, &f, u)
    }

    /// Number-distribution quantile (u ∈ [0, 1)).
    fn quantile(&self, segs: &[Segment], f: &[f64], u: f64) -> f64 {
        let mut acc = 0.0;
        for (s, fi) in segs.iter().zip(f) {
            if u < acc + fi {
                return s.quantile(((u - acc) / fi).clamp(0.0, 1.0));
            }
            acc += fi;
        }
        segs.last().map_or(0.0, |s| s.d_hi)
    }

    /// `n` diameters, stratified in the number CDF (sample k at quantile (k + U)/n), returned in
    /// random order. Stratification makes the mass fractions of even a few thousand spheres match
    /// the target closely, and it is deterministic for a given generator state.
    pub fn sample<R: Rng>(&self, n: usize, rng: &mut R) -> Vec<f64> {
        let (segs, f) = self.number_fractions();
        let mut d: Vec<f64> = (0..n)
            .map(|k| {
                let u = (k as f64 + rng.random::<f64>()) / n as f64;
                self.quantile(&segs, &f, u)
            })
            .collect();
        // Fisher–Yates shuffle.
        for i in (1..d.len()).rev() {
            let j = rng.random_range(0..=i);
            d.swap(i, j);
        }
        d
    }

    /// Mass fraction per positive-mass segment of the given diameters: (segment, target, actual).
    /// A diameter is counted in the first segment containing it, else in the nearest segment
    /// (in log-diameter): DEM packings scale their radii slightly (YADE's radius expansion).
    pub fn mass_fractions(&self, diameters: &[f64]) -> Vec<(Segment, f64, f64)> {
        let segs = self.segments();
        let mut mass = vec![0.0; segs.len()];
        let mut total = 0.0;
        for &d in diameters {
            let m = d * d * d;
            total += m;
            let dist = |s: &Segment| {
                if s.contains(d) {
                    0.0
                } else {
                    (d / s.d_lo).ln().abs().min((d / s.d_hi).ln().abs())
                }
            };
            let best = segs
                .iter()
                .enumerate()
                .min_by(|a, b| dist(a.1).total_cmp(&dist(b.1)))
                .map(|(i, _)| i);
            if let Some(i) = best {
                mass[i] += m;
            }
        }
        segs.iter()
            .zip(mass)
            .map(|(s, m)| (*s, s.mass, if total > 0.0 { m / total } else { 0.0 }))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn glass_beads_mass_fractions_within_one_percent() {
        let psd = Psd::glass_beads();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let d = psd.sample(10_000, &mut rng);
        for (seg, target, got) in psd.mass_fractions(&d) {
            assert!(
                (target - got).abs() < 0.01,
                "{seg:?}: target {target}, got {got}"
            );
        }
        // Sampled number mean agrees with the analytic one.
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        assert!((mean / psd.mean_diameter() - 1.0).abs() < 2e-3, "{mean}");
    }

    #[test]
    fn uniform_segment_mass_is_uniform_in_diameter() {
        // 1.0–1.4 mm uniform mass: the mass below 1.2 mm is half the total.
        let psd = Psd::new("u", vec![1e-3, 1.4e-3], vec![0.0, 1.0]).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let d = psd.sample(20_000, &mut rng);
        let tot: f64 = d.iter().map(|d| d * d * d).sum();
        let lo: f64 = d.iter().filter(|&&d| d < 1.2e-3).map(|d| d * d * d).sum();
        assert!((lo / tot - 0.5).abs() < 0.01, "{}", lo / tot);
        assert!(d.iter().all(|&x| (1e-3..=1.4e-3).contains(&x)));
    }

    #[test]
    fn point_mass_formulas_are_limits() {
        let s = Segment {
            d_lo: 2.0,
            d_hi: 2.0,
            mass: 1.0,
        };
        assert_eq!(s.mean_d(), 2.0);
        assert_eq!(s.mean_d3(), 8.0);
        assert_eq!(s.quantile(0.3), 2.0);
    }

    #[test]
    fn rejects_bad_psds() {
        assert!(Psd::new("x", vec![1.0], vec![0.0]).is_err());
        assert!(Psd::new("x", vec![1.0, 0.5], vec![0.0, 1.0]).is_err());
        assert!(Psd::new("x", vec![1.0, 2.0], vec![0.0, 0.9]).is_err());
        assert!(Psd::new("x", vec![-1.0, 2.0], vec![0.0, 1.0]).is_err());
        assert!(Psd::new("x", vec![f64::NAN, 2.0], vec![0.0, 1.0]).is_err());
        let e = Psd::parse_csv("diameter_mm,cumulative_mass\n1,0\nabc,1\n", "p.csv").unwrap_err();
        assert!(e.to_string().contains("p.csv:3"), "{e}");
        let e = Psd::parse_csv("d,c\n1,0\n", "p.csv").unwrap_err();
        assert!(e.to_string().contains("header"), "{e}");
    }

    #[test]
    fn csv_round_trip_of_glass_beads() {
        let text =
            "diameter_mm,cumulative_mass\n0.6,0\n0.6,0.35\n0.85,0.35\n0.85,0.7\n1.0,0.7\n1.4,1\n";
        let p = Psd::parse_csv(text, "gb.csv").unwrap();
        let g = Psd::glass_beads();
        for (a, b) in p.sizes.iter().zip(&g.sizes) {
            assert!((a - b).abs() < 1e-15);
        }
        assert_eq!(p.cumm, g.cumm);
    }
}
