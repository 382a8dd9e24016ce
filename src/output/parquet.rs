//! Atomic Parquet tables with units in field metadata and run metadata in both the Arrow schema
//! and the Parquet footer (conventions.md §8.1).
//!
//! A [`TableWriter`] writes to a temporary file beside the target and renames it on
//! [`TableWriter::finish`]; dropped unfinished (an error midway), it removes the temporary file, so
//! a failed run leaves no half file and never destroys an earlier result. Non-finite numbers are
//! refused, never written. The footer carries a checksum of the data (see [`super::checksum`]).

use std::collections::HashMap;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow_array::{ArrayRef, BooleanArray, Float64Array, Int64Array, RecordBatch, StringArray};
use arrow_schema::{DataType, Field, Schema, SchemaRef};
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, ZstdLevel};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;

use super::checksum::{ChecksumWriter, DATA_CHECKSUM_KEY};
use super::cleanup::{TempPath, remove_stale, temp_sibling};
use super::metadata::{Metadata, validate_metadata};
use crate::error::{Error, Result};

/// One column of a table schema.
#[derive(Debug, Clone, PartialEq)]
pub struct ColumnSpec {
    /// Column name (unit-suffixed where physical).
    pub name: String,
    /// Arrow type: Float64, Int64, Utf8 or Boolean.
    pub data_type: DataType,
    /// Unit string (required for Float64 columns; `"1"` for dimensionless).
    pub unit: Option<String>,
    /// Whether nulls are allowed.
    pub nullable: bool,
    /// For a column whose unit differs per row (`unit` = "per_row"): the text column holding
    /// each row's unit (field metadata `unit_column`).
    pub unit_column: Option<String>,
}

impl ColumnSpec {
    /// A float column with its unit.
    pub fn f64(name: &str, unit: &str) -> Self {
        Self {
            name: name.into(),
            data_type: DataType::Float64,
            unit: Some(unit.into()),
            nullable: false,
            unit_column: None,
        }
    }

    /// A nullable float column with its unit.
    pub fn f64_nullable(name: &str, unit: &str) -> Self {
        Self {
            nullable: true,
            ..Self::f64(name, unit)
        }
    }

    /// The same column with its per-row unit in the text column `column` (conventions.md §8.3).
    pub fn unit_in(self, column: &str) -> Self {
        Self {
            unit_column: Some(column.into()),
            ..self
        }
    }

    /// The same column with nulls allowed.
    pub fn nullable(self) -> Self {
        Self {
            nullable: true,
            ..self
        }
    }

    /// An integer column (counts, indices; unit optional).
    pub fn i64(name: &str) -> Self {
        Self {
            name: name.into(),
            data_type: DataType::Int64,
            unit: None,
            nullable: false,
            unit_column: None,
        }
    }

    /// A text column.
    pub fn utf8(name: &str) -> Self {
        Self {
            name: name.into(),
            data_type: DataType::Utf8,
            unit: None,
            nullable: false,
            unit_column: None,
        }
    }

    /// A boolean column.
    pub fn bool(name: &str) -> Self {
        Self {
            name: name.into(),
            data_type: DataType::Boolean,
            unit: None,
            nullable: false,
            unit_column: None,
        }
    }

    fn field(&self) -> Field {
        let md: HashMap<String, String> = self
            .unit
            .iter()
            .map(|u| ("unit".to_string(), u.clone()))
            .chain(
                self.unit_column
                    .iter()
                    .map(|c| ("unit_column".to_string(), c.clone())),
            )
            .collect();
        Field::new(&self.name, self.data_type.clone(), self.nullable).with_metadata(md)
    }
}

