use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use clap::{Parser, Subcommand};

use v2g::config::TrainConfig;
use v2g::data::prepare;
use v2g::report;

/// User-centric V2G scheduling with a partially input-convex neural battery-degradation model.
#[derive(Parser)]
#[command(name = "v2g", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Derive the per-cell tables (steps, reference capacities, usage) from the cell files.
    Prepare {
        /// Training configuration naming the cells.
        #[arg(long, default_value = "configs/picnn.toml")]
        config: PathBuf,
        /// Rebuild the tables even if they are up to date.
        #[arg(long)]
        force: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            let chain: Vec<String> = err.chain().map(ToString::to_string).collect();
            eprintln!("error: {}", dedup_chain(&chain));
            ExitCode::from(if v2g::is_input_error(&err) { 2 } else { 1 })
        }
    }
}

/// Joins an error chain into one line, dropping causes already quoted by their parent.
fn dedup_chain(chain: &[String]) -> String {
    let mut parts: Vec<&str> = Vec::new();
    for message in chain {
        if !parts.last().is_some_and(|p| p.contains(message.as_str())) {
            parts.push(message);
        }
    }
    parts.join(": ")
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Prepare { config, force } => run_prepare(&config, force),
    }
}

fn run_prepare(config: &std::path::Path, force: bool) -> Result<()> {
    let config = TrainConfig::load(config)?;
    let binning = config.data.binning();
    let processed = &config.data.processed;
    let sources = config.data.all_cells();
    if force {
        for source in &sources {
            prepare::prepare_cell(processed, source, binning)?;
        }
    }
    let cells = prepare::load_all(processed, &sources, binning)?;
    let rows: Vec<Vec<String>> = cells
        .iter()
        .map(|c| {
            let s = &c.summary;
            vec![
                s.name.clone(),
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
    println!(
        "{}",
        report::table(
            &[
                "cell",
                "steps",
                "refs",
                "Q0 Ah",
                "last Ah",
                "temp °C",
                "C-rate 1/h",
                "hours",
                "rows"
            ],
            &rows
        )
    );
    println!("tables in {}", processed.display());
    Ok(())
}
