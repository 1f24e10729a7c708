//! The capacity-fade-rate models: the PICNN, its baselines and their normalisation.

pub mod export;
pub mod fade;
pub mod ids;
pub mod mlp;
pub mod normalization;
pub mod picnn;
pub mod weights;

pub use fade::{Conditions, FadeModel, RateNet};
pub use normalization::Normalization;
pub use picnn::{Picnn, PicnnConfig};
