//! Why one run of a study failed: the stage, and the file, table, model or value involved.
//! The runner reports the first failed run (by run id) in [`super::RunnerError::RunsFailed`].

use crate::drainage::DrainageError;
use crate::mechanics::dem::DemError;
use crate::mechanics::oedometer::OedometerError;
use crate::mechanics::ForceError;
use crate::network::NetworkError;
use crate::packing::PackingError;
use crate::pendular::cycle::PendularError;
use crate::pendular::table::TableError;
use crate::store::StoreError;
use arrow_schema::ArrowError;
use std::sync::Arc;

/// Why the packing of a group of runs (one packing, see [`super::pipeline::run_group`]) could
/// not be produced.
#[derive(Debug, thiserror::Error)]
pub enum PackingStageError {
    #[error("no packing file for sample {0}")]
    NoFile(u64),
    /// Generating, or reading a packing file.
    #[error(transparent)]
    Packing(#[from] PackingError),
    /// Reading a DEM state file.
    #[error(transparent)]
    State(#[from] DemError),
    #[error("consolidation: {0}")]
    Consolidation(#[source] DemError),
}

/// Why one run failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The group's packing (shared by the runs of the group, hence the `Arc`).
    #[error("packing: {0}")]
    Packing(#[source] Arc<PackingStageError>),
    /// The network of `packing` (a file, or the generator seed; [`super::pipeline::source_name`]).
    #[error("network of {packing}: {source}")]
    Network {
        packing: String,
        #[source]
        source: NetworkError,
    },
    #[error("drainage: {0}")]
    Drainage(#[source] DrainageError),
    /// An observable of the drainage (`curve`, `layers`, `subdomains`, `clusters`).
    #[error("{stage}: {source}")]
    Observe {
        stage: &'static str,
        #[source]
        source: DrainageError,
    },
    /// A table's batch (a column of the wrong length, a non-finite value in an `F64` column).
    #[error("{table} table: {source}")]
    Table {
        table: &'static str,
        #[source]
        source: ArrowError,
    },
    #[error("[observe] forces_at: p̄c {value} is not a value of the schedule (nearest {nearest})")]
    ForcesAt { value: f64, nearest: f64 },
    #[error("forces: {0}")]
    Forces(#[source] ForceError),
    /// `[mechanics]` on a packing without a DEM state (`study::expand::validate` rules it out:
    /// a runner bug).
    #[error("mechanics: {packing} has no DEM state")]
    NoState { packing: String },
    /// The coupled oedometer run of `mech_curves` (the "fun" model).
    #[error("mechanics: {0}")]
    Mechanics(#[source] OedometerError),
    /// A batch of the mechanics tables (`mech_curves`, `mech_layers`, `mech_runs`).
    #[error("mechanics: {0}")]
    MechanicsTable(#[source] ArrowError),
    /// The oedometer run of a pendular model ("pen", "fun+pen").
    #[error("mechanics ({model}): {source}")]
    ModelMechanics {
        model: &'static str,
        #[source]
        source: OedometerError,
    },
    /// The bridge life cycle of a pendular model.
    #[error("pendular ({model}): {source}")]
    Pendular {
        model: &'static str,
        #[source]
        source: PendularError,
    },
    #[error("bridge tables: {0}")]
    BridgeTables(#[source] TableError),
    #[error("bridge tables: a thread panicked while building them")]
    BridgeTablesPoisoned,
    #[error("vtk: {0}")]
    Vtk(#[source] crate::observe::vtk::VtkError),
    #[error("{path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    /// Writing the run's parts.
    #[error(transparent)]
    Store(#[from] StoreError),
}

impl RunError {
    /// A table's batch error (`table`: the table's folder name).
    pub(crate) fn table(table: &'static str) -> impl FnOnce(ArrowError) -> RunError {
        move |source| RunError::Table { table, source }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::runner::RunnerError;
    use std::error::Error;

    /// The messages name the stage and the value, file or table involved; a failed run's error
    /// is shown by [`RunnerError::RunsFailed`] without being its source (the CLI's exit code of
    /// a failed run stays 1, whatever the cause).
    #[test]
    fn messages_name_what_failed() {
        let e = RunError::ForcesAt {
            value: 3.5,
            nearest: 4.0,
        };
        assert_eq!(
            e.to_string(),
            "[observe] forces_at: p̄c 3.5 is not a value of the schedule (nearest 4)"
        );
        let e = RunError::table("curves")(ArrowError::InvalidArgumentError("x".into()));
        assert_eq!(e.to_string(), "curves table: Invalid argument error: x");
        assert!(e.source().is_some());
        let e = RunError::Packing(Arc::new(PackingStageError::NoFile(7)));
        assert_eq!(e.to_string(), "packing: no packing file for sample 7");
        let all = RunnerError::RunsFailed {
            failed: 2,
            total: 5,
            run_id: "c000-s0007".into(),
            first: Box::new(e),
        };
        assert_eq!(
            all.to_string(),
            "2 of 5 runs failed; first: run c000-s0007: packing: no packing file for sample 7"
        );
        assert!(all.source().is_none());
    }
}
