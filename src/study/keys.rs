//! Stable identity strings of the study enums (ARCHITECTURE.md §3, "Identities").
//!
//! Configuration keys, the `runs` table's parameter columns and — through the packing key —
//! every packing seed are built from these strings, so they are written out by hand and must
//! never change: a changed string changes the seeds of every study that uses it and
//! invalidates existing datasets. They are the texts that the former derivation from `Debug`
//! output produced (`kebab(Debug)` for the network/drainage enums, plain `Debug` for
//! `on_unreachable`), so datasets made before this module keep their seeds and ids.
//! `tests/study.rs` pins the seeds and keys of shipped studies.

use super::schema::{
    CascadeSpec, OnUnreachableSpec, SideSpec, TrappingSpec, WallThroatSpec, WallsSpec,
};

/// A hand-written, never-changing identity string per enum variant.
pub trait StableKey {
    fn key(&self) -> &'static str;
}

impl StableKey for WallThroatSpec {
    fn key(&self) -> &'static str {
        match self {
            WallThroatSpec::Inscribed => "inscribed",
            WallThroatSpec::Msp => "msp",
        }
    }
}

impl StableKey for WallsSpec {
    fn key(&self) -> &'static str {
        match self {
            WallsSpec::FileBox => "file-box",
            WallsSpec::SphereBounds => "sphere-bounds",
        }
    }
}

impl StableKey for TrappingSpec {
    fn key(&self) -> &'static str {
        match self {
            TrappingSpec::With => "with",
            TrappingSpec::Without => "without",
        }
    }
}

impl StableKey for SideSpec {
    fn key(&self) -> &'static str {
        match self {
            SideSpec::Open => "open",
            SideSpec::Closed => "closed",
            SideSpec::ClosedThroats => "closed-throats",
        }
    }
}

impl StableKey for CascadeSpec {
    fn key(&self) -> &'static str {
        match self {
            CascadeSpec::PerStep => "per-step",
            CascadeSpec::Continuous => "continuous",
        }
    }
}

/// Capitalised (not the study file's `fail`/`densest`): the packing key has carried the
/// `Debug` text since the first datasets, and every packing seed hashes it.
impl StableKey for OnUnreachableSpec {
    fn key(&self) -> &'static str {
        match self {
            OnUnreachableSpec::Fail => "Fail",
            OnUnreachableSpec::Densest => "Densest",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    /// The study-file spelling of a value (serde), to compare with its key.
    fn parse<T: for<'de> Deserialize<'de>>(s: &str) -> T {
        #[derive(Deserialize)]
        struct W<T> {
            v: T,
        }
        let w: W<T> = toml::from_str(&format!("v = \"{s}\"")).expect(s);
        w.v
    }

    /// Keys are the study-file spellings (renaming a variant changes its serde name, so this
    /// fails), except `on_unreachable`, whose key is the capitalised historical text.
    #[test]
    fn keys_are_the_study_file_names() {
        for v in [WallThroatSpec::Inscribed, WallThroatSpec::Msp] {
            assert_eq!(parse::<WallThroatSpec>(v.key()), v);
        }
        for v in [WallsSpec::FileBox, WallsSpec::SphereBounds] {
            assert_eq!(parse::<WallsSpec>(v.key()), v);
        }
        for v in [TrappingSpec::With, TrappingSpec::Without] {
            assert_eq!(parse::<TrappingSpec>(v.key()), v);
        }
        for v in [SideSpec::Open, SideSpec::Closed, SideSpec::ClosedThroats] {
            assert_eq!(parse::<SideSpec>(v.key()), v);
        }
        for v in [CascadeSpec::PerStep, CascadeSpec::Continuous] {
            assert_eq!(parse::<CascadeSpec>(v.key()), v);
        }
        for (v, file) in [
            (OnUnreachableSpec::Fail, "fail"),
            (OnUnreachableSpec::Densest, "densest"),
        ] {
            assert_eq!(parse::<OnUnreachableSpec>(file), v);
            assert_eq!(v.key().to_lowercase(), file);
        }
    }

    /// The former derivation (kebab-cased `Debug` text), kept here only to show that the
    /// hand-written keys reproduce it (so seeds and ids of existing datasets are unchanged).
    fn kebab_debug<T: std::fmt::Debug>(v: &T) -> String {
        let mut out = String::new();
        for (i, c) in format!("{v:?}").chars().enumerate() {
            if c.is_uppercase() && i > 0 {
                out.push('-');
            }
            out.extend(c.to_lowercase());
        }
        out
    }

    #[test]
    fn keys_equal_the_former_debug_derivation() {
        fn check<T: StableKey + std::fmt::Debug>(vs: &[T]) {
            for v in vs {
                assert_eq!(v.key(), kebab_debug(v), "{v:?}");
            }
        }
        check(&[WallThroatSpec::Inscribed, WallThroatSpec::Msp]);
        check(&[WallsSpec::FileBox, WallsSpec::SphereBounds]);
        check(&[TrappingSpec::With, TrappingSpec::Without]);
        check(&[SideSpec::Open, SideSpec::Closed, SideSpec::ClosedThroats]);
        check(&[CascadeSpec::PerStep, CascadeSpec::Continuous]);
        for v in [OnUnreachableSpec::Fail, OnUnreachableSpec::Densest] {
            assert_eq!(v.key(), format!("{v:?}"));
        }
    }
}
