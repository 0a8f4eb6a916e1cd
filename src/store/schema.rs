//! The machinery of the dataset tables (BENCHMARKS.md design record §6). A table is declared once, by
//! [`define_table!`], beside the code that builds it from its domain result (`runner::*_tables`,
//! registered in `runner::tables`). The declaration generates the table's module:
//! * `TABLE`: its [`TableDef`] (folder name, documentation, columns with types, a row-count
//!   estimate) — the Arrow schema of its part files, the docs table list and `study check`'s
//!   size estimate come from it;
//! * `COL`: a typed handle per column ([`Col`]), through which analysis reads the column;
//! * `Columns`: one `Vec` per column (all but `run_id`), filled by the runner from the domain
//!   result — the compiler checks that every column is given once with its declared type —
//!   and turned into the part file's batch by `Columns::batch(run_id)` (through [`Batch`]:
//!   equal lengths, finite floats).
//!
//! Column types: `F64` (finite, non-null: a non-finite value is an error), `F64OrNull`
//! (NaN/±∞ become nulls: "never", or undefined in a mode), `U32`, `U64`, `Utf8` (non-null).

use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray, UInt32Array, UInt64Array};
use arrow_schema::{ArrowError, DataType, Field, Schema};
use std::marker::PhantomData;
use std::sync::Arc;

/// Arrow type of a column (a `Copy` mirror of the `DataType`s used).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ty {
    Float64,
    UInt32,
    UInt64,
    Utf8,
}

impl Ty {
    pub fn arrow(self) -> DataType {
        match self {
            Ty::Float64 => DataType::Float64,
            Ty::UInt32 => DataType::UInt32,
            Ty::UInt64 => DataType::UInt64,
            Ty::Utf8 => DataType::Utf8,
        }
    }
}

/// Untyped definition of one column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ColDef {
    pub name: &'static str,
    pub ty: Ty,
    pub nullable: bool,
    /// Documentation (the declaration's doc comment; may be empty).
    pub doc: &'static str,
}

/// What a run's tables hold, roughly, for the size estimate of `study check`
/// ([`TableDef::rows`]): zero counts for what the study does not ask for.
#[derive(Debug, Clone, Copy, Default)]
pub struct Shape {
    /// Schedule steps.
    pub steps: f64,
    /// `[observe] layers` (0: no `layers` table).
    pub layers: f64,
    /// Subdomains per step (0: no `subdomains` table).
    pub subdomains: f64,
    pub spheres: f64,
    /// Pores of the network (0 unless `[observe] pores`).
    pub pores: f64,
    /// Trapped clusters.
    pub clusters: f64,
    /// `[observe] forces_at` values.
    pub force_steps: f64,
    /// 1 with `[mechanics]`, else 0.
    pub mechanics: f64,
    /// Layers of the oedometer's local χ (`[mechanics] layers`).
    pub mech_layers: f64,
    /// `[pendular]` models.
    pub models: f64,
}

/// A table: its folder name under the dataset, documentation, columns in file order, and
/// its rows per run for a study of a given [`Shape`] (an estimate).
#[derive(Debug, Clone, Copy)]
pub struct TableDef {
    pub name: &'static str,
    pub doc: &'static str,
    pub columns: &'static [ColDef],
    pub rows: fn(&Shape) -> f64,
}

impl TableDef {
    /// The Arrow schema of the table's part files.
    pub fn schema(&self) -> Schema {
        Schema::new(
            self.columns
                .iter()
                .map(|c| Field::new(c.name, c.ty.arrow(), c.nullable))
                .collect::<Vec<_>>(),
        )
    }
    pub fn column(&self, name: &str) -> Option<&ColDef> {
        self.columns.iter().find(|c| c.name == name)
    }
    /// Bytes of one row before compression (strings counted as 8 bytes: they are short and
    /// dictionary-encoded).
    pub fn row_bytes(&self) -> f64 {
        self.columns
            .iter()
            .map(|c| match c.ty {
                Ty::Float64 | Ty::UInt64 | Ty::Utf8 => 8.0,
                Ty::UInt32 => 4.0,
            })
            .sum()
    }
}

/// Values a column kind does not allow.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ColumnError {
    /// A NaN or ±∞ in an `F64` column (`F64OrNull` stores them as nulls).
    #[error("column {column} row {row} is {value} (not finite)")]
    NotFinite {
        column: &'static str,
        row: usize,
        value: f64,
    },
}

