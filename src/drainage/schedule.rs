//! Imposed capillary-pressure schedules, in Pa or in normalised units p̄c = pc·D̄/γ
//! (thesis eq. 4.1).

use super::DrainageError;

/// Lowest p̄c of a normalised schedule: YADE's driver starts at p̄c = 1e-5 rather than 0
/// (fixtures/yade/README.md: p̄c = max(25·k/200, 1e-5)).
pub const PC_NORM_FLOOR: f64 = 1e-5;

/// An imposed pc schedule (non-decreasing).
#[derive(Debug, Clone, PartialEq)]
pub enum Schedule {
    /// Explicit capillary pressures (Pa).
    Pascal(Vec<f64>),
    /// `steps + 1` values p̄c_k = max(max·k/steps, [`PC_NORM_FLOOR`]), k = 0..=steps, in units
    /// of γ/D̄ (thesis eq. 4.1).
    Normalised { max: f64, steps: usize },
}

impl Schedule {
    /// The YADE fixture schedule: 201 steps, p̄c = max(25·k/200, 1e-5).
    pub fn yade_fixture() -> Self {
        Schedule::Normalised {
            max: 25.0,
            steps: 200,
        }
    }

    /// Resolve to Pa and p̄c columns, validating γ, D̄ and monotonicity.
    pub fn resolve(&self, gamma: f64, d_mean: f64) -> Result<PcSchedule, DrainageError> {
        for (name, value) in [("gamma", gamma), ("d_mean", d_mean)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(DrainageError::NonPositive { name, value });
            }
        }
        let unit = gamma / d_mean; // pc = p̄c·γ/D̄ (thesis eq. 4.1)
        let pc_norm: Vec<f64> = match self {
            Schedule::Pascal(pc) => pc.iter().map(|p| p / unit).collect(),
            Schedule::Normalised { max, steps } => {
                if !(max.is_finite() && *max > 0.0) {
                    return Err(DrainageError::NonPositive {
                        name: "schedule max",
                        value: *max,
                    });
                }
                if *steps == 0 {
                    return Err(DrainageError::EmptySchedule);
                }
                (0..=*steps)
                    .map(|k| (max * k as f64 / *steps as f64).max(PC_NORM_FLOOR))
                    .collect()
            }
        };
        let pc: Vec<f64> = match self {
            Schedule::Pascal(pc) => pc.clone(),
            Schedule::Normalised { .. } => pc_norm.iter().map(|p| p * unit).collect(),
        };
        if pc.is_empty() {
            return Err(DrainageError::EmptySchedule);
        }
        for (index, &value) in pc.iter().enumerate() {
            if !value.is_finite() {
                return Err(DrainageError::NonFiniteSchedule { index, value });
            }
            if index > 0 && value < pc[index - 1] {
                return Err(DrainageError::DecreasingSchedule {
                    index,
                    previous: pc[index - 1],
                    value,
                });
            }
        }
        Ok(PcSchedule {
            pc,
            pc_norm,
            gamma,
            d_mean,
        })
    }
}

/// A resolved schedule: step k imposes `pc[k]` Pa = `pc_norm[k]`·γ/D̄.
#[derive(Debug, Clone, PartialEq)]
pub struct PcSchedule {
    pub pc: Vec<f64>,
    pub pc_norm: Vec<f64>,
    pub gamma: f64,
    pub d_mean: f64,
}

impl PcSchedule {
    pub fn len(&self) -> usize {
        self.pc.len()
    }
    pub fn is_empty(&self) -> bool {
        self.pc.is_empty()
    }
}

/// Exact `partition_point` over a non-decreasing schedule: [`StepLookup::count`]`(x)` = the
/// number of values v with v < x (or v ≤ x when `inclusive`), found by a walk from a guess
/// read off a uniform table over the schedule's range. Any guess gives the exact answer (the
/// walk stops at the partition point); with 16 cells per value the guess is right for most x
/// of an evenly spaced schedule, so that a lookup is a table read and two comparisons instead
/// of a binary search with unpredictable branches.
pub struct StepLookup<'a> {
    pc: &'a [f64],
    inclusive: bool,
    lo: f64,
    scale: f64,
    guess: Vec<u32>,
}

