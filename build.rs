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

fn main() {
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
