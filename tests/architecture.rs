//! The architecture map (ARCHITECTURE.md) is checked against the code: every top-level module of
//! `src/` is on exactly one layer of the map's `layers` block, and every path from one top-level
//! module into another (`crate::m`, `crate::{m, ..}`, `super::` chains that reach the crate root,
//! and `porestudy::m` in the binary's `cli`) goes to the same or a lower layer, unless the map's
//! `allowed-upward-imports` block lists that pair with a reason. Comments (including doc links),
//! string and character literals do not count: they are not dependencies.
//!
//! The checker is plain std Rust over the source text; the unit tests at the bottom prove that it
//! fails on a synthetic upward import, a missing module, a stale exception and a `super::` escape.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

/// The machine-readable part of ARCHITECTURE.md.
#[derive(Debug, Default)]
struct Map {
    /// module → (layer index, bottom = 0; layer name)
    layer_of: BTreeMap<String, (usize, String)>,
    /// (from, to) → reason
    allowed: BTreeMap<(String, String), String>,
}

/// The lines of the fenced block opened by "```<tag>" (without the fences), with line numbers.
fn fenced<'a>(text: &'a str, tag: &str) -> Result<Vec<(usize, &'a str)>, String> {
    let mut out = None;
    let mut cur: Option<Vec<(usize, &str)>> = None;
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        match &mut cur {
            None if t.starts_with("```") && t[3..].trim() == tag => {
                if out.is_some() {
                    return Err(format!("ARCHITECTURE.md: two ```{tag} blocks"));
                }
                cur = Some(Vec::new());
            }
            Some(v) if t == "```" => {
                out = Some(std::mem::take(v));
                cur = None;
            }
            Some(v) => v.push((i + 1, line)),
            None => {}
        }
    }
    if cur.is_some() {
        return Err(format!("ARCHITECTURE.md: unterminated ```{tag} block"));
    }
    out.ok_or_else(|| format!("ARCHITECTURE.md: no ```{tag} block"))
}

fn parse_map(text: &str) -> Result<Map, String> {
    let mut map = Map::default();
    let mut layer = 0;
    for (ln, line) in fenced(text, "layers")? {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let (name, mods) = line
            .split_once(':')
            .ok_or_else(|| format!("ARCHITECTURE.md:{ln}: expected `layer: module ...`"))?;
        let mods: Vec<&str> = mods.split_whitespace().collect();
        if mods.is_empty() {
            return Err(format!(
                "ARCHITECTURE.md:{ln}: layer `{}` has no module",
                name.trim()
            ));
        }
        for m in mods {
            if map
                .layer_of
                .insert(m.to_string(), (layer, name.trim().to_string()))
                .is_some()
            {
                return Err(format!("ARCHITECTURE.md:{ln}: module `{m}` on two layers"));
            }
        }
        layer += 1;
    }
    for (ln, line) in fenced(text, "allowed-upward-imports")? {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let bad = || format!("ARCHITECTURE.md:{ln}: expected `from -> to: reason`");
        let (pair, reason) = line.split_once(':').ok_or_else(bad)?;
        let (from, to) = pair.split_once("->").ok_or_else(bad)?;
        if reason.trim().is_empty() {
            return Err(format!("ARCHITECTURE.md:{ln}: exception without a reason"));
        }
        map.allowed
            .insert((from.trim().into(), to.trim().into()), reason.trim().into());
    }
    Ok(map)
}

