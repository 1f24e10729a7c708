//! Checkpoint folders: the trained PICNN and everything needed to use and judge it.
//!
//! ```text
//! <checkpoint>/
//!   model.bpk           burn record (burnpack) of the PICNN weights
//!   config.toml         the resolved training configuration (architecture, data, seed)
//!   normalization.json  input statistics and output scale, from the training cells
//!   metrics.json        R², RMSE per validation cell, baselines, epochs, seconds
//!   loss.csv, loss.png  train and validation loss per epoch
//! ```
//!
//! A checkpoint is staged in a sibling folder and moved into place with renames once
//! complete, so an interrupted run leaves the previous checkpoint intact.

use std::path::{Path, PathBuf};

use burn::module::Module;
use burn::tensor::Device;

use crate::config::{ModelConfig, TrainConfig};
use crate::model::{FadeModel, Normalization, Picnn, PicnnConfig};

pub const WEIGHTS: &str = "model.bpk";
pub const CONFIG: &str = "config.toml";
pub const NORMALIZATION: &str = "normalization.json";
pub const METRICS: &str = "metrics.json";

#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error("{}: no such checkpoint folder; train one with `v2g train --config configs/picnn.toml`", path.display())]
    Missing { path: PathBuf },
    #[error("{}: missing from the checkpoint; it is incomplete, train it again", path.display())]
    MissingFile { path: PathBuf },
    #[error("{}: unreadable ({reason}); the checkpoint is corrupted, train it again", path.display())]
    Corrupt { path: PathBuf, reason: String },
    #[error(
        "{}: weights do not fit the architecture {hidden:?} of its config.toml ({reason}); the checkpoint was written by an incompatible model configuration, train it again",
        path.display()
    )]
    Incompatible {
        path: PathBuf,
        hidden: Vec<usize>,
        reason: String,
    },
}

/// A loaded checkpoint.
#[derive(Debug, Clone)]
pub struct Checkpoint {
    pub dir: PathBuf,
    pub config: TrainConfig,
    pub model: FadeModel<Picnn>,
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

pub fn picnn_config(model: &ModelConfig) -> PicnnConfig {
    PicnnConfig {
        hidden: model.hidden.clone(),
    }
}

impl Checkpoint {
    /// Loads a checkpoint: config → architecture → weights, and the normalisation.
    pub fn load(dir: &Path, device: &Device) -> Result<Self, CheckpointError> {
        if !dir.is_dir() {
            return Err(CheckpointError::Missing {
                path: dir.to_path_buf(),
            });
        }
        let config_path = dir.join(CONFIG);
        let config: TrainConfig =
            toml::from_str(&read(&config_path)?).map_err(|e| CheckpointError::Corrupt {
                path: config_path.clone(),
                reason: e.message().to_string(),
            })?;
        let norm_path = dir.join(NORMALIZATION);
        let norm: Normalization =
            serde_json::from_str(&read(&norm_path)?).map_err(|e| CheckpointError::Corrupt {
                path: norm_path.clone(),
                reason: e.to_string(),
            })?;
        let weights = dir.join(WEIGHTS);
        if !weights.is_file() {
            return Err(CheckpointError::MissingFile { path: weights });
        }
        let hidden = config.model.hidden.clone();
        let net = crate::foreign::contain(|| {
            picnn_config(&config.model)
                .init(device)
                .try_load_file(&weights)
        })
        .map_err(|reason| CheckpointError::Corrupt {
            path: weights.clone(),
            reason,
        })?
        .map_err(|e| {
            let reason = e.to_string();
            if reason.to_lowercase().contains("shape") || reason.to_lowercase().contains("missing")
            {
                CheckpointError::Incompatible {
                    path: weights.clone(),
                    hidden,
                    reason,
                }
            } else {
                CheckpointError::Corrupt {
                    path: weights.clone(),
                    reason,
                }
            }
        })?;
        Ok(Self {
            dir: dir.to_path_buf(),
            config,
            model: FadeModel { net, norm },
        })
    }
}
