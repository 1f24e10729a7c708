//! `v2g schedule`: the optimal charging profile of one session.

use std::path::Path;

use anyhow::Result;
use polars::prelude::*;

use crate::checkpoint::load_model;
use crate::data::tables::write_csv;
use crate::plot;
use crate::schedule::certify::{Method, solve};
use crate::schedule::health::HealthSource;
use crate::schedule::session::Session;
use crate::schedule::{Algorithm, Schedule, Scheduler};

/// Loads a session file, with `rho` overriding its ρ.
pub fn load_session(path: &Path, rho: Option<f64>) -> Result<Session> {
    let session = Session::load(path)?;
    Ok(match rho {
        Some(rho) => session.with_rho(rho)?,
        None => session,
    })
}

fn schedule_table(s: &Schedule) -> PolarsResult<DataFrame> {
    let steps = s.power_kw.len();
    df!(
        "t" => (0..steps as u32).collect::<Vec<_>>(),
        "start_h" => (0..steps).map(|t| t as f64 * s.dt_h).collect::<Vec<_>>(),
        "tariff_eur_per_kwh" => s.tariff_eur_per_kwh.clone(),
        "import_eur_per_kwh" => s.import_eur_per_kwh.clone(),
        "export_eur_per_kwh" => s.export_eur_per_kwh.clone(),
        "temperature_c" => s.temperature_c.clone(),
        "power_kw" => s.power_kw.clone(),
        "charge_kw" => s.charge_kw.clone(),
        "discharge_kw" => s.discharge_kw.clone(),
        "energy_pu" => s.energy_pu[1..].to_vec(),
        "fade" => s.fade.clone(),
        "calendar_fade" => s.calendar_fade.clone(),
    )
}

/// Writes `schedule.csv`, `schedule.png` and `energy.png` into `out`.
pub fn write_outputs(out: &Path, session: &Session, s: &Schedule) -> Result<()> {
    std::fs::create_dir_all(out)?;
    write_csv(&out.join("schedule.csv"), &mut schedule_table(s)?)?;
    let f = &session.file;
    let title = format!(
        "ρ = {:.2}: V2G cost {:.2} €, degradation cost {:.2} €",
        s.rho, s.v2g_cost_eur, s.degradation_cost_eur
    );
    plot::schedule(
        &out.join("schedule.png"),
        &title,
        s.dt_h,
        &s.power_kw,
        &s.tariff_eur_per_kwh,
        f.p_max_kw,
    )?;
    let target = (f.e_min.max(f.e_des - f.eps), f.e_max.min(f.e_des + f.eps));
    plot::energy(
        &out.join("energy.png"),
        &title,
        s.dt_h,
        &s.energy_pu,
        (f.e_min, f.e_max),
        target,
    )
}

/// θ2 split into the calendar ageing of the idle session and the schedule's own wear, and
/// that wear into what its states of charge add to calendar ageing and its cycling.
pub fn wear_line(s: &Schedule) -> String {
    let per_kwh = if s.wear_eur_per_kwh.is_finite() {
        format!(
            "{:.4} €/kWh over {:.1} kWh",
            s.wear_eur_per_kwh, s.throughput_kwh
        )
    } else {
        "no energy throughput".to_string()
    };
    format!(
        "degradation {:.4} € = idle (calendar ageing at zero power) {:.4} € + schedule wear {:.4} € ({per_kwh})\n\
         schedule wear {:.4} € = calendar ageing of its states of charge {:+.4} € + cycling {:.4} €",
        s.degradation_cost_eur,
        s.idle_degradation_eur,
        s.schedule_wear_eur,
        s.schedule_wear_eur,
        s.calendar_degradation_eur - s.idle_degradation_eur,
        s.cycling_degradation_eur
    )
}

/// Prints each warning on stderr, or with `strict` fails on the first.
pub fn warn(warnings: &[String], strict: bool) -> Result<()> {
    if strict && let Some(first) = warnings.first() {
        return Err(crate::schedule::range::OutOfRange(first.clone()).into());
    }
    for w in warnings {
        eprintln!("warning: {w}");
    }
    Ok(())
}

/// The state of health a schedule was priced with, and where it came from.
pub fn health_line(h: f64, source: HealthSource) -> String {
    match source {
        HealthSource::Given => format!("state of health {h:.4} (the session's soh)"),
        HealthSource::Estimated => format!(
            "state of health {h:.4}: estimated by the model for a battery of this age and efc used as its training cells were (soh = the capacity now ÷ when new prices yours)"
        ),
        HealthSource::New => format!(
            "state of health {h}: no soh given and this checkpoint cannot estimate it, priced as a new battery"
        ),
    }
}

