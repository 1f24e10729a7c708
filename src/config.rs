//! The training configuration (`configs/picnn.toml`).
//!
//! Read into serde structs (unknown keys are errors), then validated. Relative paths are
//! taken from the current folder.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::data::usage::Binning;
use crate::model::DepthLaw;

#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("{}: cannot read: {reason}", path.display())]
    Unreadable { path: PathBuf, reason: String },
    #[error("{}: {message}", path.display())]
    Syntax { path: PathBuf, message: String },
    #[error("{}: `{key}` = {value}: {fix}", path.display())]
    Invalid {
        path: PathBuf,
        key: String,
        value: String,
        fix: String,
    },
}

/// Parses TOML text into `T`, with the error naming the file, line and column.
pub fn parse_toml<T: serde::de::DeserializeOwned>(
    path: &Path,
    text: &str,
) -> Result<T, ConfigError> {
    toml::from_str(text).map_err(|e| {
        let location = e
            .span()
            .map(|span| {
                let before = &text[..span.start.min(text.len())];
                let line = before.matches('\n').count() + 1;
                let line_start = before.rfind('\n').map_or(0, |i| i + 1);
                let column = before.len() - line_start + 1;
                let source_line = text[line_start..].lines().next().unwrap_or("").trim();
                (
                    format!("line {line}, column {column}: "),
                    format!(" (in `{source_line}`)"),
                )
            })
            .unwrap_or_default();
        ConfigError::Syntax {
            path: path.to_path_buf(),
            message: format!("{}{}{}", location.0, e.message().trim_end(), location.1),
        }
    })
}

/// Reads a TOML file into `T`.
pub fn read_toml<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|e| ConfigError::Unreadable {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    parse_toml(path, &text)
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    pub data: DataConfig,
    #[serde(default)]
    pub model: ModelConfig,
    pub training: TrainingConfig,
    pub output: OutputConfig,
    /// The cell's own ageing tests, whose laws training holds (none by default).
    #[serde(default, skip_serializing_if = "LawsConfig::is_empty")]
    pub laws: LawsConfig,
}

/// `[laws]`: tables of the cell's storage and cycle-ageing tests. Training fits each law as
/// `v2g storage-law` and `v2g cycle-law` do and holds it, in place of the `[model]` key it
/// sets (README, "Laws from the cell's tests in training").
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LawsConfig {
    /// Storage tests: they set `model.calendar_soc_exponent` (needs `soc`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub storage_tests: Option<PathBuf>,
    /// Cycle-ageing tests over depths: they set `model.efc_exponent` (needs `efc`) and, with
    /// `depth` among the inputs, `model.depth_law`'s exponent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cycle_tests: Option<PathBuf>,
    /// Cycle-ageing tests over C-rates at one depth: where their wear per EFC does not grow
    /// with the rate they set `model.flat_rate_law`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rate_tests: Option<PathBuf>,
    /// κ of `model.depth_law` beside the cycle tests' exponent (full cycles do not show it);
    /// without it, training fits κ so that the window term follows the tests' law over the
    /// training cells' windows.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub depth_weight: Option<f64>,
}

