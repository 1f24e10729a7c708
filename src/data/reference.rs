//! Reference capacities: the capacity checks that measure a cell's fade.

use super::cell::Cell;
use super::error::DataError;

/// Fewest reference discharges from which a fade curve (two or more intervals) can be learned.
pub const MIN_REFERENCES: usize = 3;

/// One capacity check.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// Index of the reference-discharge step in `data.step`.
    pub step: usize,
    /// Start of the reference discharge, seconds since the start of the experiment.
    pub time_s: f64,
    /// Capacity in Ah: trapezoidal ∫ current d(relativeTime) / 3600.
    pub capacity_ah: f64,
    /// Mean cell temperature of the reference discharge (°C, time-weighted): a warmer cell
    /// delivers more charge before the cut-off voltage, so the reading depends on it.
    pub temperature_c: f64,
}

/// A cell's measured capacity curve: at least [`MIN_REFERENCES`] references in time order.
#[derive(Debug, Clone, PartialEq)]
pub struct CapacityCurve {
    pub references: Vec<Reference>,
}

impl CapacityCurve {
    /// Measures every reference discharge of `cell`.
    pub fn measure(cell: &Cell) -> Result<Self, DataError> {
        let references: Vec<Reference> = cell
            .reference_steps()
            .into_iter()
            .filter_map(|step| {
                let s = &cell.steps[step];
                Some(Reference {
                    step,
                    time_s: *s.time_s.first()?,
                    capacity_ah: s.discharged_ah(),
                    temperature_c: s.time_mean(&s.temperature_c)?,
                })
            })
            .collect();
        if references.len() < MIN_REFERENCES {
            return Err(DataError::TooFewReferences {
                path: cell.source.clone(),
                found: references.len(),
            });
        }
        if let Some(bad) = references.iter().find(|r| r.capacity_ah <= 0.0) {
            return Err(DataError::Step {
                path: cell.source.clone(),
                step: bad.step,
                problem: format!(
                    "reference discharge delivers {:.4} Ah; a capacity check must discharge (positive current)",
                    bad.capacity_ah
                ),
            });
        }
        Ok(Self { references })
    }

    /// Q₀: the capacity at the first reference (Ah).
    pub fn initial_ah(&self) -> f64 {
        self.references[0].capacity_ah
    }

    /// Start of the first reference: age zero of the cell (s).
    pub fn origin_s(&self) -> f64 {
        self.references[0].time_s
    }

    /// Age of each reference in days since the first one.
    pub fn age_days(&self) -> Vec<f64> {
        self.references
            .iter()
            .map(|r| (r.time_s - self.origin_s()) / 86_400.0)
            .collect()
    }

    /// Q/Q₀ at each reference.
    pub fn relative(&self) -> Vec<f64> {
        let q0 = self.initial_ah();
        self.references.iter().map(|r| r.capacity_ah / q0).collect()
    }

    /// Measured fade of each interval between consecutive references, as a fraction of Q₀.
    pub fn interval_fade(&self) -> Vec<f64> {
        let q0 = self.initial_ah();
        self.references
            .windows(2)
            .map(|w| (w[0].capacity_ah - w[1].capacity_ah) / q0)
            .collect()
    }

    /// Temperature of each reference after the first minus the first's (K): what moves the
    /// reading of the capacity at the end of each interval, beside the fade.
    pub fn reading_offsets_k(&self) -> Vec<f64> {
        let first = self.references[0].temperature_c;
        self.references
            .iter()
            .skip(1)
            .map(|r| r.temperature_c - first)
            .collect()
    }

    /// Start time of each reference (s): the boundaries of the usage intervals.
    pub fn boundaries_s(&self) -> Vec<f64> {
        self.references.iter().map(|r| r.time_s).collect()
    }
}
