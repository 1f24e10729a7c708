//! v2g: user-centric vehicle-to-grid scheduling with a partially input-convex neural
//! battery-degradation model.
//!
//! Pipeline: [`data`] turns NASA Randomized Battery Usage cells into capacity curves and usage
//! tables; the model learns the relative capacity-fade rate as calendar ageing plus cycling
//! wear, r = r_cal(age, temperature, throughput, soc) + r_cyc(age, temperature, throughput,
//! C-rate), convex in the state of charge and the C-rate, with r_cyc ≥ 0 and r_cyc(c = 0) = 0.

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
pub mod simulate;
pub mod training;

/// Whether an error was caused by the user's input (files, configuration, arguments) rather
/// than by v2g itself; such errors exit with code 2.
pub fn is_input_error(err: &anyhow::Error) -> bool {
    err.chain().any(|cause| {
        cause.is::<data::DataError>()
            || cause.is::<data::ageing_tests::AgeingTestError>()
            || cause.is::<training::power_fit::LawFitError>()
            || cause.is::<training::cell_tests::CellTestsError>()
            || cause.is::<training::model_at_tests::ReplayError>()
            || cause.is::<config::ConfigError>()
            || cause.is::<checkpoint::CheckpointError>()
            || cause.is::<schedule::feasible::Infeasible>()
            || cause.is::<schedule::series::SeriesError>()
            || cause.is::<schedule::fleet::FleetError>()
            || cause.is::<schedule::range::InputError>()
            || cause.is::<schedule::range::OutOfRange>()
            || matches!(
                cause.downcast_ref::<schedule::conic::ConicError>(),
                Some(schedule::conic::ConicError::NotConvex(_))
            )
            || cause.is::<std::io::Error>()
    })
}
