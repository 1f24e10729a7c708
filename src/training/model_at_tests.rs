//! What a trained model predicts for a table of the cell's ageing tests, beside what the tests
//! measured (`v2g storage-law --checkpoint`, `v2g cycle-law --checkpoint`, and
//! `Model.storage_tests` / `Model.cycle_tests` in Python): each level at its last check, the
//! model's loss from [`crate::model::test_replay`] over the tests' loss.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::cycle_law::CycleFit;
use super::storage_law::StorageFit;
use crate::model::evaluator::RateEvaluator;
use crate::model::power_laws::PowerLaws;
use crate::model::test_replay::{cycling_loss, storage_loss};

/// The highest C-rate a replay of cycle tests accepts, per h.
pub const MAX_C_RATE: f64 = 5.0;
/// The cell temperatures a replay accepts, °C.
const CELSIUS: std::ops::RangeInclusive<f64> = -40.0..=80.0;

#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    #[error(
        "{}: no celsius column: give the tests' temperature (celsius; --celsius), e.g. 25",
        tests.display()
    )]
    NoTemperature { tests: PathBuf },
    #[error(
        "{}: celsius (--celsius) = {celsius}: the table gives each check's temperature (its celsius column): drop it",
        tests.display()
    )]
    TwoTemperatures { tests: PathBuf, celsius: f64 },
    #[error("celsius (--celsius) = {0}: a cell temperature in °C, -40 to 80")]
    Temperature(f64),
    #[error(
        "c_rate (--c-rate) = {0}: the C-rate the tests charged and discharged at, per h, above 0 and at most {MAX_C_RATE}, e.g. 0.5"
    )]
    CRate(f64),
}

/// What a model predicts for a table, beside what it measured.
#[derive(Debug, Clone, Serialize)]
pub struct ModelAtTests {
    pub checkpoint: String,
    /// The C-rate the cycle tests ran at (none for storage tests).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub c_rate: Option<f64>,
    /// One per fitted law (test temperature).
    pub laws: Vec<ModelAtLaw>,
    /// The model's laws in raw units (`v2g rates`' `power_laws`).
    pub power_laws: PowerLaws,
}

#[derive(Debug, Clone, Serialize)]
pub struct ModelAtLaw {
    pub celsius: f64,
    pub levels: Vec<ModelAtLevel>,
}

/// One level at its last check.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ModelAtLevel {
    pub level: f64,
    pub clock: f64,
    pub tests_loss: f64,
    pub model_loss: f64,
    /// model_loss ÷ tests_loss.
    pub ratio: f64,
}

impl ModelAtLevel {
    fn new(level: f64, clock: f64, tests_loss: f64, model_loss: f64) -> Self {
        Self {
            level,
            clock,
            tests_loss,
            model_loss,
            ratio: model_loss / tests_loss,
        }
    }
}

impl ModelAtTests {
    /// The storage tests `fit` (of the table `tests`) replayed through `model`'s calendar part;
    /// `celsius` for a table without temperatures.
    pub fn storage(
        checkpoint: &Path,
        model: &RateEvaluator,
        tests: &Path,
        fit: &StorageFit,
        celsius: Option<f64>,
    ) -> Result<Self, ReplayError> {
        let laws = fit
            .laws
            .iter()
            .map(|law| {
                let celsius = temperature(tests, law.celsius, celsius)?;
                let levels = law
                    .levels
                    .iter()
                    .map(|l| {
                        let loss = storage_loss(model, celsius, l.soc, l.last_days);
                        ModelAtLevel::new(l.soc, l.last_days, l.last_loss, loss)
                    })
                    .collect();
                Ok(ModelAtLaw { celsius, levels })
            })
            .collect::<Result<_, ReplayError>>()?;
        Ok(Self::of(checkpoint, model, None, laws))
    }

    /// The cycle tests `fit` (of the table `tests`, run at `c_rate`) replayed through
    /// `model`'s cycling part; `celsius` for a table without temperatures.
    pub fn cycling(
        checkpoint: &Path,
        model: &RateEvaluator,
        tests: &Path,
        fit: &CycleFit,
        c_rate: f64,
        celsius: Option<f64>,
    ) -> Result<Self, ReplayError> {
        if !(c_rate.is_finite() && c_rate > 0.0 && c_rate <= MAX_C_RATE) {
            return Err(ReplayError::CRate(c_rate));
        }
        let laws = fit
            .laws
            .iter()
            .map(|law| {
                let celsius = temperature(tests, law.celsius, celsius)?;
                let levels = law
                    .levels
                    .iter()
                    .map(|l| {
                        let loss = cycling_loss(model, celsius, l.depth, c_rate, l.last_efc);
                        ModelAtLevel::new(l.depth, l.last_efc, l.last_loss, loss)
                    })
                    .collect();
                Ok(ModelAtLaw { celsius, levels })
            })
            .collect::<Result<_, ReplayError>>()?;
        Ok(Self::of(checkpoint, model, Some(c_rate), laws))
    }

    fn of(
        checkpoint: &Path,
        model: &RateEvaluator,
        c_rate: Option<f64>,
        laws: Vec<ModelAtLaw>,
    ) -> Self {
        Self {
            checkpoint: checkpoint.display().to_string(),
            c_rate,
            laws,
            power_laws: PowerLaws::of(model),
        }
    }
}

/// The temperature a law's tests are replayed at: the table's, or the one given for a table
/// without one.
fn temperature(tests: &Path, table: Option<f64>, given: Option<f64>) -> Result<f64, ReplayError> {
    match (table, given) {
        (Some(t), None) => Ok(t),
        (None, Some(t)) if t.is_finite() && CELSIUS.contains(&t) => Ok(t),
        (None, Some(t)) => Err(ReplayError::Temperature(t)),
        (Some(_), Some(celsius)) => Err(ReplayError::TwoTemperatures {
            tests: tests.to_path_buf(),
            celsius,
        }),
        (None, None) => Err(ReplayError::NoTemperature {
            tests: tests.to_path_buf(),
        }),
    }
}
