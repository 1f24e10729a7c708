//! `v2g rates`: what a checkpoint believes: r, r_cal and r_cyc over C-rates from −1.5 to 1.5
//! at one cell state, the cycling fade per equivalent full cycle, the depth fade of a day's
//! swing (for a model with a depth term), the power laws of its state scales in age and
//! throughput, and a plot of r at three ages.

use std::path::Path;

use anyhow::Result;
use serde::Serialize;

use crate::checkpoint::Checkpoint;
use crate::model::evaluator::{CellState, RateEvaluator, RateParts};
use crate::model::power_laws::PowerLaws;
use crate::model::rate_query::RateQuery;
use crate::plot::{self, RateCurve};
use crate::{device, report};

#[derive(Debug, Clone, Serialize)]
struct Row {
    c_rate: f64,
    #[serde(flatten)]
    parts: RateParts,
    rate_per_h: f64,
    /// Cycling fade per equivalent full cycle at this rate, 2·r_cyc/|c| (one EFC takes
    /// 2/|c| hours); none at rest.
    cycling_per_efc: Option<f64>,
}

/// The window fade of a 24-h window with one cycle down by `depth` and back.
#[derive(Debug, Clone, Serialize)]
struct DepthRow {
    depth: f64,
    /// Fraction of Q₀.
    depth_fade: f64,
    /// The same per equivalent full cycle of one cycle of that depth (down and back: `depth`
    /// EFC).
    depth_fade_per_efc: f64,
}

/// Depths of the depth table.
const DEPTHS: [f64; 8] = [0.05, 0.1, 0.2, 0.3, 0.4, 0.6, 0.8, 1.0];

/// C-rates −1.5, −1.4, …, 1.5.
fn c_grid() -> Vec<f64> {
    (-15..=15).map(|i| i as f64 / 10.0).collect()
}

