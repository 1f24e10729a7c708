//! The `v2g` subcommands: each reads its inputs, runs the library and writes its outputs.

pub mod ageing_table;
pub mod cycle_law;
pub mod evaluate;
pub mod export;
pub mod fleet;
pub mod prepare;
pub mod progress;
pub mod rate_law;
pub mod rates;
pub mod schedule;
pub mod simulate;
pub mod storage_law;
pub mod tradeoff;
pub mod train;
