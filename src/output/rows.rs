//! Row tables: each column declared once, as its name, unit and the extractor that reads its
//! value from a row struct, so a table's schema and its data cannot drift apart by position.
//!
//! ```
//! use maglev_stochastic::output::rows::RowTable;
//! struct Peak { channel: String, value_m: f64, realization: Option<i64> }
//! let table = RowTable::new()
//!     .text("channel", |r: &Peak| r.channel.clone())
//!     .f64("value_m", "m", |r| r.value_m)
//!     .i64_opt("realization", |r| r.realization);
//! let rows = [Peak { channel: "mid_1".into(), value_m: -1.5e-3, realization: None }];
//! assert_eq!(table.columns().len(), 3);
//! assert_eq!(table.batch(&rows).len(), 3);
//! ```

use std::path::Path;

use super::metadata::Metadata;
use super::parquet::{ColumnData, ColumnSpec, TableWriter};
use crate::error::Result;

/// The unit of a float column whose unit differs per row; the row's unit is in the text column
/// named by the field's `unit_column` metadata (conventions.md §8.3).
pub const PER_ROW: &str = "per_row";

type Get<'a, R, T> = Box<dyn Fn(&R) -> T + 'a>;

/// How one column's value is read from a row.
enum Extract<'a, R> {
    F64(Get<'a, R, f64>),
    F64Opt(Get<'a, R, Option<f64>>),
    I64(Get<'a, R, i64>),
    I64Opt(Get<'a, R, Option<i64>>),
    Text(Get<'a, R, String>),
    TextOpt(Get<'a, R, Option<String>>),
    Bool(Get<'a, R, bool>),
    BoolOpt(Get<'a, R, Option<bool>>),
}

impl<R> Extract<'_, R> {
    fn column(&self, rows: &[R]) -> ColumnData {
        match self {
            Extract::F64(g) => ColumnData::F64(rows.iter().map(g).collect()),
            Extract::F64Opt(g) => ColumnData::F64Opt(rows.iter().map(g).collect()),
            Extract::I64(g) => ColumnData::I64(rows.iter().map(g).collect()),
            Extract::I64Opt(g) => ColumnData::I64Opt(rows.iter().map(g).collect()),
            Extract::Text(g) => ColumnData::Utf8(rows.iter().map(g).collect()),
            Extract::TextOpt(g) => ColumnData::Utf8Opt(rows.iter().map(g).collect()),
            Extract::Bool(g) => ColumnData::Bool(rows.iter().map(g).collect()),
            Extract::BoolOpt(g) => ColumnData::BoolOpt(rows.iter().map(g).collect()),
        }
    }
}

/// A table of rows of type `R`: columns in declaration order, each with its schema and extractor.
pub struct RowTable<'a, R> {
    specs: Vec<ColumnSpec>,
    extract: Vec<Extract<'a, R>>,
}

impl<R> Default for RowTable<'_, R> {
    fn default() -> Self {
        Self::new()
    }
}

impl<'a, R> RowTable<'a, R> {
    /// A table with no columns yet.
    pub fn new() -> Self {
        Self {
            specs: Vec::new(),
            extract: Vec::new(),
        }
    }

    fn push(mut self, spec: ColumnSpec, extract: Extract<'a, R>) -> Self {
        self.specs.push(spec);
        self.extract.push(extract);
        self
    }

    /// A float column in `unit` (values must be finite).
    pub fn f64(self, name: &str, unit: &str, get: impl Fn(&R) -> f64 + 'a) -> Self {
        self.push(ColumnSpec::f64(name, unit), Extract::F64(Box::new(get)))
    }

    /// A nullable float column in `unit`.
    pub fn f64_opt(self, name: &str, unit: &str, get: impl Fn(&R) -> Option<f64> + 'a) -> Self {
        self.push(
            ColumnSpec::f64_nullable(name, unit),
            Extract::F64Opt(Box::new(get)),
        )
    }

    /// A float column whose unit is each row's value of the text column `unit_column`.
    pub fn per_row(self, name: &str, unit_column: &str, get: impl Fn(&R) -> f64 + 'a) -> Self {
        self.push(
            ColumnSpec::f64(name, PER_ROW).unit_in(unit_column),
            Extract::F64(Box::new(get)),
        )
    }

    /// A nullable float column whose unit is each row's value of the text column `unit_column`.
    pub fn per_row_opt(
        self,
        name: &str,
        unit_column: &str,
        get: impl Fn(&R) -> Option<f64> + 'a,
    ) -> Self {
        self.push(
            ColumnSpec::f64_nullable(name, PER_ROW).unit_in(unit_column),
            Extract::F64Opt(Box::new(get)),
        )
    }

    /// An integer column (counts, indices).
    pub fn i64(self, name: &str, get: impl Fn(&R) -> i64 + 'a) -> Self {
        self.push(ColumnSpec::i64(name), Extract::I64(Box::new(get)))
    }

    /// A nullable integer column.
    pub fn i64_opt(self, name: &str, get: impl Fn(&R) -> Option<i64> + 'a) -> Self {
        self.push(
            ColumnSpec::i64(name).nullable(),
            Extract::I64Opt(Box::new(get)),
        )
    }

    /// A text column.
    pub fn text(self, name: &str, get: impl Fn(&R) -> String + 'a) -> Self {
        self.push(ColumnSpec::utf8(name), Extract::Text(Box::new(get)))
    }

    /// A nullable text column.
    pub fn text_opt(self, name: &str, get: impl Fn(&R) -> Option<String> + 'a) -> Self {
        self.push(
            ColumnSpec::utf8(name).nullable(),
            Extract::TextOpt(Box::new(get)),
        )
    }

    /// A boolean column.
    pub fn bool(self, name: &str, get: impl Fn(&R) -> bool + 'a) -> Self {
        self.push(ColumnSpec::bool(name), Extract::Bool(Box::new(get)))
    }

    /// A nullable boolean column.
    pub fn bool_opt(self, name: &str, get: impl Fn(&R) -> Option<bool> + 'a) -> Self {
        self.push(
            ColumnSpec::bool(name).nullable(),
            Extract::BoolOpt(Box::new(get)),
        )
    }

    /// The schema, in declaration order.
    pub fn columns(&self) -> &[ColumnSpec] {
        &self.specs
    }

    /// The columns of `rows`, in declaration order (one batch).
    pub fn batch(&self, rows: &[R]) -> Vec<ColumnData> {
        self.extract.iter().map(|e| e.column(rows)).collect()
    }

    /// Starts `path` with this schema, for tables written in several batches.
    pub fn create(&self, path: &Path, metadata: &Metadata, force: bool) -> Result<TableWriter> {
        TableWriter::create(path, &self.specs, metadata, force)
    }

    /// Writes `rows` as the whole table at `path` (atomically; see [`TableWriter`]).
    pub fn write(&self, path: &Path, rows: &[R], metadata: &Metadata, force: bool) -> Result<()> {
        let mut w = self.create(path, metadata, force)?;
        w.write(self.batch(rows))?;
        w.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Row {
        x: f64,
        unit: &'static str,
        n: Option<i64>,
    }

    #[test]
    fn columns_pair_schema_and_values_in_declaration_order() {
        let t = RowTable::new()
            .text("quantity_unit", |r: &Row| r.unit.to_string())
            .per_row("value", "quantity_unit", |r| r.x)
            .i64_opt("n", |r| r.n);
        let rows = [
            Row {
                x: 1.5,
                unit: "m",
                n: Some(3),
            },
            Row {
                x: -2.0,
                unit: "N",
                n: None,
            },
        ];
        let names: Vec<&str> = t.columns().iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["quantity_unit", "value", "n"]);
        assert_eq!(t.columns()[1].unit.as_deref(), Some(PER_ROW));
        assert_eq!(t.columns()[1].unit_column.as_deref(), Some("quantity_unit"));
        assert!(t.columns()[2].nullable && !t.columns()[1].nullable);
        assert_eq!(
            t.batch(&rows),
            vec![
                ColumnData::Utf8(vec!["m".into(), "N".into()]),
                ColumnData::F64(vec![1.5, -2.0]),
                ColumnData::I64Opt(vec![Some(3), None]),
            ]
        );
    }
}
