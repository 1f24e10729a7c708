//! Ageing tests of a cell: cells held at one stress level each, a state of charge in storage,
//! a depth of discharge or a C-rate in cycling, their capacity checked now and then. A CSV
//! with one row per check:
//!
//! - the level column: `soc` (storage tests), `depth` (cycle tests over depths, per unit) or
//!   `c_rate` (cycle tests over C-rates, per h);
//! - the clock column: `days` of storage or `efc`, equivalent full cycles (charge moved ÷
//!   twice the capacity), at the check (0: the first check);
//! - `relative_capacity`: the capacity at the check ÷ the cell's capacity at its first check;
//! - `celsius` (optional): the test temperature; tests at several temperatures are fitted
//!   apart;
//! - `calendar_loss` (optional, cycle and rate tests): the loss of a stored control cell at the
//!   check's day, at the tests' temperature and mean state of charge, taken off the check's
//!   loss so that the fit sees cycling alone.

use std::path::{Path, PathBuf};

/// The columns of one kind of ageing test.
#[derive(Debug)]
pub struct TestLayout {
    /// The stress level's column.
    pub level: &'static str,
    /// What a valid level is, in an error.
    pub level_fix: &'static str,
    pub level_valid: fn(f64) -> bool,
    /// The clock's column.
    pub clock: &'static str,
    /// What a valid clock is, in an error.
    pub clock_fix: &'static str,
    /// The first check, in an error: "day 0".
    pub start: &'static str,
    /// Whether a `calendar_loss` column may take a control's calendar ageing off each check.
    pub calendar_control: bool,
}

fn state_of_charge(soc: f64) -> bool {
    (0.0..=1.0).contains(&soc)
}

fn depth_of_discharge(depth: f64) -> bool {
    depth > 0.0 && depth <= 1.0
}

fn cycling_rate(c_rate: f64) -> bool {
    c_rate > 0.0 && c_rate <= MAX_TEST_C_RATE
}

/// The highest C-rate of a rate test, per h.
pub const MAX_TEST_C_RATE: f64 = 10.0;

/// Storage tests: `soc`, `days`, `relative_capacity`, optionally `celsius`.
pub const STORAGE_TESTS: TestLayout = TestLayout {
    level: "soc",
    level_fix: "a state of charge per unit, 0 to 1 (percent ÷ 100)",
    level_valid: state_of_charge,
    clock: "days",
    clock_fix: "days of storage at the check, from 0",
    start: "day 0",
    calendar_control: false,
};

/// Cycle-ageing tests: `depth`, `efc`, `relative_capacity`, optionally `celsius`.
pub const CYCLE_TESTS: TestLayout = TestLayout {
    level: "depth",
    level_fix: "a depth of discharge per unit, above 0 and at most 1 (percent ÷ 100)",
    level_valid: depth_of_discharge,
    clock: "efc",
    clock_fix: "equivalent full cycles at the check (charge moved ÷ twice the capacity), from 0",
    start: "0 efc",
    calendar_control: true,
};

/// Cycle-ageing tests over C-rates (at one depth): `c_rate`, `efc`, `relative_capacity`,
/// optionally `celsius`.
pub const RATE_TESTS: TestLayout = TestLayout {
    level: "c_rate",
    level_fix: "the C-rate the cell cycled at, per h, above 0 and at most 10",
    level_valid: cycling_rate,
    clock: "efc",
    clock_fix: "equivalent full cycles at the check (charge moved ÷ twice the capacity), from 0",
    start: "0 efc",
    calendar_control: true,
};

impl TestLayout {
    /// The columns in an error: "soc, days, relative_capacity and optionally celsius".
    fn columns(&self) -> String {
        let optional = if self.calendar_control {
            "celsius and calendar_loss"
        } else {
            "celsius"
        };
        format!(
            "{}, {}, relative_capacity and optionally {optional}",
            self.level, self.clock
        )
    }
}

/// One capacity check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AgeingCheck {
    /// The state of charge or depth of discharge (per unit) or the C-rate (per h) the cell
    /// is tested at.
    pub level: f64,
    /// Days of storage or equivalent full cycles at the check.
    pub clock: f64,
    pub relative_capacity: f64,
    pub celsius: Option<f64>,
    /// A stored control's loss at the check, taken off: see [`AgeingCheck::loss`].
    pub calendar_loss: Option<f64>,
}

impl AgeingCheck {
    /// The loss the test's stress caused: 1 − relative capacity, less the control's calendar
    /// loss where the table gives one.
    pub fn loss(&self) -> f64 {
        1.0 - self.relative_capacity - self.calendar_loss.unwrap_or(0.0)
    }
}

