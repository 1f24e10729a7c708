//! Per-cell tables as polars data frames, and their CSV form.

use std::path::Path;

use anyhow::{Context, Result};
use polars::prelude::*;

use super::cell::Cell;
use super::reference::{CapacityCurve, Reference};
use crate::fsio;

/// One row per step: start, duration, mean current, charge, temperatures, type and comment.
pub fn step_table(cell: &Cell) -> PolarsResult<DataFrame> {
    let n = cell.steps.len();
    let mut start_s = Vec::with_capacity(n);
    let mut duration_s = Vec::with_capacity(n);
    let mut samples = Vec::with_capacity(n);
    let mut mean_current_a = Vec::with_capacity(n);
    let mut ah = Vec::with_capacity(n);
    let mut mean_temperature_c = Vec::with_capacity(n);
    let mut max_temperature_c = Vec::with_capacity(n);
    for step in &cell.steps {
        start_s.push(step.time_s.first().copied());
        duration_s.push(step.duration_s());
        samples.push(step.time_s.len() as u32);
        mean_current_a.push(step.time_mean(&step.current_a));
        ah.push(step.discharged_ah());
        mean_temperature_c.push(step.time_mean(&step.temperature_c));
        max_temperature_c.push(step.temperature_c.iter().copied().reduce(f64::max));
    }
    df!(
        "step" => (0..n as u32).collect::<Vec<_>>(),
        "type" => cell.steps.iter().map(|s| s.kind.to_string()).collect::<Vec<_>>(),
        "comment" => cell.steps.iter().map(|s| s.comment.clone()).collect::<Vec<_>>(),
        "start_s" => start_s,
        "duration_s" => duration_s,
        "samples" => samples,
        "mean_current_a" => mean_current_a,
        "ah" => ah,
        "mean_temperature_c" => mean_temperature_c,
        "max_temperature_c" => max_temperature_c,
    )
}

/// One row per reference: time, age, capacity and relative capacity Q/Q₀.
pub fn reference_table(curve: &CapacityCurve) -> PolarsResult<DataFrame> {
    let r = &curve.references;
    df!(
        "reference" => (0..r.len() as u32).collect::<Vec<_>>(),
        "step" => r.iter().map(|r| r.step as u32).collect::<Vec<_>>(),
        "time_s" => r.iter().map(|r| r.time_s).collect::<Vec<_>>(),
        "age_days" => curve.age_days(),
        "capacity_ah" => r.iter().map(|r| r.capacity_ah).collect::<Vec<_>>(),
        "relative_capacity" => curve.relative(),
        "temperature_c" => r.iter().map(|r| r.temperature_c).collect::<Vec<_>>(),
    )
}

/// Reads a capacity curve back from its table.
pub fn curve_from_table(frame: &DataFrame) -> PolarsResult<CapacityCurve> {
    let steps = frame.column("step")?.cast(&DataType::UInt32)?;
    let times = frame.column("time_s")?.cast(&DataType::Float64)?;
    let caps = frame.column("capacity_ah")?.cast(&DataType::Float64)?;
    let temperatures = frame.column("temperature_c")?.cast(&DataType::Float64)?;
    let references = steps
        .u32()?
        .into_no_null_iter()
        .zip(times.f64()?.into_no_null_iter())
        .zip(caps.f64()?.into_no_null_iter())
        .zip(temperatures.f64()?.into_no_null_iter())
        .map(|(((step, time_s), capacity_ah), temperature_c)| Reference {
            step: step as usize,
            time_s,
            capacity_ah,
            temperature_c,
        })
        .collect();
    Ok(CapacityCurve { references })
}

/// Writes `frame` as CSV, atomically.
pub fn write_csv(path: &Path, frame: &mut DataFrame) -> Result<()> {
    fsio::write_atomic_with(path, |file| {
        CsvWriter::new(file).finish(frame)?;
        Ok(())
    })
}

