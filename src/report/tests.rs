//! Composition of a report from its registered sections, and the thesis-claim lines of a
//! mechanics-only study (no dataset needed: a hand-made summary).

use super::*;
use crate::analysis::mech::{ChiBin, MechConfig, Stat};

fn stat(mean: f64) -> Stat {
    Stat {
        mean,
        ci95: f64::NAN,
        n: 1,
    }
}

/// One with-trap mechanics configuration: saturated χ^m = 0.9, a gap of 0.05 in one bin.
fn mech_config() -> MechConfig {
    let bin = ChiBin {
        sw_lo: 0.5,
        sw_hi: 0.55,
        sw: stat(0.52),
        chi_macro: stat(0.8),
        chi_micro: stat(0.76),
        gap: stat(0.05),
        above_sw: stat(0.35),
    };
    MechConfig {
        config_id: 0,
        family: "trapping=with;side=open".into(),
        trapping: "with".into(),
        n: 1000.0,
        n_runs: 1,
        solver: "quasi-static".into(),
        pc_norm: vec![0.0, 5.0],
        sw: vec![stat(1.0), stat(0.52)],
        eps11: vec![stat(0.0), stat(1e-5)],
        dsig_c: vec![stat(0.0), stat(1e3)],
        chi_macro: vec![stat(1.0), stat(0.8)],
        chi_micro: vec![stat(0.9), stat(0.76)],
        bins: vec![bin],
        sat_chi_macro: stat(0.95),
        sat_chi_micro: stat(0.9),
        sat_gap: stat(0.05),
        r2: stat(0.999),
        r2_min: 0.999,
        hysteresis: stat(0.01),
        hysteresis_max: 0.01,
        e_oed: stat(5e7),
        porosity: stat(0.42),
        z: stat(3.9),
        z_mechanical: stat(4.1),
        rattlers: stat(0.1),
        steps_unseated: 0,
        local: Vec::new(),
        seconds: [f64::NAN, 1.0, 2.0],
    }
}

fn prov() -> Provenance {
    Provenance {
        dataset_spec_hash: "0123456789abcdef".into(),
        data_revisions: vec![("abc".into(), 1)],
        analysis_revision: "abc".into(),
        date: "2026-01-01 00:00 UTC".into(),
    }
}

const MECH_CLAIMS: &str = r#"
[[mechanics]]
quantity = "saturated_chi"
value = 1.0
direction = "above"
origin = "thesis"
text = "Terzaghi: χ = 1"
condition = "saturated"
source = "§6.2"

[[mechanics]]
quantity = "chi_gap_max"
n = 40000
at = 0.0
gap = "relative"
value = 0.1
origin = "thesis"
text = "|χ^M − χ^m|/χ^M < 10 %"
condition = "with trapping, N = 40,000"
source = "§6.3"

[[mechanics]]
quantity = "swelling"
trapping = "without"
value = 0.0
direction = "above"
origin = "thesis"
text = "swells"
condition = "without trapping"
source = "fig. 4.8"
"#;

#[test]
fn sections_compose_in_registered_order() {
    let names: Vec<&str> = SECTIONS.iter().map(|s| s.name).collect();
    assert_eq!(
        names,
        [
            "header",
            "thesis",
            "configurations",
            FIGURES,
            mech::SECTION,
            super::verdict::SECTION,
            pendular::SECTION,
            "specification"
        ]
    );
    let study = Study::quickstart().unwrap();
    let s = Summary {
        mech: vec![mech_config()],
        ..Default::default()
    };
    let refs = claim::parse(MECH_CLAIMS, "test").unwrap();
    let md = markdown(&study, &s, &[], &prov(), &refs);
    let at = |h: &str| md.find(h).unwrap_or_else(|| panic!("no {h} in\n{md}"));
    let order = [
        "# ",
        "## Our numbers beside the thesis",
        "## Configurations",
        "## Figures",
        "## Mechanics: oedometer drainage and Bishop's χ",
        "### Thesis claims, evaluated at every N of this study",
        "### Configurations (mechanics)",
        "### χ by saturation",
        "## Study specification",
    ];
    for w in order.windows(2) {
        assert!(at(w[0]) < at(w[1]), "{} before {}", w[0], w[1]);
    }
    // No pendular data: no pendular section. The specification closes the report.
    assert!(!md.contains("## Pendular"), "{md}");
    assert!(md.ends_with("```\n"), "{md}");
}

#[test]
fn a_mechanics_only_study_points_to_its_claims() {
    let study = Study::quickstart().unwrap();
    let s = Summary {
        mech: vec![mech_config()],
        ..Default::default()
    };
    let refs = claim::parse(MECH_CLAIMS, "test").unwrap();
    let md = markdown(&study, &s, &[], &prov(), &refs);
    assert!(!md.contains("(no thesis reference numbers"), "{md}");
    assert!(
        md.contains("its thesis claims on the mechanics are evaluated in their sections below"),
        "{md}"
    );
    let row = |q: &str| {
        md.lines()
            .find(|l| l.starts_with(&format!("| {q} |")))
            .unwrap_or_else(|| panic!("no {q} row in\n{md}"))
            .to_string()
    };
    // 0.9 < 1 with direction "above": a miss; 0.05 ≤ 0.1 ("below" by default): a hit.
    assert!(row("SaturatedChi").ends_with("| **miss** |"), "{md}");
    let gap = row("ChiGapMax");
    assert!(gap.ends_with("| hit |"), "{gap}");
    // The thesis text's `|` are escaped, and the thesis's condition is shown.
    assert!(
        gap.starts_with(
            "| ChiGapMax | \\|χ^M − χ^m\\|/χ^M < 10 % | with trapping, N = 40,000 | §6.3 | c000 | 1000 | with |"
        ),
        "{gap}"
    );
    // No without-trap configuration.
    assert!(
        row("Swelling").contains("| not measured (no without-trap configuration) | – |"),
        "{md}"
    );
    // Every table row has as many cells as its header.
    // (An escaped `\|` has a backslash before it, so " | " counts only the separators.)
    for q in ["SaturatedChi", "ChiGapMax", "Swelling"] {
        assert_eq!(row(q).matches(" | ").count(), 8, "{}", row(q));
    }
}

#[test]
fn a_study_without_claims_says_so_once() {
    let study = Study::quickstart().unwrap();
    let s = Summary {
        mech: vec![mech_config()],
        ..Default::default()
    };
    let md = markdown(&study, &s, &[], &prov(), &claim::References::default());
    assert_eq!(
        md.matches("(no thesis reference numbers for this study)")
            .count(),
        1,
        "{md}"
    );
    assert!(!md.contains("### Thesis claims"), "{md}");
    // Claims whose data this dataset lacks (pendular claims, no pendular runs).
    let refs = claim::parse(
        "[[pendular]]\nquantity = \"pendular_share\"\nrange = [0.03, 0.05]\ntext = \"t\"\norigin = \"thesis\"\ncondition = \"c\"\nsource = \"§7.4.1\"\n",
        "test",
    )
    .unwrap();
    let md = markdown(&study, &s, &[], &prov(), &refs);
    assert!(
        md.contains("(no thesis reference numbers that this dataset measures)"),
        "{md}"
    );
}
