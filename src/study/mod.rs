//! Study files: schema, validation with precise errors, expansion into runs, stable ids.
//!
//! A study names a grid of configurations (every list-valued parameter is an axis of a
//! Cartesian product) and a set of seed indices; each (configuration, seed) pair is a run.

pub mod expand;
pub mod keys;
pub mod schema;

pub use expand::{Config, PackingSource, RunSpec};
pub use keys::StableKey;
pub use schema::{ConsolidateSpec, StudyFile};

use std::path::{Path, PathBuf};

/// Errors of study loading and validation.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    #[error("{file}: cannot read: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    /// Syntax or schema error; `message` carries line, column and a snippet (from toml).
    #[error("{file}: {message}")]
    Parse { file: String, message: String },
    /// A semantic error found after parsing.
    #[error("{file}:{line}: {key} = {value}: {reason}")]
    Invalid {
        file: String,
        line: usize,
        key: String,
        value: String,
        reason: String,
    },
}

/// A loaded, validated study.
#[derive(Debug, Clone)]
pub struct Study {
    pub file: StudyFile,
    /// Where the study was read from (`<embedded>` for the built-in quickstart).
    pub source: String,
    /// Folder against which relative paths (PSD CSVs, packing files) resolve.
    pub base_dir: PathBuf,
    /// Normalised text of the whole study (comments and layout removed), shown in reports.
    pub canonical: String,
    /// Compact canonical text of the simulation specification: the study without the keys
    /// that do not change what a run writes (see [`SPEC_EXCLUDED`], [`simulation_spec`]) —
    /// what the spec hash covers.
    pub sim_spec: String,
    /// FNV-1a 64 hash of `sim_spec`, hex (16 digits).
    pub spec_hash: String,
}

/// Top-level keys left out of the spec hash: they change neither the runs nor their tables
/// (`title` names the report, `[analysis]` only steers `porestudy analyze`). Everything else
/// is covered, `name` included (it feeds the packing seeds). The hash is over the parsed TOML
/// (comments, layout and key order do not count), not over the expanded defaults: writing a
/// default value explicitly changes it. PSD and packing files are covered by their paths as
/// written, not by their contents.
pub const SPEC_EXCLUDED: [&str; 2] = ["title", "analysis"];

/// The built-in quickstart study (`studies/quickstart.toml`), used when no study is given.
pub const QUICKSTART: &str = include_str!("../../studies/quickstart.toml");

impl Study {
    /// Reads and validates a study file.
    pub fn load(path: &Path) -> Result<Study, StudyError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| StudyError::Io {
            file: file.clone(),
            source,
        })?;
        let base = path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."));
        Self::parse(&text, &file, &base)
    }

    /// The embedded quickstart study (relative paths resolve against the current folder).
    pub fn quickstart() -> Result<Study, StudyError> {
        Self::parse(QUICKSTART, "<embedded quickstart.toml>", Path::new("."))
    }

    /// Parses and validates study text; `file` names it in errors, `base_dir` resolves paths.
    pub fn parse(text: &str, file: &str, base_dir: &Path) -> Result<Study, StudyError> {
        let value: toml::Value = toml::from_str(text).map_err(|e| StudyError::Parse {
            file: file.to_string(),
            message: e.to_string().trim_end().to_string(),
        })?;
        if let Some(f) = value.get("figures") {
            // `[figures]` was accepted and ignored by earlier versions; say so instead of the
            // generic unknown-key error.
            let (key, shown) = match f.as_table().and_then(|t| t.iter().next()) {
                Some((k, v)) => (format!("figures.{k}"), v.to_string()),
                None => ("figures".to_string(), f.to_string()),
            };
            let sub = key.strip_prefix("figures.").unwrap_or("");
            return Err(StudyError::Invalid {
                file: file.to_string(),
                line: if !sub.is_empty() {
                    locate(text, "figures", sub)
                } else {
                    text.lines()
                        .position(|l| l.trim_start().starts_with("[figures"))
                        .map(|i| i + 1)
                        .unwrap_or_else(|| locate(text, "", "figures"))
                },
                key,
                value: shown,
                reason: "figure options do not exist: the report draws every figure its data \
                         supports; remove the [figures] section"
                    .into(),
            });
        }
        let parsed: StudyFile = toml::from_str(text).map_err(|e| StudyError::Parse {
            file: file.to_string(),
            message: e.to_string().trim_end().to_string(),
        })?;
        let canonical = toml::to_string(&value).unwrap_or_default();
        let sim_spec = simulation_spec(&value);
        let study = Study {
            file: parsed,
            source: file.to_string(),
            base_dir: base_dir.to_path_buf(),
            spec_hash: format!("{:016x}", fnv1a(sim_spec.as_bytes())),
            canonical,
            sim_spec,
        };
        expand::validate(&study, text)?;
        Ok(study)
    }

    pub fn name(&self) -> &str {
        &self.file.name.0
    }
}