/// Source text with comments (nested block comments too), string literals (plain, byte, raw)
/// and character literals replaced by spaces; newlines are kept so that line numbers stay true.
fn strip(src: &str) -> String {
    let c: Vec<char> = src.chars().collect();
    let mut out = String::with_capacity(src.len());
    let blank = |out: &mut String, s: &[char]| {
        for &ch in s {
            out.push(if ch == '\n' { '\n' } else { ' ' });
        }
    };
    let ident = |ch: char| ch.is_alphanumeric() || ch == '_';
    let mut i = 0;
    while i < c.len() {
        // an `r` that starts a raw string follows no identifier character, or a lone `b`/`c`
        // prefix (`br"…"`, `cr"…"`)
        let prev_ident = i > 0
            && ident(c[i - 1])
            && !(matches!(c[i - 1], 'b' | 'c') && (i < 2 || !ident(c[i - 2])));
        let start = i;
        if c[i] == '/' && c.get(i + 1) == Some(&'/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if c[i] == '/' && c.get(i + 1) == Some(&'*') {
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
        } else if c[i] == 'r' && !prev_ident && matches!(c.get(i + 1), Some('"') | Some('#')) && {
            let mut j = i + 1;
            while c.get(j) == Some(&'#') {
                j += 1;
            }
            c.get(j) == Some(&'"')
        } {
            // raw string r#"..."#: ends at `"` followed by as many `#`
            let mut j = i + 1;
            let mut hashes = 0;
            while c[j] == '#' {
                hashes += 1;
                j += 1;
            }
            j += 1;
            loop {
                if j >= c.len() {
                    break;
                }
                if c[j] == '"' && (1..=hashes).all(|k| c.get(j + k) == Some(&'#')) {
                    j += 1 + hashes;
                    break;
                }
                j += 1;
            }
            i = j;
        } else if c[i] == '"' {
            i += 1;
            while i < c.len() && c[i] != '"' {
                i += if c[i] == '\\' { 2 } else { 1 };
            }
            i += 1;
        } else if c[i] == '\'' {
            // a char literal ('x', '\n', '\u{..}', '\'') or a lifetime/label ('a)
            if c.get(i + 1) == Some(&'\\') {
                let mut j = i + 3;
                while j < c.len() && c[j] != '\'' {
                    j += 1;
                }
                i = j + 1;
            } else if c.get(i + 2) == Some(&'\'') {
                i += 3;
            } else {
                out.push('\'');
                i += 1;
                continue;
            }
        } else {
            out.push(c[i]);
            i += 1;
            continue;
        }
        let end = i.min(c.len());
        blank(&mut out, &c[start..end]);
    }
    out
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Ident(String),
    Path, // ::
    Open,
    Close,
    Comma,
    Other(char),
}

fn tokens(src: &str) -> Vec<(usize, Tok)> {
    let c: Vec<char> = src.chars().collect();
    let mut out = Vec::new();
    let (mut i, mut line) = (0, 1);
    while i < c.len() {
        let ch = c[i];
        if ch == '\n' {
            line += 1;
            i += 1;
        } else if ch.is_whitespace() {
            i += 1;
        } else if ch.is_alphanumeric() || ch == '_' {
            let s = i;
            while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
                i += 1;
            }
            out.push((line, Tok::Ident(c[s..i].iter().collect())));
        } else if ch == ':' && c.get(i + 1) == Some(&':') {
            out.push((line, Tok::Path));
            i += 2;
        } else {
            out.push((
                line,
                match ch {
                    '{' => Tok::Open,
                    '}' => Tok::Close,
                    ',' => Tok::Comma,
                    o => Tok::Other(o),
                },
            ));
            i += 1;
        }
    }
    out
}

/// The first names of the items of a `{ .. }` group starting at `toks[i]` (== Open).
fn group_heads(toks: &[(usize, Tok)], mut i: usize) -> Vec<String> {
    let mut heads = Vec::new();
    let mut depth = 0;
    let mut at_item_start = false;
    while i < toks.len() {
        match &toks[i].1 {
            Tok::Open => {
                depth += 1;
                at_item_start = depth == 1;
            }
            Tok::Close => {
                depth -= 1;
                if depth == 0 {
                    break;
                }
            }
            Tok::Comma if depth == 1 => at_item_start = true,
            Tok::Ident(s) if at_item_start => {
                heads.push(s.clone());
                at_item_start = false;
            }
            _ => at_item_start = false,
        }
        i += 1;
    }
    heads
}

