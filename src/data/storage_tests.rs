//! Storage tests of a cell: cells rested at one state of charge (and temperature) each, their
//! capacity checked now and then. A CSV with one row per check:
//!
//! - `soc`: the state of charge the cell is stored at, per unit (0–1);
//! - `days`: days of storage at the check (0: the first check);
//! - `relative_capacity`: the capacity at the check ÷ the cell's capacity at its first check;
//! - `celsius` (optional): the storage temperature; tests at several temperatures are fitted
//!   apart.

use std::path::{Path, PathBuf};

/// The columns of a storage-test table; the last is optional.
pub const COLUMNS: [&str; 4] = ["soc", "days", "relative_capacity", "celsius"];

/// One capacity check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StorageCheck {
    pub soc: f64,
    pub days: f64,
    pub relative_capacity: f64,
    pub celsius: Option<f64>,
}

#[derive(Debug, thiserror::Error)]
pub enum StorageTestError {
    #[error("{}: cannot read: {reason}", path.display())]
    Unreadable { path: PathBuf, reason: String },
    #[error("{}: unknown column `{column}`; the columns are soc, days, relative_capacity and optionally celsius", path.display())]
    UnknownColumn { path: PathBuf, column: String },
    #[error("{}: no column `{column}`; the columns are soc, days, relative_capacity and optionally celsius", path.display())]
    MissingColumn { path: PathBuf, column: String },
    #[error("{}: row {row}: `{column}` = {value}: {fix}", path.display())]
    Invalid {
        path: PathBuf,
        row: usize,
        column: String,
        value: String,
        fix: String,
    },
    #[error("{}: no rows; one row per capacity check", path.display())]
    Empty { path: PathBuf },
}

/// Reads and checks the rows of a storage-test table.
pub fn read_checks(path: &Path) -> Result<Vec<StorageCheck>, StorageTestError> {
    let unreadable = |reason: String| StorageTestError::Unreadable {
        path: path.to_path_buf(),
        reason,
    };
    if !path.is_file() {
        return Err(unreadable("file not found".to_string()));
    }
    let bytes = std::fs::read(path).map_err(|e| unreadable(e.to_string()))?;
    parse_checks(path, bytes)
}

/// Parses and checks the CSV `bytes` of a storage-test table (named `path` in errors).
pub fn parse_checks(path: &Path, bytes: Vec<u8>) -> Result<Vec<StorageCheck>, StorageTestError> {
    let unreadable = |reason: String| StorageTestError::Unreadable {
        path: path.to_path_buf(),
        reason,
    };
    let table = super::tables::text_table(bytes).map_err(unreadable)?;
    let names = &table.names;
    if let Some(column) = names.iter().find(|n| !COLUMNS.contains(&n.as_str())) {
        return Err(StorageTestError::UnknownColumn {
            path: path.to_path_buf(),
            column: column.clone(),
        });
    }
    let required = |name: &str| {
        table
            .column(name)
            .ok_or_else(|| StorageTestError::MissingColumn {
                path: path.to_path_buf(),
                column: name.to_string(),
            })
    };
    let (soc, days, capacity) = (
        required("soc")?,
        required("days")?,
        required("relative_capacity")?,
    );
    let celsius = table.column("celsius");
    let invalid = |row: usize, column: &str, value: &str, fix: &str| StorageTestError::Invalid {
        path: path.to_path_buf(),
        row,
        column: column.to_string(),
        value: value.to_string(),
        fix: fix.to_string(),
    };
    let number = |row: usize, column: &str, value: &Option<String>| -> Result<f64, _> {
        let value = value.as_deref().unwrap_or("");
        value
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| invalid(row, column, &format!("{value:?}"), "must be a number"))
    };
    let mut checks = Vec::with_capacity(table.height);
    for i in 0..table.height {
        let row = i + 2;
        let check = StorageCheck {
            soc: number(row, "soc", &soc[i])?,
            days: number(row, "days", &days[i])?,
            relative_capacity: number(row, "relative_capacity", &capacity[i])?,
            celsius: celsius
                .as_ref()
                .map(|c| number(row, "celsius", &c[i]))
                .transpose()?,
        };
        let value = |v: f64| v.to_string();
        if !(0.0..=1.0).contains(&check.soc) {
            return Err(invalid(
                row,
                "soc",
                &value(check.soc),
                "a state of charge per unit, 0 to 1 (percent ÷ 100)",
            ));
        }
        if check.days < 0.0 {
            return Err(invalid(
                row,
                "days",
                &value(check.days),
                "days of storage at the check, from 0",
            ));
        }
        let q = check.relative_capacity;
        if check.days == 0.0 && q != 1.0 {
            return Err(invalid(
                row,
                "relative_capacity",
                &value(q),
                "1 at day 0: capacities are relative to each cell's first check",
            ));
        }
        if check.days > 0.0 && !(q > 0.0 && q < 1.0) {
            return Err(invalid(
                row,
                "relative_capacity",
                &value(q),
                "between 0 and 1 after storage: the capacity ÷ the cell's first capacity (a value above 1 may be amp-hours, or a check that read high; drop that row)",
            ));
        }
        checks.push(check);
    }
    if checks.is_empty() {
        return Err(StorageTestError::Empty {
            path: path.to_path_buf(),
        });
    }
    Ok(checks)
}