/// The normalised simulation specification of a parsed study: the TOML value without the
/// [`SPEC_EXCLUDED`] keys in the compact form of [`canonical_value`] (one line; what the spec
/// hash covers). Written by porestudy itself, not by a serialiser, so that a dependency update
/// cannot change the hashes of existing datasets.
pub fn simulation_spec(value: &toml::Value) -> String {
    let mut out = String::new();
    match value {
        toml::Value::Table(t) => {
            let mut t = t.clone();
            for k in SPEC_EXCLUDED {
                t.remove(k);
            }
            canonical_value(&toml::Value::Table(t), &mut out);
        }
        other => canonical_value(other, &mut out),
    }
    out
}

/// Compact canonical text of a TOML value: tables `{key=value,…}` with keys sorted by bytes,
/// arrays `[a,b]`, strings double-quoted with `\`, `"` and control characters escaped
/// (`\u{…}`), integers in decimal, floats in Rust's shortest round-trip form (`0.4`, `25.0`,
/// `1e-5`), booleans `true`/`false`, date-times as written by RFC 3339.
pub fn canonical_value(v: &toml::Value, out: &mut String) {
    use std::fmt::Write as _;
    match v {
        toml::Value::String(s) => {
            out.push('"');
            for c in s.chars() {
                match c {
                    '"' => out.push_str("\\\""),
                    '\\' => out.push_str("\\\\"),
                    c if c.is_control() => {
                        let _ = write!(out, "\\u{{{:x}}}", c as u32);
                    }
                    c => out.push(c),
                }
            }
            out.push('"');
        }
        toml::Value::Integer(i) => {
            let _ = write!(out, "{i}");
        }
        toml::Value::Float(f) => {
            let _ = write!(out, "{f:?}");
        }
        toml::Value::Boolean(b) => {
            let _ = write!(out, "{b}");
        }
        toml::Value::Datetime(d) => {
            let _ = write!(out, "{d}");
        }
        toml::Value::Array(a) => {
            out.push('[');
            for (i, x) in a.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                canonical_value(x, out);
            }
            out.push(']');
        }
        toml::Value::Table(t) => {
            let mut keys: Vec<&String> = t.keys().collect();
            keys.sort();
            out.push('{');
            for (i, k) in keys.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                canonical_value(&toml::Value::String((*k).clone()), out);
                out.push('=');
                canonical_value(&t[k.as_str()], out);
            }
            out.push('}');
        }
    }
}

/// FNV-1a 64-bit hash (stable across platforms and versions; used for ids and seeds).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// SplitMix64 finaliser: decorrelates hashed seeds.
pub fn splitmix64(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

/// 1-based line of `key = …` inside `[section]` (or at top level for an empty section), for
/// error messages about values that pass the schema but fail later checks.
pub fn locate(text: &str, section: &str, key: &str) -> usize {
    let mut current = String::new();
    for (i, line) in text.lines().enumerate() {
        let l = line.trim();
        if let Some(s) = l.strip_prefix('[') {
            current = s.trim_end_matches(']').trim().to_string();
            continue;
        }
        if current == section {
            if let Some(rest) = l.strip_prefix(key) {
                if rest.trim_start().starts_with('=') {
                    return i + 1;
                }
            }
        }
    }
    1
}
