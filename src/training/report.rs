//! The accuracy report of a trained PICNN next to its baselines.

use anyhow::Result;
use burn::tensor::Device;
use serde::{Deserialize, Serialize};

use super::evaluate::{CellScore, ConvexityReport, conditions, mean_r2, score, window_conditions};
use super::fade_split::{FadeSplit, fade_split};
use super::reading::ReadingSensitivity;
use crate::data::PreparedCell;
use crate::model::evaluator::RateEvaluator;
use crate::model::mlp::Mlp;
use crate::model::{FadeModel, FadeNet, RateNet};

/// One model's scores on a list of cells; `r2_mean` is the mean R² over those cells.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelReport {
    pub cells: Vec<CellScore>,
    pub r2_mean: f64,
}

/// The two baselines: an unconstrained MLP of the same size and a constant fade rate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BaselineReports {
    pub mlp: ModelReport,
    pub constant: ModelReport,
}

/// PICNN scores (top level), baselines and the convexity check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    #[serde(flatten)]
    pub picnn: ModelReport,
    pub baselines: BaselineReports,
    pub convexity: ConvexityReport,
    /// Where the PICNN puts each cell's fade (empty in reports written before the split).
    #[serde(default)]
    pub split: Vec<FadeSplit>,
}

/// Per-row rates and per-window depth fades of a cell.
type Fades = (Vec<f64>, Vec<f64>);

fn report(
    cells: &[&PreparedCell],
    fades: impl Fn(&PreparedCell) -> Result<Fades>,
    reading_per_k: f64,
) -> Result<ModelReport> {
    let cells = cells
        .iter()
        .map(|c| {
            let (rates, windows) = fades(c)?;
            score(c, &rates, &windows, reading_per_k)
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(ModelReport {
        r2_mean: mean_r2(&cells),
        cells,
    })
}

fn network<N: RateNet>(
    model: &FadeModel<N>,
    device: &Device,
) -> impl Fn(&PreparedCell) -> Result<Fades> {
    move |cell| {
        Ok((
            model.rates(&conditions(cell), device)?,
            model.window_fades(
                &window_conditions(cell),
                &cell.windows.depth,
                &cell.windows.moved,
                device,
            )?,
        ))
    }
}

/// Scores the PICNN and both baselines on `cells`, each network with its own reading
/// sensitivity (the constant rate without one); the models must live on `device`.
pub fn evaluate(
    cells: &[&PreparedCell],
    picnn: &FadeModel<FadeNet>,
    mlp: &FadeModel<Mlp>,
    constant_rate: f64,
    reading: ReadingSensitivity,
    device: &Device,
) -> Result<Evaluation> {
    let evaluator = RateEvaluator::new(picnn)?;
    Ok(Evaluation {
        picnn: report(cells, network(picnn, device), reading.picnn_per_k)?,
        baselines: BaselineReports {
            mlp: report(cells, network(mlp, device), reading.mlp_per_k)?,
            constant: report(
                cells,
                |c| Ok((vec![constant_rate; c.usage.len()], Vec::new())),
                0.0,
            )?,
        },
        convexity: ConvexityReport::check(&evaluator),
        split: cells.iter().map(|c| fade_split(c, &evaluator)).collect(),
    })
}
