//! Reading NASA's `.mat` layout (`data.step[]`) with the `matrw` crate.

use std::path::Path;

use matrw::MatVariable;

use super::cell::{Cell, Step};
use super::error::DataError;
use crate::foreign;

const NUMERIC_FIELDS: [&str; 5] = ["relativeTime", "time", "voltage", "current", "temperature"];

/// Loads and validates a cell file; the cell is named after the file stem.
pub fn load_cell(path: &Path) -> Result<Cell, DataError> {
    if !path.is_file() {
        return Err(DataError::Missing {
            path: path.to_path_buf(),
        });
    }
    let bytes = std::fs::read(path).map_err(|e| DataError::Unreadable {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    let not_mat = |reason: String| DataError::NotMat {
        path: path.to_path_buf(),
        reason,
    };
    if bytes.len() < 128 {
        return Err(not_mat(format!(
            "{} bytes, shorter than a MAT header",
            bytes.len()
        )));
    }
    let bytes = with_canonical_header_text(bytes);
    // The reader panics on some corruptions (e.g. a cut-off compressed stream).
    let mat = foreign::contain(|| matrw::load_matfile_from_u8(&bytes))
        .map_err(|_| not_mat("truncated or corrupted content".to_string()))?
        .map_err(|e| not_mat(first_line(&e.to_string())))?;

    let layout = |what: &str| DataError::Layout {
        path: path.to_path_buf(),
        what: what.to_string(),
    };
    let data = &mat["data"];
    if !matches!(data, MatVariable::Structure(_)) {
        return Err(layout("no struct variable `data`"));
    }
    let steps = match &data["step"] {
        MatVariable::StructureArray(array) => &array.value,
        MatVariable::Structure(_) => std::slice::from_ref(&data["step"]),
        _ => return Err(layout("`data` has no struct-array field `step`")),
    };
    let procedure = text(&data["procedure"]).unwrap_or_default();
    let description = text(&data["description"]).unwrap_or_default();

    let mut parsed = Vec::with_capacity(steps.len());
    for (index, step) in steps.iter().enumerate() {
        let step = read_step(step).map_err(|problem| DataError::Step {
            path: path.to_path_buf(),
            step: index,
            problem,
        })?;
        parsed.push(step);
    }
    let cell = Cell {
        name: path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        source: path.to_path_buf(),
        procedure,
        description,
        steps: parsed,
    };
    validate_time_order(&cell)?;
    Ok(cell)
}

/// The 116-byte text at the start of a MAT file is free description (MAT-file format, p. 1-7),
/// but the reader only accepts it when it begins exactly "MATLAB 5.0 MAT-file, ". scipy's
/// `savemat` and other writers leave out the comma ("MATLAB 5.0 MAT-file Platform: posix,
/// …"); such a text is replaced by the accepted one, the rest of the file is untouched.
fn with_canonical_header_text(mut bytes: Vec<u8>) -> Vec<u8> {
    const VERSION_5: &[u8] = b"MATLAB 5.0 MAT-file";
    const ACCEPTED: &[u8] = b"MATLAB 5.0 MAT-file, ";
    const TEXT: usize = 116;
    if bytes.starts_with(VERSION_5) && !bytes.starts_with(ACCEPTED) {
        bytes[..TEXT].fill(b' ');
        bytes[..ACCEPTED.len()].copy_from_slice(ACCEPTED);
    }
    bytes
}

/// The first line of a parser message, without terminal colour codes.
fn first_line(message: &str) -> String {
    let mut plain = String::with_capacity(message.len());
    let mut chars = message.chars();
    while let Some(c) = chars.next() {
        if c == '\u{1b}' {
            chars.by_ref().find(|c| c.is_ascii_alphabetic());
        } else {
            plain.push(c);
        }
    }
    plain
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty())
        .unwrap_or("malformed content")
        .to_string()
}

fn text(var: &MatVariable) -> Option<String> {
    var.to_vec_char()
        .map(|chars| chars.into_iter().collect::<String>().trim().to_string())
}

fn read_step(step: &MatVariable) -> Result<Step, String> {
    let field = |name: &str| -> Result<&MatVariable, String> {
        match &step[name] {
            MatVariable::Null => Err(format!("missing field `{name}`")),
            var => Ok(var),
        }
    };
    let comment = text(field("comment")?).ok_or("field `comment` is not text")?;
    let kind = text(field("type")?)
        .and_then(|t| t.chars().next())
        .ok_or("field `type` is not one of the letters C, D, R")?;

    let mut columns = Vec::with_capacity(NUMERIC_FIELDS.len());
    for name in NUMERIC_FIELDS {
        let values =
            numeric(field(name)?).ok_or_else(|| format!("field `{name}` is not numeric"))?;
        if let Some(bad) = values.iter().position(|v| !v.is_finite()) {
            return Err(format!(
                "field `{name}` sample {bad} is {} (NaN or infinite); remove or repair that sample",
                values[bad]
            ));
        }
        columns.push(values);
    }
    let n = columns[0].len();
    for (name, values) in NUMERIC_FIELDS.iter().zip(&columns) {
        if values.len() != n {
            return Err(format!(
                "field `{name}` has {} samples but `relativeTime` has {n}; all sample vectors of a step must have the same length",
                values.len()
            ));
        }
    }
    let [relative_time_s, time_s, voltage_v, current_a, temperature_c] =
        <[Vec<f64>; 5]>::try_from(columns).map_err(|_| "internal: field count".to_string())?;
    if let Some(i) = time_s.windows(2).position(|w| w[1] < w[0]) {
        return Err(format!(
            "`time` goes backwards at sample {}: {} s after {} s",
            i + 1,
            time_s[i + 1],
            time_s[i]
        ));
    }
    Ok(Step {
        comment,
        kind,
        relative_time_s,
        time_s,
        voltage_v,
        current_a,
        temperature_c,
    })
}

/// Numeric samples as f64, whatever numeric class MATLAB stored them in.
fn numeric(var: &MatVariable) -> Option<Vec<f64>> {
    var.to_vec_f64()
        .or_else(|| {
            var.to_vec_f32()
                .map(|v| v.into_iter().map(f64::from).collect())
        })
        .or_else(|| {
            var.to_vec_i32()
                .map(|v| v.into_iter().map(f64::from).collect())
        })
        .or_else(|| {
            var.to_vec_u8()
                .map(|v| v.into_iter().map(f64::from).collect())
        })
}

/// Steps must follow each other in time: a step may not start before the previous one ended.
fn validate_time_order(cell: &Cell) -> Result<(), DataError> {
    let mut previous_end: Option<(usize, f64)> = None;
    for (index, step) in cell.steps.iter().enumerate() {
        let (Some(&first), Some(&last)) = (step.time_s.first(), step.time_s.last()) else {
            continue;
        };
        if let Some((prev_index, prev_end)) = previous_end
            && first < prev_end
        {
            return Err(DataError::Step {
                path: cell.source.clone(),
                step: index,
                problem: format!(
                    "`time` goes backwards: the step starts at {first} s, before step {prev_index} ended at {prev_end} s"
                ),
            });
        }
        previous_end = Some((index, last));
    }
    Ok(())
}