/// One path from a module into a top-level module: (line, target top-level module).
/// `module` is the file's module path (`["mechanics", "dem", "explicit"]`); `extern_name` is the
/// library's crate name when scanning the binary (its `porestudy::m` paths name library modules).
fn imports(src: &str, module: &[String], extern_name: Option<&str>) -> Vec<(usize, String)> {
    let toks = tokens(&strip(src));
    let mut out = Vec::new();
    let mut depth = 0usize;
    let mut inline: Vec<(String, usize)> = Vec::new(); // inline `mod x {` and its brace depth
    let ident = |k: usize| match toks.get(k) {
        Some((_, Tok::Ident(s))) => Some(s.as_str()),
        _ => None,
    };
    let is = |k: usize, t: &Tok| toks.get(k).map(|x| &x.1) == Some(t);
    let mut k = 0;
    while k < toks.len() {
        let line = toks[k].0;
        match &toks[k].1 {
            Tok::Open => depth += 1,
            Tok::Close => {
                depth = depth.saturating_sub(1);
                if inline.last().is_some_and(|(_, d)| *d == depth) {
                    inline.pop();
                }
            }
            Tok::Ident(s) if s == "mod" && ident(k + 1).is_some() && is(k + 2, &Tok::Open) => {
                inline.push((ident(k + 1).unwrap_or_default().to_string(), depth));
            }
            Tok::Ident(s)
                if (s == "crate" || Some(s.as_str()) == extern_name)
                    && is(k + 1, &Tok::Path)
                    && !(k > 0 && (is(k - 1, &Tok::Other('$')) || is(k - 1, &Tok::Path))) =>
            {
                let targets = if is(k + 2, &Tok::Open) {
                    group_heads(&toks, k + 2)
                } else {
                    ident(k + 2)
                        .map(|t| vec![t.to_string()])
                        .unwrap_or_default()
                };
                let prefix = if s == "crate" { "" } else { "lib:" };
                for t in targets.into_iter().filter(|t| t != "self") {
                    out.push((line, format!("{prefix}{t}")));
                }
            }
            Tok::Ident(s) if s == "super" && !(k > 0 && is(k - 1, &Tok::Path)) => {
                // super::super::…::x, relative to the (inline) module this token is in
                let mut here: Vec<String> = module.to_vec();
                here.extend(inline.iter().map(|(m, _)| m.clone()));
                let mut j = k;
                let mut ups = 0;
                while ident(j) == Some("super") && is(j + 1, &Tok::Path) {
                    ups += 1;
                    j += 2;
                }
                if ups >= here.len() {
                    // reached the crate root: the next name is a top-level module
                    let targets = if is(j, &Tok::Open) {
                        group_heads(&toks, j)
                    } else if let Some(t) = ident(j) {
                        vec![t.to_string()]
                    } else {
                        vec!["*".to_string()] // `super::*` at the root: everything
                    };
                    out.extend(targets.into_iter().map(|t| (line, t)));
                }
                k = j.max(k + 1);
                continue;
            }
            _ => {}
        }
        k += 1;
    }
    out
}

/// The module path of a file under `src/` and whether it belongs to the binary.
fn module_of(rel: &str) -> (Vec<String>, bool) {
    let stem = rel.trim_end_matches(".rs");
    let mut parts: Vec<String> = stem.split('/').map(str::to_string).collect();
    if parts.last().is_some_and(|p| p == "mod") {
        parts.pop();
    }
    let bin = parts.first().is_some_and(|p| p == "cli" || p == "main");
    if parts.len() == 1 && (parts[0] == "lib" || parts[0] == "main") {
        parts.clear(); // the crate roots
    }
    (parts, bin)
}

/// `mod x;` / `pub mod x;` declarations of a crate root.
fn root_modules(src: &str) -> BTreeSet<String> {
    let toks = tokens(&strip(src));
    let mut out = BTreeSet::new();
    for w in toks.windows(3) {
        if let (Tok::Ident(m), Tok::Ident(name), Tok::Other(';')) = (&w[0].1, &w[1].1, &w[2].1) {
            if m == "mod" {
                out.insert(name.clone());
            }
        }
    }
    out
}

/// What the checker found: the violations of the map, and every (from, to) pair of distinct
/// top-level modules that some code path links (so a test can see that the scan sees code).
#[derive(Debug, Default)]
struct Report {
    errors: Vec<String>,
    pairs: BTreeSet<(String, String)>,
}

/// All violations of the map by the given crate roots and source files (`rel` paths under src/).
fn check(map: &Map, lib_rs: &str, main_rs: &str, files: &[(String, String)]) -> Vec<String> {
    scan(map, lib_rs, main_rs, files).errors
}