/// Values of one column of a batch.
#[derive(Debug, Clone, PartialEq)]
pub enum ColumnData {
    /// Float64 values (must be finite).
    F64(Vec<f64>),
    /// Nullable Float64 values (present values must be finite).
    F64Opt(Vec<Option<f64>>),
    /// Int64 values.
    I64(Vec<i64>),
    /// Nullable Int64 values.
    I64Opt(Vec<Option<i64>>),
    /// Text values.
    Utf8(Vec<String>),
    /// Nullable text values.
    Utf8Opt(Vec<Option<String>>),
    /// Boolean values.
    Bool(Vec<bool>),
    /// Nullable boolean values.
    BoolOpt(Vec<Option<bool>>),
}

impl ColumnData {
    fn len(&self) -> usize {
        match self {
            ColumnData::F64(v) => v.len(),
            ColumnData::F64Opt(v) => v.len(),
            ColumnData::I64(v) => v.len(),
            ColumnData::I64Opt(v) => v.len(),
            ColumnData::Utf8(v) => v.len(),
            ColumnData::Utf8Opt(v) => v.len(),
            ColumnData::Bool(v) => v.len(),
            ColumnData::BoolOpt(v) => v.len(),
        }
    }

    fn into_array(self) -> ArrayRef {
        match self {
            ColumnData::F64(v) => Arc::new(Float64Array::from(v)),
            ColumnData::F64Opt(v) => Arc::new(Float64Array::from(v)),
            ColumnData::I64(v) => Arc::new(Int64Array::from(v)),
            ColumnData::I64Opt(v) => Arc::new(Int64Array::from(v)),
            ColumnData::Utf8(v) => Arc::new(StringArray::from(v)),
            ColumnData::Utf8Opt(v) => Arc::new(StringArray::from(v)),
            ColumnData::Bool(v) => Arc::new(BooleanArray::from(v)),
            ColumnData::BoolOpt(v) => Arc::new(BooleanArray::from(v)),
        }
    }

    fn first_non_finite(&self) -> Option<(usize, f64)> {
        match self {
            ColumnData::F64(v) => v.iter().position(|x| !x.is_finite()).map(|i| (i, v[i])),
            ColumnData::F64Opt(v) => v
                .iter()
                .position(|x| x.is_some_and(|x| !x.is_finite()))
                .map(|i| (i, v[i].unwrap_or(0.0))),
            _ => None,
        }
    }
}

/// Refuses to touch an existing output unless `force` (checked before any work is done).
pub fn check_output_path(path: &Path, force: bool) -> Result<()> {
    if path.exists() && !force {
        return Err(Error::OutputExists(path.to_path_buf()));
    }
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty())
        && !parent.is_dir()
    {
        return Err(Error::invalid(
            "--out",
            path.display(),
            format!("the folder {} does not exist", parent.display()),
        ));
    }
    Ok(())
}

/// A Parquet table being written.
pub struct TableWriter {
    path: PathBuf,
    tmp: TempPath,
    schema: SchemaRef,
    writer: Option<ArrowWriter<ChecksumWriter<File>>>,
}

