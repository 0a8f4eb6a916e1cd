//! The registry of the dataset tables. Each table is declared once (`store::schema::
//! define_table!`) in the file that builds it from its domain result; this module lists the
//! producers (functions that build one or more tables of a run from [`RunData`]) in write
//! order, and every table. The runner ([`super::pipeline::compute`]), `study check`'s size
//! estimate ([`estimate_bytes`]) and the docs table list ([`markdown`], docs/tables.md,
//! checked current by a test) all iterate it.
//!
//! Adding a table: declare it with its builder in one file (or beside the tables computed
//! with it), and add one line to [`PRODUCERS`] (a new producer) or to the producer's
//! `tables` list. Analysis reads it through the declaration's `COL` handles.

use crate::drainage::Events;
use crate::mechanics::dem::DemState;
use crate::network::hygiene::Hygiene;
use crate::network::PoreNetwork;
use crate::observe::curve::Curve;
use crate::packing::Packing;
use crate::store::schema::{Shape, TableDef, Ty};
use crate::study::{RunSpec, Study};
use arrow_array::RecordBatch;

pub use super::force_tables::{force_sums, grain_forces};
pub use super::mech_tables::{mech_curves, mech_layers, mech_runs, mech_windows};
pub use super::observe_tables::{clusters, curves, layers, pores, subdomains};
pub use super::pendular_tables::{bridges, capillary_stress};
pub use super::run_tables::{runs, timings};

/// Table parts of a run, in write order.
pub type Parts = Vec<(&'static TableDef, RecordBatch)>;

/// What the producers of one run read: the study and run, and the results of the stages
/// before the observables (packing, DEM state, network, drainage events, saturation curve).
pub struct RunData<'a> {
    pub study: &'a Study,
    pub run: &'a RunSpec,
    pub rid: &'a str,
    pub packing: &'a Packing,
    pub state: Option<&'a DemState>,
    pub net: &'a PoreNetwork,
    pub hygiene: &'a Hygiene,
    pub events: &'a Events,
    pub curve: &'a Curve,
    /// Number-mean sphere diameter D̄ (m).
    pub d_mean: f64,
}

impl RunData<'_> {
    /// Whether per-step tables keep `step` (`[observe] at_steps`; all steps without it).
    pub fn keep(&self, step: u32) -> bool {
        self.study
            .file
            .observe
            .at_steps
            .as_ref()
            .is_none_or(|v| v.contains(&(step as usize)))
    }
}

/// A producer: the tables it may write and the function that builds them for a run (an empty
/// list when the study does not ask for them).
pub struct Producer {
    pub name: &'static str,
    pub tables: &'static [&'static TableDef],
    pub build: fn(&RunData) -> Result<Parts, super::RunError>,
}

/// Every producer, in write order. `runs` and `timings` are written by the runner itself
/// (`timings` holds the stage times, `runs` is written last: it marks the run as done).
pub const PRODUCERS: [Producer; 3] = [
    Producer {
        name: "observe",
        tables: &[
            &curves::TABLE,
            &layers::TABLE,
            &subdomains::TABLE,
            &clusters::TABLE,
            &pores::TABLE,
        ],
        build: super::observe_tables::observe_parts,
    },
    Producer {
        name: "forces",
        tables: &[&grain_forces::TABLE, &force_sums::TABLE],
        build: super::force_tables::force_parts,
    },
    Producer {
        name: "mechanics",
        tables: &[
            &mech_curves::TABLE,
            &mech_layers::TABLE,
            &mech_runs::TABLE,
            &mech_windows::TABLE,
            &bridges::TABLE,
            &capillary_stress::TABLE,
        ],
        build: super::pendular_tables::coupled_parts,
    },
];

/// Every table a study run writes: the producers' tables, then `timings` and `runs`.
pub fn all() -> Vec<&'static TableDef> {
    PRODUCERS
        .iter()
        .flat_map(|p| p.tables.iter().copied())
        .chain([&timings::TABLE, &runs::TABLE])
        .collect()
}

/// The definition of a table by folder name.
pub fn table(name: &str) -> Option<&'static TableDef> {
    all().into_iter().find(|t| t.name == name)
}

