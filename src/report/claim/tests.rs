//! Parsing and evaluation of thesis claims (`report::claim`).

use super::*;

const FILE: &str = "studies/references/x.toml";

fn err(text: &str) -> String {
    parse(text, FILE).unwrap_err().to_string()
}

/// Every shipped reference file parses, and names a study that exists in studies/.
#[test]
fn every_builtin_reference_file_parses() {
    for (name, text) in BUILTIN {
        parse(text, name).unwrap_or_else(|e| panic!("{name}: {e}"));
        let study = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("studies")
            .join(format!("{name}.toml"));
        assert!(study.exists(), "{name}: no study file {}", study.display());
    }
}

#[test]
fn unknown_direction_names_file_line_and_value() {
    let e = err("note = \"x\"\n\n[[mechanics]]\nquantity = \"swelling\"\nvalue = 0.0\ndirection = \"abov\"\ntext = \"t\"\norigin = \"thesis\"\ncondition = \"c\"\nsource = \"§6.2\"\n");
    assert!(
        e.contains(FILE) && e.contains("line 6") && e.contains("abov"),
        "{e}"
    );
}

#[test]
fn unknown_quantity_names_file_line_and_value() {
    // A hydraulic quantity is not a mechanics one.
    let e = err(
        "[[mechanics]]\nvalue = 0.0\nquantity = \"residual_sw\"\ntext = \"t\"\norigin = \"thesis\"\ncondition = \"c\"\nsource = \"§6.2\"\n",
    );
    assert!(
        e.contains(FILE) && e.contains("line 3") && e.contains("residual_sw"),
        "{e}"
    );
    let e = err(
        "[[reference]]\nquantity = \"alpah\"\nvalue = 1\ncondition = \"c\"\nsource = \"§4.2.2\"\n",
    );
    assert!(e.contains("line 2") && e.contains("alpah"), "{e}");
}

#[test]
fn unknown_protocol_names_file_line_and_value() {
    for (key, bad) in [
        ("side", "opne"),
        ("trapping", "witout"),
        ("cascade", "perstep"),
    ] {
        let e = err(&format!(
            "[[reference]]\nquantity = \"residual_sw\"\nn = 1000\n{key} = \"{bad}\"\nvalue = 0.2\ncondition = \"c\"\nsource = \"§4.2.2\"\n"
        ));
        assert!(
            e.contains(FILE) && e.contains("line 4") && e.contains(bad),
            "{key}: {e}"
        );
    }
    let e = err("[[pendular]]\nquantity = \"wrc_shift\"\ntrapping = \"yes\"\nvalue = 0.01\ntext = \"t\"\norigin = \"thesis\"\ncondition = \"c\"\nsource = \"§6.2\"\n");
    assert!(e.contains("line 3") && e.contains("yes"), "{e}");
}

#[test]
fn keys_are_checked_against_the_section_and_quantity() {
    // Missing key: the line of the claim's quantity.
    let e =
        err("\n[[reference]]\nquantity = \"drop_span\"\nn = 1000\nvalue = 6.5\ncondition = \"c\"\nsource = \"§4.2.2\"\n");
    assert!(e.contains("line 3") && e.contains("value_hi"), "{e}");
    // A key of another section.
    let e = err("[[mechanics]]\nquantity = \"swelling\"\nside = \"open\"\nvalue = 0.0\ntext = \"t\"\norigin = \"thesis\"\ncondition = \"c\"\nsource = \"§6.2\"\n");
    assert!(e.contains("line 2") && e.contains("`side`"), "{e}");
    let e = err("[[reference]]\nquantity = \"alpha\"\ntarget = 0.4\nvalue = 2.4\ndirection = \"above\"\ncondition = \"c\"\nsource = \"§4.2.2\"\n");
    assert!(e.contains("`direction`"), "{e}");
    let e = err("[[pendular]]\nquantity = \"pendular_share\"\nrange = [0.03, 0.05]\nvalue = 0.04\ntext = \"t\"\norigin = \"thesis\"\ncondition = \"c\"\nsource = \"§6.2\"\n");
    assert!(e.contains("not both"), "{e}");
    let e = err("[[pendular]]\nquantity = \"pendular_share\"\ntext = \"t\"\norigin = \"thesis\"\ncondition = \"c\"\nsource = \"§6.2\"\n");
    assert!(e.contains("needs `value`"), "{e}");
}

