#![no_main]
//! Any bytes given as a packing file (text or CSV) must parse or be rejected — never panic.
use libfuzzer_sys::fuzz_target;
use porestudy::packing::io::{parse, Format};

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    for f in [Format::Text, Format::Csv] {
        if let Ok(p) = parse(&text, "fuzz.txt", f) {
            let _ = porestudy::packing::info::describe(&p, 2.0);
        }
    }
});