pub fn run(checkpoint: &Path, query: &RateQuery, out: &Path, json: bool) -> Result<()> {
    let checkpoint = Checkpoint::load(checkpoint, &device::cpu())?;
    let model = RateEvaluator::new(&checkpoint.model)?;
    let norm = &model.norm;
    let (state, soc) = query.resolve(norm, &|key| {
        let flag = key.replace('_', "-");
        (format!("--{flag}"), flag)
    })?;
    let efc = state.efc;
    let rows: Vec<Row> = c_grid()
        .into_iter()
        .map(|c| {
            let parts = model.parts(&state, soc, c);
            Row {
                c_rate: c,
                parts,
                rate_per_h: parts.total_per_h(),
                cycling_per_efc: (c != 0.0).then(|| 2.0 * parts.cycling_per_h / c.abs()),
            }
        })
        .collect();
    let depths: Vec<DepthRow> = DEPTHS
        .iter()
        .filter_map(|&depth| {
            // One cycle down by `depth` and back up: 2·depth moved.
            let fade = model.window_fade(&state, depth, 2.0 * depth)?;
            Some(DepthRow {
                depth,
                depth_fade: fade,
                depth_fade_per_efc: fade / depth,
            })
        })
        .collect();

    // Three ages: the training range's ends and the requested one, with the throughput
    // scaled in proportion to age (the same use per day).
    let mut ages = vec![
        norm.age_days.min.max(0.0),
        query.age_days,
        norm.age_days.max,
    ];
    ages.sort_by(f64::total_cmp);
    ages.dedup_by(|a, b| (*a - *b).abs() < 0.5);
    let curves: Vec<RateCurve> = ages
        .iter()
        .map(|&age| {
            let scaled_efc = if query.age_days > 0.0 {
                efc * age / query.age_days
            } else {
                efc + age * norm.efc.map_or(0.0, |e| e.max / norm.age_days.max.max(1.0))
            };
            let s = CellState {
                age_days: age,
                efc: scaled_efc,
                ..state
            };
            let label = if norm.efc.is_some() {
                format!("age {age:.0} d, {scaled_efc:.0} EFC")
            } else {
                format!("age {age:.0} d")
            };
            RateCurve {
                label,
                c_rate: c_grid(),
                rate_per_h: c_grid()
                    .iter()
                    .map(|&c| model.parts(&s, soc, c).total_per_h())
                    .collect(),
            }
        })
        .collect();
    std::fs::create_dir_all(out)?;
    let png = out.join("rates.png");
    plot::rates(
        &png,
        &format!(
            "Fade rate at {:.1} °C, soc {soc:.2} ({})",
            query.celsius,
            checkpoint.dir.display()
        ),
        &curves,
    )?;
    let laws = PowerLaws::of(&model);
    let warnings: Vec<String> = crate::schedule::range::state_warnings(norm, &laws, &state);
    // What a session of this battery that gives no soh is priced with.
    let soh_estimate = norm.training_use.map(|u| u.estimate(&model, &state));
    if json {
        #[derive(Serialize)]
        struct Report<'a> {
            age_days: f64,
            efc: Option<f64>,
            celsius: f64,
            soc: Option<f64>,
            /// The mean temperature lived at (null: a model without the history input).
            history_temperature_c: Option<f64>,
            /// Whether it was given (`--history-celsius`) or estimated from the training
            /// cells' history at `celsius`.
            history_temperature_given: bool,
            rows: &'a [Row],
            /// Empty for a model without a depth term.
            depths: &'a [DepthRow],
            /// c₀ of the cycling floor, 1/h (null: a model without one).
            floor_c_rate: Option<f64>,
            power_laws: PowerLaws,
            /// The state of health the model estimates at this age and throughput (null: a
            /// checkpoint that cannot estimate it).
            soh_estimate: Option<f64>,
            warnings: &'a [String],
        }
        let report = Report {
            age_days: query.age_days,
            efc: norm.efc.is_some().then_some(efc),
            celsius: query.celsius,
            soc: norm.soc.is_some().then_some(soc),
            history_temperature_c: state.history_temperature_c,
            history_temperature_given: query.history_celsius.is_some(),
            rows: &rows,
            depths: &depths,
            floor_c_rate: norm.c_floor_per_h,
            power_laws: laws,
            soh_estimate,
            warnings: &warnings,
        };
        println!("{}", serde_json::to_string(&report)?);
    } else {
        for w in &warnings {
            eprintln!("warning: {w}");
        }
        let body: Vec<Vec<String>> = rows
            .iter()
            .map(|r| {
                vec![
                    format!("{:+.1}", r.c_rate),
                    format!("{:.4e}", r.rate_per_h),
                    format!("{:.4e}", r.parts.calendar_per_h),
                    format!("{:.4e}", r.parts.cycling_per_h),
                    r.cycling_per_efc
                        .map_or_else(|| "—".to_string(), |v| format!("{v:.4e}")),
                ]
            })
            .collect();
        println!(
            "{}",
            report::table(
                &["C-rate /h", "r /h", "r_cal /h", "r_cyc /h", "r_cyc per EFC"],
                &body
            )
        );
        if let Some(line) = super::schedule::history_line(
            state.history_temperature_c,
            query.history_celsius.is_some(),
        ) {
            println!("{line}");
        }
        if let Some(c0) = norm.c_floor_per_h {
            let share = 100.0 * crate::model::normalization::FLOOR_THROUGHPUT_SHARE;
            println!(
                "cycling floor: below {c0:.3} /h (slower than that the training cells moved {share} % of their charge) the wear per charge stays near that at {c0:.3} /h"
            );
        }
        if let (Some(p), Some(q)) = (laws.calendar_age_exponent, laws.calendar_per_kelvin) {
            let (soc, per_soc) = laws
                .calendar_soc_exponent
                .map_or_else(Default::default, |k| {
                    (
                        format!(" · e^({k:.3}·soc)"),
                        format!(", ×{:.2} per 0.1 of soc", (0.1 * k).exp()),
                    )
                });
            let (history, per_history) =
                laws.calendar_history_per_kelvin
                    .map_or_else(Default::default, |h| {
                        (
                            format!(" · e^({h:.4}·T_history)"),
                            format!(", ×{:.2} per 10 K lived warmer", (10.0 * h).exp()),
                        )
                    });
            println!(
                "calendar part ∝ (1 + age)^{p:.3} · e^({q:.4}·T){history}{soc}: ×{:.2} per 10 K{per_history}{per_soc}",
                (10.0 * q).exp()
            );
        }
        if let Some(p) = laws.cycling_efc_exponent {
            let temperature = laws.cycling_per_kelvin.map_or_else(String::new, |c| {
                format!(" · e^({c:.4}·T), ×{:.2} per 10 K", (10.0 * c).exp())
            });
            println!("cycling part ∝ (1 + efc)^{p:.3}{temperature} at a given C-rate");
        }
        if let Some(h) = soh_estimate {
            println!(
                "state of health of this battery, as a session without soh is priced: {h:.4} (the model's fade so far at this age and efc, used as its training cells were)"
            );
        }
        if !depths.is_empty() {
            let body: Vec<Vec<String>> = depths
                .iter()
                .map(|d| {
                    vec![
                        format!("{:.2}", d.depth),
                        format!("{:.4e}", d.depth_fade),
                        format!("{:.4e}", d.depth_fade_per_efc),
                    ]
                })
                .collect();
            println!(
                "\n{}",
                report::table(&["depth /day", "depth fade", "depth fade per EFC"], &body)
            );
        }
        println!("{} written", png.display());
    }
    Ok(())
}