/// Value kinds of typed columns.
pub trait Kind {
    type Item;
    const TY: Ty;
    const NULLABLE: bool;
    /// The Arrow array, or why the values are not allowed.
    fn array(name: &'static str, v: Vec<Self::Item>) -> Result<ArrayRef, ColumnError>;
}

pub struct F64;
pub struct F64OrNull;
pub struct U32;
pub struct U64;
pub struct Utf8;

impl Kind for F64 {
    type Item = f64;
    const TY: Ty = Ty::Float64;
    const NULLABLE: bool = false;
    fn array(name: &'static str, v: Vec<f64>) -> Result<ArrayRef, ColumnError> {
        if let Some(row) = v.iter().position(|x| !x.is_finite()) {
            return Err(ColumnError::NotFinite {
                column: name,
                row,
                value: v[row],
            });
        }
        Ok(Arc::new(Float64Array::from(v)))
    }
}
impl Kind for F64OrNull {
    type Item = f64;
    const TY: Ty = Ty::Float64;
    const NULLABLE: bool = true;
    fn array(_: &'static str, v: Vec<f64>) -> Result<ArrayRef, ColumnError> {
        let a: Float64Array = v.into_iter().map(|x| x.is_finite().then_some(x)).collect();
        Ok(Arc::new(a))
    }
}
impl Kind for U32 {
    type Item = u32;
    const TY: Ty = Ty::UInt32;
    const NULLABLE: bool = false;
    fn array(_: &'static str, v: Vec<u32>) -> Result<ArrayRef, ColumnError> {
        Ok(Arc::new(UInt32Array::from(v)))
    }
}
impl Kind for U64 {
    type Item = u64;
    const TY: Ty = Ty::UInt64;
    const NULLABLE: bool = false;
    fn array(_: &'static str, v: Vec<u64>) -> Result<ArrayRef, ColumnError> {
        Ok(Arc::new(UInt64Array::from(v)))
    }
}
impl Kind for Utf8 {
    type Item = String;
    const TY: Ty = Ty::Utf8;
    const NULLABLE: bool = false;
    fn array(_: &'static str, v: Vec<String>) -> Result<ArrayRef, ColumnError> {
        Ok(Arc::new(StringArray::from(v)))
    }
}

/// A typed column: its name and value kind.
pub struct Col<K> {
    pub name: &'static str,
    kind: PhantomData<K>,
}

impl<K> Clone for Col<K> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<K> Copy for Col<K> {}

impl<K: Kind> Col<K> {
    pub const fn new(name: &'static str) -> Self {
        Col {
            name,
            kind: PhantomData,
        }
    }
    pub const fn def(self) -> ColDef {
        self.def_doc("")
    }
    pub const fn def_doc(self, doc: &'static str) -> ColDef {
        ColDef {
            name: self.name,
            ty: K::TY,
            nullable: K::NULLABLE,
            doc,
        }
    }
}

/// Builder of one part file's batch: every column of the table exactly once, values of the
/// declared kind, equal lengths. Columns may be set in any order; the batch has the table's.
pub struct Batch {
    table: &'static TableDef,
    rows: Option<usize>,
    arrays: Vec<Option<ArrayRef>>,
    error: Option<String>,
}

impl Batch {
    pub fn new(table: &'static TableDef) -> Self {
        Batch {
            table,
            rows: None,
            arrays: vec![None; table.columns.len()],
            error: None,
        }
    }

    fn fail(&mut self, msg: String) {
        self.error
            .get_or_insert_with(|| format!("table {}: {msg}", self.table.name));
    }

    /// Sets a column.
    pub fn set<K: Kind>(mut self, col: Col<K>, values: Vec<K::Item>) -> Self {
        let Some(i) = self.table.columns.iter().position(|c| c.name == col.name) else {
            self.fail(format!("column {} is not part of the table", col.name));
            return self;
        };
        let d = self.table.columns[i];
        if (d.ty, d.nullable) != (K::TY, K::NULLABLE) {
            self.fail(format!("column {} is defined with another type", col.name));
            return self;
        }
        if self.arrays[i].is_some() {
            self.fail(format!("column {} set twice", col.name));
            return self;
        }
        let n = values.len();
        match self.rows {
            None => self.rows = Some(n),
            Some(m) if m != n => {
                self.fail(format!("column {} has {n} rows, expected {m}", col.name));
            }
            _ => {}
        }
        match K::array(col.name, values) {
            Ok(a) => self.arrays[i] = Some(a),
            Err(e) => self.fail(e.to_string()),
        }
        self
    }

    /// Sets a string column repeating one value over `n` rows.
    pub fn set_str(self, col: Col<Utf8>, value: &str, n: usize) -> Self {
        self.set(col, vec![value.to_string(); n])
    }

