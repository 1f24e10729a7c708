//! The training table: how long a cell spent at each (age, temperature, C-rate) between
//! consecutive reference discharges.
//!
//! The modelling contract: a fade-rate model r(age, T, c) (fraction of Q₀ per hour) predicts
//! the fade of interval k as ∫ r dt over the usage between references k and k+1. The raw
//! usage is a sequence of sample intervals (trapezoidal within a step; the gap between two
//! steps counts as rest, c = 0). Pieces are grouped by (interval, C-rate bin, temperature
//! bin); each group keeps its total duration and the duration-weighted means of age,
//! temperature and C-rate. Durations and every duration-weighted integral (charge
//! throughput ∫c dt, ∫T dt, ∫age dt) are therefore preserved exactly.

use polars::prelude::*;

use super::cell::Cell;
use super::reference::CapacityCurve;

/// Widths of the grouping bins.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Binning {
    /// C-rate bin width in 1/h.
    pub c_rate: f64,
    /// Temperature bin width in °C.
    pub temperature_c: f64,
}

impl Default for Binning {
    fn default() -> Self {
        Self {
            c_rate: 0.1,
            temperature_c: 1.0,
        }
    }
}

/// One piece of usage at (nearly) constant conditions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Piece {
    pub start_s: f64,
    pub end_s: f64,
    /// Charging C-rate in 1/h: −current/Q₀ (positive when charging).
    pub c_rate: f64,
    pub temperature_c: f64,
}

/// Every sample interval and inter-step gap of `cell` from the first reference on,
/// before the last reference.
pub fn pieces(cell: &Cell, curve: &CapacityCurve) -> Vec<Piece> {
    let q0 = curve.initial_ah();
    let (first, last) = (
        curve.origin_s(),
        *curve.boundaries_s().last().unwrap_or(&f64::NAN),
    );
    let mut out = Vec::new();
    let mut previous: Option<(f64, f64)> = None; // (end time, end temperature)
    for step in &cell.steps {
        let n = step.time_s.len();
        if n == 0 {
            continue;
        }
        if let Some((end, temperature)) = previous {
            out.push(Piece {
                start_s: end,
                end_s: step.time_s[0],
                c_rate: 0.0,
                temperature_c: 0.5 * (temperature + step.temperature_c[0]),
            });
        }
        for i in 1..n {
            out.push(Piece {
                start_s: step.time_s[i - 1],
                end_s: step.time_s[i],
                c_rate: -0.5 * (step.current_a[i - 1] + step.current_a[i]) / q0,
                temperature_c: 0.5 * (step.temperature_c[i - 1] + step.temperature_c[i]),
            });
        }
        previous = Some((step.time_s[n - 1], step.temperature_c[n - 1]));
    }
    out.retain(|p| p.start_s >= first && p.start_s < last && p.end_s > p.start_s);
    out
}

/// The aggregated usage of one cell, one row per (interval, C-rate bin, temperature bin).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct UsageTable {
    /// Index k of the interval between references k and k+1.
    pub interval: Vec<u32>,
    pub hours: Vec<f64>,
    /// Duration-weighted mean age, days since the first reference.
    pub age_days: Vec<f64>,
    pub temperature_c: Vec<f64>,
    pub c_rate: Vec<f64>,
}

impl UsageTable {
    pub const COLUMNS: [&'static str; 5] =
        ["interval", "hours", "age_days", "temperature_c", "c_rate"];

    pub fn len(&self) -> usize {
        self.hours.len()
    }

    pub fn is_empty(&self) -> bool {
        self.hours.is_empty()
    }

    /// Groups the pieces of `cell` (see the module documentation).
    pub fn build(cell: &Cell, curve: &CapacityCurve, binning: Binning) -> PolarsResult<Self> {
        let boundaries = curve.boundaries_s();
        let origin = curve.origin_s();
        let pieces = pieces(cell, curve);
        let n = pieces.len();
        let (mut interval, mut c_bin, mut t_bin) = (
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
        );
        let (mut hours, mut age_h, mut temp_h, mut c_h) = (
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
        );
        for p in &pieces {
            let k = boundaries.partition_point(|&b| b <= p.start_s) - 1;
            let h = (p.end_s - p.start_s) / 3600.0;
            let mid_age_days = (0.5 * (p.start_s + p.end_s) - origin) / 86_400.0;
            interval.push(k as u32);
            c_bin.push((p.c_rate / binning.c_rate).round() as i64);
            t_bin.push((p.temperature_c / binning.temperature_c).round() as i64);
            hours.push(h);
            age_h.push(h * mid_age_days);
            temp_h.push(h * p.temperature_c);
            c_h.push(h * p.c_rate);
        }
        let frame = df!(
            "interval" => interval,
            "c_bin" => c_bin,
            "t_bin" => t_bin,
            "hours" => hours,
            "age_h" => age_h,
            "temp_h" => temp_h,
            "c_h" => c_h,
        )?;
        let keys = ["interval", "c_bin", "t_bin"];
        // The eager group-by is deprecated in favour of polars' lazy engine, whose feature
        // pulls an async runtime and cloud I/O into the build; the eager one does this job.
        #[allow(deprecated)]
        let grouped = frame
            .group_by(keys)?
            .select(["hours", "age_h", "temp_h", "c_h"])
            .sum()?
            .sort(keys, SortMultipleOptions::default())?;
        let column = |name: &str| -> PolarsResult<Vec<f64>> {
            Ok(grouped.column(name)?.f64()?.into_no_null_iter().collect())
        };
        let hours = column("hours_sum")?;
        let mean = |name: &str| -> PolarsResult<Vec<f64>> {
            Ok(column(name)?
                .iter()
                .zip(&hours)
                .map(|(s, h)| s / h)
                .collect())
        };
        Ok(Self {
            interval: grouped
                .column("interval")?
                .u32()?
                .into_no_null_iter()
                .collect(),
            age_days: mean("age_h_sum")?,
            temperature_c: mean("temp_h_sum")?,
            c_rate: mean("c_h_sum")?,
            hours,
        })
    }

    pub fn to_frame(&self) -> PolarsResult<DataFrame> {
        df!(
            "interval" => self.interval.clone(),
            "hours" => self.hours.clone(),
            "age_days" => self.age_days.clone(),
            "temperature_c" => self.temperature_c.clone(),
            "c_rate" => self.c_rate.clone(),
        )
    }

    pub fn from_frame(frame: &DataFrame) -> PolarsResult<Self> {
        let f64s = |name: &str| -> PolarsResult<Vec<f64>> {
            let column = frame.column(name)?.cast(&DataType::Float64)?;
            Ok(column.f64()?.into_no_null_iter().collect())
        };
        let interval = frame.column("interval")?.cast(&DataType::UInt32)?;
        Ok(Self {
            interval: interval.u32()?.into_no_null_iter().collect(),
            hours: f64s("hours")?,
            age_days: f64s("age_days")?,
            temperature_c: f64s("temperature_c")?,
            c_rate: f64s("c_rate")?,
        })
    }
}
