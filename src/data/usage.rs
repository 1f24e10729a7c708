//! The training table: how long a cell spent at each (age, temperature, throughput, state of
//! charge, C-rate) between consecutive reference discharges.
//!
//! The modelling contract: a fade-rate model r(age, T, efc, soc, c) (fraction of Q₀ per hour)
//! predicts the fade of interval k as ∫ r dt over the usage between references k and k+1.
//! The raw usage is a sequence of sample intervals (trapezoidal within a step; the gap between
//! two steps counts as rest, c = 0). Each piece carries its mid-point throughput
//! efc = ∫|I| dt / (2·Q₀) since the first reference, and its mean state of charge by charge
//! counting from the start of its interval, where the cell is full (the start of a reference
//! discharge): soc = 1 + ∫I_charge dt / Q_k, clamped to [0, 1], with Q_k that reference's
//! capacity. Pieces are grouped by (interval, C-rate bin, temperature bin, soc bin); each
//! group keeps its total duration and the duration-weighted means of age, temperature,
//! throughput, soc and C-rate. Durations and every duration-weighted integral (charge
//! throughput ∫c dt, ∫T dt, ∫age dt, ∫efc dt, ∫soc dt) are therefore preserved exactly.

use polars::prelude::*;

use super::cell::Cell;
use super::reference::CapacityCurve;
use super::tables::{f64_column, u32_column};

/// Widths of the grouping bins.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Binning {
    /// C-rate bin width in 1/h.
    pub c_rate: f64,
    /// Temperature bin width in °C.
    pub temperature_c: f64,
    /// State-of-charge bin width, per unit.
    pub soc: f64,
}

impl Default for Binning {
    fn default() -> Self {
        Self {
            c_rate: 0.1,
            temperature_c: 1.0,
            soc: 0.1,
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
    /// Equivalent full cycles since the first reference, at the piece's mid-point.
    pub efc: f64,
    /// Mean state of charge over the piece.
    pub soc: f64,
}

/// Every sample interval and inter-step gap of `cell` from the first reference on,
/// before the last reference, with its throughput and state of charge.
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
                efc: 0.0,
                soc: 0.0,
            });
        }
        for i in 1..n {
            out.push(Piece {
                start_s: step.time_s[i - 1],
                end_s: step.time_s[i],
                c_rate: -0.5 * (step.current_a[i - 1] + step.current_a[i]) / q0,
                temperature_c: 0.5 * (step.temperature_c[i - 1] + step.temperature_c[i]),
                efc: 0.0,
                soc: 0.0,
            });
        }
        previous = Some((step.time_s[n - 1], step.temperature_c[n - 1]));
    }
    out.retain(|p| p.start_s >= first && p.start_s < last && p.end_s > p.start_s);
    count_charge(&mut out, curve);
    out
}

/// Fills in each piece's throughput and state of charge (see the module documentation).
fn count_charge(pieces: &mut [Piece], curve: &CapacityCurve) {
    let q0 = curve.initial_ah();
    let boundaries = curve.boundaries_s();
    let mut k = 0;
    let (mut charged_ah, mut efc) = (0.0, 0.0);
    for p in pieces.iter_mut() {
        while k + 1 < boundaries.len() && p.start_s >= boundaries[k + 1] {
            k += 1;
            charged_ah = 0.0;
        }
        let q_k = curve.references[k.min(curve.references.len() - 1)].capacity_ah;
        let ah = p.c_rate * q0 * (p.end_s - p.start_s) / 3600.0;
        let cycles = ah.abs() / (2.0 * q0);
        p.efc = efc + 0.5 * cycles;
        p.soc = (1.0 + (charged_ah + 0.5 * ah) / q_k).clamp(0.0, 1.0);
        efc += cycles;
        charged_ah += ah;
    }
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
    /// Duration-weighted mean equivalent full cycles since the first reference.
    pub efc: Vec<f64>,
    /// Duration-weighted mean state of charge.
    pub soc: Vec<f64>,
    pub c_rate: Vec<f64>,
}

/// Columns and types of `usage.csv`.
pub const USAGE_SCHEMA: [(&str, DataType); 7] = [
    ("interval", DataType::UInt32),
    ("hours", DataType::Float64),
    ("age_days", DataType::Float64),
    ("temperature_c", DataType::Float64),
    ("efc", DataType::Float64),
    ("soc", DataType::Float64),
    ("c_rate", DataType::Float64),
];

impl UsageTable {
    pub const COLUMNS: [&'static str; 7] = [
        "interval",
        "hours",
        "age_days",
        "temperature_c",
        "efc",
        "soc",
        "c_rate",
    ];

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
        let mut interval = Vec::with_capacity(n);
        let [mut c_bin, mut t_bin, mut s_bin] = [(); 3].map(|_| Vec::with_capacity(n));
        let [
            mut hours,
            mut age_h,
            mut temp_h,
            mut efc_h,
            mut soc_h,
            mut c_h,
        ] = [(); 6].map(|_| Vec::with_capacity(n));
        for p in &pieces {
            let k = boundaries.partition_point(|&b| b <= p.start_s) - 1;
            let h = (p.end_s - p.start_s) / 3600.0;
            let mid_age_days = (0.5 * (p.start_s + p.end_s) - origin) / 86_400.0;
            interval.push(k as u32);
            c_bin.push((p.c_rate / binning.c_rate).round() as i64);
            t_bin.push((p.temperature_c / binning.temperature_c).round() as i64);
            s_bin.push((p.soc / binning.soc).round() as i64);
            hours.push(h);
            age_h.push(h * mid_age_days);
            temp_h.push(h * p.temperature_c);
            efc_h.push(h * p.efc);
            soc_h.push(h * p.soc);
            c_h.push(h * p.c_rate);
        }
        let frame = df!(
            "interval" => interval,
            "c_bin" => c_bin,
            "t_bin" => t_bin,
            "s_bin" => s_bin,
            "hours" => hours,
            "age_h" => age_h,
            "temp_h" => temp_h,
            "efc_h" => efc_h,
            "soc_h" => soc_h,
            "c_h" => c_h,
        )?;
        let keys = ["interval", "c_bin", "t_bin", "s_bin"];
        // The eager group-by is deprecated in favour of polars' lazy engine, whose feature
        // pulls an async runtime and cloud I/O into the build; the eager one does this job.
        #[allow(deprecated)]
        let grouped = frame
            .group_by(keys)?
            .select(["hours", "age_h", "temp_h", "efc_h", "soc_h", "c_h"])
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
            efc: mean("efc_h_sum")?,
            soc: mean("soc_h_sum")?,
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
            "efc" => self.efc.clone(),
            "soc" => self.soc.clone(),
            "c_rate" => self.c_rate.clone(),
        )
    }

    /// Reads the table back from a frame with the columns of [`USAGE_SCHEMA`].
    pub fn from_frame(frame: &DataFrame) -> PolarsResult<Self> {
        Ok(Self {
            interval: u32_column(frame, "interval")?,
            hours: f64_column(frame, "hours")?,
            age_days: f64_column(frame, "age_days")?,
            temperature_c: f64_column(frame, "temperature_c")?,
            efc: f64_column(frame, "efc")?,
            soc: f64_column(frame, "soc")?,
            c_rate: f64_column(frame, "c_rate")?,
        })
    }
}
