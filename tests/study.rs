//! Study files: malformed inputs give precise errors; expansion counts; stable run ids.
use porestudy::study::{expand, Study};
use std::path::Path;

const GOOD: &str = r#"
name = "t"
seeds = 3
[packing]
n = [100, 200]
porosity = 0.4
[drainage]
side = ["open", "closed"]
"#;

fn parse(text: &str) -> Result<Study, String> {
    Study::parse(text, "s.toml", Path::new(env!("CARGO_MANIFEST_DIR"))).map_err(|e| e.to_string())
}

fn err(text: &str) -> String {
    match parse(text) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e,
    }
}

#[test]
fn expansion_counts_and_ids() {
    let s = parse(GOOD).unwrap();
    let cfgs = expand::configs(&s, GOOD).unwrap();
    assert_eq!(cfgs.len(), 4);
    let runs = expand::runs(&s).unwrap();
    assert_eq!(runs.len(), 12);
    let mut ids: Vec<_> = runs.iter().map(|r| r.run_id.clone()).collect();
    ids.sort();
    ids.dedup();
    assert_eq!(ids.len(), 12);
    // Open and closed runs of one (n, seed) share the packing seed; different seeds differ.
    let a: Vec<_> = runs
        .iter()
        .filter(|r| r.config.n_label == "100" && r.seed_index == 1)
        .collect();
    assert_eq!(a.len(), 2);
    assert_eq!(a[0].packing_seed, a[1].packing_seed);
    assert_ne!(a[0].config.side, a[1].config.side);
    let b = runs
        .iter()
        .find(|r| r.config.n_label == "100" && r.seed_index == 2)
        .unwrap();
    assert_ne!(a[0].packing_seed, b.packing_seed);
    // Shards partition the runs.
    let mut all: Vec<String> = (0..3)
        .flat_map(|i| expand::shard(&runs, i, 3))
        .map(|r| r.run_id)
        .collect();
    all.sort();
    let mut want: Vec<String> = runs.iter().map(|r| r.run_id.clone()).collect();
    want.sort();
    assert_eq!(all, want);
    // The spec hash ignores comments and layout but not values.
    let s2 = parse(&format!("# comment\n{GOOD}")).unwrap();
    assert_eq!(s.spec_hash, s2.spec_hash);
    let s3 = parse(&GOOD.replace("0.4", "0.41")).unwrap();
    assert_ne!(s.spec_hash, s3.spec_hash);
}

/// `porosity = { consolidate = … }` expands into configurations with the consolidation
/// attached and its label in the packing key.
#[test]
fn consolidation_is_a_porosity_option() {
    let text = GOOD.replace(
        "porosity = 0.4",
        "porosity = [0.4, { consolidate = \"refd\" }, { consolidate = \"fixed\", stress = 2e5 }]",
    );
    let s = parse(&text).unwrap();
    let cfgs = expand::configs(&s, &text).unwrap();
    assert_eq!(cfgs.len(), 2 * 3 * 2);
    let c: Vec<_> = cfgs.iter().filter_map(|c| c.consolidate).collect();
    assert_eq!(c.len(), 8);
    assert!(cfgs.iter().any(|c| c
        .packing_key
        .contains("porosity=consolidate:refd@100000,15,30")));
    assert!(cfgs.iter().any(|c| c
        .packing_key
        .contains("porosity=consolidate:fixed@200000,15,30")));
}

#[test]
fn quickstart_is_valid() {
    let s = Study::quickstart().unwrap();
    assert_eq!(s.name(), "quickstart");
    assert_eq!(expand::runs(&s).unwrap().len(), 3 * 2 * 10);
    let f = Study::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/quickstart.toml"))
        .unwrap();
    assert_eq!(f.spec_hash, s.spec_hash);
}