    pub fn finish(self) -> Result<RecordBatch, ArrowError> {
        if let Some(e) = self.error {
            return Err(ArrowError::InvalidArgumentError(e));
        }
        let mut arrays = Vec::with_capacity(self.arrays.len());
        for (c, a) in self.table.columns.iter().zip(self.arrays) {
            arrays.push(a.ok_or_else(|| {
                ArrowError::InvalidArgumentError(format!(
                    "table {}: column {} not set",
                    self.table.name, c.name
                ))
            })?);
        }
        RecordBatch::try_new(Arc::new(self.table.schema()), arrays)
    }
}

/// Declares a dataset table (see the module documentation): doc comment, module name, folder
/// name, the rows-per-run estimate, then the columns after the implicit first column `run_id`
/// (`Utf8`), each `name: Kind` with an optional doc comment. The column's name in the files is
/// its identifier.
macro_rules! define_table {
    (
        $(#[doc = $tdoc:literal])*
        $modname:ident, $tname:literal, rows = $rows:expr,
        { $($(#[doc = $cdoc:literal])* $c:ident : $k:ident),+ $(,)? }
    ) => {
        $(#[doc = $tdoc])*
        pub mod $modname {
            #[allow(unused_imports)]
            use $crate::store::schema::{Col, Kind, Shape, TableDef, F64, F64OrNull, U32, U64, Utf8};

            /// Typed handles of the columns (analysis reads through them).
            #[derive(Clone, Copy)]
            pub struct Cols {
                pub run_id: Col<Utf8>,
                $( pub $c: Col<$k>, )+
            }

            pub const COL: Cols = Cols {
                run_id: Col::new("run_id"),
                $( $c: Col::new(stringify!($c)), )+
            };

            pub const TABLE: TableDef = TableDef {
                name: $tname,
                doc: concat!($($tdoc, "\n"),*),
                columns: &[COL.run_id.def(), $( COL.$c.def_doc(concat!("", $($cdoc, "\n"),*)) ),+],
                rows: $rows,
            };

            /// The values of one part file, one `Vec` per column (`run_id` is added by
            /// [`Columns::batch`]).
            #[derive(Default)]
            pub struct Columns {
                $( $(#[doc = $cdoc])* pub $c: Vec<<$k as Kind>::Item>, )+
            }

            impl Columns {
                /// The part file's batch, with `run_id` repeated over the rows.
                pub fn batch(
                    self,
                    run_id: &str,
                ) -> Result<arrow_array::RecordBatch, arrow_schema::ArrowError> {
                    let rows = [$(self.$c.len()),+][0];
                    $crate::store::schema::Batch::new(&TABLE)
                        .set_str(COL.run_id, run_id, rows)
                        $( .set(COL.$c, self.$c) )+
                        .finish()
                }
            }
        }
    };
}
pub(crate) use define_table;

#[cfg(test)]
mod tests {
    define_table!(
        /// A table of the tests.
        demo, "demo", rows = |s: &Shape| s.steps,
        {
            /// A float.
            a: F64,
            b: U32,
            c: F64OrNull,
        }
    );

    #[test]
    fn declaration_gives_schema_docs_and_batch() {
        let t = &demo::TABLE;
        let names: Vec<_> = t.columns.iter().map(|c| c.name).collect();
        assert_eq!(names, ["run_id", "a", "b", "c"]);
        assert_eq!(t.doc, " A table of the tests.\n");
        assert_eq!(t.columns[1].doc, " A float.\n");
        assert!(t.columns[3].nullable && !t.columns[1].nullable);
        assert_eq!(t.row_bytes(), 8.0 + 8.0 + 4.0 + 8.0);
        let b = demo::Columns {
            a: vec![1.0, 2.0],
            b: vec![3, 4],
            c: vec![f64::NAN, 5.0],
        }
        .batch("r")
        .unwrap();
        assert_eq!(b.schema().as_ref(), &t.schema());
        assert_eq!(b.num_rows(), 2);
        assert_eq!(b.column(3).null_count(), 1);
        let rows = demo::Columns {
            a: vec![1.0],
            b: vec![3, 4],
            c: vec![5.0],
        }
        .batch("r")
        .unwrap_err()
        .to_string();
        assert!(rows.contains("2 rows, expected 1"), "{rows}");
        let nan = demo::Columns {
            a: vec![f64::INFINITY],
            b: vec![3],
            c: vec![5.0],
        }
        .batch("r")
        .unwrap_err()
        .to_string();
        assert!(nan.contains("not finite"), "{nan}");
    }
}
