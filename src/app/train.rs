//! `v2g train`: fit the PICNN and its baselines, score them, write the checkpoint.

use std::path::Path;

use anyhow::Result;
use burn::module::Module;
use polars::prelude::*;
use serde::{Deserialize, Serialize};

use crate::checkpoint::{self, Baselines, CheckpointContents, fade_net_config, mlp_inputs};
use crate::config::TrainConfig;
use crate::data::{PreparedCell, prepare};
use crate::model::FadeModel;
use crate::model::evaluator::RateEvaluator;
use crate::model::mlp::mlp;
use crate::model::power_laws::PowerLaws;
use crate::model::state_of_health::TrainingUse;
use crate::training::cell_tests::{HeldLaw, LawsOfTests, fit_tables};
use crate::training::convergence::{STILL_FALLING, late_epochs, late_fall};
use crate::training::depth_weight::DepthWeightFit;
use crate::training::evaluate::constant_rate;
use crate::training::reading::{MIN_READING_SPAN_K, reference_span_k};
use crate::training::report::{Evaluation, evaluate};
use crate::training::{EpochLoss, ReadingSensitivity, TrainSettings, train};
use crate::{device, plot};

/// `metrics.json` of a checkpoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainMetrics {
    pub seed: u64,
    /// The seed whose start won the race of `training.restarts` starts.
    pub winning_seed: u64,
    pub epochs: usize,
    /// Wall-clock seconds of the PICNN's training.
    pub seconds: f64,
    pub mlp_seconds: f64,
    pub learning_rate_initial: f64,
    pub learning_rate_final: f64,
    pub final_train_loss: f64,
    pub final_validation_loss: f64,
    /// The share of the training loss the last tenth of the epochs removed
    /// ([`late_fall`]; null for fewer than 10 epochs).
    #[serde(default)]
    pub late_train_loss_fall: Option<f64>,
    /// The trained model's laws in raw units (null in checkpoints trained before them).
    #[serde(default)]
    pub power_laws: Option<PowerLaws>,
    /// How much the capacity a reference discharge reads grows per K of the cell's
    /// temperature during it, fraction of Q₀ (fitted with the rates; 0: not identified).
    pub reading_per_k: f64,
    /// The largest spread of one training cell's reference temperatures (K): β is fitted from
    /// `MIN_READING_SPAN_K` on.
    pub reference_span_k: f64,
    /// Scores on the validation cells, then the real-data cells.
    pub evaluation: Evaluation,
    /// The laws fitted from the configuration's `[laws]` tables and held (the checkpoint's
    /// config.toml has their values in `[model]`).
    #[serde(default)]
    pub held_from_tests: Vec<HeldLaw>,
    /// The depth law's κ where it was fitted to the training cells' windows (no
    /// `laws.depth_weight`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub depth_weight_fit: Option<DepthWeightFit>,
}

fn loss_table(history: &[EpochLoss]) -> PolarsResult<DataFrame> {
    df!(
        "epoch" => history.iter().map(|e| e.epoch as u32).collect::<Vec<_>>(),
        "learning_rate" => history.iter().map(|e| e.learning_rate).collect::<Vec<_>>(),
        "train_loss" => history.iter().map(|e| e.train).collect::<Vec<_>>(),
        "validation_loss" => history.iter().map(|e| e.validation).collect::<Vec<_>>(),
    )
}

