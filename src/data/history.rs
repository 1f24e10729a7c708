//! The temperature a cell has lived at: the duration-weighted mean cell temperature since
//! its first reference, the thermal history that calendar ageing so far carries.
//!
//! A cell's calendar loss so far grows with the temperatures it has lived at, and the rate
//! of calendar ageing slows as that loss grows (the loss-based power laws of calendar
//! ageing): of two cells of one age at today's temperature, the one that lived warmer ages
//! slower now. Age and today's temperature alone cannot tell them apart.
//!
//! Each usage row gets the mean at the middle of its interval between references,
//! (∫T dt before the interval + ½·∫T dt over it) / (hours before + ½·hours of it), so rows of
//! one interval share one value; within two weeks the mean of months or years barely moves.

use super::usage::UsageTable;

/// Whether `celsius` can be a battery's mean temperature so far (finite, −40 … 80 °C).
pub fn is_plausible_history_c(celsius: f64) -> bool {
    celsius.is_finite() && (-40.0..=80.0).contains(&celsius)
}

/// The fix named when a given history temperature is not plausible.
pub const HISTORY_C_FIX: &str = "the battery's mean temperature so far in °C, from -40 to 80 (about the local annual mean ambient)";

/// The mean cell temperature since the first reference at the middle of each interval
/// (°C), for intervals 0 … max(interval) of `usage`; an interval without rows gets the
/// running mean so far.
pub fn interval_history_c(usage: &UsageTable) -> Vec<f64> {
    let intervals = usage.interval.iter().max().map_or(0, |&k| k as usize + 1);
    let mut hours = vec![0.0; intervals];
    let mut degree_hours = vec![0.0; intervals];
    for ((&k, &h), &t) in usage
        .interval
        .iter()
        .zip(&usage.hours)
        .zip(&usage.temperature_c)
    {
        hours[k as usize] += h;
        degree_hours[k as usize] += h * t;
    }
    let (mut before_h, mut before_dh) = (0.0, 0.0);
    let mut last = f64::NAN;
    hours
        .iter()
        .zip(&degree_hours)
        .map(|(&h, &dh)| {
            let (weight, sum) = (before_h + 0.5 * h, before_dh + 0.5 * dh);
            if weight > 0.0 {
                last = sum / weight;
            }
            before_h += h;
            before_dh += dh;
            last
        })
        .collect()
}

/// The history temperature of each of `intervals`' items (usage rows or windows), °C.
pub fn history_c_of(per_interval: &[f64], intervals: &[u32]) -> Vec<f64> {
    intervals
        .iter()
        .map(|&k| {
            per_interval
                .get(k as usize)
                .or(per_interval.last())
                .copied()
                .unwrap_or(f64::NAN)
        })
        .collect()
}

/// The history temperature of each usage row of `usage`, °C.
pub fn row_history_c(usage: &UsageTable) -> Vec<f64> {
    history_c_of(&interval_history_c(usage), &usage.interval)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(interval: Vec<u32>, hours: Vec<f64>, temperature_c: Vec<f64>) -> UsageTable {
        let n = interval.len();
        UsageTable {
            interval,
            hours,
            age_days: vec![0.0; n],
            temperature_c,
            efc: vec![0.0; n],
            soc: vec![0.0; n],
            c_rate: vec![0.0; n],
        }
    }

    #[test]
    fn the_running_mean_reads_each_interval_at_its_middle() {
        // Interval 0: 10 h at 10 °C and 10 h at 20 °C (mean 15); interval 1: 20 h at 30 °C.
        let usage = table(
            vec![0, 0, 1],
            vec![10.0, 10.0, 20.0],
            vec![10.0, 20.0, 30.0],
        );
        let per_interval = interval_history_c(&usage);
        assert!((per_interval[0] - 15.0).abs() < 1e-12);
        // (300 + ½·600) / (20 + ½·20) = 600 / 30.
        assert!((per_interval[1] - 20.0).abs() < 1e-12);
        assert_eq!(row_history_c(&usage), vec![15.0, 15.0, 20.0]);
    }

    #[test]
    fn an_interval_without_rows_keeps_the_mean_so_far() {
        let usage = table(vec![0, 2], vec![10.0, 10.0], vec![10.0, 40.0]);
        let per_interval = interval_history_c(&usage);
        assert_eq!(per_interval[1], 10.0);
        // (100 + ½·400) / (10 + 5).
        assert!((per_interval[2] - 20.0).abs() < 1e-12);
        assert_eq!(history_c_of(&per_interval, &[5]), vec![per_interval[2]]);
    }
}
