//! `v2g eval`: score a checkpoint on cells it never saw.

use std::path::{Path, PathBuf};

use anyhow::Result;

use crate::checkpoint::Checkpoint;
use crate::data::prepare;
use crate::training::report::{Evaluation, evaluate};
use crate::{device, plot, report};

/// The score table: one row per cell, PICNN then baselines, and the convexity check.
pub fn score_table(evaluation: &Evaluation) -> String {
    let b = &evaluation.baselines;
    let rows: Vec<Vec<String>> = evaluation
        .picnn
        .cells
        .iter()
        .zip(&b.mlp.cells)
        .zip(&b.constant.cells)
        .map(|((p, m), c)| {
            vec![
                p.name.clone(),
                if p.simulated { "simulated" } else { "measured" }.to_string(),
                p.n.to_string(),
                format!("{:.4}", p.r2),
                format!("{:.4}", p.rmse_ah),
                format!("{:.4}", p.mae_ah),
                format!("{:.4}", m.r2),
                format!("{:.4}", m.rmse_ah),
                format!("{:.4}", c.r2),
                format!("{:.4}", c.rmse_ah),
            ]
        })
        .collect();
    let c = &evaluation.convexity;
    format!(
        "{}\nmean R²: PICNN {:.4}, MLP {:.4}, constant rate {:.4}\nstructure: min W(z) = {:.3e} (must be ≥ 0); over {} grid points min second difference (r_cyc in C-rate, r_cal in soc) = {:.3e} (must be ≥ -1e-9), min r_cyc = {:.3e} /h (must be ≥ -1e-12): {}",
        report::table(
            &[
                "cell",
                "data",
                "n",
                "PICNN R²",
                "RMSE Ah",
                "MAE Ah",
                "MLP R²",
                "MLP RMSE",
                "const R²",
                "const RMSE"
            ],
            &rows
        ),
        evaluation.picnn.r2_mean,
        b.mlp.r2_mean,
        b.constant.r2_mean,
        c.min_convex_weight,
        c.points,
        c.min_second_difference,
        c.min_cycling_per_h,
        if c.holds() {
            "convex, cycling wear ≥ 0"
        } else {
            "VIOLATED"
        }
    )
}

/// Where the PICNN puts each cell's fade from its first reference to its last, % of Q₀.
fn split_table(evaluation: &Evaluation) -> String {
    let percent = |v: f64| format!("{:.3}", 100.0 * v);
    let rows: Vec<Vec<String>> = evaluation
        .split
        .iter()
        .map(|s| {
            vec![
                s.name.clone(),
                if s.simulated { "simulated" } else { "measured" }.to_string(),
                percent(s.calendar),
                percent(s.cycling),
                percent(s.window),
                percent(s.total()),
                format!("{:.3}", s.calendar_share()),
            ]
        })
        .collect();
    format!(
        "where the PICNN puts each cell's fade, first reference to last (% of Q₀; capacities fix the total, not the split):\n{}",
        report::table(
            &[
                "cell",
                "data",
                "calendar",
                "cycling (rates)",
                "cycling (windows)",
                "total",
                "calendar share"
            ],
            &rows
        )
    )
}

/// `eval --json`: the scores and the reading sensitivity their predicted curves include.
#[derive(serde::Serialize)]
struct EvalOutput<'a> {
    #[serde(flatten)]
    evaluation: &'a Evaluation,
    reading_per_k: f64,
}

pub fn run(checkpoint: &Path, cells: &[PathBuf], out: Option<&Path>, json: bool) -> Result<()> {
    let cpu = device::cpu();
    let checkpoint = Checkpoint::load(checkpoint, &cpu)?;
    let (mlp, baselines) = checkpoint.baselines(&cpu)?;
    let data = &checkpoint.config.data;
    let sources: Vec<PathBuf> = if cells.is_empty() {
        data.validate.iter().chain(&data.real).cloned().collect()
    } else {
        cells.to_vec()
    };
    let prepared = prepare::load_all(&data.processed, &sources, data.binning())?;
    let refs: Vec<_> = prepared.iter().collect();
    let evaluation = evaluate(
        &refs,
        &checkpoint.model,
        &mlp,
        baselines.constant_rate_per_h,
        checkpoint.reading,
        &cpu,
    )?;

    let out = out.unwrap_or(&checkpoint.dir);
    std::fs::create_dir_all(out)?;
    for cell in &evaluation.picnn.cells {
        let title = format!(
            "{}{}: capacity, R² = {:.4}",
            cell.name,
            if cell.simulated {
                " (simulated data)"
            } else {
                " (measured data)"
            },
            cell.r2
        );
        plot::capacity(
            &out.join(format!("capacity-{}.png", cell.name)),
            &title,
            &cell.age_days,
            &cell.measured_ah,
            &cell.predicted_ah,
        )?;
    }
    let reading_per_k = checkpoint.reading.picnn_per_k;
    if json {
        println!(
            "{}",
            serde_json::to_string(&EvalOutput {
                evaluation: &evaluation,
                reading_per_k,
            })?
        );
    } else {
        println!("{}", score_table(&evaluation));
        if reading_per_k > 0.0 {
            println!(
                "predicted readings include the checkpoint's +{:.4} % of Q₀ per K of each reference's temperature above the cell's first",
                100.0 * reading_per_k
            );
        }
        println!("{}", split_table(&evaluation));
        println!("capacity plots in {}", out.display());
    }
    Ok(())
}
