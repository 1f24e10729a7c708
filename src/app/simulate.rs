//! `v2g simulate`: a year of one car under several policies.

use std::path::Path;
use std::time::Instant;

use anyhow::Result;
use serde::Serialize;

use crate::checkpoint::load_model;
use crate::config::read_toml;
use crate::data::tables::write_csv;
use crate::plot::{self, YearSeries};
use crate::simulate::profile::Profile;
use crate::simulate::summary::{PolicyYear, annual, days_table, months_table};
use crate::simulate::year::{Day, Policy, Span, simulate};

/// The `--json` document.
#[derive(Serialize)]
struct Report<'a> {
    year: i32,
    days: usize,
    seconds: f64,
    policies: &'a [PolicyYear],
    warnings: Vec<String>,
}

fn cumulative(days: &[Day]) -> Vec<f64> {
    days.iter()
        .scan(0.0, |sum, d| {
            *sum += d.net_cost_eur;
            Some(*sum)
        })
        .collect()
}

pub fn run(
    checkpoint: &Path,
    profile_path: &Path,
    year: i32,
    days: Option<usize>,
    policies: &[String],
    out: &Path,
    json: bool,
) -> Result<()> {
    if days == Some(0) {
        return Err(crate::config::ConfigError::Invalid {
            path: "--days".into(),
            key: "days".to_string(),
            value: "0".to_string(),
            fix: "simulate at least one day".to_string(),
        }
        .into());
    }
    let profile: Profile = read_toml(profile_path)?;
    let profile = profile.check(profile_path)?;
    let policies: Vec<Policy> = if policies.is_empty() {
        let mut p = vec![Policy::Uncontrolled, Policy::Smart];
        p.extend(profile.file.rho.iter().map(|&r| Policy::V2g(r)));
        p.push(Policy::PriceOnly);
        p
    } else {
        policies
            .iter()
            .flat_map(|s| s.split(','))
            .map(Policy::parse)
            .collect::<Result<_, _>>()?
    };
    let (model, device) = load_model(checkpoint)?;
    let days_in_year = chrono::NaiveDate::from_ymd_opt(year, 12, 31)
        .map(|d| chrono::Datelike::ordinal(&d) as usize)
        .unwrap_or(365)
        .min(days.unwrap_or(usize::MAX));
    let bar = super::progress::bar(
        days_in_year * policies.len(),
        "{bar:30} {pos}/{len} days [{elapsed_precise}<{eta_precise}]",
        !json,
    );
    let clock = Instant::now();
    let results = simulate(
        &model,
        &device,
        &profile,
        profile_path,
        Span { year, days },
        &policies,
        &|| bar.inc(1),
    );
    let seconds = clock.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let days: Vec<Vec<Day>> = results?;
    let table = annual(&days, profile.file.state_of_health);

    let mut notes = Vec::new();
    if let Some(file) = &profile.file.temperature.file {
        notes.push(format!(
            "temperatures: {} stands in for {year} by day of year and hour (clock UTC{:+})",
            file.display(),
            profile.file.utc_offset_h
        ));
    }
    // One line per kind of warning (the condition named before " = "), with its count.
    let mut kinds: Vec<(String, usize, String)> = Vec::new();
    for w in days.iter().flatten().flat_map(|d| &d.warnings) {
        let kind = w.split(" = ").next().unwrap_or(w).to_string();
        match kinds.iter_mut().find(|(k, _, _)| *k == kind) {
            Some((_, n, _)) => *n += 1,
            None => kinds.push((kind, 1, w.clone())),
        }
    }
    let mut warnings = notes;
    warnings.extend(kinds.into_iter().map(|(_, n, first)| {
        format!("{n} session-days with a condition outside the training range, first: {first}")
    }));

    std::fs::create_dir_all(out)?;
    let mut frame = days_table(&days)?;
    write_csv(&out.join("days.csv"), &mut frame)?;
    write_csv(&out.join("months.csv"), &mut months_table(&frame)?)?;
    let series = |f: fn(&[Day]) -> Vec<f64>| -> Vec<YearSeries> {
        days.iter()
            .filter_map(|d| {
                Some(YearSeries {
                    label: d.first()?.policy.clone(),
                    values: f(d),
                })
            })
            .collect()
    };
    plot::year_lines(
        &out.join("year-cost.png"),
        &format!("{year}: cumulative net charging cost (simulated cell model)"),
        "net cost so far (€, − = earned)",
        &series(cumulative),
    )?;
    plot::year_lines(
        &out.join("year-health.png"),
        &format!("{year}: state of health (simulated cell model)"),
        "capacity / nominal capacity",
        &series(|d| d.iter().map(|d| d.state_of_health).collect()),
    )?;
    if json {
        let report = Report {
            year,
            days: days_in_year,
            seconds,
            policies: &table,
            warnings,
        };
        println!("{}", serde_json::to_string(&report)?);
        return Ok(());
    }
    for w in &warnings {
        eprintln!("note: {w}");
    }
    println!(
        "{year}, {days_in_year} days, {} policies in {seconds:.1} s (wear from a model trained on simulated cells)",
        policies.len()
    );
    println!(
        "{:<14} {:>10} {:>10} {:>9} {:>9} {:>9} {:>10} {:>10} {:>9} {:>11} {:>10} {:>10}",
        "policy",
        "net €",
        "revenue €",
        "wear €",
        "idle €",
        "sched. €",
        "unplug. €",
        "cycling €",
        "lost %",
        "through kWh",
        "flagged d",
        "vs unc. €"
    );
    for p in &table {
        println!(
            "{:<14} {:>10.2} {:>10.2} {:>9.2} {:>9.2} {:>9.2} {:>10.2} {:>10.2} {:>9.3} {:>11.0} {:>10} {:>10}",
            p.name,
            p.net_cost_eur,
            p.v2g_revenue_eur,
            p.wear_eur,
            p.idle_degradation_eur,
            p.schedule_wear_eur,
            p.unplugged_wear_eur,
            p.cycling_wear_eur,
            p.capacity_lost_pct,
            p.throughput_kwh,
            p.infeasible_days,
            p.vs_uncontrolled_eur
                .map_or("—".to_string(), |v| format!("{v:.2}"))
        );
    }
    println!(
        "days.csv, months.csv, year-cost.png, year-health.png in {}",
        out.display()
    );
    Ok(())
}
