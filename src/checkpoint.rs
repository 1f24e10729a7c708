//! Checkpoint folders: the trained PICNN and everything needed to use and judge it.
//!
//! ```text
//! <checkpoint>/
//!   model.bpk           burn record (burnpack) of the calendar and cycling PICNNs
//!   baseline-mlp.bpk    burn record of the unconstrained MLP baseline
//!   config.toml         the resolved training configuration (architecture, data, seed),
//!                       its data paths relative to the checkpoint folder
//!   normalization.json  input statistics and output scale, from the training cells
//!   baselines.json      the constant-rate baseline
//!   reading.json        how each network's reference readings grow with temperature
//!   metrics.json        R², RMSE per validation cell, baselines, epochs, seconds
//!   loss.csv, loss.png  train and validation loss per epoch
//! ```
//!
//! A checkpoint is staged in a sibling folder and moved into place with renames once
//! complete, so an interrupted run leaves the previous checkpoint intact. Loading follows
//! burn's pattern: config → architecture → weights.

use std::path::{Path, PathBuf};

use anyhow::Result;
use burn::module::Module;
use burn::tensor::Device;
use serde::{Deserialize, Serialize};

use crate::config::{ModelConfig, TrainConfig};
use crate::fsio::{self, StagingDir};
use crate::model::mlp::{Mlp, mlp};
use crate::model::{FadeModel, FadeNet, FadeNetConfig, Normalization};
use crate::training::ReadingSensitivity;

pub const WEIGHTS: &str = "model.bpk";
pub const MLP_WEIGHTS: &str = "baseline-mlp.bpk";
pub const CONFIG: &str = "config.toml";
pub const NORMALIZATION: &str = "normalization.json";
pub const BASELINES: &str = "baselines.json";
pub const METRICS: &str = "metrics.json";
pub const READING: &str = "reading.json";

#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error(
        "{}: no such checkpoint folder; train one with `v2g train --config configs/picnn.toml`",
        path.display()
    )]
    Missing { path: PathBuf },
    #[error("{}: missing from the checkpoint; it is incomplete, train it again", path.display())]
    MissingFile { path: PathBuf },
    #[error("{}: unreadable ({reason}); the checkpoint is corrupted, train it again", path.display())]
    Corrupt { path: PathBuf, reason: String },
    #[error(
        "{}: weights do not fit the architecture {hidden:?} of its config.toml ({reason}); the checkpoint comes from an incompatible model configuration, train it again",
        path.display()
    )]
    Incompatible {
        path: PathBuf,
        hidden: Vec<usize>,
        reason: String,
    },
}

/// The non-network baseline kept with a checkpoint.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Baselines {
    /// Fade rate of the constant-rate model, fraction of Q₀ per hour.
    pub constant_rate_per_h: f64,
}

/// A loaded checkpoint.
#[derive(Debug, Clone)]
pub struct Checkpoint {
    pub dir: PathBuf,
    pub config: TrainConfig,
    pub model: FadeModel<FadeNet>,
    /// Zero for checkpoints from before the reading term.
    pub reading: ReadingSensitivity,
}

/// Everything a training run produced, to be written as one checkpoint.
pub struct CheckpointContents<'a> {
    pub config: &'a TrainConfig,
    pub model: &'a FadeModel<FadeNet>,
    pub mlp: &'a Mlp,
    pub baselines: Baselines,
    pub reading: ReadingSensitivity,
    /// Writes the caller's further files (metrics, loss table and plot) into the staging folder.
    pub extra: &'a dyn Fn(&Path) -> Result<()>,
}

/// Writes a checkpoint to `dir`, replacing any previous one only once complete.
pub fn write(dir: &Path, contents: CheckpointContents) -> Result<()> {
    let staging = StagingDir::beside(dir)?;
    let at = |name: &str| staging.path().join(name);
    contents.model.net.clone().save_file(at(WEIGHTS))?;
    contents.mlp.clone().save_file(at(MLP_WEIGHTS))?;
    fsio::write_atomic(
        &at(CONFIG),
        toml::to_string_pretty(&TrainConfig {
            data: contents.config.data.relative_to(dir),
            ..contents.config.clone()
        })?
        .as_bytes(),
    )?;
    fsio::write_json(&at(NORMALIZATION), &contents.model.norm)?;
    fsio::write_json(&at(BASELINES), &contents.baselines)?;
    fsio::write_json(&at(READING), &contents.reading)?;
    (contents.extra)(staging.path())?;
    pause_before_commit(staging.path());
    staging.commit(dir)
}

/// Test hook: with `V2G_TEST_PAUSE_BEFORE_COMMIT_MS` set, announce the fully staged checkpoint
/// (a file `<staging>.paused` beside it) and wait that long before committing, so that a test
/// can kill `train` inside the commit window.
fn pause_before_commit(staging: &Path) {
    let Some(ms) = std::env::var("V2G_TEST_PAUSE_BEFORE_COMMIT_MS")
        .ok()
        .and_then(|v| v.parse::<u64>().ok())
    else {
        return;
    };
    let mut marker = staging.as_os_str().to_owned();
    marker.push(".paused");
    let _ = std::fs::write(&marker, b"");
    std::thread::sleep(std::time::Duration::from_millis(ms));
    let _ = std::fs::remove_file(&marker);
}

fn read(path: &Path) -> Result<String, CheckpointError> {
    std::fs::read_to_string(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => CheckpointError::MissingFile {
            path: path.to_path_buf(),
        },
        _ => CheckpointError::Corrupt {
            path: path.to_path_buf(),
            reason: e.to_string(),
        },
    })
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, CheckpointError> {
    serde_json::from_str(&read(path)?).map_err(|e| CheckpointError::Corrupt {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })
}