/// Trains from a configuration file and writes its checkpoint; returns the metrics. The laws
/// of its `[laws]` tables are fitted first and held.
pub fn train_from_config(config: &TrainConfig, progress: bool) -> Result<TrainMetrics> {
    // The tables' errors come before any cell is read; only a κ left to the windows waits.
    let tables = fit_tables(config)?;
    let binning = config.data.binning();
    let processed = &config.data.processed;
    let load = |paths: &[std::path::PathBuf]| prepare::load_all(processed, paths, binning);
    let (train_cells, validate_cells, real_cells) = (
        load(&config.data.train)?,
        load(&config.data.validate)?,
        load(&config.data.real)?,
    );
    let windows: Vec<_> = train_cells.iter().map(|c| &c.windows).collect();
    let LawsOfTests {
        config,
        held: held_from_tests,
        depth_weight_fit,
    } = tables.hold(&windows)?;
    let config = &config;
    let train_set: Vec<&PreparedCell> = train_cells.iter().collect();
    let validate_set: Vec<&PreparedCell> = validate_cells.iter().collect();

    let t = &config.training;
    let settings = TrainSettings {
        seed: t.seed,
        epochs: t.epochs,
        learning_rate: t.learning_rate,
        lr_decay: t.lr_decay,
        inputs: config.model.optional_inputs(),
        restarts: t.restarts,
        restart_epochs: t.restart_epochs,
    };
    let bar = super::progress::bar(
        settings.epochs + settings.race_epochs(),
        "{bar:30} epoch {pos}/{len} {msg} [{elapsed_precise}<{eta_precise}]",
        progress,
    );
    let report = |e: &crate::training::EpochLoss| {
        bar.set_message(format!(
            "train {:.3e} val {:.3e} lr {:.2e}",
            e.train, e.validation, e.learning_rate
        ));
        bar.inc(1);
    };
    // The model and its MLP baseline train side by side, one core each.
    let (picnn, baseline) = rayon::join(
        || {
            train(
                |d, norm| fade_net_config(&config.model, norm).init(d),
                &train_set,
                &validate_set,
                &settings,
                &report,
            )
        },
        || {
            train(
                |d, norm| mlp(mlp_inputs(norm.n_x()), &config.model.hidden, d),
                &train_set,
                &validate_set,
                &settings,
                &|_| {},
            )
        },
    );
    bar.finish_and_clear();
    let (mut picnn, baseline) = (picnn?, baseline?);
    let constant = constant_rate(&train_set);

    let cpu = device::cpu();
    let frozen = FadeModel {
        net: picnn.model.net.valid(),
        norm: picnn.model.norm.clone(),
    };
    let frozen_mlp = FadeModel {
        net: baseline.model.net.valid(),
        norm: baseline.model.norm.clone(),
    };
    let scored: Vec<&PreparedCell> = validate_cells.iter().chain(&real_cells).collect();
    let reading = ReadingSensitivity {
        picnn_per_k: picnn.reading_per_k,
        mlp_per_k: baseline.reading_per_k,
    };
    let evaluation = evaluate(&scored, &frozen, &frozen_mlp, constant, reading, &cpu)?;
    let evaluator = RateEvaluator::new(&frozen)?;
    let power_laws = PowerLaws::of(&evaluator);
    // What a session's missing state of health is estimated from (model::state_of_health).
    let usage: Vec<_> = train_set.iter().map(|c| &c.usage).collect();
    picnn.model.norm.training_use = TrainingUse::fit(&evaluator, &usage, &windows);
    let last = picnn.history.last().copied();
    let metrics = TrainMetrics {
        seed: t.seed,
        winning_seed: picnn.seed,
        epochs: t.epochs,
        seconds: picnn.seconds,
        mlp_seconds: baseline.seconds,
        learning_rate_initial: picnn.history.first().map_or(f64::NAN, |e| e.learning_rate),
        learning_rate_final: last.map_or(f64::NAN, |e| e.learning_rate),
        final_train_loss: last.map_or(f64::NAN, |e| e.train),
        final_validation_loss: last.map_or(f64::NAN, |e| e.validation),
        late_train_loss_fall: late_fall(&picnn.history),
        power_laws: Some(power_laws),
        reading_per_k: picnn.reading_per_k,
        reference_span_k: reference_span_k(&train_set),
        evaluation,
        held_from_tests,
        depth_weight_fit,
    };
    let history = picnn.history.clone();
    let extra = |dir: &Path| -> Result<()> {
        crate::fsio::write_json(&dir.join(checkpoint::METRICS), &metrics)?;
        crate::data::tables::write_csv(&dir.join("loss.csv"), &mut loss_table(&history)?)?;
        plot::loss(&dir.join("loss.png"), &history)
    };
    checkpoint::write(
        &config.output.checkpoint,
        CheckpointContents {
            config,
            model: &picnn.model,
            mlp: &baseline.model.net,
            baselines: Baselines {
                constant_rate_per_h: constant,
            },
            reading,
            extra: &extra,
        },
    )?;
    Ok(metrics)
}

