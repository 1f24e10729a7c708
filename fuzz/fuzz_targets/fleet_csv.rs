//! The fleet sessions reader on arbitrary bytes, then each row's session over the default
//! base session (validation included, series files not read).
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use v2g::schedule::fleet::parse_rows;
use v2g::schedule::session::{SessionFile, TariffSource};

fuzz_target!(|data: &[u8]| {
    if let Ok(rows) = parse_rows(Path::new("fuzz.csv"), data.to_vec()) {
        let base = SessionFile {
            tariff: TariffSource { values_eur_per_kwh: Some(vec![0.1; 48]), ..TariffSource::default() },
            ..SessionFile::default()
        };
        for row in rows.iter().take(16) {
            let _ = row.session_file(&base);
        }
    }
});
