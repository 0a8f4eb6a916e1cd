//! Every row of studies/references/*.toml cites places that exist in the thesis (issue 25,
//! Deliver 6): its sections, figures, tables and equations against the thesis's own numbers in
//! tests/fixtures/thesis/numbers.toml (made once by scripts/thesis_numbers.py from the thesis's
//! plain text; numbers only). The test reads the fixture, never the thesis.
#![cfg(feature = "analysis")]

use porestudy::report::claim::{self, Citation, Origin, References};
use std::collections::BTreeSet;
use std::path::Path;

/// The thesis's numbers (the body; the back matter's are numbered on in chapter 7 by the text
/// and are not accepted as citations).
struct Thesis {
    chapters: BTreeSet<u32>,
    conclusions: BTreeSet<u32>,
    sections: BTreeSet<String>,
    figures: BTreeSet<String>,
    tables: BTreeSet<String>,
    equations: BTreeSet<String>,
}

fn thesis() -> Thesis {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/thesis/numbers.toml");
    let v: toml::Table = std::fs::read_to_string(&path)
        .unwrap()
        .parse()
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let strs = |k: &str| -> BTreeSet<String> {
        v[k].as_array()
            .unwrap_or_else(|| panic!("{k}"))
            .iter()
            .map(|x| x.as_str().unwrap().to_string())
            .collect()
    };
    let ints = |k: &str| -> BTreeSet<u32> {
        v[k].as_array()
            .unwrap_or_else(|| panic!("{k}"))
            .iter()
            .map(|x| x.as_integer().unwrap() as u32)
            .collect()
    };
    Thesis {
        chapters: ints("chapters"),
        conclusions: ints("conclusions"),
        sections: strs("sections"),
        figures: strs("figures"),
        tables: strs("tables"),
        equations: strs("equations"),
    }
}

impl Thesis {
    fn has(&self, c: &Citation) -> bool {
        match c {
            Citation::Chapter(k) => self.chapters.contains(k),
            Citation::Conclusions(k) => self.conclusions.contains(k),
            Citation::Section(n) => self.sections.contains(&n.to_string()),
            Citation::Figure(n) => self.figures.contains(&n.to_string()),
            Citation::Table(n) => self.tables.contains(&n.to_string()),
            Citation::Equation(n) => self.equations.contains(&n.to_string()),
            Citation::Issue(_) => true,
        }
    }
    /// Every problem of a reference file: a citation the thesis does not have, and a row that
    /// cites no place in the thesis yet calls its threshold the thesis's.
    fn problems(&self, file: &str, refs: &References) -> Vec<String> {
        let mut out = Vec::new();
        for c in &refs.claims {
            for cit in c.source.citations.iter().filter(|cit| !self.has(cit)) {
                out.push(format!(
                    "{file}, line {}: {} cites {cit}, which is not in the thesis",
                    c.line,
                    c.quantity.name()
                ));
            }
            if !c.source.cites_thesis() && c.origin == Origin::Thesis {
                out.push(format!(
                    "{file}, line {}: {} cites no place in the thesis but its origin is \"thesis\"",
                    c.line,
                    c.quantity.name()
                ));
            }
        }
        out
    }
}

#[test]
fn every_reference_row_cites_places_that_exist_in_the_thesis() {
    let th = thesis();
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/references");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 12, "{files:?}");
    let mut problems = Vec::new();
    let mut rows = 0;
    for f in &files {
        let name = f.display().to_string();
        let refs = claim::parse(&std::fs::read_to_string(f).unwrap(), &name)
            .unwrap_or_else(|e| panic!("{e}"));
        rows += refs.claims.len();
        problems.extend(th.problems(&name, &refs));
    }
    assert!(rows > 100, "{rows} rows");
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

/// The check fails on a row citing the invented §7.4.3, a figure of the back matter (the
/// appendix's fig. 7.17) and an equation past chapter 6's last (eq. 6.10).
#[test]
fn a_row_citing_a_place_the_thesis_lacks_fails() {
    let th = thesis();
    let text = "[[pendular]]\nquantity = \"chi_gap_max\"\ntrapping = \"with\"\nat = 0.05\ngap = \"relative\"\nvalue = 0.10\norigin = \"thesis\"\ntext = \"< 10 % with bridges\"\ncondition = \"Fun+Pen\"\nsource = \"§7.4.3 (figs. 7.14, 7.17), eq. 6.10\"\n\n[[mechanics]]\nquantity = \"saturated_gap\"\nvalue = 0.02\norigin = \"thesis\"\ntext = \"t\"\ncondition = \"c\"\nsource = \"issue 14\"\n";
    let refs = claim::parse(text, "bad.toml").unwrap();
    let p = th.problems("bad.toml", &refs);
    assert_eq!(p.len(), 4, "{p:?}");
    // Claims come by section: the [[mechanics]] row first.
    assert!(
        p[0].contains("line 13") && p[0].contains("no place in the thesis"),
        "{p:?}"
    );
    assert!(
        p[1].contains("bad.toml, line 2") && p[1].contains("§7.4.3"),
        "{p:?}"
    );
    assert!(p[2].contains("fig. 7.17"), "{p:?}");
    assert!(p[3].contains("eq. 6.10"), "{p:?}");
    // The same row with §7.4.2's own place passes.
    let good = text.replace("§7.4.3 (figs. 7.14, 7.17), eq. 6.10", "§7.4.2, fig. 7.14");
    let refs = claim::parse(&good, "good.toml").unwrap();
    assert_eq!(th.problems("good.toml", &refs).len(), 1);
}

/// The fixture is the thesis's structure: seven chapters, §7.4.2 but no §7.4.3, figs. 7.14 and
/// 7.16 (the χ gaps), eqs. 6.4 and 6.7 (χ^M, χ^m), table 4.1 (the PSD).
#[test]
fn the_fixture_holds_the_thesis_numbers_the_claims_use() {
    let th = thesis();
    assert_eq!(th.chapters, (1..=7).collect());
    assert!(th.sections.contains("7.4.2") && !th.sections.contains("7.4.3"));
    assert!(!th.sections.contains("5.5"));
    assert!(th.figures.contains("7.14") && th.figures.contains("7.16"));
    assert!(!th.figures.contains("7.17"));
    assert!(th.equations.contains("6.4") && th.equations.contains("6.7"));
    assert!(th.tables.contains("4.1") && th.tables.len() == 1);
}
