//! The `source` of a claim: where the thesis states it, parsed into typed citations so that a
//! test can check each against the thesis's own numbers (tests/fixtures/thesis/numbers.toml,
//! tests/reference_sources.rs; issue 25).
//!
//! Grammar: citations separated by `,`, `;` or parentheses — `§7.4.2`, `ch. 5`,
//! `ch. 5 conclusions` (a chapter's unnumbered Conclusions), `fig. 6.3`, `figs. 7.8–7.9` (a
//! range within one chapter), `eq. 6.4`, `eqs. 6.5–6.6`, `table 4.1`, and `issue 14` (a project
//! issue: not a thesis number). A bare number continues the previous kind
//! (`figs. 7.14, 7.16`). Anything else is an error.

use std::fmt;

/// A figure, table or equation number "chapter.k", or a section number "a.b" / "a.b.c".
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct Number(pub Vec<u32>);

impl fmt::Display for Number {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let parts: Vec<String> = self.0.iter().map(u32::to_string).collect();
        f.write_str(&parts.join("."))
    }
}

/// One place a claim cites.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Citation {
    Chapter(u32),
    /// The unnumbered "Conclusions" section of a chapter.
    Conclusions(u32),
    Section(Number),
    Figure(Number),
    Table(Number),
    Equation(Number),
    /// A project issue (our own check, not a thesis number).
    Issue(u32),
}

impl fmt::Display for Citation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Citation::Chapter(c) => write!(f, "ch. {c}"),
            Citation::Conclusions(c) => write!(f, "ch. {c} conclusions"),
            Citation::Section(n) => write!(f, "§{n}"),
            Citation::Figure(n) => write!(f, "fig. {n}"),
            Citation::Table(n) => write!(f, "table {n}"),
            Citation::Equation(n) => write!(f, "eq. {n}"),
            Citation::Issue(i) => write!(f, "issue {i}"),
        }
    }
}

/// A `source` that does not follow the grammar of the module docs.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SourceError {
    #[error(
        "source is empty: name the thesis section, figure or equation (e.g. \"§7.4.2, fig. 7.14\")"
    )]
    Empty,
    #[error("source \"{source_text}\": `{piece}` is not a citation (§a.b[.c], ch. N [conclusions], fig./figs., eq./eqs., table, issue N)")]
    Unknown { source_text: String, piece: String },
    #[error("source \"{source_text}\": `{piece}` is not a {kind} number")]
    BadNumber {
        source_text: String,
        piece: String,
        kind: &'static str,
    },
    #[error("source \"{source_text}\": range `{piece}` must stay in one chapter and ascend")]
    BadRange { source_text: String, piece: String },
}

/// A claim's `source` as written and its citations.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Source {
    pub text: String,
    pub citations: Vec<Citation>,
}

#[derive(Clone, Copy)]
enum Kind {
    Section,
    Figure,
    Table,
    Equation,
}

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Kind::Section => "section",
            Kind::Figure => "figure",
            Kind::Table => "table",
            Kind::Equation => "equation",
        }
    }
    /// Components of a valid number: sections a.b or a.b.c, the rest chapter.k.
    fn parts_ok(self, n: usize) -> bool {
        match self {
            Kind::Section => (2..=3).contains(&n),
            _ => n == 2,
        }
    }
    fn cite(self, n: Number) -> Citation {
        match self {
            Kind::Section => Citation::Section(n),
            Kind::Figure => Citation::Figure(n),
            Kind::Table => Citation::Table(n),
            Kind::Equation => Citation::Equation(n),
        }
    }
}

fn number(s: &str, kind: Kind) -> Option<Number> {
    let parts: Option<Vec<u32>> = s.split('.').map(|p| p.parse().ok()).collect();
    parts.filter(|p| kind.parts_ok(p.len())).map(Number)
}

impl Source {
    pub fn parse(text: &str) -> Result<Source, SourceError> {
        let unknown = |piece: &str| SourceError::Unknown {
            source_text: text.into(),
            piece: piece.into(),
        };
        let mut citations = Vec::new();
        let mut last: Option<Kind> = None;
        for piece in text
            .split([',', ';', '(', ')'])
            .map(str::trim)
            .filter(|p| !p.is_empty())
        {
            let lower = piece.to_lowercase();
            let words: Vec<&str> = lower.split_whitespace().collect();
            let int = |w: &str| w.parse::<u32>().map_err(|_| unknown(piece));
            match words.as_slice() {
                ["issue", n] => {
                    citations.push(Citation::Issue(int(n)?));
                    last = None;
                    continue;
                }
                ["ch.", n] => {
                    citations.push(Citation::Chapter(int(n)?));
                    last = None;
                    continue;
                }
                ["ch.", n, "conclusions"] => {
                    citations.push(Citation::Conclusions(int(n)?));
                    last = None;
                    continue;
                }
                _ => {}
            }
            let (kind, rest) = if let Some(r) = lower.strip_prefix('§') {
                (Kind::Section, r)
            } else if let Some((head, r)) = lower.split_once(' ') {
                let k = match head {
                    "fig." | "figs." => Kind::Figure,
                    "eq." | "eqs." => Kind::Equation,
                    "table" | "tables" | "tab." => Kind::Table,
                    _ => return Err(unknown(piece)),
                };
                (k, r)
            } else {
                match last {
                    Some(k) if lower.starts_with(|c: char| c.is_ascii_digit()) => (k, &lower[..]),
                    _ => return Err(unknown(piece)),
                }
            };
            let rest = rest.trim();
            let bad = || SourceError::BadNumber {
                source_text: text.into(),
                piece: piece.into(),
                kind: kind.name(),
            };
            match rest.split_once(['–', '-']) {
                Some((a, b)) => {
                    let (a, b) = (
                        number(a.trim(), kind).ok_or_else(bad)?,
                        number(b.trim(), kind).ok_or_else(bad)?,
                    );
                    let (depth, same) = (a.0.len(), a.0[..a.0.len() - 1] == b.0[..b.0.len() - 1]);
                    if a.0.len() != b.0.len() || !same || a.0[depth - 1] > b.0[depth - 1] {
                        return Err(SourceError::BadRange {
                            source_text: text.into(),
                            piece: piece.into(),
                        });
                    }
                    for k in a.0[depth - 1]..=b.0[depth - 1] {
                        let mut n = a.0.clone();
                        n[depth - 1] = k;
                        citations.push(kind.cite(Number(n)));
                    }
                }
                None => citations.push(kind.cite(number(rest, kind).ok_or_else(bad)?)),
            }
            last = Some(kind);
        }
        if citations.is_empty() {
            return Err(SourceError::Empty);
        }
        Ok(Source {
            text: text.into(),
            citations,
        })
    }

    /// Whether at least one citation is a place in the thesis (not only a project issue).
    pub fn cites_thesis(&self) -> bool {
        self.citations
            .iter()
            .any(|c| !matches!(c, Citation::Issue(_)))
    }
}

impl fmt::Display for Source {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}
