//! Laws from the cell's own ageing tests (`[laws]` of the configuration), for training to
//! hold: the storage tests' k and p − 1 ([`super::storage_law`]) as
//! `model.calendar_soc_exponent` and `model.calendar_age_exponent`, the cycle tests' p − 1 and
//! γ ([`super::cycle_law`]) as `model.efc_exponent` and, with `depth` among the inputs,
//! `model.depth_law`. Each is fitted as `v2g storage-law` and
//! `v2g cycle-law` fit it, at full precision. The depth law's κ, which full cycles do not
//! show, is `laws.depth_weight` where given, else fitted so that the window term follows the
//! tests' law over the training cells' windows ([`super::depth_weight`]).
//!
//! Tests at several temperatures give one law and the rate's growth with temperature: storage
//! tests the calendar rate's ([`StorageAcrossTemperatures`], held as
//! `model.calendar_per_kelvin`), cycle tests the cycling rate's ([`AcrossTemperatures`],
//! `model.cycling_per_kelvin`). Cycle tests over C-rates ([`super::rate_law`]) whose wear per
//! EFC does not grow with the rate at any of their temperatures set `model.flat_rate_law`.
//! Laws the model's structure cannot hold are refused (k ≤ 0, γ < 1 or ≈ 1 with the window
//! term, p > 1, a wear per EFC that grows or falls with the C-rate).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::cycle_law::{AcrossTemperatures, CycleFit, CycleLaw, DepthResponse};
use super::depth_weight::{DepthWeightError, DepthWeightFit, fit_depth_weight};
use super::power_fit::LawFitError;
use super::rate_law::{RateLaw, RateResponse};
use super::storage_law::{StorageAcrossTemperatures, StorageFit, StorageLaw};
use crate::config::{LawsConfig, TrainConfig};
use crate::data::ageing_tests::{
    AgeingTestError, CYCLE_TESTS, RATE_TESTS, STORAGE_TESTS, read_checks,
};
use crate::data::windows::WindowTable;
use crate::model::DepthLaw;

#[derive(Debug, thiserror::Error)]
pub enum CellTestsError {
    #[error("laws.{key}")]
    Read {
        key: &'static str,
        #[source]
        source: AgeingTestError,
    },
    #[error("{} (laws.{key}): cannot fit", path.display())]
    Fit {
        path: PathBuf,
        key: &'static str,
        #[source]
        source: LawFitError,
    },
    #[error("{} (laws.{key}): the tests give no law to hold; add checks", path.display())]
    NoLaw { path: PathBuf, key: &'static str },
    #[error(
        "{} (laws.storage_tests): k = {k:.3} ≤ 0: calendar ageing does not grow with the state of charge in these tests; remove laws.storage_tests and soc from model.inputs",
        path.display()
    )]
    SocLawNotGrowing { path: PathBuf, k: f64 },
    #[error(
        "{} (laws.cycle_tests): γ = {exponent:.3}: the wear per EFC {how} with the depth in these tests, which the window term cannot hold; remove depth from model.inputs and laws.depth_weight (the cycle tests still set model.efc_exponent)",
        path.display()
    )]
    NoDepthLaw {
        path: PathBuf,
        exponent: f64,
        how: &'static str,
    },
    #[error(
        "{} (laws.cycle_tests): p = {p:.3} > 1: the fade accelerates with the cycles, which the throughput law (1 + efc)^(p − 1) with −1 < p − 1 ≤ 0 cannot hold; remove laws.cycle_tests and leave efc_exponent to training",
        path.display()
    )]
    Accelerating { path: PathBuf, p: f64 },
    #[error(
        "{} (laws.rate_tests): the wear per EFC {how} with the C-rate in these tests{at} (∝ C^{exponent:.3}): the model holds a flat rate law only; remove laws.rate_tests{fix}",
        path.display()
    )]
    RateDependent {
        path: PathBuf,
        exponent: f64,
        how: &'static str,
        at: String,
        fix: &'static str,
    },
    #[error("{} (laws.cycle_tests): the depth law's weight", path.display())]
    DepthWeight {
        path: PathBuf,
        #[source]
        source: DepthWeightError,
    },
}

