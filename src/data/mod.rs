//! Battery-cell data: NASA's Randomized Battery Usage `.mat` files → capacity curves and
//! usage tables.

pub mod ageing_tests;
pub mod cell;
pub mod error;
pub mod history;
pub mod mat;
pub mod prepare;
pub mod reference;
pub mod tables;
pub mod usage;
pub mod windows;

pub use cell::{Cell, Step};
pub use error::DataError;
pub use prepare::PreparedCell;
