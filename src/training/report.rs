//! The accuracy report of a trained PICNN next to its baselines.

use anyhow::Result;
use burn::tensor::Device;
use serde::{Deserialize, Serialize};

use super::evaluate::{CellScore, ConvexityReport, conditions, mean_r2, score};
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
}

fn report(
    cells: &[&PreparedCell],
    rates: impl Fn(&PreparedCell) -> Result<Vec<f64>>,
) -> Result<ModelReport> {
    let cells = cells
        .iter()
        .map(|c| score(c, &rates(c)?))
        .collect::<Result<Vec<_>>>()?;
    Ok(ModelReport {
        r2_mean: mean_r2(&cells),
        cells,
    })
}

fn network<N: RateNet>(
    model: &FadeModel<N>,
    device: &Device,
) -> impl Fn(&PreparedCell) -> Result<Vec<f64>> {
    move |cell| Ok(model.rates(&conditions(cell), device)?)
}

/// Scores the PICNN and both baselines on `cells`; the models must live on `device`.
pub fn evaluate(
    cells: &[&PreparedCell],
    picnn: &FadeModel<FadeNet>,
    mlp: &FadeModel<Mlp>,
    constant_rate: f64,
    device: &Device,
) -> Result<Evaluation> {
    Ok(Evaluation {
        picnn: report(cells, network(picnn, device))?,
        baselines: BaselineReports {
            mlp: report(cells, network(mlp, device))?,
            constant: report(cells, |c| Ok(vec![constant_rate; c.usage.len()]))?,
        },
        convexity: ConvexityReport::check(&RateEvaluator::new(picnn)?),
    })
}