/// Compressed bytes per uncompressed row byte (zstd on mostly smooth floats and repeated
/// keys), and the fixed bytes of a part file (footer, metadata) plus per column: fitted to the
/// quickstart dataset (2.7 MB of parts; per-table ratios range from 0.03 for `layers` to 0.3
/// for `curves`, so the estimate is rough — `study check` says so).
pub const COMPRESSION: f64 = 0.15;
pub const PART_BYTES: f64 = 1000.0;
pub const COLUMN_BYTES: f64 = 250.0;

/// Estimated Parquet bytes of one run of the given shape: Σ over the tables it writes of
/// the part overhead plus rows × row bytes × [`COMPRESSION`].
pub fn estimate_bytes(shape: &Shape) -> f64 {
    all()
        .iter()
        .map(|t| {
            let rows = (t.rows)(shape);
            if rows > 0.0 {
                PART_BYTES
                    + COLUMN_BYTES * t.columns.len() as f64
                    + rows * t.row_bytes() * COMPRESSION
            } else {
                0.0
            }
        })
        .sum()
}

/// Markdown list of every table and its columns (docs/tables.md), generated from the registry.
pub fn markdown() -> String {
    let line = |doc: &str| {
        doc.lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .collect::<Vec<_>>()
            .join(" ")
            .replace('|', "\\|")
    };
    let mut s = String::from(
        "# Dataset tables\n\n\
         Generated from the table registry (`runner::tables`) by `porestudy::runner::tables::markdown`;\n\
         `cargo test --release --test tables_doc` fails when this file is out of date\n\
         (`PORESTUDY_BLESS=1` rewrites it). Every table is `data/<study>/<table>/part-<run_id>.parquet`;\n\
         nullable columns (`?`) hold nulls for \"never\" or \"undefined\", never NaN.\n",
    );
    for p in &PRODUCERS {
        s += &format!("\nProducer `{}`: {}.\n", p.name, names(p.tables));
    }
    s += &format!(
        "\nWritten by the runner itself: {}.\n",
        names(&[&timings::TABLE, &runs::TABLE])
    );
    for t in all() {
        s += &format!(
            "\n## `{}`\n\n{}\n\n| column | type | |\n|---|---|---|\n",
            t.name,
            line(t.doc)
        );
        for c in t.columns {
            let ty = match c.ty {
                Ty::Float64 => "f64",
                Ty::UInt32 => "u32",
                Ty::UInt64 => "u64",
                Ty::Utf8 => "string",
            };
            let q = if c.nullable { "?" } else { "" };
            s += &format!("| `{}` | {ty}{q} | {} |\n", c.name, line(c.doc));
        }
    }
    s
}

fn names(tables: &[&TableDef]) -> String {
    tables
        .iter()
        .map(|t| format!("`{}`", t.name))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The shape of a run of `study` for the size estimate (`n` spheres; networks have ≈ 6.5
/// pores per sphere for the thesis packings; trapped clusters ≈ 1 per 20 spheres, a guess).
pub fn shape(study: &Study, n: f64) -> Shape {
    let f = &study.file;
    let obs = &f.observe;
    let subdomains = obs.subdomains.as_ref().map_or(0.0, |sd| {
        (sd.grid[0] * sd.grid[1] * sd.grid[2]) as f64 * sd.sizes_dmean.len() as f64
    });
    Shape {
        steps: f.drainage.schedule.len() as f64,
        layers: obs.layers as f64,
        subdomains,
        spheres: n,
        pores: if obs.pores { 6.5 * n } else { 0.0 },
        clusters: n / 20.0,
        force_steps: obs.forces_at.len() as f64,
        mechanics: if f.mechanics.is_some() { 1.0 } else { 0.0 },
        mech_layers: f.mechanics.as_ref().map_or(0.0, |m| m.layers as f64),
        models: f.pendular.as_ref().map_or(0.0, |p| p.models.0.len() as f64),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_every_table_starts_with_run_id() {
        let all = all();
        assert_eq!(all.len(), 15);
        // `store::Dataset::done_runs` (below the registry) reads the `runs` folder by name.
        assert_eq!(runs::TABLE.name, "runs");
        for t in &all {
            assert_eq!(t.columns[0].name, "run_id", "{}", t.name);
            for (i, c) in t.columns.iter().enumerate() {
                assert!(
                    t.columns[..i].iter().all(|d| d.name != c.name),
                    "{}.{} twice",
                    t.name,
                    c.name
                );
            }
            assert_eq!(all.iter().filter(|u| u.name == t.name).count(), 1);
            assert!(table(t.name).unwrap().columns == t.columns, "{}", t.name);
        }
    }
}
