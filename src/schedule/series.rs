//! Hourly time series from CSV files (day-ahead prices, temperature forecasts).
//!
//! The file has a timestamp column (RFC 3339, `2024-06-14T08:00:00Z` or
//! `2010-07-10 08:00:00+02:00`) and a value column. A window is read from `start` on:
//! consecutive hourly rows, each held constant within its hour; a missing hour, a
//! non-finite value or a window running past the file is an error naming the row.

use std::path::{Path, PathBuf};

use chrono::{DateTime, Duration, FixedOffset};
use polars::prelude::*;

#[derive(Debug, thiserror::Error)]
pub enum SeriesError {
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
        "{}: row {row}: hour missing, {found} follows {previous} (v2g does not fill gaps; choose another `start`)",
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

/// Reads `hours` consecutive hourly values starting at `start`.
pub fn hourly_window(
    path: &Path,
    columns: &Columns,
    start: &str,
    hours: usize,
) -> Result<Vec<f64>, SeriesError> {
    let start_time = parse_timestamp(start).ok_or_else(|| SeriesError::BadStart {
        start: start.to_string(),
    })?;
    let frame = CsvReadOptions::default()
        .with_has_header(true)
        .with_infer_schema_length(Some(0)) // every column as text: parsed and checked here
        .try_into_reader_with_file_path(Some(path.to_path_buf()))
        .and_then(|r| r.finish())
        .map_err(|e| SeriesError::Unreadable {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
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
        let strings = column.str().map_err(|e| SeriesError::Unreadable {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        Ok(strings.into_iter().map(|v| v.map(str::to_string)).collect())
    };
    let times = text_column(columns.time, columns.time_key)?;
    let values = text_column(columns.value, columns.value_key)?;
    // Data rows are numbered from 2: row 1 is the header.
    let timestamp = |i: usize| -> Result<DateTime<FixedOffset>, SeriesError> {
        let text = times[i].clone().unwrap_or_default();
        parse_timestamp(&text).ok_or(SeriesError::BadTimestamp {
            path: path.to_path_buf(),
            row: i + 2,
            value: text,
        })
    };
    let n = times.len();
    let outside = || -> Result<SeriesError, SeriesError> {
        let edge = |i: usize| times.get(i).cloned().flatten().unwrap_or_default();
        Ok(SeriesError::StartOutside {
            path: path.to_path_buf(),
            start: start.to_string(),
            first: edge(0),
            last: edge(n.saturating_sub(1)),
        })
    };
    if n == 0 {
        return Err(outside()?);
    }
    let (first, last) = (timestamp(0)?, timestamp(n - 1)?);
    if start_time < first || start_time > last {
        return Err(outside()?);
    }
    // Rows are hourly and ordered, so the start row is found by bisection on the timestamps.
    let (mut lo, mut hi) = (0, n - 1);
    while lo < hi {
        let mid = (lo + hi) / 2;
        if timestamp(mid)? < start_time {
            lo = mid + 1
        } else {
            hi = mid
        }
    }
    if timestamp(lo)? != start_time {
        return Err(outside()?);
    }
    if lo + hours > n {
        return Err(SeriesError::TooShort {
            path: path.to_path_buf(),
            start: start.to_string(),
            needed: hours,
            available: n - lo,
        });
    }
    let mut window = Vec::with_capacity(hours);
    for (i, value) in values.iter().enumerate().skip(lo).take(hours) {
        if i > lo {
            let (previous, found) = (timestamp(i - 1)?, timestamp(i)?);
            if found - previous != Duration::hours(1) {
                return Err(SeriesError::Gap {
                    path: path.to_path_buf(),
                    row: i + 2,
                    previous: previous.to_rfc3339(),
                    found: found.to_rfc3339(),
                });
            }
        }
        let value = value
            .as_deref()
            .and_then(|v| v.trim().parse::<f64>().ok())
            .filter(|v| v.is_finite());
        window.push(value.ok_or(SeriesError::BadValue {
            path: path.to_path_buf(),
            row: i + 2,
        })?);
    }
    Ok(window)
}

/// Holds hourly values constant within each hour: the value of interval t (length `dt_h`).
pub fn per_interval(hourly: &[f64], dt_h: f64, steps: usize) -> Vec<f64> {
    (0..steps)
        .map(|t| hourly[((t as f64 * dt_h) + 1e-9).floor() as usize])
        .collect()
}

/// Number of hourly rows a horizon of `steps` intervals of `dt_h` hours touches.
pub fn hours_needed(dt_h: f64, steps: usize) -> usize {
    (((steps - 1) as f64 * dt_h) + 1e-9).floor() as usize + 1
}
