//! Input normalisation and output scale, fitted on the training cells only.
//!
//! Each input is mapped affinely, v ↦ (v − mean)/std, so convexity in the normalised C-rate
//! (or state of charge) is convexity in the raw one. Age and throughput, non-convex inputs,
//! enter as ln(1 + v): a term linear in them is a power law, the form of calendar and cycle
//! fade in time and throughput. The network's output is multiplied by `rate_scale_per_h`
//! (the training cells' mean fade rate) so that it is of order one.

use serde::{Deserialize, Serialize};

use super::history_prior::HistoryPrior;
use super::state_of_health::TrainingUse;
use crate::data::history::row_history_c;
use crate::data::usage::UsageTable;

/// An affine map v ↦ (v − mean)/std, or with `log1p` v ↦ (ln(1 + v) − mean)/std, with the
/// raw range of the values it was fitted on.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Affine {
    pub mean: f64,
    pub std: f64,
    pub min: f64,
    pub max: f64,
    /// The input enters as ln(1 + v) (age and throughput: their effects are power laws).
    #[serde(default)]
    pub log1p: bool,
}

impl Affine {
    /// Duration-weighted mean and standard deviation (std floored so that it never divides by 0).
    fn fit(values: impl Iterator<Item = (f64, f64)>, log1p: bool) -> Self {
        let (mut w, mut s, mut s2) = (0.0, 0.0, 0.0);
        let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
        for (v, weight) in values {
            min = min.min(v);
            max = max.max(v);
            let v = if log1p { v.max(0.0).ln_1p() } else { v };
            w += weight;
            s += weight * v;
            s2 += weight * v * v;
        }
        let mean = s / w;
        let std = (s2 / w - mean * mean).max(0.0).sqrt().max(1e-6);
        Self {
            mean,
            std,
            min,
            max,
            log1p,
        }
    }

    pub fn apply(&self, v: f64) -> f64 {
        let v = if self.log1p { v.max(0.0).ln_1p() } else { v };
        (v - self.mean) / self.std
    }
}

/// Which optional inputs a model takes besides age, temperature and C-rate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct OptionalInputs {
    /// Equivalent full cycles since the first reference (non-convex input).
    pub efc: bool,
    /// State of charge (convex input of the calendar part).
    pub soc: bool,
    /// The mean cell temperature since the first reference (non-convex input of the
    /// calendar part).
    #[serde(default)]
    pub history: bool,
}

/// Everything that maps raw units to the network's and back.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Normalization {
    /// Age, days since the cell's first reference discharge.
    pub age_days: Affine,
    /// Cell temperature, °C.
    pub temperature_c: Affine,
    /// Equivalent full cycles ∫|I| dt / (2·Q₀) since the first reference (absent: not an input).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub efc: Option<Affine>,
    /// State of charge, per unit (absent: not an input).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub soc: Option<Affine>,
    /// The mean cell temperature since the first reference, °C (absent: not an input).
    #[serde(
        default,
        rename = "history_temperature_c",
        skip_serializing_if = "Option::is_none"
    )]
    pub history_c: Option<Affine>,
    /// The training rows' history temperature against their temperature, for sessions that
    /// do not give theirs (absent: no history input).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub history_prior: Option<HistoryPrior>,
    /// Charging C-rate, 1/h (positive when charging).
    pub c_rate: Affine,
    /// Fade rate (fraction of Q₀ per hour) for a network output of 1.
    pub rate_scale_per_h: f64,
    /// c₀ of the cycling floor, 1/h: the C-rate below which the training cells moved
    /// [`FLOOR_THROUGHPUT_SHARE`] of their charge (absent in checkpoints from before the
    /// floor: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c_floor_per_h: Option<f64>,
    /// The training cells' use as the trained model prices it, for the state of health a
    /// session does not give (set after training; absent for a model without throughput and
    /// in checkpoints from before it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub training_use: Option<TrainingUse>,
}

/// The share of the training cells' charge throughput moved below the cycling floor's c₀.
pub const FLOOR_THROUGHPUT_SHARE: f64 = 0.01;

