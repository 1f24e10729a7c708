//! A year of V2G for one car: the profile, the day-by-day simulation and its summaries.

pub mod profile;
pub mod summary;
pub mod year;