impl<'a> StepLookup<'a> {
    pub fn new(pc: &'a [f64], inclusive: bool) -> Self {
        let (lo, hi) = match (pc.first(), pc.last()) {
            (Some(&a), Some(&b)) => (a, b),
            _ => (0.0, 0.0),
        };
        // Many more cells than values (at most 64k): the guess is then mostly exact already.
        let cells = (16 * pc.len() + 1).min(1 << 16);
        let span = hi - lo;
        let scale = if span > 0.0 && span.is_finite() {
            cells as f64 / span
        } else {
            0.0
        };
        let mut lookup = Self {
            pc,
            inclusive,
            lo,
            scale,
            guess: Vec::new(),
        };
        let mut guess = Vec::with_capacity(cells + 1);
        let mut i = 0usize;
        for c in 0..=cells {
            // The partition point of the cell's lower edge (any guess would do).
            let edge = if scale > 0.0 {
                lo + c as f64 / scale
            } else {
                lo
            };
            while i < pc.len() && lookup.below(pc[i], edge) {
                i += 1;
            }
            guess.push(i as u32);
        }
        lookup.guess = guess;
        lookup
    }
    /// Whether schedule value `v` is counted for `x`.
    #[inline]
    fn below(&self, v: f64, x: f64) -> bool {
        if self.inclusive {
            v <= x
        } else {
            v < x
        }
    }
    /// Number of schedule values below `x` (`pc.partition_point(|v| v < x)`, or `<=`).
    #[inline(always)]
    pub fn count(&self, x: f64) -> u32 {
        let k = self.pc.len();
        if k == 0 || x.is_nan() {
            return 0; // nothing compares below NaN
        }
        // ±∞ (never / from the start) are the most common event values: exact shortcuts.
        if x == f64::INFINITY && (self.inclusive || self.pc[k - 1] < x) {
            return k as u32;
        }
        if x == f64::NEG_INFINITY && (!self.inclusive || self.pc[0] > x) {
            return 0;
        }
        let f = (x - self.lo) * self.scale;
        let c = if f > 0.0 {
            (f as usize).min(self.guess.len() - 1)
        } else {
            0
        };
        let pc = self.pc;
        let mut i = self.guess[c] as usize;
        // Check the guess (branch-free) and walk only if it is off.
        let done_up = (i == k) | !self.below(pc[i.min(k - 1)], x);
        let done_down = (i == 0) | self.below(pc[i.saturating_sub(1)], x);
        if !(done_up & done_down) {
            while i > 0 && !self.below(pc[i - 1], x) {
                i -= 1;
            }
            while i < k && self.below(pc[i], x) {
                i += 1;
            }
        }
        i as u32
    }
}

#[cfg(test)]
mod tests {
    use super::StepLookup;

    #[test]
    fn step_lookup_is_partition_point() {
        let schedules: [Vec<f64>; 6] = [
            (0..=200)
                .map(|k| (25.0 * k as f64 / 200.0).max(1e-5))
                .collect(),
            vec![0.5, 0.5, 0.5, 2.0, 2.0, 9.0, 1e6, 1e6],
            vec![3.0],
            vec![-1.0, 0.0, 0.0, 1e-300, 7.5],
            vec![f64::NEG_INFINITY, 1.0, 2.0, f64::INFINITY, f64::INFINITY],
            vec![],
        ];
        let mut xs = vec![
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -0.0,
            1e300,
            -1e300,
        ];
        for s in &schedules {
            for &v in s {
                xs.extend([v, v.next_up(), v.next_down(), 0.5 * v, 1.5 * v + 0.1]);
            }
        }
        for s in &schedules {
            for inclusive in [false, true] {
                let l = StepLookup::new(s, inclusive);
                for &x in &xs {
                    let want = if inclusive {
                        s.partition_point(|&v| v <= x)
                    } else {
                        s.partition_point(|&v| v < x)
                    };
                    assert_eq!(l.count(x) as usize, want, "{s:?} {inclusive} {x}");
                }
            }
        }
    }
}
