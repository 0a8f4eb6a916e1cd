//! Lazy scans of a study dataset (polars), joined on the `runs` table so that only finished runs
//! count (a killed run may leave complete parts of other tables without its `runs` part).

use super::AnalysisError;
use crate::runner::tables::runs;
use crate::store::schema::{Col, TableDef};
use polars::prelude::*;
use std::path::Path;

/// Columns of `runs` carried into every joined table (handles of the table's declaration,
/// `runner::run_tables`, which the runner writes with).
pub const RUN_KEYS: [&str; 9] = [
    runs::COL.run_id.name,
    runs::COL.config_id.name,
    runs::COL.family.name,
    runs::COL.n_target.name,
    runs::COL.n_spheres.name,
    runs::COL.side.name,
    runs::COL.trapping.name,
    runs::COL.aspect.name,
    runs::COL.d_mean.name,
];

/// A column of a frame: a dataset column (its declaration's typed handle) or a column the
/// analysis made itself (an aggregate's alias).
pub trait ColName {
    fn col_name(&self) -> &str;
}
impl<K> ColName for Col<K> {
    fn col_name(&self) -> &str {
        self.name
    }
}
impl ColName for &str {
    fn col_name(&self) -> &str {
        self
    }
}

/// The polars expression of a dataset column.
pub fn c<K>(column: Col<K>) -> Expr {
    col(column.name)
}

fn scan(dir: &Path, table: &str) -> Result<Option<LazyFrame>, AnalysisError> {
    let tdir = dir.join(table);
    let has_parts = std::fs::read_dir(&tdir)
        .map(|rd| {
            rd.flatten()
                .any(|e| e.file_name().to_string_lossy().ends_with(".parquet"))
        })
        .unwrap_or(false);
    if !has_parts {
        return Ok(None);
    }
    let glob = format!("{}/part-*.parquet", tdir.display());
    Ok(Some(LazyFrame::scan_parquet(
        PlRefPath::new(glob),
        ScanArgsParquet::default(),
    )?))
}

/// The `runs` table (one row per finished run), sorted by run id.
pub fn runs(dir: &Path) -> Result<DataFrame, AnalysisError> {
    let lf = scan(dir, runs::TABLE.name)?.ok_or_else(|| {
        AnalysisError::Empty(format!(
            "{}: no finished runs (runs/ is empty)",
            dir.display()
        ))
    })?;
    Ok(lf
        .sort([runs::COL.run_id.name], Default::default())
        .collect()?)
}

/// A table joined with the run keys, or None when the table has no parts.
pub fn table(dir: &Path, table: &TableDef) -> Result<Option<DataFrame>, AnalysisError> {
    let Some(lf) = scan(dir, table.name)? else {
        return Ok(None);
    };
    let runs = scan(dir, runs::TABLE.name)?
        .ok_or_else(|| AnalysisError::Empty(format!("{}: no finished runs", dir.display())))?;
    let keys: Vec<Expr> = RUN_KEYS.iter().map(|k| col(*k)).collect();
    let joined = lf
        .join(
            runs.select(keys),
            [c(runs::COL.run_id)],
            [c(runs::COL.run_id)],
            JoinArgs::new(JoinType::Inner),
        )
        .collect()?;
    Ok(Some(joined))
}

/// A float column as a Vec.
pub fn f64s(df: &DataFrame, name: impl ColName) -> Result<Vec<f64>, AnalysisError> {
    let c = df.column(name.col_name())?.cast(&DataType::Float64)?;
    Ok(c.f64()?.iter().map(|v| v.unwrap_or(f64::NAN)).collect())
}

/// An unsigned column as a Vec<u64>.
pub fn u64s(df: &DataFrame, name: impl ColName) -> Result<Vec<u64>, AnalysisError> {
    let c = df.column(name.col_name())?.cast(&DataType::UInt64)?;
    Ok(c.u64()?.iter().map(|v| v.unwrap_or(0)).collect())
}

/// A string column as a Vec.
pub fn strs(df: &DataFrame, name: impl ColName) -> Result<Vec<String>, AnalysisError> {
    Ok(df
        .column(name.col_name())?
        .str()?
        .iter()
        .map(|v| v.unwrap_or("").to_string())
        .collect())
}

/// Writes a DataFrame atomically as Parquet.
pub fn write(df: &mut DataFrame, path: &Path) -> Result<(), AnalysisError> {
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d)
            .map_err(|e| AnalysisError::Io(format!("{}: {e}", d.display())))?;
    }
    let tmp = path.with_extension("parquet.tmp");
    let f = std::fs::File::create(&tmp)
        .map_err(|e| AnalysisError::Io(format!("{}: {e}", tmp.display())))?;
    ParquetWriter::new(f).finish(df)?;
    std::fs::rename(&tmp, path)
        .map_err(|e| AnalysisError::Io(format!("{}: {e}", path.display())))?;
    Ok(())
}