pub fn run(config_path: &Path, quiet: bool) -> Result<()> {
    let written = TrainConfig::load(config_path)?;
    let metrics = train_from_config(&written, !quiet)?;
    println!(
        "trained {} epochs (start seed {}) in {:.1} s (MLP baseline {:.1} s); lr {:.3} → {:.4}; final loss train {:.3e}, validation {:.3e}",
        metrics.epochs,
        metrics.winning_seed,
        metrics.seconds,
        metrics.mlp_seconds,
        metrics.learning_rate_initial,
        metrics.learning_rate_final,
        metrics.final_train_loss,
        metrics.final_validation_loss
    );
    if let Some(fall) = metrics.late_train_loss_fall.filter(|&f| f > STILL_FALLING) {
        let last = late_epochs(metrics.epochs);
        eprintln!(
            "warning: the training loss still fell {:.1} % over the last {last} epochs: more [training] epochs or a higher learning_rate (in {}) may fit the capacities better",
            100.0 * fall,
            config_path.display()
        );
    }
    if metrics.reference_span_k >= MIN_READING_SPAN_K {
        println!(
            "reference readings: +{:.4} % of Q₀ per K of the reference discharge's temperature (references {:.1} K apart)",
            100.0 * metrics.reading_per_k,
            metrics.reference_span_k
        );
    } else {
        println!(
            "reference readings: not fitted (each training cell's references lie within {:.2} K; from {MIN_READING_SPAN_K} K on)",
            metrics.reference_span_k
        );
    }
    // The laws of one table share its concerns: each is said once.
    let mut warnings: Vec<String> = vec![];
    for law in &metrics.held_from_tests {
        for concern in &law.concerns {
            let line = format!(
                "warning: {} ({}): {concern}",
                law.tests.display(),
                law.source
            );
            if !warnings.contains(&line) {
                eprintln!("{line}");
                warnings.push(line);
            }
        }
    }
    let laws = metrics.power_laws;
    // `trained` says how far capacities fix the law (README: the state-of-charge law).
    let how = |key: &str, in_config: bool, trained: &str, tests: &str| {
        let from_tests = metrics.held_from_tests.iter().find(|l| l.key == key);
        match from_tests {
            Some(law) => format!("held ({}: {})", law.source, law.tests.display()),
            None if in_config => format!("held (model.{key})"),
            None => format!("trained ({trained}; {tests}, model.{key})"),
        }
    };
    if let Some(k) = laws.and_then(|l| l.calendar_soc_exponent) {
        let how = how(
            "calendar_soc_exponent",
            written.model.calendar_soc_exponent.is_some(),
            "capacity records barely move it from where training starts",
            "storage tests can hold it: v2g storage-law",
        );
        println!("calendar part ∝ e^({k:.3}·soc): {how}");
    }
    if let Some(p) = laws.and_then(|l| l.calendar_age_exponent) {
        let how = how(
            "calendar_age_exponent",
            written.model.calendar_age_exponent.is_some(),
            "capacity records of cells that age and cycle together fix it only loosely",
            "storage tests can hold it: v2g storage-law",
        );
        println!("calendar part ∝ (1 + age)^({p:.3}): {how}");
    }
    if let Some(p) = laws.and_then(|l| l.cycling_efc_exponent) {
        let how = how(
            "efc_exponent",
            written.model.efc_exponent.is_some(),
            "capacities fix it only weakly",
            "cycle-ageing tests can hold it: v2g cycle-law",
        );
        println!("cycling part ∝ (1 + efc)^({p:.3}): {how}");
    }
    // A trained q is part of the calendar line of `v2g rates`; a held one is named here.
    let calendar_per_kelvin_held = written.model.calendar_per_kelvin.is_some()
        || metrics
            .held_from_tests
            .iter()
            .any(|l| l.key == "calendar_per_kelvin");
    if let Some(q) = laws
        .and_then(|l| l.calendar_per_kelvin)
        .filter(|_| calendar_per_kelvin_held)
    {
        let how = how("calendar_per_kelvin", true, "", "");
        println!(
            "calendar part ∝ e^({q:.4}·T), ×{:.2} per 10 K: {how}",
            (10.0 * q).exp()
        );
    }
    if let Some(h) = laws.and_then(|l| l.calendar_history_per_kelvin) {
        // Calendar loss so far ∝ e^(q·p·T_history)·t^p and a rate that slows with it as
        // loss^(1 − 1/p) give e^(q·(p − 1)·T_history) (README: the temperature lived at).
        let loss_law = laws
            .and_then(|l| l.calendar_per_kelvin.zip(l.calendar_age_exponent))
            .map_or(String::new(), |(q, exponent)| {
                format!(
                    "; a calendar rate that slows with its loss so far gives q·(p − 1) = {:.4}",
                    q * exponent
                )
            });
        println!(
            "calendar part ∝ e^({h:.4}·T_history) in the mean temperature lived at: trained (the training cells' climates differ{loss_law})"
        );
    }
    if let Some(c) = laws.and_then(|l| l.cycling_per_kelvin) {
        let how = how(
            "cycling_per_kelvin",
            written.model.cycling_per_kelvin.is_some(),
            "not identified by capacity records",
            "cycle tests at several temperatures hold it",
        );
        println!(
            "cycling part ∝ e^({c:.4}·T), ×{:.2} per 10 K: {how}",
            (10.0 * c).exp()
        );
    }
    let flat_from_tests = metrics
        .held_from_tests
        .iter()
        .find(|l| l.key == "flat_rate_law");
    if written.model.flat_rate_law || flat_from_tests.is_some() {
        let how = match flat_from_tests {
            Some(law) => format!(
                "held ({}: {}; their wear per EFC ∝ C^{:.3})",
                law.source,
                law.tests.display(),
                law.value
            ),
            None => "held (model.flat_rate_law)".to_string(),
        };
        println!(
            "cycling part's rate shape: flat, wear per charge moved a·|c| at any C-rate (PICNN held at 0): {how}"
        );
    }
    if let Some(law) = metrics
        .held_from_tests
        .iter()
        .find(|l| l.key == "depth_law.exponent")
    {
        println!(
            "window term's depth law: exponent {:.3}: held ({}: {})",
            law.value,
            law.source,
            law.tests.display()
        );
        if let Some(fit) = metrics.depth_weight_fit {
            println!(
                "window term's depth weight: κ {:.3}: fitted so that the term follows that law, charge moved × depth^(exponent − 1), over the training cells' {} windows (wear-weighted RMS of ln(term / law) {:.3}; laws.depth_weight holds another)",
                fit.depth_weight, fit.windows, fit.rms_log_error
            );
        }
    }
    println!("{}", super::evaluate::score_table(&metrics.evaluation));
    println!(
        "checkpoint written to {}",
        written.output.checkpoint.display()
    );
    Ok(())
}
