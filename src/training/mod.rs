//! Fitting fade-rate models to measured capacity curves, and scoring them.

pub mod cell_tests;
pub mod convergence;
pub mod cycle_law;
pub mod dataset;
pub mod depth_weight;
pub mod evaluate;
pub mod fade_split;
pub mod metrics;
pub mod model_at_tests;
pub mod power_fit;
pub mod rate_law;
pub mod reading;
pub mod report;
pub mod storage_law;
pub mod train;

pub use metrics::Fit;
pub use reading::ReadingSensitivity;
pub use train::{EpochLoss, TrainSettings, Trained, train};