/// The history temperature a schedule was priced with, for a model that reads one.
pub fn history_line(history_c: Option<f64>, given: bool) -> Option<String> {
    history_c.map(|t| {
        if given {
            format!("history temperature {t:.1} °C (given)")
        } else {
            format!(
                "history temperature {t:.1} °C: estimated, the training cells' history at this temperature (a battery that has lived warmer ages slower now: its own mean temperature so far, history_temperature_c, prices yours)"
            )
        }
    })
}

/// The costs, the wear split and the final energy of a schedule, however it was found.
fn outcome(s: &Schedule) -> String {
    let history = history_line(s.history_temperature_c, s.history_temperature_given)
        .map_or(String::new(), |line| format!("{line}\n"));
    format!(
        "ρ = {:.3}: V2G cost {:.4} €, degradation cost {:.4} €, objective {:.4} €\n{}\n{}\n{history}final energy {:.4} pu",
        s.rho,
        s.v2g_cost_eur,
        s.degradation_cost_eur,
        s.objective_eur,
        wear_line(s),
        health_line(s.state_of_health, s.state_of_health_source),
        s.energy_pu.last().copied().unwrap_or(f64::NAN),
    )
}

/// [`outcome`] and the solver's account of the solve.
pub fn summary(s: &Schedule) -> String {
    let (name, stationarity, qp) = match s.algorithm {
        Algorithm::Newton => (
            "projected Newton",
            "predicted decrease (€)",
            "Newton-step QPs",
        ),
        Algorithm::Fista => ("FISTA", "gradient-mapping norm", "projections"),
    };
    format!(
        "{}; {name}: {} iterations, converged: {}, {stationarity} {:.2e}, {:.1} ms (gradients {:.1} ms in {}, values {:.1} ms in {}, {qp} {:.1} ms in {}{}{}){}{}",
        outcome(s),
        s.iterations,
        s.converged,
        s.stationarity,
        s.solve_ms,
        s.timings.gradient_ms,
        s.timings.gradients,
        s.timings.value_ms,
        s.timings.values,
        s.timings.projection_ms,
        s.timings.projections,
        if s.timings.on_active_set > 0 {
            format!(
                ", {} of them on the previous step's active set",
                s.timings.on_active_set
            )
        } else {
            String::new()
        },
        if s.timings.certificates > 0 {
            format!(
                ", optimality certificates {:.1} ms in {}",
                s.timings.certificate_ms, s.timings.certificates
            )
        } else {
            String::new()
        },
        if s.timings.inexact_projections > 0 {
            format!(
                "; {} QPs at clarabel's reduced accuracy, constraint violation {:.1e}",
                s.timings.inexact_projections, s.violation
            )
        } else {
            String::new()
        },
        s.stopped_by
            .as_ref()
            .map(|w| format!("\nstopped: {w}"))
            .unwrap_or_default()
    )
}

pub fn run(
    checkpoint: &Path,
    session: &Path,
    rho: Option<f64>,
    (method, algorithm): (Method, Algorithm),
    out: &Path,
    json: bool,
    strict: bool,
) -> Result<()> {
    let (model, device) = load_model(checkpoint)?;
    let path = session.display().to_string();
    let session = load_session(session, rho)?;
    let scheduler = Scheduler::new(&model, device)?.with_algorithm(algorithm);
    let report = solve(&scheduler, &session, &path, method)?;
    warn(&report.schedule.warnings, strict)?;
    write_outputs(out, &session, &report.schedule)?;
    if json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        if method == Method::Conic {
            println!("{}", outcome(&report.schedule));
        } else {
            println!("{}", summary(&report.schedule));
        }
        if let (Some(bound), Some(gap)) = (report.lower_bound_eur, report.gap_rel) {
            println!(
                "cone program: objective {:.6} €, dual bound {:.6} €, relative gap {:.1e}, {:.1} ms",
                report.conic_objective_eur.unwrap_or(f64::NAN),
                bound,
                gap,
                report.conic_solve_ms.unwrap_or(f64::NAN)
            );
        }
        if let Some(diff) = report.pgd_vs_conic_rel {
            println!(
                "PGD vs certified optimum: (J_pgd − J_conic)/max(|J_conic|, ρ|θ1| + (1−ρ)|θ2|) = {diff:.2e}"
            );
        }
        println!(
            "schedule.csv, schedule.png, energy.png in {}",
            out.display()
        );
    }
    Ok(())
}
