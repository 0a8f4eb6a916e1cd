#![no_main]
//! Any text given as a study file must parse or be rejected with an error — never panic.
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(study) = porestudy::study::Study::parse(text, "fuzz.toml", std::path::Path::new(".")) {
            let _ = porestudy::study::expand::runs(&study);
        }
    }
});