impl LawsConfig {
    pub fn is_empty(&self) -> bool {
        *self == Self::default()
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DataConfig {
    /// Cells whose usage and fade the model is fitted to.
    pub train: Vec<PathBuf>,
    /// Unseen cells for validation loss and evaluation.
    pub validate: Vec<PathBuf>,
    /// Further cells reported by `eval` (default: the real NASA cell RW26).
    #[serde(default = "default_real")]
    pub real: Vec<PathBuf>,
    /// Folder of the derived per-cell tables.
    #[serde(default = "default_processed")]
    pub processed: PathBuf,
    /// Width of the C-rate bins of the training table, 1/h.
    #[serde(default = "default_c_rate_bin")]
    pub c_rate_bin: f64,
    /// Width of the temperature bins of the training table, °C.
    #[serde(default = "default_temperature_bin")]
    pub temperature_bin_c: f64,
    /// Width of the state-of-charge bins of the training table, per unit.
    #[serde(default = "default_soc_bin")]
    pub soc_bin: f64,
}

impl DataConfig {
    fn map_paths(&self, f: impl Fn(&Path) -> PathBuf) -> Self {
        let all = |paths: &[PathBuf]| paths.iter().map(|p| f(p)).collect();
        Self {
            train: all(&self.train),
            validate: all(&self.validate),
            real: all(&self.real),
            processed: f(&self.processed),
            ..self.clone()
        }
    }

    /// The paths (relative to the working folder) made relative to `folder`, as a checkpoint
    /// stores them: it can then be read from any working folder, and moves with its repository.
    pub fn relative_to(&self, folder: &Path) -> Self {
        let folder = std::path::absolute(folder).unwrap_or_else(|_| folder.to_path_buf());
        self.map_paths(|p| {
            let absolute = std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
            pathdiff::diff_paths(&absolute, &folder).unwrap_or(absolute)
        })
    }

    /// The paths of a checkpoint's configuration (relative to its `folder`) as paths usable
    /// from the working folder.
    pub fn resolved_from(&self, folder: &Path) -> Self {
        self.map_paths(|p| {
            if p.is_absolute() {
                p.to_path_buf()
            } else {
                folder.join(p)
            }
        })
    }
}

fn default_real() -> Vec<PathBuf> {
    vec![PathBuf::from("data/nasa/RW26.mat")]
}
fn default_processed() -> PathBuf {
    PathBuf::from("data/processed")
}
fn default_c_rate_bin() -> f64 {
    Binning::default().c_rate
}
fn default_temperature_bin() -> f64 {
    Binning::default().temperature_c
}

fn default_soc_bin() -> f64 {
    Binning::default().soc
}

impl DataConfig {
    pub fn binning(&self) -> Binning {
        Binning {
            c_rate: self.c_rate_bin,
            temperature_c: self.temperature_bin_c,
            soc: self.soc_bin,
        }
    }

    /// Every cell the configuration names, each once, in the order train, validate, real.
    pub fn all_cells(&self) -> Vec<PathBuf> {
        let mut cells: Vec<PathBuf> = Vec::new();
        for path in self.train.iter().chain(&self.validate).chain(&self.real) {
            if !cells.contains(path) {
                cells.push(path.clone());
            }
        }
        cells
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModelConfig {
    /// Sizes of each convex network's layers; the last must be 1.
    pub hidden: Vec<usize>,
    /// Hidden units of each free term of the cycling scale, which reads age and temperature
    /// in models without a throughput input (default 4). With `efc` the scales are power laws
    /// and exponentials only, so the key is refused there.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scale_width: Option<usize>,
    /// The model's inputs: `age_days`, `temperature_c` and `c_rate` always, `efc`
    /// (throughput, non-convex), `soc` (state of charge, convex in the calendar part) and
    /// `depth` (each day's swing of the state of charge, convex; needs `efc`) and
    /// `history_temperature_c` (the mean cell temperature so far, non-convex, in the calendar
    /// part; needs `efc`) if listed.
    pub inputs: Vec<String>,
    /// The window term's depth law, held instead of trained (needs `depth` among the inputs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub depth_law: Option<DepthLaw>,
    /// p′ of the cycling rate ∝ (1 + efc)^p′, held instead of trained (needs `efc`): from a
    /// cell's cycle-ageing tests, whose fade grows as EFCᵖ (p′ = p − 1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub efc_exponent: Option<f64>,
    /// c of the cycling rate ∝ e^(c·T), per K, held (needs `efc_exponent`, which it stands
    /// beside in the cycling scale): from cycle-ageing tests at several temperatures. Without
    /// it the cycling scale has no temperature term (a free one is not identified by EV
    /// capacity records, README "The fade model").
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cycling_per_kelvin: Option<f64>,
    /// q of the calendar rate ∝ e^(q·T), per K, held instead of trained: from storage tests at
    /// several temperatures.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub calendar_per_kelvin: Option<f64>,
    /// p′ of the calendar rate ∝ (1 + age)^p′, held instead of trained: from storage tests,
    /// whose fade grows as K(soc)·tᵖ (p′ = p − 1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub calendar_age_exponent: Option<f64>,
    /// k of the calendar rate ∝ e^(k·soc), per unit of state of charge, held instead of
    /// trained (needs `soc`): from storage tests at several states of charge, whose fade
    /// grows as K(soc)·tᵖ (k = d ln K / d soc ÷ p).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub calendar_soc_exponent: Option<f64>,
    /// The cycling wear per charge moved does not grow with the C-rate: the PICNN's rate shape
    /// is held at zero, so the throughput term a·|c| (and the window term) carry all cycling.
    /// From cycle tests over C-rates (`v2g rate-law`); without it the PICNN trains the shape.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub flat_rate_law: bool,
}

/// Every input a model may take, in the order they are listed.
pub const INPUTS: [&str; 7] = [
    "age_days",
    "temperature_c",
    "efc",
    "history_temperature_c",
    "soc",
    "depth",
    "c_rate",
];
/// The inputs every model takes.
const REQUIRED_INPUTS: [&str; 3] = ["age_days", "temperature_c", "c_rate"];

impl Default for ModelConfig {
    fn default() -> Self {
        Self {
            hidden: vec![32, 8, 1],
            scale_width: None,
            // The window term and the history temperature are opt-in (README, "The window
            // term", "The temperature a battery has lived at").
            inputs: INPUTS
                .iter()
                .filter(|i| !["depth", "history_temperature_c"].contains(*i))
                .map(|s| s.to_string())
                .collect(),
            depth_law: None,
            efc_exponent: None,
            cycling_per_kelvin: None,
            calendar_per_kelvin: None,
            calendar_age_exponent: None,
            calendar_soc_exponent: None,
            flat_rate_law: false,
        }
    }
}

/// Hidden units per free scale term when `model.scale_width` is not given.
const DEFAULT_SCALE_WIDTH: usize = 4;

impl ModelConfig {
    pub fn scale_width(&self) -> usize {
        self.scale_width.unwrap_or(DEFAULT_SCALE_WIDTH)
    }

    pub fn optional_inputs(&self) -> crate::model::OptionalInputs {
        let has = |name: &str| self.inputs.iter().any(|i| i == name);
        crate::model::OptionalInputs {
            efc: has("efc"),
            soc: has("soc"),
            history: has("history_temperature_c"),
        }
    }

    /// Whether each day's depth of cycling adds wear.
    pub fn depth_wear(&self) -> bool {
        self.inputs.iter().any(|i| i == "depth")
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainingConfig {
    pub seed: u64,
    #[serde(default = "default_epochs")]
    pub epochs: usize,
    /// Initial Adam learning rate (paper: 0.04).
    #[serde(default = "default_learning_rate")]
    pub learning_rate: f64,
    /// Ratio of the final to the initial learning rate (paper: decay 0.1).
    #[serde(default = "default_lr_decay")]
    pub lr_decay: f64,
    /// Initial weights raced for `restart_epochs` epochs (seeds seed, seed + 1, …); the best
    /// continues (1: one run).
    #[serde(default = "default_restarts")]
    pub restarts: usize,
    #[serde(default = "default_restart_epochs")]
    pub restart_epochs: usize,
}

fn default_restarts() -> usize {
    1
}

fn default_restart_epochs() -> usize {
    20
}

fn default_epochs() -> usize {
    300
}
fn default_learning_rate() -> f64 {
    0.04
}
fn default_lr_decay() -> f64 {
    0.1
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputConfig {
    /// Checkpoint folder.
    pub checkpoint: PathBuf,
}

impl TrainConfig {
    /// Reads and validates a configuration file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let config: Self = read_toml(path)?;
        config.validate(path)?;
        Ok(config)
    }

    /// Checks what the types cannot: non-empty, disjoint cell lists, positive bin widths, an
    /// architecture ending in one output, a usable learning-rate schedule.
    pub fn validate(&self, path: &Path) -> Result<(), ConfigError> {
        let invalid = |key: &str, value: String, fix: &str| ConfigError::Invalid {
            path: path.to_path_buf(),
            key: key.to_string(),
            value,
            fix: fix.to_string(),
        };
        // A law held for an input the model does not take.
        let needs_input = |key: &str, value: String, input: &str, role: &str| {
            invalid(
                key,
                value,
                &format!("add {input} to model.inputs ({role}) or remove the key"),
            )
        };
        if self.data.train.is_empty() {
            return Err(invalid(
                "data.train",
                "[]".into(),
                "name at least one training cell (.mat)",
            ));
        }
        if self.data.validate.is_empty() {
            return Err(invalid(
                "data.validate",
                "[]".into(),
                "name at least one validation cell (.mat)",
            ));
        }
        if let Some(overlap) = self
            .data
            .validate
            .iter()
            .find(|v| self.data.train.contains(v))
        {
            return Err(invalid(
                "data.validate",
                format!("{:?}", overlap.display().to_string()),
                "a validation cell must not also be a training cell",
            ));
        }
        for (key, value) in [
            ("data.c_rate_bin", self.data.c_rate_bin),
            ("data.temperature_bin_c", self.data.temperature_bin_c),
            ("data.soc_bin", self.data.soc_bin),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(invalid(
                    key,
                    value.to_string(),
                    "must be a positive bin width",
                ));
            }
        }
        let hidden = &self.model.hidden;
        if hidden.is_empty() || hidden.contains(&0) || hidden.last() != Some(&1) {
            return Err(invalid(
                "model.hidden",
                format!("{hidden:?}"),
                "positive layer sizes ending in 1 (the fade rate), e.g. [32, 8, 1]",
            ));
        }
        let inputs = &self.model.inputs;
        let unknown = inputs.iter().find(|i| !INPUTS.contains(&i.as_str()));
        let missing = REQUIRED_INPUTS
            .iter()
            .find(|r| !inputs.iter().any(|i| i == *r));
        let repeated = inputs
            .iter()
            .enumerate()
            .any(|(k, i)| inputs[..k].contains(i));
        if unknown.is_some() || missing.is_some() || repeated {
            return Err(invalid(
                "model.inputs",
                format!("{inputs:?}"),
                "each of age_days, temperature_c, c_rate once, optionally efc, history_temperature_c, soc and depth",
            ));
        }
        // Inputs that scale with the throughput's power laws need the throughput input.
        let optional = self.model.optional_inputs();
        let needs_efc = [
            (
                optional.history,
                "add efc: the history temperature is a term of the power-law calendar scale, which models with the throughput input have",
            ),
            (
                self.model.depth_wear(),
                "add efc: the depth term scales with the cycling factor B(efc), which needs the throughput input",
            ),
        ];
        if let Some((_, fix)) = needs_efc
            .iter()
            .find(|(listed, _)| *listed && !optional.efc)
        {
            return Err(invalid("model.inputs", format!("{inputs:?}"), fix));
        }
        if let Some(law) = self.model.depth_law {
            if !self.model.depth_wear() {
                return Err(needs_input(
                    "model.depth_law",
                    format!("{law:?}"),
                    "depth",
                    "the law shapes the window term",
                ));
            }
            if !(law.exponent.is_finite() && law.exponent >= 1.0) {
                return Err(invalid(
                    "model.depth_law.exponent",
                    law.exponent.to_string(),
                    "at least 1 (below it the window term is not convex), e.g. 2.4",
                ));
            }
            if !(law.depth_weight.is_finite() && law.depth_weight > 0.0) {
                return Err(invalid(
                    "model.depth_law.depth_weight",
                    law.depth_weight.to_string(),
                    "a positive weight of the depth beside the charge moved, e.g. 3.6",
                ));
            }
        }
        if let Some(exponent) = self.model.efc_exponent {
            if !self.model.optional_inputs().efc {
                return Err(needs_input(
                    "model.efc_exponent",
                    exponent.to_string(),
                    "efc",
                    "the exponent is the cycling rate's in throughput",
                ));
            }
            if !(exponent.is_finite() && exponent > -1.0 && exponent <= 0.0) {
                return Err(invalid(
                    "model.efc_exponent",
                    exponent.to_string(),
                    "in (-1, 0]: fade ∝ EFCᵖ with 0 < p ≤ 1 gives p − 1, e.g. -0.3",
                ));
            }
        }
        if let Some(exponent) = self.model.calendar_age_exponent
            && !(exponent.is_finite() && exponent > -1.0 && exponent <= 0.0)
        {
            return Err(invalid(
                "model.calendar_age_exponent",
                exponent.to_string(),
                "in (-1, 0]: storage fade ∝ tᵖ with 0 < p ≤ 1 gives p − 1, e.g. -0.5",
            ));
        }
        if let Some(per_kelvin) = self.model.calendar_per_kelvin
            && !(per_kelvin.is_finite() && (0.0..=0.5).contains(&per_kelvin))
        {
            return Err(invalid(
                "model.calendar_per_kelvin",
                per_kelvin.to_string(),
                "a growth of the calendar rate per K in [0, 0.5], e.g. 0.04",
            ));
        }
        if let Some(per_kelvin) = self.model.cycling_per_kelvin {
            if !self.model.optional_inputs().efc {
                return Err(needs_input(
                    "model.cycling_per_kelvin",
                    per_kelvin.to_string(),
                    "efc",
                    "the cycling scale's temperature term stands beside its throughput law",
                ));
            }
            if !(per_kelvin.is_finite() && per_kelvin.abs() <= 0.5) {
                return Err(invalid(
                    "model.cycling_per_kelvin",
                    per_kelvin.to_string(),
                    "a growth of the cycling rate per K within ±0.5, e.g. -0.04 (faster when colder)",
                ));
            }
        }
        if let Some(exponent) = self.model.calendar_soc_exponent {
            if !self.model.optional_inputs().soc {
                return Err(needs_input(
                    "model.calendar_soc_exponent",
                    exponent.to_string(),
                    "soc",
                    "the exponent is the calendar rate's in the state of charge",
                ));
            }
            if !(exponent.is_finite() && exponent > 0.0) {
                return Err(invalid(
                    "model.calendar_soc_exponent",
                    exponent.to_string(),
                    "a positive growth per unit of state of charge, e.g. 2.3 (a calendar rate that does not depend on it: remove soc from model.inputs)",
                ));
            }
        }
        self.validate_laws(&invalid)?;
        match self.model.scale_width {
            Some(0) => {
                return Err(invalid(
                    "model.scale_width",
                    "0".into(),
                    "at least one hidden unit per free term, e.g. 4",
                ));
            }
            Some(width) if self.model.optional_inputs().efc => {
                return Err(invalid(
                    "model.scale_width",
                    width.to_string(),
                    "remove the key: with efc among the inputs the state scales are power laws and exponentials without free terms",
                ));
            }
            _ => {}
        }
        if self.training.epochs == 0 {
            return Err(invalid(
                "training.epochs",
                "0".into(),
                "train for at least one epoch",
            ));
        }
        if self.training.restarts == 0 {
            return Err(invalid(
                "training.restarts",
                "0".into(),
                "race at least one start (1 = a single run)",
            ));
        }
        if self.training.restarts > 1 && self.training.restart_epochs == 0 {
            return Err(invalid(
                "training.restart_epochs",
                "0".into(),
                "each start must run at least one epoch before the best is chosen, e.g. 20",
            ));
        }
        let lr = self.training.learning_rate;
        if !(lr.is_finite() && lr > 0.0) {
            return Err(invalid(
                "training.learning_rate",
                lr.to_string(),
                "must be positive, e.g. 0.04",
            ));
        }
        let decay = self.training.lr_decay;
        if !(decay.is_finite() && decay > 0.0 && decay <= 1.0) {
            return Err(invalid(
                "training.lr_decay",
                decay.to_string(),
                "must be in (0, 1], e.g. 0.1",
            ));
        }
        Ok(())
    }

    /// `[laws]`: each table sets a `[model]` key, so the two cannot both be given, and the
    /// law needs the input it shapes.
    fn validate_laws(
        &self,
        invalid: &impl Fn(&str, String, &str) -> ConfigError,
    ) -> Result<(), ConfigError> {
        let laws = &self.laws;
        let model = &self.model;
        let shown = |path: &Path| format!("{:?}", path.display().to_string());
        if let Some(tests) = &laws.storage_tests {
            if let Some(k) = model.calendar_soc_exponent {
                return Err(invalid(
                    "model.calendar_soc_exponent",
                    k.to_string(),
                    &format!(
                        "laws.storage_tests = {} sets it from the tests: remove one of the two",
                        shown(tests)
                    ),
                ));
            }
            if let Some(p) = model.calendar_age_exponent {
                return Err(invalid(
                    "model.calendar_age_exponent",
                    p.to_string(),
                    &format!(
                        "laws.storage_tests = {} sets it from the tests' power of time: remove one of the two",
                        shown(tests)
                    ),
                ));
            }
            if let Some(q) = model.calendar_per_kelvin {
                return Err(invalid(
                    "model.calendar_per_kelvin",
                    q.to_string(),
                    &format!(
                        "laws.storage_tests = {} sets it where its tests span several temperatures: remove one of the two",
                        shown(tests)
                    ),
                ));
            }
            if !model.optional_inputs().soc {
                return Err(invalid(
                    "laws.storage_tests",
                    shown(tests),
                    "add soc to model.inputs (the storage tests' law is the calendar rate's in the state of charge) or remove the key",
                ));
            }
        }
        if let Some(tests) = &laws.cycle_tests {
            let conflict = |key: &str, value: String| {
                invalid(
                    key,
                    value,
                    &format!(
                        "laws.cycle_tests = {} sets it from the tests: remove one of the two",
                        shown(tests)
                    ),
                )
            };
            if let Some(p) = model.efc_exponent {
                return Err(conflict("model.efc_exponent", p.to_string()));
            }
            if let Some(c) = model.cycling_per_kelvin {
                return Err(conflict("model.cycling_per_kelvin", c.to_string()));
            }
            if let Some(law) = model.depth_law {
                return Err(conflict("model.depth_law", format!("{law:?}")));
            }
            if !model.optional_inputs().efc {
                return Err(invalid(
                    "laws.cycle_tests",
                    shown(tests),
                    "add efc to model.inputs (the cycle tests' law is the cycling rate's in throughput) or remove the key",
                ));
            }
        }
        if let Some(tests) = &laws.rate_tests
            && model.flat_rate_law
        {
            return Err(invalid(
                "model.flat_rate_law",
                "true".to_string(),
                &format!(
                    "laws.rate_tests = {} sets it from the tests: remove one of the two",
                    shown(tests)
                ),
            ));
        }
        let depth_law_from_tests = laws.cycle_tests.is_some() && model.depth_wear();
        match laws.depth_weight {
            Some(kappa) if !depth_law_from_tests => Err(invalid(
                "laws.depth_weight",
                kappa.to_string(),
                "remove the key: it weighs the depth in the depth law that laws.cycle_tests sets with depth among model.inputs",
            )),
            Some(kappa) if !(kappa.is_finite() && kappa > 0.0) => Err(invalid(
                "laws.depth_weight",
                kappa.to_string(),
                "a positive weight of the depth beside the charge moved, e.g. 3.6",
            )),
            _ => Ok(()),
        }
    }
}