#[test]
fn claims_of_every_domain_parse_to_one_type() {
    let r = parse(
        "note = \"n\"\n[[reference]]\nquantity = \"drop_span\"\nn = 1000\nvalue = 6.5\nvalue_hi = 11.0\nside = \"closed-throats\"\ncascade = \"continuous\"\ncondition = \"c\"\nsource = \"§4.2.2\"\n\
         [[mechanics]]\nquantity = \"chi_above_sw\"\ntrapping = \"without\"\nvalue = 1.0\ndirection = \"above\"\ntext = \"t\"\norigin = \"thesis\"\ncondition = \"c\"\nsource = \"§6.3\"\n\
         [[pendular]]\nquantity = \"pendular_share\"\nrange = [0.03, 0.05]\ntext = \"t\"\norigin = \"thesis\"\ncondition = \"c\"\nsource = \"§7.4.1\"\n",
        FILE,
    )
    .unwrap();
    assert_eq!(r.claims.len(), 3);
    let (h, m, p) = (&r.claims[0], &r.claims[1], &r.claims[2]);
    assert_eq!(h.quantity, Quantity::Hydraulic(HydQuantity::DropSpan));
    assert_eq!(h.expected, Expected::Interval(6.5, 11.0));
    assert_eq!(h.direction, Direction::Near);
    assert_eq!(h.protocol.side, Side::ClosedThroats);
    assert_eq!(
        h.protocol.text(),
        "closed-throats-side with-trap continuous"
    );
    assert_eq!(h.thesis_text(), "6.5 – 11");
    assert_eq!(m.quantity, Quantity::Mechanics(MechQuantity::ChiAboveSw));
    assert_eq!(
        (m.protocol.trapping, m.direction),
        (Trapping::Without, Direction::Above)
    );
    assert_eq!(p.quantity, Quantity::Pendular(PenQuantity::PendularShare));
    assert_eq!((h.line, m.line, p.line), (3, 12, 21));
    assert_eq!(r.of(Domain::Mechanics).len(), 1);
    assert_eq!(r.hydraulic().count(), 1);
}

#[test]
fn verdicts_follow_the_typed_direction() {
    assert_eq!(Direction::Below.verdict(0.5, 1.0), "hit");
    assert_eq!(Direction::Below.verdict(1.5, 1.0), "**miss**");
    assert_eq!(Direction::Above.verdict(1.0, 1.0), "hit");
    assert_eq!(Direction::Above.verdict(0.9, 1.0), "**miss**");
    assert_eq!(Direction::Near.verdict(1.25, 1.0), "+0.250");
    assert_eq!(Direction::Above.verdict(f64::NAN, 1.0), "not measurable");
    let r = parse("[[pendular]]\nquantity = \"pendular_share\"\nrange = [0.03, 0.05]\ntext = \"t\"\norigin = \"thesis\"\ncondition = \"c\"\nsource = \"§6.2\"\n", FILE).unwrap();
    let c = &r.claims[0];
    assert_eq!(c.verdict(0.04), "hit");
    assert_eq!(c.verdict(0.06), "**miss**");
    assert_eq!(c.verdict(f64::NAN), "not measurable");
}

#[test]
fn protocols_match_family_keys_by_their_typed_value() {
    let p = Protocol {
        side: Side::Open,
        trapping: Trapping::Without,
        cascade: Cascade::PerStep,
        aspect: 1.0,
    };
    let fam = "psd=x;aspect=1;porosity=0.4;wall_throat=inscribed;trapping=without;side=open;cascade=per-step";
    assert!(p.matches_family(fam));
    // Older keys without cascade match any.
    assert!(p.matches_family("aspect=1;trapping=without;side=open"));
    assert!(!p.matches_family("aspect=1;trapping=with;side=open"));
    assert!(!p.matches_family("aspect=2;trapping=without;side=open"));
    assert!(!p.matches_family("trapping=without;side=closed-throats"));
    assert!(!p.matches_family("trapping=without;side=open;cascade=continuous"));
    // Every key that `study::expand` writes parses back to its variant.
    for s in <Side as clap::ValueEnum>::value_variants() {
        assert_eq!(from_key::<Side>(s.key()), Some(*s));
    }
    for t in <Trapping as clap::ValueEnum>::value_variants() {
        assert_eq!(from_key::<Trapping>(t.key()), Some(*t));
    }
    for c in <Cascade as clap::ValueEnum>::value_variants() {
        assert_eq!(from_key::<Cascade>(c.key()), Some(*c));
    }
}