#[test]
fn malformed_studies_are_rejected_with_position_and_reason() {
    let cases: &[(&str, &[&str])] = &[
        // unknown key, with the allowed ones
        (
            &GOOD.replace("porosity = 0.4", "porosity = 0.4\nporosty = 0.3"),
            &["line 7", "porosty", "expected one of"],
        ),
        // wrong type
        (
            &GOOD.replace("n = [100, 200]", "n = \"many\""),
            &["line 5", "many", "expected i64"],
        ),
        // empty list
        (
            &GOOD.replace("n = [100, 200]", "n = []"),
            &["line 5", "empty list"],
        ),
        // negative N
        (
            &GOOD.replace("n = [100, 200]", "n = [100, -5]"),
            &["line 5", "-5", "between 1 and"],
        ),
        // unknown consolidation protocol; consolidation fields outside `consolidate`
        (
            &GOOD.replace("porosity = 0.4", "porosity = { consolidate = \"slow\" }"),
            &["line 6", "slow", "refd", "fixed"],
        ),
        (
            &GOOD.replace(
                "porosity = 0.4",
                "porosity = { consolidate = \"refd\", friction = 95 }",
            ),
            &["line 6", "friction = 95", "0 ≤ φ < 90"],
        ),
        (
            &GOOD.replace("porosity = 0.4", "porosity = { box = 0.4, stress = 1e5 }"),
            &["line 6", "belong to { consolidate"],
        ),
        // porosity ≥ 1
        (
            &GOOD.replace("porosity = 0.4", "porosity = 1.2"),
            &["line 6", "1.2", "impossible"],
        ),
        // unknown PSD
        (
            &GOOD.replace("porosity = 0.4", "porosity = 0.4\npsd = \"sand\""),
            &["s.toml:7", "packing.psd", "sand", "glass-beads"],
        ),
        // missing PSD file
        (
            &GOOD.replace("porosity = 0.4", "porosity = 0.4\npsd = \"data/none.csv\""),
            &["s.toml:7", "does not exist"],
        ),
        // missing packing files
        (
            "name = \"t\"\n[packing]\nfiles = [\"nowhere/*.txt\"]\n",
            &["s.toml:3", "packing.files", "no file matches"],
        ),
        // unknown enum value lists the allowed ones
        (
            &GOOD.replace(
                "side = [\"open\", \"closed\"]",
                "side = [\"open\", \"shut\"]",
            ),
            &["line 8", "shut", "open", "closed-throats"],
        ),
        // missing seeds
        (&GOOD.replace("seeds = 3", ""), &["seeds", "need `seeds"]),
        // bad name
        (
            &GOOD.replace("name = \"t\"", "name = \"a b\""),
            &["line 2", "invalid name"],
        ),
        // bad schedule
        (
            &format!("{GOOD}schedule = {{ pc_norm = [3, 2] }}\n"),
            &["schedule", "strictly increasing"],
        ),
        // TOML syntax error
        (&GOOD.replace("seeds = 3", "seeds = = 3"), &["line 3"]),
        // both n and box
        (
            &GOOD.replace("n = [100, 200]", "n = 100\nbox_mm = [5, 6, 5]"),
            &["packing.box_mm", "either `n` or `box_mm`"],
        ),
        // missing [packing]
        ("name = \"t\"\nseeds = 2\n", &["packing"]),
    ];
    for (text, needles) in cases {
        let e = err(text);
        for n in *needles {
            assert!(e.contains(n), "error for\n{text}\nlacks `{n}`:\n{e}");
        }
        assert!(e.starts_with("s.toml"), "{e}");
    }
}

