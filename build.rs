//! Build script: records the code revision (git commit, and whether the sources differed from
//! it) for reports and dataset metadata (`porestudy::provenance::CODE_REVISION`).
//!
//! Obtained at build time, so a report names the code that was compiled, whatever folder the
//! binary later runs in. "dirty" means uncommitted changes in the paths that make up the binary
//! (`src/`, `build.rs`, `Cargo.toml`, `Cargo.lock`, the embedded `studies/quickstart.toml`);
//! edits to reports, studies or data do not count. Without git (e.g. a source tarball) the
//! revision is "unknown", or the value of the environment variable `PORESTUDY_REVISION`.
use std::path::{Path, PathBuf};
use std::process::Command;

const CODE_PATHS: [&str; 5] = [
    "src",
    "build.rs",
    "Cargo.toml",
    "Cargo.lock",
    "studies/quickstart.toml",
];

fn git(dir: &Path, args: &[&str]) -> Option<String> {
    let out = Command::new("git")
        .arg("-C")
        .arg(dir)
        .args(args)
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    Some(String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// Link flags of the release binary (issue 24 Deliver 7; measured in BENCHMARKS.md, "Release
/// binary size"). On Linux the linker compresses the debug sections (zlib, 27 → 9 MB; std's
/// backtrace symbolizer reads them compressed) and discards the local symbols (`--discard-all`:
/// 17.4 → 10.5 MB of symbol table; the global symbols stay). Backtraces still name porestudy's
/// frames, with file:line, from its own debug info (`debug = "limited"` in Cargo.toml), std's
/// from std's and the dependencies' from their global symbols; a dependency function private to
/// its crate prints as `<unknown>`.
/// `PORESTUDY_KEEP_SYMBOLS=1 cargo build --release` keeps the symbol table (`perf` names functions
/// from it). The binaries only: test and bench executables link as before.
fn release_link_args() {
    println!("cargo:rerun-if-env-changed=PORESTUDY_KEEP_SYMBOLS");
    let linux = std::env::var("CARGO_CFG_TARGET_OS").is_ok_and(|os| os == "linux");
    let release = std::env::var("PROFILE").is_ok_and(|p| p == "release");
    if !(linux && release) {
        return;
    }
    println!("cargo:rustc-link-arg-bins=-Wl,--compress-debug-sections=zlib");
    let keep = std::env::var("PORESTUDY_KEEP_SYMBOLS").is_ok_and(|v| !v.is_empty() && v != "0");
    if !keep {
        println!("cargo:rustc-link-arg-bins=-Wl,--discard-all");
    }
}

fn main() {
    release_link_args();
    let dir = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap_or_else(|_| ".".into()));
    println!("cargo:rerun-if-env-changed=PORESTUDY_REVISION");
    for p in CODE_PATHS {
        println!("cargo:rerun-if-changed={p}");
    }
    let revision = match std::env::var("PORESTUDY_REVISION") {
        Ok(v) if !v.trim().is_empty() => v.trim().to_string(),
        _ => match git(&dir, &["rev-parse", "HEAD"]) {
            None => "unknown".to_string(),
            Some(commit) => {
                // Rerun when HEAD moves (commit, checkout) or the index changes (add, commit).
                let mut watch = vec![
                    "HEAD".to_string(),
                    "index".to_string(),
                    "packed-refs".into(),
                ];
                if let Some(r) = git(&dir, &["rev-parse", "--symbolic-full-name", "HEAD"]) {
                    if r.starts_with("refs/") {
                        watch.push(r);
                    }
                }
                for w in watch {
                    if let Some(p) = git(&dir, &["rev-parse", "--git-path", &w]) {
                        let p = if Path::new(&p).is_absolute() {
                            PathBuf::from(p)
                        } else {
                            dir.join(p)
                        };
                        if p.exists() {
                            println!("cargo:rerun-if-changed={}", p.display());
                        }
                    }
                }
                let mut args = vec!["status", "--porcelain", "--"];
                args.extend(CODE_PATHS);
                match git(&dir, &args) {
                    Some(s) if s.is_empty() => commit,
                    Some(_) => format!("{commit}-dirty"),
                    None => format!("{commit}-unknown-status"),
                }
            }
        },
    };
    println!("cargo:rustc-env=PORESTUDY_CODE_REVISION={revision}");
}
