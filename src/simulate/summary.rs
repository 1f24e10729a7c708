//! What a year of each policy adds up to: the annual table and the monthly sums.

use polars::prelude::*;
use serde::Serialize;

use super::year::Day;

/// One policy over the year.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PolicyYear {
    pub name: String,
    /// Σ θ1: charging cost net of V2G revenue, €.
    pub net_cost_eur: f64,
    pub v2g_revenue_eur: f64,
    /// Σ θ2 of the sessions and its two parts, €.
    pub wear_eur: f64,
    pub idle_degradation_eur: f64,
    pub schedule_wear_eur: f64,
    /// The driving and unplugged hours' fade priced at γ, €.
    pub unplugged_wear_eur: f64,
    /// The cycling part of all that wear (sessions and driving), €; the rest is calendar
    /// ageing.
    pub cycling_wear_eur: f64,
    /// Capacity lost over the year, % of the nominal capacity (sessions, driving, parking).
    pub capacity_lost_pct: f64,
    pub throughput_kwh: f64,
    /// Days whose target was moved to the closest reachable one.
    pub infeasible_days: usize,
    /// net cost + wear + unplugged wear − the same for `uncontrolled`, € (absent without it).
    pub vs_uncontrolled_eur: Option<f64>,
}

/// The annual totals of each policy's days (`start_soh`: the state of health on 1 January).
pub fn annual(policies: &[Vec<Day>], start_soh: f64) -> Vec<PolicyYear> {
    let mut rows: Vec<PolicyYear> = policies
        .iter()
        .filter_map(|days| {
            let last = days.last()?;
            let sum = |f: fn(&Day) -> f64| days.iter().map(f).sum::<f64>();
            Some(PolicyYear {
                name: last.policy.clone(),
                net_cost_eur: sum(|d| d.net_cost_eur),
                v2g_revenue_eur: sum(|d| d.v2g_revenue_eur),
                wear_eur: sum(|d| d.wear_eur),
                idle_degradation_eur: sum(|d| d.idle_degradation_eur),
                schedule_wear_eur: sum(|d| d.schedule_wear_eur),
                unplugged_wear_eur: sum(|d| d.unplugged_wear_eur),
                cycling_wear_eur: sum(|d| d.cycling_wear_eur),
                capacity_lost_pct: 100.0 * (start_soh - last.state_of_health),
                throughput_kwh: sum(|d| d.throughput_kwh),
                infeasible_days: days.iter().filter(|d| d.flagged.is_some()).count(),
                vs_uncontrolled_eur: None,
            })
        })
        .collect();
    let total = |p: &PolicyYear| p.net_cost_eur + p.wear_eur + p.unplugged_wear_eur;
    if let Some(base) = rows.iter().find(|p| p.name == "uncontrolled").map(total) {
        for p in &mut rows {
            p.vs_uncontrolled_eur = Some(total(p) - base);
        }
    }
    rows
}

/// One row per day and policy.
pub fn days_table(policies: &[Vec<Day>]) -> PolarsResult<DataFrame> {
    let days: Vec<&Day> = policies.iter().flatten().collect();
    let col = |f: fn(&Day) -> f64| days.iter().map(|d| f(d)).collect::<Vec<_>>();
    df!(
        "date" => days.iter().map(|d| d.date.to_string()).collect::<Vec<_>>(),
        "month" => days.iter().map(|d| d.date.format("%Y-%m").to_string()).collect::<Vec<_>>(),
        "policy" => days.iter().map(|d| d.policy.clone()).collect::<Vec<_>>(),
        "plugged_in" => days.iter().map(|d| d.plugged_in).collect::<Vec<_>>(),
        "e0" => col(|d| d.e0),
        "e_final" => col(|d| d.e_final),
        "target" => col(|d| d.target),
        "net_cost_eur" => col(|d| d.net_cost_eur),
        "v2g_revenue_eur" => col(|d| d.v2g_revenue_eur),
        "wear_eur" => col(|d| d.wear_eur),
        "idle_degradation_eur" => col(|d| d.idle_degradation_eur),
        "schedule_wear_eur" => col(|d| d.schedule_wear_eur),
        "unplugged_wear_eur" => col(|d| d.unplugged_wear_eur),
        "cycling_wear_eur" => col(|d| d.cycling_wear_eur),
        "throughput_kwh" => col(|d| d.throughput_kwh),
        "capacity_kwh" => col(|d| d.capacity_kwh),
        "state_of_health" => col(|d| d.state_of_health),
        "efc" => col(|d| d.efc),
        "age_days" => col(|d| d.age_days),
        "flagged" => days.iter().map(|d| d.flagged.clone().unwrap_or_default()).collect::<Vec<_>>(),
        "warnings" => days.iter().map(|d| d.warnings.join("; ")).collect::<Vec<_>>(),
    )
}

/// Monthly sums of the costs and throughput per policy and month (a polars group-by over
/// [`days_table`]), sorted by policy and month.
pub fn months_table(days: &DataFrame) -> PolarsResult<DataFrame> {
    let summed = [
        "net_cost_eur",
        "v2g_revenue_eur",
        "wear_eur",
        "idle_degradation_eur",
        "schedule_wear_eur",
        "unplugged_wear_eur",
        "cycling_wear_eur",
        "throughput_kwh",
    ];
    // The eager aggregation: polars' lazy engine would pull its async runtime into the build.
    #[allow(deprecated)]
    let mut months = days
        .group_by_stable(["policy", "month"])?
        .select(summed)
        .sum()?;
    for name in summed {
        months.rename(&format!("{name}_sum"), name.into())?;
    }
    Ok(months)
}
