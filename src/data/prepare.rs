//! `v2g prepare`: cell files → per-cell tables under the processed folder, cached.
//!
//! Per cell `<processed>/<name>/` holds `steps.csv`, `references.csv`, `usage.csv`,
//! `windows.csv` and `manifest.json` (written last). The tables are stale when the manifest is missing, was
//! made by another table format or binning, or records another size or modification time
//! of the source file.

use std::path::{Path, PathBuf};
use std::time::UNIX_EPOCH;

use anyhow::{Context, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::error::DataError;
use super::mat::load_cell;
use super::reference::CapacityCurve;
use super::tables::{
    REFERENCES_SCHEMA, curve_from_table, read_csv, reference_table, step_table, write_csv,
};
use super::usage::{Binning, USAGE_SCHEMA, UsageTable, pieces};
use super::windows::{WINDOW_SCHEMA, WindowTable};
use crate::fsio;

/// Version of the table layout; bump when the derived tables change meaning.
const TABLE_FORMAT: u32 = 6;

/// What identifies the source a cell's tables were derived from (not its path, so that the
/// same file named relatively or absolutely shares its tables).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Fingerprint {
    format: u32,
    source_bytes: u64,
    source_modified_ns: u128,
    binning: Binning,
}

impl Fingerprint {
    fn of(source: &Path, binning: Binning) -> Result<Self, DataError> {
        let meta = std::fs::metadata(source).map_err(|_| DataError::Missing {
            path: source.to_path_buf(),
        })?;
        let modified = meta
            .modified()
            .ok()
            .and_then(|t| t.duration_since(UNIX_EPOCH).ok())
            .map_or(0, |d| d.as_nanos());
        Ok(Self {
            format: TABLE_FORMAT,
            source_bytes: meta.len(),
            source_modified_ns: modified,
            binning,
        })
    }
}

/// The per-cell summary `prepare` prints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellSummary {
    pub name: String,
    /// The file declares itself simulated: results on it are results on simulated data.
    pub simulated: bool,
    pub steps: usize,
    pub references: usize,
    pub q0_ah: f64,
    pub last_ah: f64,
    pub temperature_min_c: f64,
    pub temperature_max_c: f64,
    pub c_rate_min: f64,
    pub c_rate_max: f64,
    /// Hours of usage between the first and the last reference.
    pub hours: f64,
    pub usage_rows: usize,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
struct Manifest {
    fingerprint: Fingerprint,
    summary: CellSummary,
}

/// A cell as training and evaluation use it: its capacity curve, its usage table and its
/// daily depths.
#[derive(Debug, Clone)]
pub struct PreparedCell {
    pub summary: CellSummary,
    pub curve: CapacityCurve,
    pub usage: UsageTable,
    pub windows: WindowTable,
}

/// Folder of a cell's tables: `<stem>-<digest>`, the digest a CRC-32 of the cell's absolute
/// path, so two cells of the same name in different folders (prepared in parallel) never
/// share a folder, and the same file reached by another relative path reuses its tables.
pub fn cell_dir(processed: &Path, source: &Path) -> PathBuf {
    let name = source
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let absolute = std::path::absolute(source).unwrap_or_else(|_| source.to_path_buf());
    let digest = crc32fast::hash(absolute.as_os_str().as_encoded_bytes());
    processed.join(format!("{name}-{digest:08x}"))
}

/// The manifest of `source`'s tables if they are up to date (None: missing or stale).
fn current_manifest(
    processed: &Path,
    source: &Path,
    binning: Binning,
) -> Result<Option<Manifest>, DataError> {
    let current = Fingerprint::of(source, binning)?;
    Ok(read_manifest(&cell_dir(processed, source)).filter(|m| m.fingerprint == current))
}

fn read_manifest(dir: &Path) -> Option<Manifest> {
    let text = std::fs::read_to_string(dir.join("manifest.json")).ok()?;
    serde_json::from_str(&text).ok()
}

/// Loads a cell file, derives its tables and writes them; returns the prepared cell.
pub fn prepare_cell(processed: &Path, source: &Path, binning: Binning) -> Result<PreparedCell> {
    let fingerprint = Fingerprint::of(source, binning)?;
    let cell = load_cell(source)?;
    let curve = CapacityCurve::measure(&cell)?;
    let usage = UsageTable::build(&cell, &curve, binning)
        .with_context(|| format!("{}: cannot aggregate usage", source.display()))?;
    let raw = pieces(&cell, &curve);
    let windows = WindowTable::build(&raw, &curve.boundaries_s(), curve.origin_s());
    let (t_min, t_max) = min_max(raw.iter().map(|p| p.temperature_c));
    let (c_min, c_max) = min_max(raw.iter().map(|p| p.c_rate));
    let summary = CellSummary {
        name: cell.name.clone(),
        simulated: cell.is_simulated(),
        steps: cell.steps.len(),
        references: curve.references.len(),
        q0_ah: curve.initial_ah(),
        last_ah: curve.references.last().map_or(f64::NAN, |r| r.capacity_ah),
        temperature_min_c: t_min,
        temperature_max_c: t_max,
        c_rate_min: c_min,
        c_rate_max: c_max,
        hours: usage.hours.iter().sum(),
        usage_rows: usage.len(),
    };

    let dir = cell_dir(processed, source);
    write_csv(&dir.join("steps.csv"), &mut step_table(&cell)?)?;
    write_csv(&dir.join("references.csv"), &mut reference_table(&curve)?)?;
    write_csv(&dir.join("usage.csv"), &mut usage.to_frame()?)?;
    write_csv(&dir.join("windows.csv"), &mut windows.to_frame()?)?;
    let manifest = Manifest {
        fingerprint,
        summary: summary.clone(),
    };
    fsio::write_json(&dir.join("manifest.json"), &manifest)?;
    Ok(PreparedCell {
        summary,
        curve,
        usage,
        windows,
    })
}

/// Reads a cell's tables, preparing them first if they are missing or stale.
pub fn load_prepared(processed: &Path, source: &Path, binning: Binning) -> Result<PreparedCell> {
    let Some(manifest) = current_manifest(processed, source, binning)? else {
        return prepare_cell(processed, source, binning);
    };
    let dir = cell_dir(processed, source);
    let curve = curve_from_table(&read_csv(&dir.join("references.csv"), &REFERENCES_SCHEMA)?)
        .with_context(|| format!("{}: malformed references table", dir.display()))?;
    let usage = UsageTable::from_frame(&read_csv(&dir.join("usage.csv"), &USAGE_SCHEMA)?)
        .with_context(|| format!("{}: malformed usage table", dir.display()))?;
    let windows = WindowTable::from_frame(&read_csv(&dir.join("windows.csv"), &WINDOW_SCHEMA)?)
        .with_context(|| format!("{}: malformed windows table", dir.display()))?;
    Ok(PreparedCell {
        summary: manifest.summary,
        curve,
        usage,
        windows,
    })
}

/// Prepares (or reads from cache) several cells in parallel, in the given order.
pub fn load_all(
    processed: &Path,
    sources: &[PathBuf],
    binning: Binning,
) -> Result<Vec<PreparedCell>> {
    sources
        .par_iter()
        .map(|source| load_prepared(processed, source, binning))
        .collect()
}

fn min_max(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    })
}