/// A law fitted from a `[laws]` table and held in training (`metrics.json`'s
/// `held_from_tests`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HeldLaw {
    /// The `[model]` key it sets: `calendar_soc_exponent`, `efc_exponent`,
    /// `depth_law.exponent`, … or `flat_rate_law`.
    pub key: String,
    /// The value held; for `flat_rate_law` the tests' m of the wear per EFC ∝ C^m (≈ 0, held
    /// at 0).
    pub value: f64,
    /// The `[laws]` key that names the table, and the table.
    pub source: String,
    pub tests: PathBuf,
    /// What the fit shows that the held value does not carry.
    pub concerns: Vec<String>,
}

/// A configuration with the laws of its `[laws]` tables in `[model]`.
#[derive(Debug, Clone, PartialEq)]
pub struct LawsOfTests {
    /// `[laws]` emptied: the checkpoint stores the values.
    pub config: TrainConfig,
    pub held: Vec<HeldLaw>,
    /// The depth law's κ where it was fitted to the training cells' windows.
    pub depth_weight_fit: Option<DepthWeightFit>,
}

/// The `[laws]` tables read, fitted and checked, before any cell is read: every law to hold
/// but a κ left to the training cells' windows ([`FittedTables::hold`]).
#[derive(Debug, Clone, PartialEq)]
pub struct FittedTables {
    laws: LawsOfTests,
    /// The depth law κ is to be fitted for, where `laws.depth_weight` is not given.
    depth_weight_to_fit: Option<PendingDepthWeight>,
}

/// A depth law whose κ waits for the training windows.
#[derive(Debug, Clone, PartialEq)]
struct PendingDepthWeight {
    exponent: f64,
    /// The cycle tests that gave the exponent.
    tests: PathBuf,
    /// Where κ joins `held`: after the exponent.
    held_at: usize,
}

