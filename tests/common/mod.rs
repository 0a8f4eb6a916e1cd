//! Helpers shared by the dataset integration tests.
use std::collections::BTreeMap;
use std::path::Path;

/// Every complete part file of a dataset, as `table/name → bytes`; the `timings` table (wall
/// clock) and the `slurm` log folder are left out, as are temporary files (never matched by
/// the `part-*.parquet` readers; see [`temporaries`]).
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