/// Columns and types of `references.csv`.
pub const REFERENCES_SCHEMA: [(&str, DataType); 7] = [
    ("reference", DataType::UInt32),
    ("step", DataType::UInt32),
    ("time_s", DataType::Float64),
    ("age_days", DataType::Float64),
    ("capacity_ah", DataType::Float64),
    ("relative_capacity", DataType::Float64),
    ("temperature_c", DataType::Float64),
];

/// The values of a frame's column as f64.
pub fn f64_column(frame: &DataFrame, name: &str) -> PolarsResult<Vec<f64>> {
    let column = frame.column(name)?.cast(&DataType::Float64)?;
    Ok(column.f64()?.into_no_null_iter().collect())
}

/// The values of a frame's column as u32.
pub fn u32_column(frame: &DataFrame, name: &str) -> PolarsResult<Vec<u32>> {
    let column = frame.column(name)?.cast(&DataType::UInt32)?;
    Ok(column.u32()?.into_no_null_iter().collect())
}

/// Reads a CSV with a header row, parsing the `columns` with their types (a value that does
/// not parse is an error naming the file); every column must be present and free of
/// missing values.
pub fn read_csv(path: &Path, columns: &[(&str, DataType)]) -> Result<DataFrame> {
    let schema: Schema = columns
        .iter()
        .map(|(name, dtype)| Field::new((*name).into(), dtype.clone()))
        .collect();
    let frame = CsvReadOptions::default()
        .with_has_header(true)
        .with_schema_overwrite(Some(std::sync::Arc::new(schema)))
        .try_into_reader_with_file_path(Some(path.to_path_buf()))
        .and_then(|reader| reader.finish())
        .with_context(|| format!("cannot read table {}", path.display()))?;
    for (name, _) in columns {
        if frame.column(name).is_err() {
            anyhow::bail!("{}: no column `{name}`", path.display());
        }
    }
    if let Some(column) = frame.get_columns().iter().find(|c| c.null_count() > 0) {
        anyhow::bail!(
            "{}: column `{}` has {} missing value(s)",
            path.display(),
            column.name(),
            column.null_count()
        );
    }
    Ok(frame)
}

/// A CSV read as text: every cell trimmed and nothing inferred, so that the caller checks each
/// value and names its row.
#[derive(Debug, Clone, PartialEq)]
pub struct TextTable {
    /// The header, in file order.
    pub names: Vec<String>,
    /// One column per name: the cells, `None` where empty.
    pub columns: Vec<Vec<Option<String>>>,
    /// Rows below the header.
    pub height: usize,
}

impl TextTable {
    /// The cells of column `name`, if the table has it.
    pub fn column(&self, name: &str) -> Option<&[Option<String>]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|k| self.columns[k].as_slice())
    }
}

/// Parses CSV `bytes` with a header row into a [`TextTable`]. The CSV reader runs inside the
/// panic guard: malformed bytes become an error message, never a crash.
pub fn text_table(bytes: Vec<u8>) -> Result<TextTable, String> {
    let frame = crate::foreign::contain(|| {
        CsvReadOptions::default()
            .with_has_header(true)
            .with_infer_schema_length(Some(0))
            .into_reader_with_file_handle(std::io::Cursor::new(bytes))
            .finish()
    })?
    .map_err(|e| e.to_string())?;
    let names: Vec<String> = frame
        .get_column_names()
        .iter()
        .map(|c| c.to_string())
        .collect();
    let columns = names
        .iter()
        .map(|n| {
            let column = frame.column(n).map_err(|e| e.to_string())?;
            let text = column.str().map_err(|e| e.to_string())?;
            Ok(text
                .into_iter()
                .map(|v| v.map(|s| s.trim().to_string()))
                .collect())
        })
        .collect::<Result<_, String>>()?;
    Ok(TextTable {
        names,
        columns,
        height: frame.height(),
    })
}
