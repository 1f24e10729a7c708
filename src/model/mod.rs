//! The capacity-fade-rate models: the PICNN, its baselines and their normalisation.

pub mod evaluator;
pub mod export;
pub mod fade;
pub mod fade_net;
pub mod fixed_input;
pub mod floor;
pub mod history_prior;
pub mod ids;
pub mod mlp;
pub mod normalization;
pub mod picnn;
pub mod power_laws;
pub mod precision;
pub mod rate_query;
pub mod rows;
pub mod scale;
pub mod state_of_health;
pub mod test_replay;
pub mod weights;

pub use fade::{Conditions, FadeModel, RateNet};
pub use fade_net::{DepthLaw, DistinctRates, FadeNet, FadeNetConfig, NetInput, StateScales};
pub use normalization::{Normalization, OptionalInputs};
pub use picnn::{Picnn, PicnnConfig};