#[derive(Debug, thiserror::Error)]
pub enum AgeingTestError {
    #[error("{}: cannot read: {reason}", path.display())]
    Unreadable { path: PathBuf, reason: String },
    #[error("{}: unknown column `{column}`; the columns are {columns}", path.display())]
    UnknownColumn {
        path: PathBuf,
        column: String,
        columns: String,
    },
    #[error("{}: no column `{column}`; the columns are {columns}", path.display())]
    MissingColumn {
        path: PathBuf,
        column: String,
        columns: String,
    },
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

/// Reads and checks the rows of an ageing-test table of `layout`.
pub fn read_checks(layout: &TestLayout, path: &Path) -> Result<Vec<AgeingCheck>, AgeingTestError> {
    let unreadable = |reason: String| AgeingTestError::Unreadable {
        path: path.to_path_buf(),
        reason,
    };
    if !path.is_file() {
        return Err(unreadable("file not found".to_string()));
    }
    let bytes = std::fs::read(path).map_err(|e| unreadable(e.to_string()))?;
    parse_checks(layout, path, bytes)
}

/// Parses and checks the CSV `bytes` of an ageing-test table of `layout` (named `path` in
/// errors).
pub fn parse_checks(
    layout: &TestLayout,
    path: &Path,
    bytes: Vec<u8>,
) -> Result<Vec<AgeingCheck>, AgeingTestError> {
    let unreadable = |reason: String| AgeingTestError::Unreadable {
        path: path.to_path_buf(),
        reason,
    };
    let table = super::tables::text_table(bytes).map_err(unreadable)?;
    let known = [layout.level, layout.clock, "relative_capacity", "celsius"];
    let allowed = |n: &str| known.contains(&n) || (layout.calendar_control && n == "calendar_loss");
    if let Some(column) = table.names.iter().find(|n| !allowed(n)) {
        return Err(AgeingTestError::UnknownColumn {
            path: path.to_path_buf(),
            column: column.clone(),
            columns: layout.columns(),
        });
    }
    let required = |name: &str| {
        table
            .column(name)
            .ok_or_else(|| AgeingTestError::MissingColumn {
                path: path.to_path_buf(),
                column: name.to_string(),
                columns: layout.columns(),
            })
    };
    let (level, clock, capacity) = (
        required(layout.level)?,
        required(layout.clock)?,
        required("relative_capacity")?,
    );
    let celsius = table.column("celsius");
    let control = table.column("calendar_loss");
    let invalid = |row: usize, column: &str, value: &str, fix: &str| AgeingTestError::Invalid {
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
        let check = AgeingCheck {
            level: number(row, layout.level, &level[i])?,
            clock: number(row, layout.clock, &clock[i])?,
            relative_capacity: number(row, "relative_capacity", &capacity[i])?,
            celsius: celsius
                .as_ref()
                .map(|c| number(row, "celsius", &c[i]))
                .transpose()?,
            calendar_loss: control
                .as_ref()
                .map(|c| number(row, "calendar_loss", &c[i]))
                .transpose()?,
        };
        let value = |v: f64| v.to_string();
        if !(layout.level_valid)(check.level) {
            return Err(invalid(
                row,
                layout.level,
                &value(check.level),
                layout.level_fix,
            ));
        }
        if check.clock < 0.0 {
            return Err(invalid(
                row,
                layout.clock,
                &value(check.clock),
                layout.clock_fix,
            ));
        }
        let q = check.relative_capacity;
        if check.clock == 0.0 && q != 1.0 {
            return Err(invalid(
                row,
                "relative_capacity",
                &value(q),
                &format!(
                    "1 at {}: capacities are relative to each cell's first check",
                    layout.start
                ),
            ));
        }
        if check.clock > 0.0 && !(q > 0.0 && q < 1.0) {
            return Err(invalid(
                row,
                "relative_capacity",
                &value(q),
                "between 0 and 1 after ageing: the capacity ÷ the cell's first capacity (a value above 1 may be amp-hours, or a check that read high; drop that row)",
            ));
        }
        if let Some(control) = check.calendar_loss {
            if control < 0.0 || (check.clock == 0.0 && control != 0.0) {
                return Err(invalid(
                    row,
                    "calendar_loss",
                    &value(control),
                    &format!(
                        "the stored control's loss at the check, from 0 at {}",
                        layout.start
                    ),
                ));
            }
            if check.clock > 0.0 && check.loss() <= 0.0 {
                return Err(invalid(
                    row,
                    "calendar_loss",
                    &value(control),
                    &format!(
                        "below the check's loss 1 − relative_capacity = {}: the control lost at least as much as the cycled cell, so no cycling loss is left to fit",
                        1.0 - q
                    ),
                ));
            }
        }
        checks.push(check);
    }
    if checks.is_empty() {
        return Err(AgeingTestError::Empty {
            path: path.to_path_buf(),
        });
    }
    Ok(checks)
}
