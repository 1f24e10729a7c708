//! Hourly time series from CSV files (day-ahead prices, temperature forecasts).
//!
//! The file has a timestamp column (RFC 3339, `2024-06-14T08:00:00Z` or
//! `2010-07-10 08:00:00+02:00`) and a value column. A window is read from `start` on:
//! consecutive hourly rows, each held constant within its hour; a missing hour, a
//! non-finite value or a window running past the file is an error naming the row.

use std::path::{Path, PathBuf};

use chrono::{DateTime, FixedOffset};
use polars::prelude::*;

#[derive(Debug, thiserror::Error)]
pub enum SeriesError {
    #[error("{}: file not found; check `file` (paths are relative to the current folder)", path.display())]
    Missing { path: PathBuf },
    #[error("{}: cannot read: {reason}", path.display())]
    Unreadable { path: PathBuf, reason: String },
    #[error("{}: no column `{column}` (columns: {available}); set `{key}` to one of them", path.display())]
    MissingColumn {
        path: PathBuf,
        column: String,
        available: String,
        key: String,
    },
    #[error("{}: row {row}: timestamp {value:?} is not RFC 3339 (e.g. 2024-06-14T08:00:00Z)", path.display())]
    BadTimestamp {
        path: PathBuf,
        row: usize,
        value: String,
    },
    #[error("`start` = {start:?} is not an RFC 3339 timestamp (e.g. 2024-06-14T08:00:00Z)")]
    BadStart { start: String },
    #[error("{}: `start` = {start} is outside the file, which covers {first} … {last}", path.display())]
    StartOutside {
        path: PathBuf,
        start: String,
        first: String,
        last: String,
    },
    #[error("{}: row {row}: value is missing or not finite; repair the file or choose another `start`", path.display())]
    BadValue { path: PathBuf, row: usize },
    #[error(
        "{}: the horizon needs {needed} hourly rows from {start} but the file ends after {available}",
        path.display()
    )]
    TooShort {
        path: PathBuf,
        start: String,
        needed: usize,
        available: usize,
    },
    #[error(
        "{}: row {row}: hours missing, {found} follows {previous} (longer than the gap [tariff] fill_gaps_h allows, default 0: raise it to interpolate, or choose another `start`)",
        path.display()
    )]
    Gap {
        path: PathBuf,
        row: usize,
        previous: String,
        found: String,
    },
}

/// Parses an RFC 3339 timestamp, with `T` or a space between date and time.
pub fn parse_timestamp(text: &str) -> Option<DateTime<FixedOffset>> {
    let text = text.trim();
    DateTime::parse_from_rfc3339(text)
        .or_else(|_| DateTime::parse_from_str(text, "%Y-%m-%d %H:%M:%S%:z"))
        .ok()
}

/// Which columns of a series file to use.
#[derive(Debug, Clone, PartialEq)]
pub struct Columns<'a> {
    pub time: &'a str,
    pub value: &'a str,
    /// Config keys naming the columns, for error messages.
    pub time_key: &'a str,
    pub value_key: &'a str,
}

/// A series file read once: timestamps parsed, values kept as text until a window needs them.
#[derive(Debug, Clone, PartialEq)]
pub struct HourlySeries {
    path: PathBuf,
    times: Vec<DateTime<FixedOffset>>,
    values: Vec<Option<String>>,
}

impl HourlySeries {
    /// The first timestamp and the number of rows.
    pub fn span(&self) -> Option<(DateTime<FixedOffset>, usize)> {
        Some((*self.times.first()?, self.times.len()))
    }

