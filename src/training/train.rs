//! The training loop: full-batch Adam on the cumulative-fade MSE with an exponential
//! learning-rate schedule.
//!
//! Schedule: burn's `ExponentialLrScheduler`, lrₑ = lr₀·γᵉ for epoch e = 0 … E−1 with
//! γ = decay^(1/(E−1)), so the last epoch runs at exactly decay·lr₀ (paper: lr₀ = 0.04,
//! decay 0.1). After every optimiser step the network's constraints are restored
//! ([`RateNet::project`]: W⁽ᶻ⁾ ≥ 0 for the PICNN).

use std::time::Instant;

use anyhow::{Result, anyhow};
use burn::lr_scheduler::exponential::ExponentialLrSchedulerConfig;
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::Device;
use serde::{Deserialize, Serialize};

use super::dataset::FadeTargets;
use super::reading::Reading;
use crate::data::PreparedCell;
use crate::model::fade::scalar;
use crate::model::{FadeModel, Normalization, OptionalInputs, RateNet};

static INIT: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Settings of one training run.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainSettings {
    pub seed: u64,
    pub epochs: usize,
    pub learning_rate: f64,
    pub lr_decay: f64,
    /// The optional inputs of the model.
    pub inputs: OptionalInputs,
    /// Number of initial weights raced (1: a single run from `seed`).
    pub restarts: usize,
    /// Epochs each start runs before the best one continues.
    pub restart_epochs: usize,
}

/// Loss of one epoch.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EpochLoss {
    pub epoch: usize,
    pub learning_rate: f64,
    pub train: f64,
    pub validation: f64,
}

/// A trained model with its history.
#[derive(Debug, Clone)]
pub struct Trained<N> {
    pub model: FadeModel<N>,
    pub history: Vec<EpochLoss>,
    pub seconds: f64,
    /// The seed of the start that won the race.
    pub seed: u64,
    /// How much the capacity a reference discharge reads grows per K of its temperature,
    /// fraction of Q₀ (fitted with the rates; see [`super::reading`]).
    pub reading_per_k: f64,
}

impl TrainSettings {
    /// Epochs spent on the starts that lost the race.
    pub fn race_epochs(&self) -> usize {
        if self.restarts > 1 {
            (self.restarts - 1) * self.restart_epochs.min(self.epochs)
        } else {
            0
        }
    }
}

/// The summed measured fade of `cells` (for the output scale of the normalisation).
pub fn total_fade(cells: &[&PreparedCell]) -> f64 {
    cells
        .iter()
        .map(|c| c.curve.interval_fade().iter().sum::<f64>())
        .sum()
}

/// Trains the network built by `init` (given the device and the number of non-convex inputs)
/// on `train`, reporting the loss on `validation`.
///
/// With `restarts` = K > 1, K networks (seeds seed, seed + 1, …) each run the first
/// `restart_epochs` epochs; the one with the lowest training loss continues to the end. The
/// loss surface has poor basins that some initial weights fall into; a short race between
/// starts avoids them at a fraction of the cost of full runs. `progress` is called after
/// every epoch ([`TrainSettings::race_epochs`] + `epochs` calls in all).
pub fn train<N: RateNet>(
    init: impl Fn(&Device, &Normalization) -> N,
    train: &[&PreparedCell],
    validation: &[&PreparedCell],
    settings: &TrainSettings,
    progress: &(dyn Fn(&EpochLoss) + Sync),
) -> Result<Trained<N>> {
    let start = Instant::now();
    let norm = Normalization::fit(
        &train.iter().map(|c| &c.usage).collect::<Vec<_>>(),
        total_fade(train),
        settings.inputs,
    );
    let device = crate::device::cpu_autodiff(settings.seed);
    let train_targets = FadeTargets::new(train, &norm, &device)?;
    let inference = device.clone().without_autodiff();
    let validation_targets = FadeTargets::new(validation, &norm, &inference)?;
    let gamma = if settings.epochs > 1 {
        settings.lr_decay.powf(1.0 / (settings.epochs - 1) as f64)
    } else {
        1.0
    };
    let run_epochs = |run: &mut Run<N>, epochs: std::ops::Range<usize>| -> Result<()> {
        for epoch in epochs {
            let lr = run.schedule.step();
            let (loss, per_kelvin) = train_targets.loss(&run.model, Reading::Fitted)?;
            run.reading_per_k = per_kelvin;
            let train_loss = scalar(loss.clone())?;
            if !train_loss.is_finite() {
                return Err(anyhow!(
                    "training diverged at epoch {epoch} (loss {train_loss}); lower training.learning_rate"
                ));
            }
            let grads = GradientsParams::from_grads(loss.backward(), &run.model.net);
            let net = run.model.net.clone();
            run.model.net = run.optimizer.step(lr.clone(), net, grads).project();
            let validation_loss = if validation.is_empty() {
                f64::NAN
            } else {
                let frozen = FadeModel {
                    net: run.model.net.valid(),
                    norm: run.model.norm.clone(),
                };
                scalar(
                    validation_targets
                        .loss(&frozen, Reading::Given(per_kelvin))?
                        .0,
                )?
            };
            run.history.push(EpochLoss {
                epoch,
                learning_rate: lr.base(),
                train: train_loss,
                validation: validation_loss,
            });
            if let Some(last) = run.history.last() {
                progress(last);
            }
        }
        Ok(())
    };
    let head = settings.restart_epochs.min(settings.epochs);
    let mut best: Option<Run<N>> = None;
    for k in 0..settings.restarts.max(1) {
        let seed = settings.seed + k as u64;
        // The backend's random generator is shared: seeding and drawing the initial weights
        // happen under one lock, so that runs in parallel threads stay reproducible.
        let net = {
            let _guard = INIT
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            device.seed(seed);
            // Parameters are drawn lazily; renumbering them materialises every one here.
            crate::model::ids::with_sequential_ids(init(&device, &norm)).project()
        };
        let mut run = Run {
            model: FadeModel {
                net,
                norm: norm.clone(),
            },
            optimizer: AdamConfig::new().init(),
            schedule: ExponentialLrSchedulerConfig::new(settings.learning_rate, gamma)
                .init()
                .map_err(|e| anyhow!("learning-rate schedule: {e}"))?,
            history: Vec::with_capacity(settings.epochs),
            seed,
            reading_per_k: 0.0,
        };
        let epochs = if settings.restarts > 1 {
            head
        } else {
            settings.epochs
        };
        run_epochs(&mut run, 0..epochs)?;
        let loss = |r: &Run<N>| r.history.last().map_or(f64::INFINITY, |e| e.train);
        if best.as_ref().is_none_or(|b| loss(&run) < loss(b)) {
            best = Some(run);
        }
    }
    let mut run = best.ok_or_else(|| anyhow!("no training run"))?;
    if settings.restarts > 1 {
        run_epochs(&mut run, head..settings.epochs)?;
    }
    Ok(Trained {
        model: run.model,
        history: run.history,
        seconds: start.elapsed().as_secs_f64(),
        seed: run.seed,
        reading_per_k: run.reading_per_k,
    })
}

/// One training run: the model, its optimiser and schedule, its losses so far.
struct Run<N: RateNet> {
    model: FadeModel<N>,
    optimizer: burn::optim::ModuleOptimizer,
    schedule: burn::lr_scheduler::module_lr_scheduler::ModuleLrScheduler,
    history: Vec<EpochLoss>,
    seed: u64,
    /// β of the last epoch: the capacity's reading per K of the reference's temperature.
    reading_per_k: f64,
}