/// A mechanics/pendular row in the escaped form of these tests, with `extra` keys.
fn row(section: &str, quantity: &str, extra: &str) -> String {
    format!(
        "[[{section}]]\nquantity = \"{quantity}\"\n{extra}value = 0.01\ntext = \"t\"\ncondition = \"c\"\n"
    )
}

#[test]
fn sources_parse_into_typed_citations() {
    let s = Source::parse(
        "§7.4.2 (figs. 7.14, 7.16); eqs. 6.5–6.6, table 4.1, ch. 5 conclusions, issue 14",
    )
    .unwrap();
    let n = |v: &[u32]| Number(v.to_vec());
    assert_eq!(
        s.citations,
        [
            Citation::Section(n(&[7, 4, 2])),
            Citation::Figure(n(&[7, 14])),
            Citation::Figure(n(&[7, 16])),
            Citation::Equation(n(&[6, 5])),
            Citation::Equation(n(&[6, 6])),
            Citation::Table(n(&[4, 1])),
            Citation::Conclusions(5),
            Citation::Issue(14),
        ]
    );
    assert!(s.cites_thesis());
    assert!(!Source::parse("issue 14").unwrap().cites_thesis());
    assert_eq!(Source::parse("figs. 7.8–7.10").unwrap().citations.len(), 3);
    assert_eq!(Citation::Section(n(&[7, 4, 2])).to_string(), "§7.4.2");
    for bad in [
        "",
        "s",
        "model test",
        "§7",
        "fig. 7",
        "fig. 7.4.1",
        "figs. 7.9–7.8",
        "figs. 6.9–7.1",
        "eq 6.4",
    ] {
        assert!(Source::parse(bad).is_err(), "{bad:?} parsed");
    }
}

#[test]
fn a_bad_source_names_file_line_and_piece() {
    let e = err(&format!(
        "{}origin = \"thesis\"\nsource = \"§7.4.2 (model test)\"\n",
        row("pendular", "wrc_shift", "")
    ));
    assert!(
        e.contains(FILE) && e.contains("line 2") && e.contains("`model test`"),
        "{e}"
    );
}

#[test]
fn condition_origin_and_gap_are_required_where_they_apply() {
    // No condition: a TOML error at the row.
    let e = err(
        "[[reference]]\nquantity = \"alpha\"\ntarget = 0.4\nvalue = 2.4\nsource = \"eq. 5.2\"\n",
    );
    assert!(e.contains("condition"), "{e}");
    let e = err("[[reference]]\nquantity = \"alpha\"\ntarget = 0.4\nvalue = 2.4\ncondition = \" \"\nsource = \"eq. 5.2\"\n");
    assert!(e.contains("`condition` is empty"), "{e}");
    // A verdict row without its origin.
    let e = err(&format!(
        "{}source = \"§6.2\"\n",
        row("mechanics", "swelling", "")
    ));
    assert!(e.contains("needs `origin`"), "{e}");
    // A χ gap without its measure, and a measure or a model on another quantity.
    let e = err(&format!(
        "{}origin = \"thesis\"\nsource = \"§6.3.3\"\n",
        row("mechanics", "chi_gap_max", "")
    ));
    assert!(e.contains("needs `gap`"), "{e}");
    let e = err(&format!(
        "{}origin = \"thesis\"\nsource = \"§6.2\"\n",
        row("mechanics", "swelling", "gap = \"relative\"\n")
    ));
    assert!(e.contains("`gap` does not apply"), "{e}");
    let e = err(&format!(
        "{}origin = \"thesis\"\nsource = \"§7.4.1\"\n",
        row("pendular", "wrc_shift", "model = \"fun\"\n")
    ));
    assert!(e.contains("`model` does not apply"), "{e}");
    let e = err(&format!(
        "{}origin = \"thesis\"\nsource = \"§7.4.2\"\n",
        row(
            "pendular",
            "chi_gap_max",
            "gap = \"relative\"\nconsolidate = \"refd\"\n"
        )
    ));
    assert!(e.contains("`consolidate` does not apply"), "{e}");
    let e = err(&format!(
        "{}origin = \"ours\"\nsource = \"§6.2\"\n",
        row("mechanics", "swelling", "")
    ));
    assert!(e.contains("line 6") && e.contains("ours"), "{e}");
    // All of them, typed.
    let r = parse(
        &format!(
            "{}origin = \"ours-after-data\"\nsource = \"§7.4.2, fig. 7.16\"\n{}origin = \"thesis\"\nsource = \"§6.3.3\"\n",
            row("pendular", "chi_gap_max", "trapping = \"without\"\nmodel = \"fun\"\nat = 0.0\nsw_max = 0.3\ngap = \"absolute\"\n"),
            row("mechanics", "chi_gap_max", "consolidate = \"fixed\"\ngap = \"relative\"\n"),
        ),
        FILE,
    )
    .unwrap();
    let (p, m) = (&r.claims[1], &r.claims[0]);
    assert_eq!(p.quantity, Quantity::Pendular(PenQuantity::ChiGapMax));
    assert_eq!(
        (p.gap, p.model, p.origin),
        (
            Some(GapMeasure::Absolute),
            Some(Model::Fun),
            Origin::OursAfterData
        )
    );
    assert_eq!((p.at, p.sw_max), (Some(0.0), Some(0.3)));
    assert_eq!(
        (m.gap, m.consolidate, m.origin),
        (
            Some(GapMeasure::Relative),
            Some(Consolidation::Fixed),
            Origin::Thesis
        )
    );
    assert!(Origin::OursAfterData.note().contains("after"));
    assert_eq!(Origin::Thesis.note(), "");
}