    pub fn read(path: &Path, columns: &Columns) -> Result<Self, SeriesError> {
        if !path.is_file() {
            return Err(SeriesError::Missing {
                path: path.to_path_buf(),
            });
        }
        let bytes = std::fs::read(path).map_err(|e| SeriesError::Unreadable {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        Self::parse(path, bytes, columns)
    }

    /// Parses CSV `bytes` (named `path` in errors).
    pub fn parse(path: &Path, bytes: Vec<u8>, columns: &Columns) -> Result<Self, SeriesError> {
        let unreadable = |reason: String| SeriesError::Unreadable {
            path: path.to_path_buf(),
            reason,
        };
        let frame = crate::foreign::contain(|| {
            CsvReadOptions::default()
                .with_has_header(true)
                .with_infer_schema_length(Some(0)) // every column as text: parsed and checked here
                .into_reader_with_file_handle(std::io::Cursor::new(bytes))
                .finish()
        })
        .map_err(unreadable)?
        .map_err(|e| unreadable(e.to_string()))?;
        let unreadable = |e: PolarsError| unreadable(e.to_string());
        let text_column = |name: &str, key: &str| -> Result<Vec<Option<String>>, SeriesError> {
            let column = frame.column(name).map_err(|_| SeriesError::MissingColumn {
                path: path.to_path_buf(),
                column: name.to_string(),
                available: frame
                    .get_column_names()
                    .iter()
                    .map(|c| c.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
                key: key.to_string(),
            })?;
            Ok(column
                .str()
                .map_err(unreadable)?
                .into_iter()
                .map(|v| v.map(str::to_string))
                .collect())
        };
        // Data rows are numbered from 2: row 1 is the header.
        let times = text_column(columns.time, columns.time_key)?
            .into_iter()
            .enumerate()
            .map(|(i, text)| {
                let text = text.unwrap_or_default();
                parse_timestamp(&text).ok_or(SeriesError::BadTimestamp {
                    path: path.to_path_buf(),
                    row: i + 2,
                    value: text,
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let values = text_column(columns.value, columns.value_key)?;
        Ok(Self {
            path: path.to_path_buf(),
            times,
            values,
        })
    }

    /// `hours` consecutive hourly values from `start` on. A gap of up to `fill_h` missing
    /// hours between two rows is filled by linear interpolation; a longer one is an error.
    pub fn window(&self, start: &str, hours: usize, fill_h: u32) -> Result<Vec<f64>, SeriesError> {
        let path = || self.path.clone();
        let start_time = parse_timestamp(start).ok_or_else(|| SeriesError::BadStart {
            start: start.to_string(),
        })?;
        let n = self.times.len();
        let outside = || SeriesError::StartOutside {
            path: path(),
            start: start.to_string(),
            first: self
                .times
                .first()
                .map(|t| t.to_rfc3339())
                .unwrap_or_default(),
            last: self
                .times
                .last()
                .map(|t| t.to_rfc3339())
                .unwrap_or_default(),
        };
        // Rows are hourly and ordered: the start row is found by bisection.
        let first = self.times.partition_point(|t| *t < start_time);
        if first >= n || self.times[first] != start_time {
            return Err(outside());
        }
        let value = |i: usize| {
            self.values[i]
                .as_deref()
                .and_then(|v| v.trim().parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or(SeriesError::BadValue {
                    path: path(),
                    row: i + 2,
                })
        };
        let mut window = Vec::with_capacity(hours);
        window.push(value(first)?);
        let mut i = first;
        while window.len() < hours {
            i += 1;
            if i >= n {
                return Err(SeriesError::TooShort {
                    path: path(),
                    start: start.to_string(),
                    needed: hours,
                    available: window.len(),
                });
            }
            let step = (self.times[i] - self.times[i - 1]).num_minutes();
            let missing = step / 60 - 1;
            if step % 60 != 0 || missing < 0 || missing > i64::from(fill_h) {
                return Err(SeriesError::Gap {
                    path: path(),
                    row: i + 2,
                    previous: self.times[i - 1].to_rfc3339(),
                    found: self.times[i].to_rfc3339(),
                });
            }
            let (before, after) = (value(i - 1)?, value(i)?);
            for k in 1..=missing {
                let w = k as f64 / (missing + 1) as f64;
                window.push(before + w * (after - before));
            }
            window.push(after);
        }
        window.truncate(hours);
        Ok(window)
    }
}

/// Series files read so far, so that many sessions share one read of each file.
#[derive(Debug, Default)]
pub struct SeriesCache {
    files: std::sync::Mutex<
        std::collections::HashMap<(PathBuf, String, String), std::sync::Arc<HourlySeries>>,
    >,
}

impl SeriesCache {
    pub fn get(
        &self,
        path: &Path,
        columns: &Columns,
    ) -> Result<std::sync::Arc<HourlySeries>, SeriesError> {
        let key = (
            path.to_path_buf(),
            columns.time.to_string(),
            columns.value.to_string(),
        );
        let lock = || {
            self.files
                .lock()
                .unwrap_or_else(|poisoned| poisoned.into_inner())
        };
        if let Some(series) = lock().get(&key) {
            return Ok(series.clone());
        }
        // Read without holding the lock: the CSV reader runs on a thread pool, and a worker
        // waiting for it may pick up another session that asks this cache.
        let series = std::sync::Arc::new(HourlySeries::read(path, columns)?);
        Ok(lock().entry(key).or_insert(series).clone())
    }
}

/// The value of each interval t (length `dt_h`): the duration-weighted mean of the hourly
/// values over [t·dt, (t + 1)·dt), so an interval that spans parts of several hours (dt_h not
/// a divisor of one hour, or longer than an hour) gets each hour's share; with dt_h dividing
/// an hour it is that hour's value.
pub fn per_interval(hourly: &[f64], dt_h: f64, steps: usize) -> Vec<f64> {
    (0..steps)
        .map(|t| {
            let (start, end) = (t as f64 * dt_h, (t + 1) as f64 * dt_h);
            let first = (start + 1e-9).floor() as usize;
            let last = ((end - 1e-9).ceil() as usize).max(first + 1);
            let weighted: f64 = (first..last)
                .map(|h| {
                    let overlap = (end.min(h as f64 + 1.0) - start.max(h as f64)).max(0.0);
                    hourly[h.min(hourly.len() - 1)] * overlap
                })
                .sum();
            weighted / dt_h
        })
        .collect()
}

/// Number of hourly rows a horizon of `steps` intervals of `dt_h` hours touches.
pub fn hours_needed(dt_h: f64, steps: usize) -> usize {
    ((steps as f64 * dt_h) - 1e-9).ceil().max(1.0) as usize
}
