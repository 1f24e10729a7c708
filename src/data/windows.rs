//! The daily depth of cycling: how far the state of charge swung in each 24-h window.
//!
//! Cycle fade grows with the depth of the cycles, not only with the charge throughput: a
//! lithium-ion electrode cracks and rebuilds its SEI more when it swings over a wider range
//! of lithiation. A cell's usage is cut into windows of 24 h from the start of its time axis
//! (midnight of the first day in NASA's layout); each window keeps its depth
//! D = max s − min s over the pieces' mean states of charge ([`super::usage`]), the charge it
//! moved Θ = ∫|c| dt (in and out, per unit of Q₀), its mean age, temperature and throughput
//! in equivalent full cycles, and the interval whose fade it adds to: the one in which the
//! window ends, because a reference discharge measures the wear of the days before it.
//! Windows that end after the last reference are not measured by any interval and are left
//! out.

use polars::prelude::*;

use super::tables::{f64_column, u32_column};

use super::usage::Piece;

/// Length of a depth window, s.
pub const WINDOW_S: f64 = 86_400.0;

/// One row per 24-h window of a cell's usage.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct WindowTable {
    /// Index k of the interval between references k and k+1 that the window's wear adds to.
    pub interval: Vec<u32>,
    /// Mean age over the window, days since the first reference.
    pub age_days: Vec<f64>,
    pub temperature_c: Vec<f64>,
    /// Mean equivalent full cycles since the first reference.
    pub efc: Vec<f64>,
    /// max − min of the state of charge over the window, per unit.
    pub depth: Vec<f64>,
    /// Θ = ∫|c| dt over the window: charge moved in and out, per unit of Q₀.
    pub moved: Vec<f64>,
}

/// Columns and types of `windows.csv`.
pub const WINDOW_SCHEMA: [(&str, DataType); 6] = [
    ("interval", DataType::UInt32),
    ("age_days", DataType::Float64),
    ("temperature_c", DataType::Float64),
    ("efc", DataType::Float64),
    ("depth", DataType::Float64),
    ("moved", DataType::Float64),
];

/// Running sums of one window.
#[derive(Debug, Clone, Copy)]
struct Accumulator {
    hours: f64,
    age_h: f64,
    temp_h: f64,
    efc_h: f64,
    moved: f64,
    soc_min: f64,
    soc_max: f64,
}

impl Accumulator {
    fn new() -> Self {
        Self {
            hours: 0.0,
            age_h: 0.0,
            temp_h: 0.0,
            efc_h: 0.0,
            moved: 0.0,
            soc_min: f64::INFINITY,
            soc_max: f64::NEG_INFINITY,
        }
    }
}

impl WindowTable {
    pub fn len(&self) -> usize {
        self.depth.len()
    }

    pub fn is_empty(&self) -> bool {
        self.depth.is_empty()
    }

    /// Windows of `pieces` (in time order) between the interval `boundaries` (s), with ages
    /// counted from `origin_s`.
    pub fn build(pieces: &[Piece], boundaries: &[f64], origin_s: f64) -> Self {
        let mut table = Self::default();
        let Some(&last) = boundaries.last() else {
            return table;
        };
        let mut current: Option<(i64, Accumulator)> = None;
        let close = |index: i64, acc: Accumulator, table: &mut Self| {
            let end = (index + 1) as f64 * WINDOW_S;
            if end > last || acc.hours <= 0.0 {
                return;
            }
            let k = boundaries.partition_point(|&b| b < end).saturating_sub(1);
            table.interval.push(k as u32);
            table.age_days.push(acc.age_h / acc.hours);
            table.temperature_c.push(acc.temp_h / acc.hours);
            table.efc.push(acc.efc_h / acc.hours);
            table.depth.push(acc.soc_max - acc.soc_min);
            table.moved.push(acc.moved);
        };
        for p in pieces {
            let index = (p.start_s / WINDOW_S).floor() as i64;
            match current {
                Some((i, acc)) if i != index => {
                    close(i, acc, &mut table);
                    current = Some((index, Accumulator::new()));
                }
                None => current = Some((index, Accumulator::new())),
                _ => {}
            }
            if let Some((_, acc)) = current.as_mut() {
                let h = (p.end_s - p.start_s) / 3600.0;
                let mid_age_days = (0.5 * (p.start_s + p.end_s) - origin_s) / 86_400.0;
                acc.hours += h;
                acc.age_h += h * mid_age_days;
                acc.temp_h += h * p.temperature_c;
                acc.efc_h += h * p.efc;
                acc.moved += (p.c_rate * h).abs();
                acc.soc_min = acc.soc_min.min(p.soc);
                acc.soc_max = acc.soc_max.max(p.soc);
            }
        }
        if let Some((i, acc)) = current {
            close(i, acc, &mut table);
        }
        table
    }

    pub fn to_frame(&self) -> PolarsResult<DataFrame> {
        df!(
            "interval" => self.interval.clone(),
            "age_days" => self.age_days.clone(),
            "temperature_c" => self.temperature_c.clone(),
            "efc" => self.efc.clone(),
            "depth" => self.depth.clone(),
            "moved" => self.moved.clone(),
        )
    }

    /// Reads the table back from a frame with the columns of [`WINDOW_SCHEMA`].
    pub fn from_frame(frame: &DataFrame) -> PolarsResult<Self> {
        Ok(Self {
            interval: u32_column(frame, "interval")?,
            age_days: f64_column(frame, "age_days")?,
            temperature_c: f64_column(frame, "temperature_c")?,
            efc: f64_column(frame, "efc")?,
            depth: f64_column(frame, "depth")?,
            moved: f64_column(frame, "moved")?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn piece(start_s: f64, end_s: f64, soc: f64) -> Piece {
        Piece {
            start_s,
            end_s,
            c_rate: 0.1,
            temperature_c: 20.0,
            efc: 1.0,
            soc,
        }
    }

    #[test]
    fn a_window_keeps_its_swing_and_goes_to_the_interval_it_ends_in() {
        let day = WINDOW_S;
        let pieces = [
            piece(0.2 * day, 0.5 * day, 0.9),
            piece(0.5 * day, 0.9 * day, 0.4),
            piece(1.1 * day, 1.5 * day, 0.7),
            piece(1.5 * day, 1.8 * day, 0.6),
            // Ends after the last boundary: not measured.
            piece(2.1 * day, 2.5 * day, 0.1),
        ];
        let table = WindowTable::build(&pieces, &[0.1 * day, 1.3 * day, 2.2 * day], 0.1 * day);
        assert_eq!(table.interval, vec![0, 1]);
        assert!((table.depth[0] - 0.5).abs() < 1e-12);
        assert!((table.depth[1] - 0.1).abs() < 1e-12);
        // 0.7 days at 0.1 /h.
        assert!((table.moved[0] - 0.1 * 0.7 * 24.0).abs() < 1e-12);
        // Day 0's pieces are 0.3 and 0.4 days long, centred 0.25 and 0.6 days after the origin.
        let age = (0.3 * 0.25 + 0.4 * 0.6) / 0.7;
        assert!((table.age_days[0] - age).abs() < 1e-12);
    }
}