fn scan(map: &Map, lib_rs: &str, main_rs: &str, files: &[(String, String)]) -> Report {
    let mut errs = Vec::new();
    let mut pairs = BTreeSet::new();
    let lib_mods = root_modules(lib_rs);
    let bin_mods = root_modules(main_rs);
    let all: BTreeSet<String> = lib_mods.union(&bin_mods).cloned().collect();
    for m in &all {
        if !map.layer_of.contains_key(m) {
            errs.push(format!(
                "module `{m}` of src/ is on no layer of ARCHITECTURE.md"
            ));
        }
    }
    for m in map.layer_of.keys() {
        if !all.contains(m) {
            errs.push(format!(
                "ARCHITECTURE.md places `{m}`, which src/lib.rs and src/main.rs do not declare"
            ));
        }
    }
    let mut used = BTreeSet::new();
    for (rel, text) in files {
        let (module, bin) = module_of(rel);
        let Some(from) = module.first() else { continue };
        let ext = if bin { Some("porestudy") } else { None };
        for (line, target) in imports(text, &module, ext) {
            // in the binary, `crate::x` is a binary module and `porestudy::x` a library one
            let to = target.strip_prefix("lib:").unwrap_or(&target).to_string();
            if to == *from {
                continue;
            }
            let known = if bin && !target.starts_with("lib:") {
                &bin_mods
            } else {
                &lib_mods
            };
            if to == "*" || !known.contains(&to) {
                errs.push(format!("src/{rel}:{line}: `{from}` reaches `{to}` at the crate root, not a known top-level module"));
                continue;
            }
            pairs.insert((from.clone(), to.clone()));
            let (Some((lf, nf)), Some((lt, nt))) = (map.layer_of.get(from), map.layer_of.get(&to))
            else {
                continue; // reported above as missing from the map
            };
            if lt > lf {
                let pair = (from.clone(), to.clone());
                if map.allowed.contains_key(&pair) {
                    used.insert(pair);
                } else {
                    errs.push(format!(
                        "src/{rel}:{line}: `{from}` (layer {lf} `{nf}`) imports `{to}` (layer {lt} `{nt}`), \
                         above it; fix the import or list `{from} -> {to}: reason` in ARCHITECTURE.md"
                    ));
                }
            }
        }
    }
    for pair in map.allowed.keys() {
        let upward = match (map.layer_of.get(&pair.0), map.layer_of.get(&pair.1)) {
            (Some((a, _)), Some((b, _))) => b > a,
            _ => false,
        };
        if !upward || !used.contains(pair) {
            errs.push(format!(
                "ARCHITECTURE.md allows `{} -> {}`, but no such upward import exists: remove it",
                pair.0, pair.1
            ));
        }
    }
    Report {
        errors: errs,
        pairs,
    }
}

fn rs_files(dir: &Path, root: &Path, out: &mut Vec<(String, String)>) {
    let mut entries: Vec<PathBuf> = fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rs_files(&p, root, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            let rel = p
                .strip_prefix(root)
                .expect("under src")
                .to_string_lossy()
                .replace('\\', "/");
            let text = fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            out.push((rel, text));
        }
    }
}

#[test]
fn the_code_follows_the_architecture_map() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let doc = fs::read_to_string(root.join("ARCHITECTURE.md")).expect("ARCHITECTURE.md");
    let map = parse_map(&doc).unwrap_or_else(|e| panic!("{e}"));
    let src = root.join("src");
    let mut files = Vec::new();
    rs_files(&src, &src, &mut files);
    assert!(files.len() > 50, "scanned only {} files", files.len());
    let lib = fs::read_to_string(src.join("lib.rs")).expect("src/lib.rs");
    let main = fs::read_to_string(src.join("main.rs")).expect("src/main.rs");
    let report = scan(&map, &lib, &main, &files);
    let errs = &report.errors;
    assert!(
        errs.is_empty(),
        "ARCHITECTURE.md and src/ disagree:\n{}",
        errs.join("\n")
    );
    // the scan sees the dependencies that the map's rules name (a scanner that found nothing
    // would pass vacuously)
    for (from, to) in [
        ("geometry", "packing"),
        ("mechanics", "pendular"),
        ("study", "mechanics"),
        ("runner", "store"),
        ("report", "analysis"),
        ("cli", "runner"),
    ] {
        assert!(
            report.pairs.contains(&(from.to_string(), to.to_string())),
            "the scan no longer sees `{from}` using `{to}`; update the rules in ARCHITECTURE.md §2"
        );
    }
}

#[test]
fn the_map_is_at_most_200_lines() {
    let doc = fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("ARCHITECTURE.md"))
        .expect("ARCHITECTURE.md");
    let n = doc.lines().count();
    assert!(n <= 200, "ARCHITECTURE.md has {n} lines; the map is at most 200 (details go to module docs, measurements to BENCHMARKS.md)");
}