/// Checks that a run would make only when generating a packing are made when the study is
/// loaded (so `study check` fails before any run), naming file, line, key and value.
#[test]
fn run_time_checks_fail_at_load_with_file_key_and_value() {
    let cases: &[(&str, &[&str])] = &[
        // porosity below the random-packing limit (packing::generate::validate)
        (
            &GOOD.replace("porosity = 0.4", "porosity = 0.1"),
            &["s.toml:6", "packing.porosity = 0.1", "0.25"],
        ),
        // aspect ratio outside the generator's range
        (
            &GOOD.replace("porosity = 0.4", "porosity = 0.4\naspect = 50"),
            &["s.toml:7", "packing.aspect = 50", "[0.05, 20]"],
        ),
        // a box smaller than two largest diameters (n too small)
        (
            &GOOD.replace("n = [100, 200]", "n = [100, 2]"),
            &["s.toml:5", "packing.n = 2", "two largest diameters"],
        ),
        // more spheres than the generator accepts
        (
            &GOOD.replace("n = [100, 200]", "n = 6000000"),
            &["s.toml:5", "packing.n = 6000000", "5000000"],
        ),
        // [figures] does nothing: rejected, naming the option
        (
            &format!("{GOOD}[figures]\nformat = \"png\"\n"),
            &[
                "s.toml:10",
                "figures.format = \"png\"",
                "remove the [figures] section",
            ],
        ),
        // a bad [analysis] target
        (
            &format!("{GOOD}[analysis]\nsigma_targets = [0.4, 1.5]\n"),
            &["s.toml", "line 10", "sigma_targets", "1.5", "(0, 1)"],
        ),
        (
            &format!("{GOOD}[analysis]\nsigma_targets = [\"resid\"]\n"),
            &["line 10", "sigma_targets", "resid", "\"residual\""],
        ),
        // an unknown [analysis] key lists the allowed ones
        (
            &format!("{GOOD}[analysis]\nbias = 0.02\n"),
            &["line 10", "bias", "bias_threshold"],
        ),
        (
            &format!("{GOOD}[analysis]\nbias_threshold = 2\n"),
            &["line 10", "bias_threshold = 2"],
        ),
        // observe steps beyond the schedule
        (
            &format!("{GOOD}[observe]\nat_steps = [0, 500]\n"),
            &["s.toml:10", "observe.at_steps", "500", "0..=200"],
        ),
        // forces_at must name schedule values (default schedule: steps of 0.125)
        (
            &format!("{GOOD}[observe]\nforces_at = [8.5, 8.3]\n"),
            &["s.toml:10", "observe.forces_at = 8.3", "nearest 8.25"],
        ),
        (
            &format!(
                "{}[observe]\nforces_at = [8.5]\n",
                GOOD.replace("[drainage]", "[drainage]\nschedule = { pc = [100, 200] }")
            ),
            &["observe.forces_at", "absolute pc schedule"],
        ),
        // aspect is not used with box_mm
        (
            &GOOD.replace("n = [100, 200]", "box_mm = [5, 6, 5]\naspect = 2"),
            &["packing.aspect", "box_mm"],
        ),
    ];
    for (text, needles) in cases {
        let e = err(text);
        for n in *needles {
            assert!(e.contains(n), "error for\n{text}\nlacks `{n}`:\n{e}");
        }
        assert!(e.starts_with("s.toml"), "{e}");
    }
    // A valid [analysis] table is read into the options.
    let s = parse(&format!(
        "{GOOD}[analysis]\nsigma_targets = [0.3, \"residual\"]\nbias_threshold = 0.01\n"
    ))
    .unwrap();
    let a = s.file.analysis.unwrap();
    assert_eq!(a.sigma_targets, vec![Some(0.3), None]);
    assert_eq!(a.bias_threshold, 0.01);
    assert_eq!(a.bootstrap, 1000);
    // forces_at on schedule values is accepted (8.5 = step 68 of 25/200).
    let s = parse(&format!("{GOOD}[observe]\nforces_at = [8.5, 25]\n")).unwrap();
    assert_eq!(s.file.observe.forces_at, vec![8.5, 25.0]);
}

/// The spec hash covers what changes a run's output and nothing else.
#[test]
fn spec_hash_covers_the_simulation_only() {
    let base = parse(GOOD).unwrap();
    let same = [
        format!("title = \"A title\"\n{GOOD}"),
        format!("{GOOD}[analysis]\nbias_threshold = 0.01\nfit_min_n = 100\n"),
        // key order and layout
        GOOD.replace("name = \"t\"\nseeds = 3", "seeds = 3\nname   =   \"t\""),
    ];
    for t in &same {
        assert_eq!(parse(t).unwrap().spec_hash, base.spec_hash, "{t}");
    }
    let different = [
        GOOD.replace("name = \"t\"", "name = \"u\""), // the name feeds the packing seeds
        GOOD.replace("seeds = 3", "seeds = 4"),
        GOOD.replace("n = [100, 200]", "n = [100, 300]"),
        format!("{GOOD}[observe]\nlayers = 5\n"),
        format!("{GOOD}[network]\ngamma = 0.07\n"),
    ];
    for t in &different {
        assert_ne!(parse(t).unwrap().spec_hash, base.spec_hash, "{t}");
    }
    assert!(!base.sim_spec.contains("title"));
    // Pinned: a change of the hash definition invalidates every dataset; it must be deliberate.
    assert_eq!(
        Study::quickstart().unwrap().spec_hash,
        QUICKSTART_SPEC_HASH,
        "the spec hash of the quickstart study changed"
    );
}

/// Spec hash of `studies/quickstart.toml` (pinned by `spec_hash_covers_the_simulation_only`).
const QUICKSTART_SPEC_HASH: &str = "a50859d0beed0f8a";
