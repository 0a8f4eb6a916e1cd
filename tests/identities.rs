//! Stable identities (ARCHITECTURE.md §3): the packing seeds, run ids and configuration keys of
//! shipped studies are pinned to the numbers and texts of the datasets already made. A change of
//! a key string (src/study/keys.rs), of a label format or of the seed derivation fails here;
//! such a change invalidates every existing dataset and must not happen by accident.
use porestudy::study::{expand, fnv1a, RunSpec, Study};
use std::path::Path;

fn load(name: &str) -> (Study, Vec<RunSpec>) {
    let s =
        Study::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("studies/{name}.toml")))
            .unwrap();
    let runs = expand::runs(&s).unwrap();
    (s, runs)
}

/// FNV-1a of one `run_id packing_seed config_key` line per run, in run order.
fn digest(runs: &[RunSpec]) -> u64 {
    let mut text = String::new();
    for r in runs {
        text += &format!("{} {} {}\n", r.run_id, r.packing_seed, r.config.key);
    }
    fnv1a(text.as_bytes())
}

fn seed_of(runs: &[RunSpec], run_id: &str) -> u64 {
    runs.iter()
        .find(|r| r.run_id == run_id)
        .unwrap_or_else(|| panic!("no run {run_id}"))
        .packing_seed
}

/// Runs of one (packing, seed) drain the same packing: equal packing seeds within a group,
/// distinct across groups.
fn check_groups(runs: &[RunSpec]) {
    let mut seen = std::collections::BTreeMap::new();
    for r in runs {
        let k = (r.config.packing_key.clone(), r.seed_index);
        let s = *seen.entry(k).or_insert(r.packing_seed);
        assert_eq!(s, r.packing_seed, "{}", r.run_id);
    }
    let distinct: std::collections::BTreeSet<u64> = seen.values().copied().collect();
    assert_eq!(distinct.len(), seen.len(), "two packings share a seed");
}

#[test]
fn quickstart_ids_and_seeds_are_pinned() {
    let (_, runs) = load("quickstart");
    check_groups(&runs);
    let cfgs: Vec<String> = {
        let mut v: Vec<(usize, String)> = runs
            .iter()
            .map(|r| (r.config.id, r.config.key.clone()))
            .collect();
        v.sort();
        v.dedup();
        v.into_iter().map(|(_, k)| k).collect()
    };
    let tail = "aspect=1;porosity=densest;on_unreachable=Densest;wall_throat=inscribed;walls=file-box;gamma=0.0728;trapping=with";
    let want: Vec<String> = [250, 1000, 4000]
        .iter()
        .flat_map(|n| {
            ["open", "closed"]
                .map(|side| format!("psd=glass-beads;n={n};{tail};side={side};cascade=per-step"))
        })
        .collect();
    assert_eq!(cfgs, want);
    assert_eq!(runs.len(), 60);
    for (run_id, seed) in PIN_QUICKSTART {
        assert_eq!(seed_of(&runs, run_id), *seed, "{run_id}");
    }
    assert_eq!(
        digest(&runs),
        DIGEST_QUICKSTART,
        "quickstart run list changed"
    );
}

#[test]
fn rev_size_ids_and_seeds_are_pinned() {
    let (_, runs) = load("rev-size");
    check_groups(&runs);
    assert_eq!(runs.len(), 1600);
    for (run_id, seed) in PIN_REV_SIZE {
        assert_eq!(seed_of(&runs, run_id), *seed, "{run_id}");
    }
    assert_eq!(digest(&runs), DIGEST_REV_SIZE, "rev-size run list changed");
}

/// Printed by `cargo test --test identities -- --ignored --nocapture` (to re-pin deliberately).
#[test]
#[ignore]
fn print_pins() {
    for name in ["quickstart", "rev-size"] {
        let (_, runs) = load(name);
        println!("{name}: digest 0x{:016x}", digest(&runs));
        for r in runs
            .iter()
            .filter(|r| r.seed_index == 0 || r.seed_index == 9)
        {
            println!("    (\"{}\", {}),", r.run_id, r.packing_seed);
        }
    }
}

// Values of the datasets made so far (computed by the former `Debug`-based derivation and
// independently from the documented formula, ARCHITECTURE.md §3).
const DIGEST_QUICKSTART: u64 = 0xe558_7f4a_35d3_91b9;
const DIGEST_REV_SIZE: u64 = 0x32c0_e3fa_c9f1_5d2d;
const PIN_QUICKSTART: &[(&str, u64)] = &[
    ("c000-s0000", 15517358492449642276),
    ("c001-s0000", 15517358492449642276),
    ("c000-s0009", 2713578635345041426),
    ("c002-s0000", 15946818929327320969),
    ("c002-s0009", 2795585091773611427),
    ("c004-s0000", 4875373371234077780),
    ("c005-s0009", 163470937477881830),
];
const PIN_REV_SIZE: &[(&str, u64)] = &[
    ("c000-s0000", 9011027627557172923),
    ("c000-s0009", 13580895111757014929),
    ("c002-s0000", 17773151224439644730),
    ("c002-s0009", 7609688857657616139),
    ("c004-s0000", 17687055282539169120),
    ("c004-s0009", 6557929049812938020),
    ("c006-s0000", 16607104020946051981),
    ("c006-s0009", 17112542698236167238),
    ("c008-s0000", 10149421336115234939),
    ("c008-s0009", 17321298179286951368),
    ("c010-s0000", 3319116020640693245),
    ("c010-s0009", 17770680015115323021),
    ("c012-s0000", 11248518040991322976),
    ("c012-s0009", 12668194790823846802),
    ("c014-s0000", 3008988378423612056),
    ("c015-s0009", 16063710438886355976),
];