#[test]
fn consolidation_matches_the_porosity_label_of_a_family() {
    let fam = |p: &str| format!("psd=glass-beads;aspect=1;porosity={p};trapping=with;side=open");
    assert!(Consolidation::Refd.matches_family(&fam("consolidate:refd@100000,15,30")));
    assert!(!Consolidation::Fixed.matches_family(&fam("consolidate:refd@100000,15,30")));
    assert!(
        Consolidation::Fixed.matches_family(&fam("consolidate:fixed@100000,15,30,hertz-mindlin"))
    );
    assert!(!Consolidation::Refd.matches_family(&fam("0.4")));
}

fn bin(lo: f64, runs: usize, chi_m: f64, chi_mu: f64) -> crate::analysis::mech::ChiBin {
    let st = |mean: f64| crate::analysis::mech::Stat {
        mean,
        ci95: 0.001,
        n: runs,
    };
    crate::analysis::mech::ChiBin {
        sw_lo: lo,
        sw_hi: lo + 0.05,
        sw: st(lo + 0.025),
        chi_macro: st(chi_m),
        chi_micro: st(chi_mu),
        gap: st((chi_m - chi_mu) / chi_m),
        above_sw: st(0.0),
    }
}

/// The relative gap judges the bins with χ^M ≥ 0.1 and the absolute one the rest: a bin's
/// relative gap where χ is small (0.094 vs 0.065: 31 %) is never a relative verdict.
#[test]
fn the_gap_measures_split_the_bins_at_chi_one_tenth() {
    let bins = [
        bin(0.0, 20, 0.094, 0.065),
        bin(0.05, 20, 0.138, 0.124),
        bin(0.35, 20, 0.33, 0.32),
        bin(0.10, 3, 0.2, 0.1),
    ];
    let (v, t) = worst_gap(&bins, 20, 0.0, 0.3, GapMeasure::Relative);
    assert!((v - 0.014 / 0.138).abs() < 1e-12, "{v} {t}");
    assert!(t.contains("1 bin(s) with χ^M < 0.1"), "{t}");
    let (v, t) = worst_gap(&bins, 20, 0.0, 0.3, GapMeasure::Absolute);
    assert!((v - 0.029).abs() < 1e-12, "{v} {t}");
    assert!(
        t.contains("|χ^M − χ^m|") && t.contains("bin s_w 0.00–0.05"),
        "{t}"
    );
    // Above s_w = 0.3 no bin has χ^M < 0.1: the absolute measure has nothing to judge.
    let (v, t) = worst_gap(&bins, 20, 0.3, 1.0, GapMeasure::Absolute);
    assert!(v.is_nan() && t.starts_with("no bin"), "{t}");
    // The bin 0.10–0.15 holds 3 of 20 runs: left out (fewer than half).
    let (v, _) = worst_gap(&bins[3..], 20, 0.0, 1.0, GapMeasure::Relative);
    assert!(v.is_nan());
}
