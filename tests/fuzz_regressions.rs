//! The fuzz corpus and every regression input found by `cargo fuzz` (fuzz/regressions/) go
//! through the parsers without panicking, plus a few thousand deterministic mutations of the
//! corpus (a brief stable-Rust stand-in for the libFuzzer runs in CI).
use porestudy::packing::io::{parse, Format};
use porestudy::study::Study;
use std::path::Path;

fn files(dir: &str) -> Vec<(String, Vec<u8>)> {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
    let mut v: Vec<_> = std::fs::read_dir(&d)
        .map(|rd| {
            rd.flatten()
                .map(|e| {
                    (
                        e.file_name().to_string_lossy().into_owned(),
                        std::fs::read(e.path()).unwrap(),
                    )
                })
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

fn study(data: &[u8]) {
    if let Ok(text) = std::str::from_utf8(data) {
        match Study::parse(text, "fuzz.toml", Path::new(".")) {
            Ok(s) => {
                let _ = porestudy::study::expand::runs(&s);
            }
            Err(e) => assert!(
                e.to_string().starts_with("fuzz.toml"),
                "error does not name the file: {e}"
            ),
        }
    }
}

fn packing(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    for f in [Format::Text, Format::Csv] {
        match parse(&text, "fuzz.txt", f) {
            Ok(p) => {
                let _ = porestudy::packing::info::describe(&p, 2.0);
            }
            Err(e) => assert!(
                e.to_string().starts_with("fuzz.txt:"),
                "error lacks file:line: {e}"
            ),
        }
    }
}

/// Deterministic mutations: byte replacement, deletion, duplication of a slice, truncation.
fn mutations(seed: &[u8], n: usize, f: impl Fn(&[u8])) {
    let mut x: u64 = 0x9e3779b97f4a7c15 ^ seed.len() as u64;
    let mut next = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    };
    const TOKENS: [&[u8]; 12] = [
        b"NaN", b"-1", b"1e308", b"=", b"[", b"]", b"\"", b"\n", b"#", b",", b"0", b"inf",
    ];
    for _ in 0..n {
        let mut v = seed.to_vec();
        for _ in 0..(1 + next() % 4) {
            if v.is_empty() {
                break;
            }
            let i = (next() as usize) % v.len();
            match next() % 5 {
                0 => v[i] = next() as u8,
                1 => {
                    let j = (i + (next() as usize) % 16).min(v.len());
                    v.drain(i..j);
                }
                2 => {
                    let j = (i + (next() as usize) % 32).min(v.len());
                    let s: Vec<u8> = v[i..j].to_vec();
                    v.splice(i..i, s);
                }
                3 => v.truncate(i),
                _ => {
                    let t = TOKENS[(next() as usize) % TOKENS.len()];
                    v.splice(i..i, t.iter().copied());
                }
            }
        }
        f(&v);
    }
}

#[test]
fn study_corpus_and_regressions_never_panic() {
    let corpus = files("fuzz/corpus/study");
    assert!(corpus.len() >= 3);
    for (_, d) in files("fuzz/regressions/study").iter().chain(&corpus) {
        study(d);
    }
    for (_, d) in &corpus {
        mutations(d, 1500, study);
    }
}

#[test]
fn packing_corpus_and_regressions_never_panic() {
    let corpus = files("fuzz/corpus/packing");
    assert!(corpus.len() >= 2);
    for (_, d) in files("fuzz/regressions/packing").iter().chain(&corpus) {
        packing(d);
    }
    for (_, d) in &corpus {
        mutations(d, 3000, packing);
    }
}
