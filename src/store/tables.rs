//! Arrow record batches of the dataset tables (ARCHITECTURE.md §6). Every table carries the
//! `run_id` column so that tables join on it; columns are non-nullable; floats are finite
//! (checked here: NaN/∞ never reach a file).

use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray, UInt32Array, UInt64Array};
use arrow_schema::{ArrowError, DataType, Field, Schema};
use std::sync::Arc;

/// Column-wise builder of one table's batch.
#[derive(Default)]
pub struct Columns {
    fields: Vec<Field>,
    arrays: Vec<ArrayRef>,
    rows: Option<usize>,
    error: Option<String>,
}

impl Columns {
    pub fn new() -> Self {
        Self::default()
    }
    fn push(mut self, name: &str, dt: DataType, a: ArrayRef) -> Self {
        match self.rows {
            None => self.rows = Some(a.len()),
            Some(n) if n != a.len() => {
                self.error
                    .get_or_insert(format!("column {name} has {} rows, expected {n}", a.len()));
            }
            _ => {}
        }
        self.fields.push(Field::new(name, dt, false));
        self.arrays.push(a);
        self
    }
    /// A float column; NaN or ∞ is an error (reported by `finish`).
    pub fn f64(mut self, name: &str, v: Vec<f64>) -> Self {
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            self.error
                .get_or_insert(format!("column {name} row {i} is {} (not finite)", v[i]));
        }
        self.push(name, DataType::Float64, Arc::new(Float64Array::from(v)))
    }
    /// A nullable float column: NaN and ±∞ become nulls (e.g. "never invaded", or a quantity
    /// undefined in a mode), so no non-finite value reaches a file.
    pub fn f64_or_null(self, name: &str, v: Vec<f64>) -> Self {
        let a: Float64Array = v.into_iter().map(|x| x.is_finite().then_some(x)).collect();
        self.push_nullable(name, DataType::Float64, Arc::new(a))
    }
    fn push_nullable(mut self, name: &str, dt: DataType, a: ArrayRef) -> Self {
        self = self.push(name, dt.clone(), a);
        if let Some(f) = self.fields.last_mut() {
            *f = Field::new(name, dt, true);
        }
        self
    }
    pub fn u32(self, name: &str, v: Vec<u32>) -> Self {
        self.push(name, DataType::UInt32, Arc::new(UInt32Array::from(v)))
    }
    pub fn u64(self, name: &str, v: Vec<u64>) -> Self {
        self.push(name, DataType::UInt64, Arc::new(UInt64Array::from(v)))
    }
    pub fn str(self, name: &str, v: Vec<String>) -> Self {
        self.push(name, DataType::Utf8, Arc::new(StringArray::from(v)))
    }
    /// A string column repeating one value over `n` rows.
    pub fn str_const(self, name: &str, value: &str, n: usize) -> Self {
        self.str(name, vec![value.to_string(); n])
    }
    pub fn len(&self) -> usize {
        self.rows.unwrap_or(0)
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    pub fn finish(self) -> Result<RecordBatch, ArrowError> {
        if let Some(e) = self.error {
            return Err(ArrowError::InvalidArgumentError(e));
        }
        RecordBatch::try_new(Arc::new(Schema::new(self.fields)), self.arrays)
    }
}
