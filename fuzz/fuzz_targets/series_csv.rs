//! The tariff/temperature CSV reader on arbitrary bytes, then a window from its first row.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use v2g::schedule::series::{Columns, HourlySeries};

fuzz_target!(|data: &[u8]| {
    let columns = Columns { time: "datetime_utc", value: "price_eur_per_mwh", time_key: "time_column", value_key: "value_column" };
    if let Ok(series) = HourlySeries::parse(Path::new("fuzz.csv"), data.to_vec(), &columns) {
        for start in ["2024-06-14T08:00:00Z", "2015-01-01T00:00:00Z"] {
            let _ = series.window(start, 12, 0);
            let _ = series.window(start, 12, 2);
        }
    }
});