impl TableWriter {
    /// Starts `path` with the given columns and metadata (validated now and before closing).
    pub fn create(
        path: &Path,
        columns: &[ColumnSpec],
        metadata: &Metadata,
        force: bool,
    ) -> Result<Self> {
        check_output_path(path, force)?;
        let md: HashMap<String, String> = metadata.as_map().clone().into_iter().collect();
        let schema = Arc::new(Schema::new_with_metadata(
            columns.iter().map(ColumnSpec::field).collect::<Vec<_>>(),
            md,
        ));
        validate_metadata(&schema)?;
        remove_stale(path);
        let tmp = TempPath::remove_on_failure(temp_sibling(path, "tmp"));
        let file = File::create(tmp.path()).map_err(|e| Error::io(tmp.path(), e))?;
        let kv = metadata
            .as_map()
            .iter()
            .map(|(k, v)| KeyValue::new(k.clone(), v.clone()))
            .collect();
        // measured floats almost never repeat: a dictionary only costs hashing (text columns,
        // channel names and units, keep theirs)
        let props = columns
            .iter()
            .filter(|c| c.data_type == DataType::Float64)
            .fold(WriterProperties::builder(), |b, c| {
                b.set_column_dictionary_enabled(c.name.as_str().into(), false)
            })
            .set_compression(Compression::ZSTD(ZstdLevel::default()))
            .set_key_value_metadata(Some(kv))
            .build();
        let writer = ArrowWriter::try_new(ChecksumWriter::new(file), schema.clone(), Some(props))
            .map_err(|e| Error::Parquet {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        Ok(Self {
            path: path.to_path_buf(),
            tmp,
            schema,
            writer: Some(writer),
        })
    }

    /// Appends one batch; `columns` in schema order, equal lengths, finite floats.
    pub fn write(&mut self, columns: Vec<ColumnData>) -> Result<()> {
        let fields = self.schema.fields();
        if columns.len() != fields.len() {
            return Err(Error::Numerical(format!(
                "{}: batch has {} columns, schema {}",
                self.path.display(),
                columns.len(),
                fields.len()
            )));
        }
        for (c, f) in columns.iter().zip(fields.iter()) {
            if let Some((i, v)) = c.first_non_finite() {
                return Err(Error::Numerical(format!(
                    "{}: column '{}' row {i} is {v}; non-finite values are never written",
                    self.path.display(),
                    f.name()
                )));
            }
        }
        let n = columns.first().map_or(0, ColumnData::len);
        if columns.iter().any(|c| c.len() != n) {
            return Err(Error::Numerical(format!(
                "{}: columns of unequal length in one batch",
                self.path.display()
            )));
        }
        let arrays: Vec<ArrayRef> = columns.into_iter().map(ColumnData::into_array).collect();
        let batch =
            RecordBatch::try_new(self.schema.clone(), arrays).map_err(|e| self.parquet_err(e))?;
        self.writer
            .as_mut()
            .expect("open until finish")
            .write(&batch)
            .map_err(|e| self.parquet_err(e))
    }

    fn parquet_err(&self, e: impl std::fmt::Display) -> Error {
        Error::Parquet {
            path: self.path.clone(),
            message: e.to_string(),
        }
    }

    /// Closes the file and renames it into place (on any failure the temporary file is removed
    /// when `self` drops).
    pub fn finish(mut self) -> Result<()> {
        validate_metadata(&self.schema)?;
        let mut writer = self.writer.take().expect("open until finish");
        // every row group reaches the file, then its bytes' checksum goes into the footer
        writer.flush().map_err(|e| self.parquet_err(e))?;
        writer.sync().map_err(|e| self.parquet_err(e))?;
        let checksum = writer.inner().checksum_value();
        writer.append_key_value_metadata(KeyValue::new(DATA_CHECKSUM_KEY.into(), checksum));
        writer.close().map_err(|e| self.parquet_err(e))?;
        std::fs::rename(self.tmp.path(), &self.path).map_err(|e| Error::io(&self.path, e))?;
        self.tmp.release();
        Ok(())
    }
}

/// Writes a whole table in one batch.
pub fn write_table(
    path: &Path,
    columns: &[ColumnSpec],
    data: Vec<ColumnData>,
    metadata: &Metadata,
    force: bool,
) -> Result<()> {
    let mut w = TableWriter::create(path, columns, metadata, force)?;
    w.write(data)?;
    w.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::metadata::RunInfo;

    fn md() -> Metadata {
        Metadata::for_run(
            "summary",
            &RunInfo::new("t", &serde_json::json!({"a": 1}), Some(3), 1),
        )
    }

    #[test]
    fn atomic_write_and_no_overwrite() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.parquet");
        let cols = [ColumnSpec::f64("x_m", "m"), ColumnSpec::utf8("channel")];
        write_table(
            &p,
            &cols,
            vec![
                ColumnData::F64(vec![1.0, 2.0]),
                ColumnData::Utf8(vec!["a".into(), "b".into()]),
            ],
            &md(),
            false,
        )
        .unwrap();
        let before = std::fs::read(&p).unwrap();
        let e = write_table(
            &p,
            &cols,
            vec![
                ColumnData::F64(vec![1.0]),
                ColumnData::Utf8(vec!["a".into()]),
            ],
            &md(),
            false,
        )
        .unwrap_err();
        assert!(matches!(e, Error::OutputExists(_)));
        // a failing write with --force leaves the earlier file intact and no temporary file
        let e = write_table(
            &p,
            &cols,
            vec![
                ColumnData::F64(vec![f64::NAN]),
                ColumnData::Utf8(vec!["a".into()]),
            ],
            &md(),
            true,
        )
        .unwrap_err();
        assert!(e.to_string().contains("non-finite"), "{e}");
        assert_eq!(std::fs::read(&p).unwrap(), before);
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    /// Float columns are written without a dictionary (their values do not repeat: it only
    /// cost hashing, and made a passage's time series 25 % larger); text columns keep theirs.
    #[test]
    fn only_text_columns_are_dictionary_encoded() {
        use parquet::basic::Encoding;
        use parquet::file::reader::{FileReader, SerializedFileReader};
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.parquet");
        let n = 1000;
        write_table(
            &p,
            &[ColumnSpec::f64("x_m", "m"), ColumnSpec::utf8("channel")],
            vec![
                ColumnData::F64((0..n).map(|k| (k as f64).sin()).collect()),
                ColumnData::Utf8(vec!["span1_mid_disp_m".into(); n]),
            ],
            &md(),
            false,
        )
        .unwrap();
        let reader = SerializedFileReader::new(std::fs::File::open(&p).unwrap()).unwrap();
        let group = reader.metadata().row_group(0);
        let dictionary = |c: usize| {
            group
                .column(c)
                .encodings()
                .any(|e| matches!(e, Encoding::RLE_DICTIONARY | Encoding::PLAIN_DICTIONARY))
        };
        assert!(!dictionary(0), "x_m");
        assert!(dictionary(1), "channel");
    }

    #[test]
    fn float_columns_need_units() {
        let dir = tempfile::tempdir().unwrap();
        let spec = ColumnSpec {
            unit: None,
            ..ColumnSpec::f64("x", "m")
        };
        let per_row = ColumnSpec::f64("v", "per_row").unit_in("quantity_unit");
        assert_eq!(
            per_row
                .field()
                .metadata()
                .get("unit_column")
                .map(String::as_str),
            Some("quantity_unit")
        );
        assert!(TableWriter::create(&dir.path().join("a.parquet"), &[spec], &md(), false).is_err());
    }

    #[test]
    fn a_damaged_data_page_is_refused_and_an_intact_file_reads() {
        use crate::output::read::read_record;
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.parquet");
        // incompressible values, so that the data pages span most of the file
        let x: Vec<f64> = (0..4000)
            .map(|i| ((i * 7919) % 4001) as f64 * 1.3e-3)
            .collect();
        write_table(
            &p,
            &[ColumnSpec::f64("x_m", "m")],
            vec![ColumnData::F64(x.clone())],
            &md(),
            false,
        )
        .unwrap();
        assert_eq!(read_record(&p, &["x_m"]).unwrap().columns[0], x);
        let table = crate::output::table::Table::read(&p).unwrap();
        assert!(!table.metadata().contains_key(super::DATA_CHECKSUM_KEY));
        let mut bytes = std::fs::read(&p).unwrap();
        bytes[100] ^= 0x01;
        std::fs::write(&p, &bytes).unwrap();
        let e = read_record(&p, &["x_m"]).unwrap_err();
        assert_eq!(e.exit_code(), 2, "{e}");
        let msg = e.to_string();
        assert!(
            msg.contains("t.parquet") && msg.contains("corrupted"),
            "{msg}"
        );
    }
}
