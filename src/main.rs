use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use clap::{Parser, Subcommand};

use v2g::app;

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
    /// Train the fade-rate model (calendar ageing + cycling PICNN) and its baselines; write a checkpoint.
    Train {
        #[arg(long, default_value = "configs/picnn.toml")]
        config: PathBuf,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Score a checkpoint: capacity curves rebuilt from usage vs measured, R², RMSE, MAE.
    Eval {
        #[arg(long, default_value = "checkpoints/picnn")]
        checkpoint: PathBuf,
        /// Cell files to score (default: the checkpoint's validation and real-data cells).
        #[arg(long, num_args = 1..)]
        cells: Vec<PathBuf>,
        /// Folder for the capacity plots (default: the checkpoint folder).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print exactly one JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Optimal charging profile of one session (projected Newton or gradient descent on J).
    Schedule {
        #[arg(long, default_value = "checkpoints/picnn")]
        checkpoint: PathBuf,
        #[arg(long, default_value = "configs/session.toml")]
        session: PathBuf,
        /// User preference ρ ∈ [0, 1], overriding the session file's.
        #[arg(long)]
        rho: Option<f64>,
        /// pgd (projected descent, see --algorithm), conic (exact cone program with dual
        /// bound) or both.
        #[arg(long, value_enum, default_value = "pgd")]
        method: v2g::schedule::certify::Method,
        /// newton (fast: projected Newton on J in f64) or fista (the reference path: burn
        /// autodiff gradients, accelerated projected gradient).
        #[arg(long, value_enum, default_value = "newton")]
        algorithm: v2g::schedule::Algorithm,
        /// Output folder for schedule.csv, schedule.png, energy.png.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Print exactly one JSON object on stdout.
        #[arg(long)]
        json: bool,
        /// Fail (exit 2) when a session condition lies outside the model's training range.
        #[arg(long)]
        strict: bool,
    },
    /// The ρ trade-off curve: one optimal schedule per ρ from 0 to 1, plus references.
    Tradeoff {
        #[arg(long, default_value = "checkpoints/picnn")]
        checkpoint: PathBuf,
        #[arg(long, default_value = "configs/session.toml")]
        session: PathBuf,
        /// Number of ρ values, evenly spaced over [0, 1].
        #[arg(long, default_value_t = 11)]
        points: usize,
        /// newton (fast: projected Newton on J in f64) or fista (the reference path: burn
        /// autodiff gradients, accelerated projected gradient).
        #[arg(long, value_enum, default_value = "newton")]
        algorithm: v2g::schedule::Algorithm,
        /// Output folder for tradeoff.csv and tradeoff.png.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Print exactly one JSON object on stdout.
        #[arg(long)]
        json: bool,
        /// Fail (exit 2) when a session condition lies outside the model's training range.
        #[arg(long)]
        strict: bool,
    },
    /// What a checkpoint believes: r, r_cal and r_cyc over C-rates from −1.5 to 1.5, and a plot.
    Rates {
        #[arg(long, default_value = "checkpoints/picnn")]
        checkpoint: PathBuf,
        /// Battery age, days since its first capacity check.
        #[arg(long)]
        age_days: f64,
        /// Equivalent full cycles done (required when the checkpoint uses throughput).
        #[arg(long)]
        efc: Option<f64>,
        /// Cell temperature, °C.
        #[arg(long)]
        celsius: f64,
        /// State of charge for the calendar part (checkpoints with a soc input; default 0.5).
        #[arg(long)]
        soc: Option<f64>,
        /// Mean temperature the cell has lived at, °C (checkpoints with the history input;
        /// default: --celsius).
        #[arg(long)]
        history_celsius: Option<f64>,
        /// Folder for rates.png.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Print exactly one JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Write a checkpoint's PICNN (weights, activations, normalisation, units) as JSON.
    Export {
        #[arg(long, default_value = "checkpoints/picnn")]
        checkpoint: PathBuf,
        #[arg(long, default_value = "weights.json")]
        out: PathBuf,
    },
    /// A year of V2G for one car: every day scheduled under each policy, the battery ageing
    /// day by day.
    Simulate {
        #[arg(long, default_value = "checkpoints/picnn")]
        checkpoint: PathBuf,
        /// Driver profile: the car, plug-in times, driving, target, tariff, temperature.
        #[arg(long, default_value = "configs/commuter.toml")]
        profile: PathBuf,
        /// Calendar year of the prices (the shipped file covers 2015–2024 in full).
        #[arg(long, default_value_t = 2024)]
        year: i32,
        /// Only the first N days of the year.
        #[arg(long)]
        days: Option<usize>,
        /// Policies, comma-separated: uncontrolled, smart, v2g:ρ, price-only (default:
        /// uncontrolled, smart, v2g:ρ for each of the profile's ρ, price-only).
        #[arg(long, value_delimiter = ',')]
        policies: Vec<String>,
        /// Output folder for days.csv, months.csv, year-cost.png, year-health.png.
        #[arg(long, default_value = "out/year")]
        out: PathBuf,
        /// Print exactly one JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// The calendar part's growth with the state of charge from a cell's storage tests: the
    /// value of `[model] calendar_soc_exponent`.
    StorageLaw {
        /// CSV, one row per capacity check: soc, days, relative_capacity (÷ the cell's first
        /// check) and optionally celsius (each temperature is fitted apart).
        #[arg(long)]
        tests: PathBuf,
        /// Also replay the tests through this checkpoint's calendar part and print its loss
        /// beside the tests' at each state of charge's last check.
        #[arg(long)]
        checkpoint: Option<PathBuf>,
        /// The tests' temperature, °C, for a table without a celsius column (with --checkpoint).
        #[arg(long, requires = "checkpoint")]
        celsius: Option<f64>,
        /// Print exactly one JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// The window term's depth law and the cycling part's throughput law from a cell's
    /// cycle-ageing tests: the values of `[model] depth_law`'s exponent and
    /// `[model] efc_exponent`.
    CycleLaw {
        /// CSV, one row per capacity check: depth (of discharge, per unit), efc (equivalent
        /// full cycles), relative_capacity (÷ the cell's first check) and optionally celsius
        /// (each temperature is fitted apart) and calendar_loss (a stored control's loss on
        /// the check's day, taken off each check's loss).
        #[arg(long)]
        tests: PathBuf,
        /// Also replay the tests through this checkpoint's cycling part and print its loss
        /// beside the tests' at each depth's last check (needs --c-rate).
        #[arg(long, requires = "c_rate")]
        checkpoint: Option<PathBuf>,
        /// The C-rate the tests charged and discharged at, per h (with --checkpoint).
        #[arg(long, requires = "checkpoint")]
        c_rate: Option<f64>,
        /// The tests' temperature, °C, for a table without a celsius column (with --checkpoint).
        #[arg(long, requires = "checkpoint")]
        celsius: Option<f64>,
        /// Print exactly one JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Whether the cycling wear per charge moved grows with the C-rate, from a cell's cycle
    /// tests over C-rates at one depth: the value of `[model] flat_rate_law`.
    RateLaw {
        /// CSV, one row per capacity check: c_rate (per h), efc (equivalent full cycles),
        /// relative_capacity (÷ the cell's first check) and optionally celsius (each
        /// temperature is fitted apart) and calendar_loss (a stored control's loss on the
        /// check's day, taken off each check's loss).
        #[arg(long)]
        tests: PathBuf,
        /// Print exactly one JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Schedule many EV sessions (one per row of a CSV) in parallel.
    Fleet {
        #[arg(long, default_value = "checkpoints/picnn")]
        checkpoint: PathBuf,
        /// One row per EV: id, start (or arrival, departure), horizon_h, e0, e_des, capacity_kwh, p_max_kw, rho, age_days, efc, eta (average losses) or eta_charge and eta_discharge (split losses); empty cells take the base session's values.
        ///
        /// Each row gets a status: ok, "not converged" (scheduled; the solver stopped early), infeasible (the reachable range is given), invalid (a bad or missing value) or error (a solver or model failure). Exit code 0 when at least one row was scheduled, 2 when none was (the statuses are still written).
        #[arg(long)]
        sessions: PathBuf,
        /// Base session: defaults and the shared tariff and temperature sources.
        #[arg(long, default_value = "configs/session.toml")]
        session: PathBuf,
        /// Per-EV results; the profiles go to <name>-profiles.csv beside it.
        #[arg(long, default_value = "out/fleet-results.csv")]
        out: PathBuf,
        /// newton (fast: projected Newton on J in f64) or fista (the reference path: burn
        /// autodiff gradients, accelerated projected gradient).
        #[arg(long, value_enum, default_value = "newton")]
        algorithm: v2g::schedule::Algorithm,
        /// Print exactly one JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::from(if v2g::is_input_error(&err) { 2 } else { 1 })
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Prepare { config, force } => app::prepare::run(&config, force),
        Command::Train { config, quiet } => app::train::run(&config, quiet),
        Command::Schedule {
            checkpoint,
            session,
            rho,
            method,
            algorithm,
            out,
            json,
            strict,
        } => app::schedule::run(
            &checkpoint,
            &session,
            rho,
            (method, algorithm),
            &out,
            json,
            strict,
        ),
        Command::Tradeoff {
            checkpoint,
            session,
            points,
            algorithm,
            out,
            json,
            strict,
        } => app::tradeoff::run(&checkpoint, &session, points, algorithm, &out, json, strict),
        Command::Rates {
            checkpoint,
            age_days,
            efc,
            celsius,
            soc,
            history_celsius,
            out,
            json,
        } => app::rates::run(
            &checkpoint,
            &v2g::model::rate_query::RateQuery {
                age_days,
                efc,
                celsius,
                soc,
                history_celsius,
            },
            &out,
            json,
        ),
        Command::Export { checkpoint, out } => app::export::run(&checkpoint, &out),
        Command::Simulate {
            checkpoint,
            profile,
            year,
            days,
            policies,
            out,
            json,
        } => app::simulate::run(&checkpoint, &profile, year, days, &policies, &out, json),
        Command::Fleet {
            checkpoint,
            sessions,
            session,
            out,
            algorithm,
            json,
        } => app::fleet::run(&checkpoint, &sessions, &session, algorithm, &out, json),
        Command::StorageLaw {
            tests,
            checkpoint,
            celsius,
            json,
        } => {
            let replay = checkpoint
                .as_deref()
                .map(|checkpoint| app::ageing_table::Replay {
                    checkpoint,
                    celsius,
                });
            app::storage_law::run(&tests, json, replay)
        }
        Command::CycleLaw {
            tests,
            checkpoint,
            c_rate,
            celsius,
            json,
        } => {
            let replay = checkpoint
                .as_deref()
                .zip(c_rate)
                .map(|(checkpoint, c_rate)| {
                    (
                        app::ageing_table::Replay {
                            checkpoint,
                            celsius,
                        },
                        c_rate,
                    )
                });
            app::cycle_law::run(&tests, json, replay)
        }
        Command::RateLaw { tests, json } => app::rate_law::run(&tests, json),
        Command::Eval {
            checkpoint,
            cells,
            out,
            json,
        } => app::evaluate::run(&checkpoint, &cells, out.as_deref(), json),
    }
}
