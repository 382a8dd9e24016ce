//! Reading back the tool's own Parquet tables (typed columns and metadata), e.g. to merge runs.
//! Errors name the file and the column.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use arrow_array::cast::AsArray;
use arrow_array::types::{ArrowPrimitiveType, Float64Type, Int64Type};
use arrow_array::{Array, RecordBatch};

use super::checksum::{file_metadata, open_footer, open_parquet};
use crate::error::{Error, Result};

/// A whole table in memory: its schema metadata and its batches.
#[derive(Debug, Clone)]
pub struct Table {
    path: PathBuf,
    metadata: BTreeMap<String, String>,
    batches: Vec<RecordBatch>,
}

impl Table {
    /// Reads `path`.
    pub fn read(path: &Path) -> Result<Self> {
        let bad = |e: &dyn std::fmt::Display| {
            Error::bad_file(path, "-", format!("not a readable Parquet file: {e}"))
        };
        let builder = open_parquet(path)?;
        let metadata = file_metadata(builder.schema());
        let batches = builder
            .build()
            .map_err(|e| bad(&e))?
            .collect::<std::result::Result<Vec<_>, _>>()
            .map_err(|e| bad(&e))?;
        Ok(Self {
            path: path.to_path_buf(),
            metadata,
            batches,
        })
    }

    /// The schema metadata of `path`, from the file's footer only (no data page is read).
    pub fn read_metadata(path: &Path) -> Result<BTreeMap<String, String>> {
        Ok(file_metadata(open_footer(path)?.schema()))
    }

    /// Schema metadata.
    pub fn metadata(&self) -> &BTreeMap<String, String> {
        &self.metadata
    }

    /// A metadata value, or an error naming the key.
    pub fn meta(&self, key: &str) -> Result<&str> {
        self.metadata
            .get(key)
            .map(String::as_str)
            .ok_or_else(|| Error::bad_file(&self.path, key, "metadata key missing"))
    }

    fn columns(&self, name: &str) -> Result<Vec<&dyn Array>> {
        self.batches
            .iter()
            .map(|b| {
                b.column_by_name(name)
                    .map(|c| c.as_ref())
                    .ok_or_else(|| Error::bad_file(&self.path, name, "column missing"))
            })
            .collect()
    }

    fn wrong_type(&self, name: &str, want: &str) -> Error {
        Error::bad_file(&self.path, name, format!("column is not {want}"))
    }

    /// A nullable column of Arrow primitive type `T` (named `want` in errors).
    fn primitive_opt<T: ArrowPrimitiveType>(
        &self,
        name: &str,
        want: &str,
    ) -> Result<Vec<Option<T::Native>>> {
        let mut out = Vec::new();
        for c in self.columns(name)? {
            let a = c
                .as_primitive_opt::<T>()
                .ok_or_else(|| self.wrong_type(name, want))?;
            out.extend(a.iter());
        }
        Ok(out)
    }

    /// The values of a column that must have no nulls.
    fn required<V>(&self, name: &str, values: Vec<Option<V>>) -> Result<Vec<V>> {
        values
            .into_iter()
            .map(|v| v.ok_or_else(|| Error::bad_file(&self.path, name, "unexpected null")))
            .collect()
    }

    /// A nullable float column.
    pub fn f64_opt(&self, name: &str) -> Result<Vec<Option<f64>>> {
        self.primitive_opt::<Float64Type>(name, "float64")
    }

    /// A float column without nulls.
    pub fn f64(&self, name: &str) -> Result<Vec<f64>> {
        self.required(name, self.f64_opt(name)?)
    }

    /// A nullable integer column.
    pub fn i64_opt(&self, name: &str) -> Result<Vec<Option<i64>>> {
        self.primitive_opt::<Int64Type>(name, "int64")
    }

    /// An integer column without nulls.
    pub fn i64(&self, name: &str) -> Result<Vec<i64>> {
        self.required(name, self.i64_opt(name)?)
    }

    /// A text column without nulls.
    pub fn utf8(&self, name: &str) -> Result<Vec<String>> {
        let mut out = Vec::new();
        for c in self.columns(name)? {
            let a = c
                .as_string_opt::<i32>()
                .ok_or_else(|| self.wrong_type(name, "utf8"))?;
            out.extend(a.iter().map(|v| v.map(str::to_string)));
        }
        self.required(name, out)
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}
