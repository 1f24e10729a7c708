//! Fitting fade-rate models to measured capacity curves, and scoring them.

pub mod dataset;
pub mod metrics;
pub mod train;

pub use metrics::Fit;
pub use train::{EpochLoss, TrainSettings, Trained, train};
