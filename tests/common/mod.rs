//! Helpers shared by the dataset integration tests.
use std::collections::BTreeMap;
use std::path::Path;

/// Every complete part file of a dataset, as `table/name → bytes`; the `timings` table (wall
/// clock) and the `slurm` log folder are left out, as are temporary files (never matched by
/// the `part-*.parquet` readers; see [`temporaries`]).
#[allow(dead_code)]
pub fn contents(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut m = BTreeMap::new();
    for t in std::fs::read_dir(dir).unwrap().flatten() {
        let tn = t.file_name().to_string_lossy().into_owned();
        if !t.path().is_dir() || tn == "timings" || tn == "slurm" {
            continue;
        }
        for f in std::fs::read_dir(t.path()).unwrap().flatten() {
            let name = f.file_name().to_string_lossy().into_owned();
            if !name.ends_with(".tmp") {
                m.insert(format!("{tn}/{name}"), std::fs::read(f.path()).unwrap());
            }
        }
    }
    m
}

/// Temporary files left in the table folders of a dataset.
#[allow(dead_code)]
pub fn temporaries(dir: &Path) -> Vec<String> {
    let mut v = Vec::new();
    for t in std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .filter(|t| t.path().is_dir())
    {
        for f in std::fs::read_dir(t.path()).unwrap().flatten() {
            let name = f.file_name().to_string_lossy().into_owned();
            if name.ends_with(".tmp") {
                v.push(name);
            }
        }
    }
    v
}

/// YADE 2023.02a's consolidated 1000-sphere state of the thesis script
/// (tests/fixtures/yade-mech, README §2): its materials after consolidation — spheres
/// E = 15e7 Pa, ks/kn 0.4, 30°, 2600 kg/m³; walls frictionless — all walls as read (fixed).
#[allow(dead_code)]
pub fn yade_oedometer_state() -> porestudy::mechanics::dem::DemState {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/yade-mech");
    yade_state(&dir, "oed_N1000_s1_trap")
}

/// A YADE state `prefix_packing.txt` + `prefix_contacts.csv` of `dir` with the thesis script's
/// materials (E 150 MPa, ks/kn 0.4, 30° spheres, frictionless walls, 2600 kg/m³).
#[allow(dead_code)]
pub fn yade_state(dir: &Path, prefix: &str) -> porestudy::mechanics::dem::DemState {
    use porestudy::mechanics::dem::{io, Material};
    let sphere = Material {
        young: 15e7,
        ks_kn: 0.4,
        friction_deg: 30.0,
        density: 2600.0,
    };
    let wall = Material {
        friction_deg: 0.0,
        ..sphere
    };
    io::read_yade(
        &dir.join(format!("{prefix}_packing.txt")),
        &dir.join(format!("{prefix}_contacts.csv")),
        sphere,
        wall,
    )
    .unwrap()
}

/// Quiet run options for `out` with `jobs` threads (no shard, no force, every seed).
#[allow(dead_code)]
pub fn run_options(out: &Path, jobs: usize) -> porestudy::runner::RunOptions {
    porestudy::runner::RunOptions {
        out: out.to_path_buf(),
        jobs,
        shard: None,
        force: false,
        progress: porestudy::runner::ProgressMode::Quiet,
        max_seeds: None,
    }
}
