//! `v2g prepare`.

use std::path::Path;

use anyhow::Result;

use crate::config::TrainConfig;
use crate::data::PreparedCell;
use crate::data::prepare;
use crate::report;

/// Per-cell summary table.
pub fn summary_table(cells: &[PreparedCell]) -> String {
    let rows: Vec<Vec<String>> = cells
        .iter()
        .map(|c| {
            let s = &c.summary;
            vec![
                s.name.clone(),
                if s.simulated { "simulated" } else { "measured" }.to_string(),
                s.steps.to_string(),
                s.references.to_string(),
                format!("{:.4}", s.q0_ah),
                format!("{:.4}", s.last_ah),
                format!("{:.1}..{:.1}", s.temperature_min_c, s.temperature_max_c),
                format!("{:+.2}..{:+.2}", s.c_rate_min, s.c_rate_max),
                format!("{:.0}", s.hours),
                s.usage_rows.to_string(),
            ]
        })
        .collect();
    report::table(
        &[
            "cell",
            "data",
            "steps",
            "refs",
            "Q0 Ah",
            "last Ah",
            "temp °C",
            "C-rate 1/h",
            "hours",
            "rows",
        ],
        &rows,
    )
}

pub fn run(config: &Path, force: bool) -> Result<()> {
    let config = TrainConfig::load(config)?;
    let binning = config.data.binning();
    let processed = &config.data.processed;
    let sources = config.data.all_cells();
    let cells = if force {
        sources
            .iter()
            .map(|s| prepare::prepare_cell(processed, s, binning))
            .collect::<Result<Vec<_>>>()?
    } else {
        prepare::load_all(processed, &sources, binning)?
    };
    println!("{}", summary_table(&cells));
    println!("tables in {}", processed.display());
    Ok(())
}