// --- the checker itself, on synthetic sources -------------------------------------------------

const MAP: &str = "intro\n```layers\n# bottom-up\nbase: low other\nmid: mid\ntop: high cli\n```\n\
                   ```allowed-upward-imports\n# from -> to: reason\n```\n";
const LIB: &str = "pub mod low;\npub mod other;\npub mod mid;\npub mod high;\n";
const MAIN: &str = "mod cli;\nfn main() {}\n";

fn files(list: &[(&str, &str)]) -> Vec<(String, String)> {
    list.iter()
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect()
}

fn errors(map: &str, list: &[(&str, &str)]) -> Vec<String> {
    check(&parse_map(map).expect("map"), LIB, MAIN, &files(list))
}

#[test]
fn checker_accepts_downward_and_same_layer_imports() {
    let errs = errors(
        MAP,
        &[
            ("low/mod.rs", "use crate::other::X;\n"),
            (
                "mid.rs",
                "use crate::{low::A, other::{B, C}};\nfn f() { crate::low::g(); }\n",
            ),
            (
                "high/deep/x.rs",
                "use super::super::super::mid::Y;\nuse super::sibling;\n",
            ),
            (
                "cli/mod.rs",
                "use porestudy::high::Z;\nuse crate::cli::w;\n",
            ),
        ],
    );
    assert!(errs.is_empty(), "{errs:?}");
}

#[test]
fn checker_fails_on_a_synthetic_upward_import() {
    let errs = errors(
        MAP,
        &[("low/a.rs", "fn f() {}\n\nuse crate::mid::Thing;\n")],
    );
    assert_eq!(errs.len(), 1, "{errs:?}");
    assert!(
        errs[0].contains("src/low/a.rs:3") && errs[0].contains("`low`"),
        "{errs:?}"
    );
    // inside a use group, through super:: to the root, and from an inline module
    for src in [
        "use crate::{other::A, high::B};",
        "use super::super::high::B;",
        "mod tests { use super::super::super::high::B; }",
        "fn f() { let x = crate::high::make(); }",
    ] {
        let errs = errors(MAP, &[("low/b.rs", src)]);
        assert_eq!(errs.len(), 1, "{src}: {errs:?}");
        assert!(errs[0].contains("imports `high`"), "{src}: {errs:?}");
    }
}

#[test]
fn checker_ignores_comments_strings_and_inner_modules() {
    let src = "//! see [`crate::high`]\n/* crate::high /* nested */ crate::high */\n\
               const S: &str = \"crate::high\"; const R: &str = r#\"crate::high\"#;\n\
               const B: &[u8] = br\"\\\"; const D: &str = \"crate::high\";\n\
               const C: char = '\"'; fn f<'a>(x: &'a str) {}\n\
               mod tests { use super::*; use super::helper; }\nuse super::other::Ok;\n";
    assert!(errors(MAP, &[("low/c.rs", src)]).is_empty());
}

#[test]
fn checker_accepts_a_listed_exception_and_rejects_a_stale_one() {
    let with = MAP.replace("# from -> to: reason\n", "low -> high: a reason\n");
    let up = [("low/a.rs", "use crate::high::B;\n")];
    assert!(errors(&with, &up).is_empty());
    let errs = errors(&with, &[("low/a.rs", "use crate::other::B;\n")]);
    assert!(
        errs.len() == 1 && errs[0].contains("no such upward import"),
        "{errs:?}"
    );
    let no_reason = MAP.replace("# from -> to: reason\n", "low -> high:\n");
    assert!(parse_map(&no_reason).is_err());
}

#[test]
fn checker_fails_when_a_module_is_missing_from_the_map_or_unknown() {
    let missing = MAP.replace("base: low other", "base: low");
    let errs = errors(&missing, &[]);
    assert!(errs.len() == 1 && errs[0].contains("`other`"), "{errs:?}");
    let extra = MAP.replace("mid: mid", "mid: mid ghost");
    let errs = errors(&extra, &[]);
    assert!(errs.len() == 1 && errs[0].contains("`ghost`"), "{errs:?}");
    let errs = errors(MAP, &[("mid.rs", "use crate::nowhere::X;\n")]);
    assert!(errs.len() == 1 && errs[0].contains("`nowhere`"), "{errs:?}");
}
