//! A battery cell's cycling record: the steps of NASA's Randomized Battery Usage layout.

use std::path::PathBuf;

/// Comment NASA gives the 1 A (set 4) / 2 A (set 1) constant-current capacity checks.
pub const REFERENCE_DISCHARGE: &str = "reference discharge";

/// One step of `data.step[]`: a charge, discharge or rest period with its samples.
#[derive(Debug, Clone)]
pub struct Step {
    pub comment: String,
    /// 'C' charging, 'D' discharging, 'R' resting (NASA's one-letter code).
    pub kind: char,
    /// Seconds since the start of this step.
    pub relative_time_s: Vec<f64>,
    /// Seconds since the start of the experiment.
    pub time_s: Vec<f64>,
    pub voltage_v: Vec<f64>,
    /// Amperes, positive = discharge (NASA's sign convention).
    pub current_a: Vec<f64>,
    pub temperature_c: Vec<f64>,
}

impl Step {
    pub fn is_reference_discharge(&self) -> bool {
        self.comment == REFERENCE_DISCHARGE
    }

    /// Charge delivered during the step in Ah, by the trapezoidal rule over `relativeTime`
    /// (NASA's method for reference capacities).
    pub fn discharged_ah(&self) -> f64 {
        trapezoid(&self.relative_time_s, &self.current_a) / 3600.0
    }

    /// Time-weighted mean of one of the step's sample columns (the plain mean of a step
    /// without duration; None without samples).
    pub fn time_mean(&self, values: &[f64]) -> Option<f64> {
        let duration = self.duration_s();
        if values.is_empty() {
            None
        } else if duration > 0.0 {
            Some(trapezoid(&self.time_s, values) / duration)
        } else {
            Some(values.iter().sum::<f64>() / values.len() as f64)
        }
    }

    pub fn duration_s(&self) -> f64 {
        match (self.time_s.first(), self.time_s.last()) {
            (Some(first), Some(last)) => last - first,
            _ => 0.0,
        }
    }
}

/// ∫ y dx by the trapezoidal rule.
pub fn trapezoid(x: &[f64], y: &[f64]) -> f64 {
    x.windows(2)
        .zip(y.windows(2))
        .map(|(x, y)| 0.5 * (y[0] + y[1]) * (x[1] - x[0]))
        .sum()
}

/// A cell: its name (the file stem), where it came from and its steps in time order.
#[derive(Debug, Clone)]
pub struct Cell {
    pub name: String,
    pub source: PathBuf,
    pub procedure: String,
    pub description: String,
    pub steps: Vec<Step>,
}

impl Cell {
    /// Whether the file declares itself simulated (in `data.procedure` or `data.description`).
    pub fn is_simulated(&self) -> bool {
        let simulated = |text: &str| text.to_lowercase().contains("simulated");
        simulated(&self.procedure) || simulated(&self.description)
    }

    /// Indices of the reference-discharge steps, in time order.
    pub fn reference_steps(&self) -> Vec<usize> {
        self.steps
            .iter()
            .enumerate()
            .filter(|(_, s)| s.is_reference_discharge())
            .map(|(i, _)| i)
            .collect()
    }
}
