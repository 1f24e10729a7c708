//! v2g: user-centric vehicle-to-grid scheduling with a partially input-convex neural
//! battery-degradation model.
//!
//! Pipeline: [`data`] turns NASA Randomized Battery Usage cells into capacity curves and usage
//! tables; the model learns the relative capacity-fade rate r(age, temperature, C-rate),
//! convex in the C-rate.

pub mod app;
pub mod checkpoint;
pub mod config;
pub mod data;
pub mod device;
pub mod foreign;
pub mod fsio;
pub mod model;
pub mod plot;
pub mod report;
pub mod schedule;
pub mod training;

/// Whether an error was caused by the user's input (files, configuration, arguments) rather
/// than by v2g itself; such errors exit with code 2.
pub fn is_input_error(err: &anyhow::Error) -> bool {
    err.chain().any(|cause| {
        cause.is::<data::DataError>()
            || cause.is::<config::ConfigError>()
            || cause.is::<checkpoint::CheckpointError>()
            || cause.is::<schedule::feasible::Infeasible>()
            || cause.is::<schedule::series::SeriesError>()
            || cause.is::<schedule::fleet::FleetError>()
            || cause.is::<std::io::Error>()
    })
}