fn load_weights<M: Module>(module: M, path: &Path, hidden: &[usize]) -> Result<M, CheckpointError> {
    if !path.is_file() {
        return Err(CheckpointError::MissingFile {
            path: path.to_path_buf(),
        });
    }
    crate::foreign::contain(|| module.try_load_file(path))
        .map_err(|reason| CheckpointError::Corrupt {
            path: path.to_path_buf(),
            reason,
        })?
        .map_err(|e| {
            let reason = brief(&e.to_string());
            let lower = reason.to_lowercase();
            if lower.contains("shape") || lower.contains("missing") || lower.contains("not found") {
                CheckpointError::Incompatible {
                    path: path.to_path_buf(),
                    hidden: hidden.to_vec(),
                    reason,
                }
            } else {
                CheckpointError::Corrupt {
                    path: path.to_path_buf(),
                    reason,
                }
            }
        })
}

/// The first 160 characters of a long loader message (burn lists every mismatched tensor).
fn brief(reason: &str) -> String {
    match reason.char_indices().nth(160) {
        Some((cut, _)) => format!("{}…", &reason[..cut]),
        None => reason.to_string(),
    }
}

pub fn fade_net_config(model: &ModelConfig, norm: &Normalization) -> FadeNetConfig {
    FadeNetConfig {
        n_x: norm.n_x(),
        history: norm.history_c.is_some(),
        // The exponent in raw units is the slope in ln(1 + efc) over its standard deviation.
        cycling_slope: model
            .efc_exponent
            .zip(norm.efc.as_ref())
            .map(|(exponent, efc)| exponent * efc.std),
        // Temperature is normalised linearly: the slope per K times its standard deviation.
        cycling_temperature_slope: model
            .cycling_per_kelvin
            .map(|per_kelvin| per_kelvin * norm.temperature_c.std),
        // Age is normalised as ln(1 + age) too.
        calendar_age_slope: model
            .calendar_age_exponent
            .map(|exponent| exponent * norm.age_days.std),
        calendar_temperature_slope: model
            .calendar_per_kelvin
            .map(|per_kelvin| per_kelvin * norm.temperature_c.std),
        // κ in the normalised state of charge is k times its standard deviation.
        soc_slope: model
            .calendar_soc_exponent
            .zip(norm.soc.as_ref())
            .map(|(exponent, soc)| exponent * soc.std),
        hidden: model.hidden.clone(),
        scale_width: model.scale_width(),
        soc: model.optional_inputs().soc,
        depth: model.depth_wear(),
        depth_law: model.depth_law,
        flat_rate_law: model.flat_rate_law,
    }
}

/// Number of inputs of the MLP baseline: x, the state of charge and the C-rate.
pub fn mlp_inputs(n_x: usize) -> usize {
    n_x + 2
}

impl Checkpoint {
    /// Loads a checkpoint's configuration, PICNN and normalisation.
    pub fn load(dir: &Path, device: &Device) -> Result<Self, CheckpointError> {
        if !dir.is_dir() {
            return Err(CheckpointError::Missing {
                path: dir.to_path_buf(),
            });
        }
        let config_path = dir.join(CONFIG);
        let mut config: TrainConfig =
            toml::from_str(&read(&config_path)?).map_err(|e| CheckpointError::Corrupt {
                path: config_path.clone(),
                reason: e.message().to_string(),
            })?;
        // Stored relative to the checkpoint folder: usable from any working folder.
        config.data = config.data.resolved_from(dir);
        config
            .validate(&config_path)
            .map_err(|e| CheckpointError::Corrupt {
                path: config_path.clone(),
                reason: e.to_string(),
            })?;
        let norm_path = dir.join(NORMALIZATION);
        let norm: Normalization = read_json(&norm_path)?;
        if norm.inputs() != config.model.optional_inputs() {
            return Err(CheckpointError::Corrupt {
                path: norm_path,
                reason: format!(
                    "its inputs do not match `model.inputs` = {:?} of config.toml",
                    config.model.inputs
                ),
            });
        }
        let hidden = &config.model.hidden;
        let net = load_weights(
            fade_net_config(&config.model, &norm).init(device),
            &dir.join(WEIGHTS),
            hidden,
        )?;
        let reading_path = dir.join(READING);
        let reading = if reading_path.exists() {
            read_json(&reading_path)?
        } else {
            ReadingSensitivity::default()
        };
        Ok(Self {
            dir: dir.to_path_buf(),
            config,
            model: FadeModel { net, norm },
            reading,
        })
    }

    /// The MLP baseline and the constant-rate baseline stored with the checkpoint.
    pub fn baselines(
        &self,
        device: &Device,
    ) -> Result<(FadeModel<Mlp>, Baselines), CheckpointError> {
        let hidden = &self.config.model.hidden;
        let n_in = mlp_inputs(self.model.norm.n_x());
        let net = load_weights(
            mlp(n_in, hidden, device),
            &self.dir.join(MLP_WEIGHTS),
            hidden,
        )?;
        let baselines: Baselines = read_json(&self.dir.join(BASELINES))?;
        Ok((
            FadeModel {
                net,
                norm: self.model.norm.clone(),
            },
            baselines,
        ))
    }
}

/// The checkpoint's model with constant weights on the autodiff device (∇ w.r.t. inputs only).
pub fn load_model(checkpoint: &Path) -> Result<(FadeModel<FadeNet>, Device)> {
    let device = crate::device::cpu_autodiff(0);
    let checkpoint = Checkpoint::load(checkpoint, &device)?;
    let model = FadeModel {
        net: checkpoint.model.net.valid(),
        norm: checkpoint.model.norm,
    };
    Ok((model, device))
}