/// Reads and fits `config`'s `[laws]` tables into its `[model]`. A configuration without
/// `[laws]` comes back as it is.
pub fn fit_tables(config: &TrainConfig) -> Result<FittedTables, CellTestsError> {
    let mut resolved = config.clone();
    resolved.laws = LawsConfig::default();
    let mut held = vec![];
    let mut depth_weight_to_fit = None;
    let laws = &config.laws;
    if let Some(path) = &laws.storage_tests {
        let (law, across) = storage_law(path)?;
        let k = law
            .holdable_exponent()
            .ok_or_else(|| CellTestsError::SocLawNotGrowing {
                path: path.clone(),
                k: law.calendar_soc_exponent,
            })?;
        resolved.model.calendar_soc_exponent = Some(k);
        let mut concerns: Vec<String> = law
            .concerns()
            .into_iter()
            .map(StorageLaw::explain)
            .collect();
        if let Some(across) = &across {
            concerns.extend(across.concerns());
        }
        let age_exponent = law.holdable_age_exponent();
        if age_exponent.is_none() {
            concerns.push(format!(
                "p = {:.3}: the storage loss does not follow tᵖ with 0 < p ≤ 1, so the calendar part's law in age, (1 + age)^(p − 1), is left to training",
                law.p
            ));
        }
        held.push(held_law(
            "calendar_soc_exponent",
            k,
            STORAGE,
            path,
            concerns.clone(),
        ));
        if let Some(exponent) = age_exponent {
            resolved.model.calendar_age_exponent = Some(exponent);
            held.push(held_law(
                "calendar_age_exponent",
                exponent,
                STORAGE,
                path,
                concerns.clone(),
            ));
        }
        if let Some(across) = across {
            resolved.model.calendar_per_kelvin = Some(across.calendar_per_kelvin);
            held.push(held_law(
                "calendar_per_kelvin",
                across.calendar_per_kelvin,
                STORAGE,
                path,
                concerns,
            ));
        }
    }
    if let Some(path) = &laws.cycle_tests {
        let (law, across) = cycle_law(path)?;
        let mut concerns: Vec<String> = law.concerns().into_iter().map(CycleLaw::explain).collect();
        if let Some(across) = &across {
            concerns.extend(across.concerns());
        }
        let efc_exponent =
            law.holdable_efc_exponent()
                .ok_or_else(|| CellTestsError::Accelerating {
                    path: path.clone(),
                    p: law.p,
                })?;
        resolved.model.efc_exponent = Some(efc_exponent);
        if resolved.model.depth_wear() {
            let no_depth_law = |exponent, how| CellTestsError::NoDepthLaw {
                path: path.clone(),
                exponent,
                how,
            };
            let exponent = match law.depth_response() {
                DepthResponse::Grows { exponent } => exponent,
                DepthResponse::Flat { exponent } => {
                    return Err(no_depth_law(exponent, "does not grow"));
                }
                DepthResponse::Falls { exponent } => return Err(no_depth_law(exponent, "falls")),
            };
            match laws.depth_weight {
                Some(depth_weight) => {
                    resolved.model.depth_law = Some(DepthLaw {
                        exponent,
                        depth_weight,
                    });
                }
                None => {
                    depth_weight_to_fit = Some(PendingDepthWeight {
                        exponent,
                        tests: path.clone(),
                        held_at: held.len() + 1,
                    });
                }
            }
            held.push(held_law(
                "depth_law.exponent",
                exponent,
                CYCLE,
                path,
                concerns.clone(),
            ));
        }
        held.push(held_law(
            "efc_exponent",
            efc_exponent,
            CYCLE,
            path,
            concerns.clone(),
        ));
        if let Some(across) = across {
            resolved.model.cycling_per_kelvin = Some(across.cycling_per_kelvin);
            held.push(held_law(
                "cycling_per_kelvin",
                across.cycling_per_kelvin,
                CYCLE,
                path,
                concerns,
            ));
        }
    }
    if let Some(path) = &laws.rate_tests {
        let law = flat_rate_law(path)?;
        resolved.model.flat_rate_law = true;
        held.push(held_law(
            "flat_rate_law",
            law.rate_exponent,
            RATE,
            path,
            law.concerns(),
        ));
    }
    Ok(FittedTables {
        laws: LawsOfTests {
            config: resolved,
            held,
            depth_weight_fit: None,
        },
        depth_weight_to_fit,
    })
}

impl FittedTables {
    /// The laws to hold, with κ fitted to the training cells' `windows` where it is left to
    /// them (the windows are not read otherwise).
    pub fn hold(self, windows: &[&WindowTable]) -> Result<LawsOfTests, CellTestsError> {
        let mut laws = self.laws;
        if let Some(pending) = self.depth_weight_to_fit {
            let fit = fit_depth_weight(pending.exponent, windows).map_err(|source| {
                CellTestsError::DepthWeight {
                    path: pending.tests.clone(),
                    source,
                }
            })?;
            laws.config.model.depth_law = Some(DepthLaw {
                exponent: pending.exponent,
                depth_weight: fit.depth_weight,
            });
            laws.held.insert(
                pending.held_at,
                held_law(
                    "depth_law.depth_weight",
                    fit.depth_weight,
                    CYCLE,
                    &pending.tests,
                    vec![],
                ),
            );
            laws.depth_weight_fit = Some(fit);
        }
        Ok(laws)
    }
}

const STORAGE: &str = "storage_tests";
const CYCLE: &str = "cycle_tests";
const RATE: &str = "rate_tests";

fn held_law(key: &str, value: f64, source: &str, tests: &Path, concerns: Vec<String>) -> HeldLaw {
    HeldLaw {
        key: key.to_string(),
        value,
        source: format!("laws.{source}"),
        tests: tests.to_path_buf(),
        concerns,
    }
}

