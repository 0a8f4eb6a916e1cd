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
