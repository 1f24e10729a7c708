//! The training-config and session parsers (and the session's validation) on arbitrary text:
//! errors are fine, panics are not.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use v2g::config::{TrainConfig, parse_toml};
use v2g::schedule::series::SeriesCache;
use v2g::schedule::session::{Session, SessionFile};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let path = Path::new("fuzz.toml");
    let _ = parse_toml::<TrainConfig>(path, text).map(|c| c.validate(path));
    if let Ok(file) = parse_toml::<SessionFile>(path, text) {
        // Only inline series: a fuzzer must not read arbitrary files.
        if file.tariff.file.is_none() && file.temperature.file.is_none() {
            let _ = Session::resolve(file, path, &SeriesCache::default());
        }
    }
});