/// The storage tests' law: at one temperature its fit, at several the fit nearest their
/// mean temperature (for its levels' concerns) with the mean k, and the growth per K.
fn storage_law(
    path: &Path,
) -> Result<(StorageLaw, Option<StorageAcrossTemperatures>), CellTestsError> {
    let checks = read_checks(&STORAGE_TESTS, path).map_err(|source| CellTestsError::Read {
        key: STORAGE,
        source,
    })?;
    let fit = StorageFit::of(&checks).map_err(|source| CellTestsError::Fit {
        path: path.to_path_buf(),
        key: STORAGE,
        source,
    })?;
    let across = fit.across_temperatures;
    let celsius = across.as_ref().map(|a| a.celsius.as_slice());
    let mut law = law_to_hold(path, STORAGE, fit.laws, celsius, |l| l.celsius)?;
    if let Some(across) = &across {
        law.p = across.p;
        law.calendar_soc_exponent = across.calendar_soc_exponent;
        law.calendar_age_exponent = across.calendar_age_exponent;
    }
    Ok((law, across))
}

/// The cycle tests' law: at one temperature its fit, at several the fit nearest their mean
/// temperature (for its depths' concerns) with the means of γ and p, and the growth per K.
fn cycle_law(path: &Path) -> Result<(CycleLaw, Option<AcrossTemperatures>), CellTestsError> {
    let checks = read_checks(&CYCLE_TESTS, path)
        .map_err(|source| CellTestsError::Read { key: CYCLE, source })?;
    let fit = CycleFit::of(&checks).map_err(|source| CellTestsError::Fit {
        path: path.to_path_buf(),
        key: CYCLE,
        source,
    })?;
    let across = fit.across_temperatures;
    let celsius = across.as_ref().map(|a| a.celsius.as_slice());
    let mut law = law_to_hold(path, CYCLE, fit.laws, celsius, |l| l.celsius)?;
    if let Some(across) = &across {
        law.p = across.p;
        law.depth_exponent = across.depth_exponent;
        law.efc_exponent = across.efc_exponent;
    }
    Ok((law, across))
}

/// The rate tests' law where it is flat at every test temperature: the fit nearest their mean
/// temperature.
fn flat_rate_law(path: &Path) -> Result<RateLaw, CellTestsError> {
    let checks = read_checks(&RATE_TESTS, path)
        .map_err(|source| CellTestsError::Read { key: RATE, source })?;
    let laws = super::rate_law::fit(&checks).map_err(|source| CellTestsError::Fit {
        path: path.to_path_buf(),
        key: RATE,
        source,
    })?;
    for law in &laws {
        let (exponent, how, fix) = match law.response() {
            RateResponse::Flat { .. } => continue,
            RateResponse::Grows { exponent } => (
                exponent,
                "grows",
                " (the PICNN then trains the rate shape from the capacities)",
            ),
            RateResponse::Falls { exponent } => (
                exponent,
                "falls",
                " (a convex rate shape cannot fall with the rate; the PICNN trains it from the capacities)",
            ),
        };
        return Err(CellTestsError::RateDependent {
            path: path.to_path_buf(),
            exponent,
            how,
            at: law.celsius.map_or(String::new(), |t| format!(" at {t} °C")),
            fix,
        });
    }
    let celsius: Option<Vec<f64>> = laws.iter().map(|l| l.celsius).collect();
    let across = celsius.filter(|t| t.len() > 1);
    law_to_hold(path, RATE, laws, across.as_deref(), |l| l.celsius)
}

/// The fit a model holds: the one law of tests at one temperature, or the fit of the
/// temperature nearest the mean of `across` (the tests' temperatures). A table without checks
/// is refused when read, so there is at least one.
fn law_to_hold<L>(
    path: &Path,
    key: &'static str,
    laws: Vec<L>,
    across: Option<&[f64]>,
    at: impl Fn(&L) -> Option<f64>,
) -> Result<L, CellTestsError> {
    let mean = across.map(|t| t.iter().sum::<f64>() / t.len() as f64);
    let distance = |l: &L| match (at(l), mean) {
        (Some(t), Some(mean)) => (t - mean).abs(),
        _ => 0.0,
    };
    laws.into_iter()
        .min_by(|a, b| distance(a).total_cmp(&distance(b)))
        .ok_or_else(|| CellTestsError::NoLaw {
            path: path.to_path_buf(),
            key,
        })
}
