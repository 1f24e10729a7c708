//! Input normalisation and output scale, fitted on the training cells only.
//!
//! Each input is mapped affinely, v ↦ (v − mean)/std, so convexity in the normalised C-rate
//! is convexity in the raw C-rate. The network's output is multiplied by `rate_scale_per_h`
//! (the training cells' mean fade rate) so that it is of order one.

use serde::{Deserialize, Serialize};

use crate::data::usage::UsageTable;

/// An affine map v ↦ (v − mean)/std, with the range of the values it was fitted on.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Affine {
    pub mean: f64,
    pub std: f64,
    pub min: f64,
    pub max: f64,
}

impl Affine {
    /// Duration-weighted mean and standard deviation (std floored so that it never divides by 0).
    fn fit(values: impl Iterator<Item = (f64, f64)>) -> Self {
        let (mut w, mut s, mut s2) = (0.0, 0.0, 0.0);
        let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
        for (v, weight) in values {
            w += weight;
            s += weight * v;
            s2 += weight * v * v;
            min = min.min(v);
            max = max.max(v);
        }
        let mean = s / w;
        let std = (s2 / w - mean * mean).max(0.0).sqrt().max(1e-6);
        Self {
            mean,
            std,
            min,
            max,
        }
    }

    pub fn apply(&self, v: f64) -> f64 {
        (v - self.mean) / self.std
    }
}

/// Everything that maps raw units to the network's and back.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Normalization {
    /// Age, days since the cell's first reference discharge.
    pub age_days: Affine,
    /// Cell temperature, °C.
    pub temperature_c: Affine,
    /// Charging C-rate, 1/h (positive when charging).
    pub c_rate: Affine,
    /// Fade rate (fraction of Q₀ per hour) for a network output of 1.
    pub rate_scale_per_h: f64,
}

impl Normalization {
    /// Fits the statistics on the usage of the training cells, weighting rows by duration;
    /// `total_fade` is the summed measured fade of those cells.
    pub fn fit(usage: &[&UsageTable], total_fade: f64) -> Self {
        let rows = || {
            usage
                .iter()
                .flat_map(|u| (0..u.len()).map(move |i| (*u, i)))
        };
        let hours: f64 = rows().map(|(u, i)| u.hours[i]).sum();
        Self {
            age_days: Affine::fit(rows().map(|(u, i)| (u.age_days[i], u.hours[i]))),
            temperature_c: Affine::fit(rows().map(|(u, i)| (u.temperature_c[i], u.hours[i]))),
            c_rate: Affine::fit(rows().map(|(u, i)| (u.c_rate[i], u.hours[i]))),
            rate_scale_per_h: (total_fade / hours).abs().max(1e-12),
        }
    }
}