/// The C-rate below which `share` of the rows' charge throughput ∫|c| dt was moved (None
/// when they moved none).
fn throughput_quantile(rows: impl Iterator<Item = (f64, f64)>, share: f64) -> Option<f64> {
    let mut moved: Vec<(f64, f64)> = rows
        .map(|(c, hours)| (c.abs(), c.abs() * hours))
        .filter(|&(_, charge)| charge > 0.0)
        .collect();
    moved.sort_by(|a, b| a.0.total_cmp(&b.0));
    let total: f64 = moved.iter().map(|m| m.1).sum();
    let mut sum = 0.0;
    moved.into_iter().find_map(|(c, charge)| {
        sum += charge;
        (sum >= share * total).then_some(c)
    })
}

impl Normalization {
    /// Fits the statistics on the usage of the training cells, weighting rows by duration;
    /// `total_fade` is the summed measured fade of those cells.
    pub fn fit(usage: &[&UsageTable], total_fade: f64, inputs: OptionalInputs) -> Self {
        let rows = || {
            usage
                .iter()
                .flat_map(|u| (0..u.len()).map(move |i| (*u, i)))
        };
        let fit = |column: fn(&UsageTable) -> &[f64], log1p: bool| {
            Affine::fit(rows().map(|(u, i)| (column(u)[i], u.hours[i])), log1p)
        };
        let hours: f64 = rows().map(|(u, i)| u.hours[i]).sum();
        let histories: Vec<Vec<f64>> = if inputs.history {
            usage.iter().map(|u| row_history_c(u)).collect()
        } else {
            Vec::new()
        };
        let history_rows = || {
            usage.iter().zip(&histories).flat_map(|(u, history)| {
                (0..u.len()).map(move |i| (u.temperature_c[i], history[i], u.hours[i]))
            })
        };
        let history_c = inputs
            .history
            .then(|| Affine::fit(history_rows().map(|(_, h, hours)| (h, hours)), false));
        let history_prior = history_c.and_then(|_| HistoryPrior::fit(history_rows()));
        Self {
            age_days: fit(|u| &u.age_days, true),
            temperature_c: fit(|u| &u.temperature_c, false),
            efc: inputs.efc.then(|| fit(|u| &u.efc, true)),
            soc: inputs.soc.then(|| fit(|u| &u.soc, false)),
            history_c,
            history_prior,
            c_rate: fit(|u| &u.c_rate, false),
            rate_scale_per_h: (total_fade / hours).abs().max(1e-12),
            c_floor_per_h: throughput_quantile(
                rows().map(|(u, i)| (u.c_rate[i], u.hours[i])),
                FLOOR_THROUGHPUT_SHARE,
            ),
            training_use: None,
        }
    }

    pub fn inputs(&self) -> OptionalInputs {
        OptionalInputs {
            efc: self.efc.is_some(),
            soc: self.soc.is_some(),
            history: self.history_c.is_some(),
        }
    }

    /// Number of non-convex inputs: age, temperature and, if used, throughput and the
    /// history temperature.
    pub fn n_x(&self) -> usize {
        2 + usize::from(self.efc.is_some()) + usize::from(self.history_c.is_some())
    }

    /// The column of x that holds the history temperature, if it is an input.
    pub fn history_column(&self) -> Option<usize> {
        self.history_c.map(|_| self.n_x() - 1)
    }

    /// The normalised non-convex inputs of one row: age, temperature, then throughput and
    /// the history temperature where they are inputs.
    pub fn x_row(&self, age_days: f64, temperature_c: f64, efc: f64, history_c: f64) -> Vec<f64> {
        let mut x = vec![
            self.age_days.apply(age_days),
            self.temperature_c.apply(temperature_c),
        ];
        if let Some(a) = &self.efc {
            x.push(a.apply(efc));
        }
        if let Some(a) = &self.history_c {
            x.push(a.apply(history_c));
        }
        x
    }

    /// The calendar part's convex input for a state of charge (0 when soc is not an input).
    pub fn soc_input(&self, soc: f64) -> f64 {
        self.soc.map_or(0.0, |a| a.apply(soc))
    }

    /// The normalised C-rate of 0 (where the cycling part and its slope vanish).
    pub fn c_zero(&self) -> f64 {
        self.c_rate.apply(0.0)
    }

    /// The cycling floor's c₀ (1/h) and its normalised value, if the model has a floor.
    pub fn floor(&self) -> Option<FloorRate> {
        self.c_floor_per_h.map(|c_rate| FloorRate {
            c_rate,
            y: self.c_rate.apply(c_rate),
        })
    }
}

/// The C-rate c₀ of the cycling floor, raw and normalised (−c₀ is the mirror 2y₀ − y).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FloorRate {
    pub c_rate: f64,
    pub y: f64,
}
