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
    let e = err("note = \"x\"\n\n[[mechanics]]\nquantity = \"swelling\"\nvalue = 0.0\ndirection = \"abov\"\ntext = \"t\"\nsource = \"s\"\n");
    assert!(
        e.contains(FILE) && e.contains("line 6") && e.contains("abov"),
        "{e}"
    );
}

#[test]
fn unknown_quantity_names_file_line_and_value() {
    // A hydraulic quantity is not a mechanics one.
    let e = err(
        "[[mechanics]]\nvalue = 0.0\nquantity = \"residual_sw\"\ntext = \"t\"\nsource = \"s\"\n",
    );
    assert!(
        e.contains(FILE) && e.contains("line 3") && e.contains("residual_sw"),
        "{e}"
    );
    let e = err("[[reference]]\nquantity = \"alpah\"\nvalue = 1\nsource = \"s\"\n");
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
            "[[reference]]\nquantity = \"residual_sw\"\nn = 1000\n{key} = \"{bad}\"\nvalue = 0.2\nsource = \"s\"\n"
        ));
        assert!(
            e.contains(FILE) && e.contains("line 4") && e.contains(bad),
            "{key}: {e}"
        );
    }
    let e = err("[[pendular]]\nquantity = \"wrc_shift\"\ntrapping = \"yes\"\nvalue = 0.01\ntext = \"t\"\nsource = \"s\"\n");
    assert!(e.contains("line 3") && e.contains("yes"), "{e}");
}

#[test]
fn keys_are_checked_against_the_section_and_quantity() {
    // Missing key: the line of the claim's quantity.
    let e =
        err("\n[[reference]]\nquantity = \"drop_span\"\nn = 1000\nvalue = 6.5\nsource = \"s\"\n");
    assert!(e.contains("line 3") && e.contains("value_hi"), "{e}");
    // A key of another section.
    let e = err("[[mechanics]]\nquantity = \"swelling\"\nside = \"open\"\nvalue = 0.0\ntext = \"t\"\nsource = \"s\"\n");
    assert!(e.contains("line 2") && e.contains("`side`"), "{e}");
    let e = err("[[reference]]\nquantity = \"alpha\"\ntarget = 0.4\nvalue = 2.4\ndirection = \"above\"\nsource = \"s\"\n");
    assert!(e.contains("`direction`"), "{e}");
    let e = err("[[pendular]]\nquantity = \"pendular_share\"\nrange = [0.03, 0.05]\nvalue = 0.04\ntext = \"t\"\nsource = \"s\"\n");
    assert!(e.contains("not both"), "{e}");
    let e = err("[[pendular]]\nquantity = \"pendular_share\"\ntext = \"t\"\nsource = \"s\"\n");
    assert!(e.contains("needs `value`"), "{e}");
}

#[test]
fn claims_of_every_domain_parse_to_one_type() {
    let r = parse(
        "note = \"n\"\n[[reference]]\nquantity = \"drop_span\"\nn = 1000\nvalue = 6.5\nvalue_hi = 11.0\nside = \"closed-throats\"\ncascade = \"continuous\"\nsource = \"§4.2.2\"\n\
         [[mechanics]]\nquantity = \"chi_above_sw\"\ntrapping = \"without\"\nvalue = 1.0\ndirection = \"above\"\ntext = \"t\"\nsource = \"§6.3\"\n\
         [[pendular]]\nquantity = \"pendular_share\"\nrange = [0.03, 0.05]\ntext = \"t\"\nsource = \"§7.4.1\"\n",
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
    assert_eq!((h.line, m.line, p.line), (3, 11, 18));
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
    let r = parse("[[pendular]]\nquantity = \"pendular_share\"\nrange = [0.03, 0.05]\ntext = \"t\"\nsource = \"s\"\n", FILE).unwrap();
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
