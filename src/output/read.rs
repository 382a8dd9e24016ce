//! Reading numeric columns of records: Parquet (any float or integer column) and CSV with a
//! header line. Errors name the file and column, and list the available columns.

use std::fs::File;
use std::path::Path;

use arrow_array::Array;
use arrow_array::cast::AsArray;
use arrow_array::types::{Float32Type, Float64Type, Int32Type, Int64Type};
use arrow_schema::DataType;
use parquet::arrow::ProjectionMask;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

use crate::error::{Error, Result};

/// Requested columns of a record, in request order.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// Column names.
    pub names: Vec<String>,
    /// Values per column.
    pub columns: Vec<Vec<f64>>,
    /// Field metadata `unit` of each column, where the file has one.
    pub units: Vec<Option<String>>,
}

fn missing(path: &Path, name: &str, available: &[String]) -> Error {
    Error::Unknown {
        kind: format!("column in {}", path.display()),
        name: name.into(),
        available: available.join(", "),
    }
}

/// The column names of a `.parquet` or `.csv` file.
pub fn column_names(path: &Path) -> Result<Vec<String>> {
    match path.extension().and_then(|e| e.to_str()) {
        Some("parquet") => {
            let file = File::open(path).map_err(|e| Error::io(path, e))?;
            let builder = ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| {
                Error::bad_file(path, "-", format!("not a readable Parquet file: {e}"))
            })?;
            Ok(builder
                .schema()
                .fields()
                .iter()
                .map(|f| f.name().clone())
                .collect())
        }
        _ => {
            let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
            let header = text
                .lines()
                .find(|l| !l.trim().is_empty() && !l.starts_with('#'))
                .unwrap_or("");
            Ok(header
                .split(',')
                .map(|s| s.trim().trim_matches('"').to_string())
                .collect())
        }
    }
}

/// Reads `names` from a `.parquet` or `.csv` file.
pub fn read_record(path: &Path, names: &[&str]) -> Result<Record> {
    match path.extension().and_then(|e| e.to_str()) {
        Some("parquet") => read_parquet(path, names),
        Some("csv") => read_csv(path, names),
        other => Err(Error::invalid(
            "input file",
            path.display(),
            format!(
                "unsupported extension {:?}; expected .parquet or .csv",
                other.unwrap_or("")
            ),
        )),
    }
}

fn read_parquet(path: &Path, names: &[&str]) -> Result<Record> {
    let perr = |e: &dyn std::fmt::Display| Error::Parquet {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let file = File::open(path).map_err(|e| Error::io(path, e))?;
    let builder = ParquetRecordBatchReaderBuilder::try_new(file)
        .map_err(|e| Error::bad_file(path, "-", format!("not a readable Parquet file: {e}")))?;
    let schema = builder.schema().clone();
    let available: Vec<String> = schema.fields().iter().map(|f| f.name().clone()).collect();
    let mut leaf_indices = Vec::new();
    let mut units = Vec::new();
    for n in names {
        let idx = schema
            .index_of(n)
            .map_err(|_| missing(path, n, &available))?;
        let f = schema.field(idx);
        if !matches!(
            f.data_type(),
            DataType::Float64 | DataType::Float32 | DataType::Int64 | DataType::Int32
        ) {
            return Err(Error::bad_file(
                path,
                format!("column '{n}'"),
                format!("is {}, expected a numeric column", f.data_type()),
            ));
        }
        leaf_indices.push(idx);
        units.push(f.metadata().get("unit").cloned());
    }
    let mask = ProjectionMask::roots(builder.parquet_schema(), leaf_indices.iter().copied());
    let reader = builder
        .with_projection(mask)
        .build()
        .map_err(|e| perr(&e))?;
    let mut columns = vec![Vec::new(); names.len()];
    for batch in reader {
        let batch = batch.map_err(|e| perr(&e))?;
        for (i, n) in names.iter().enumerate() {
            let a = batch.column_by_name(n).expect("projected column");
            if a.null_count() > 0 {
                return Err(Error::bad_file(
                    path,
                    format!("column '{n}'"),
                    "has null values; expected numbers in every row",
                ));
            }
            let out = &mut columns[i];
            match a.data_type() {
                DataType::Float64 => {
                    out.extend(a.as_primitive::<Float64Type>().values().iter().copied())
                }
                DataType::Float32 => out.extend(
                    a.as_primitive::<Float32Type>()
                        .values()
                        .iter()
                        .map(|&v| v as f64),
                ),
                DataType::Int64 => out.extend(
                    a.as_primitive::<Int64Type>()
                        .values()
                        .iter()
                        .map(|&v| v as f64),
                ),
                DataType::Int32 => out.extend(
                    a.as_primitive::<Int32Type>()
                        .values()
                        .iter()
                        .map(|&v| v as f64),
                ),
                _ => unreachable!("checked above"),
            }
        }
    }
    Ok(Record {
        names: names.iter().map(|s| s.to_string()).collect(),
        columns,
        units,
    })
}

fn read_csv(path: &Path, names: &[&str]) -> Result<Record> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
    let (_, header) = lines
        .next()
        .ok_or_else(|| Error::bad_file(path, "-", "empty file; expected a header line"))?;
    let available: Vec<String> = header
        .split(',')
        .map(|s| s.trim().trim_matches('"').to_string())
        .collect();
    let idx: Vec<usize> = names
        .iter()
        .map(|n| {
            available
                .iter()
                .position(|a| a == n)
                .ok_or_else(|| missing(path, n, &available))
        })
        .collect::<Result<_>>()?;
    let mut columns = vec![Vec::new(); names.len()];
    for (line_no, line) in lines {
        let fields: Vec<&str> = line.split(',').collect();
        for (c, &i) in idx.iter().enumerate() {
            let raw = fields.get(i).map(|s| s.trim()).unwrap_or("");
            let v: f64 = raw.parse().map_err(|_| {
                Error::bad_file(
                    path,
                    format!("column '{}', line {}", names[c], line_no + 1),
                    format!("'{raw}' is not a number"),
                )
            })?;
            columns[c].push(v);
        }
    }
    Ok(Record {
        names: names.iter().map(|s| s.to_string()).collect(),
        columns,
        units: vec![None; names.len()],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_columns_and_errors() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("r.csv");
        std::fs::write(&p, "t_s,a,b\n0,1.5,x\n0.1,2.5,3\n").unwrap();
        let r = read_record(&p, &["a", "t_s"]).unwrap();
        assert_eq!(r.columns[0], vec![1.5, 2.5]);
        let e = read_record(&p, &["c"]).unwrap_err().to_string();
        assert!(e.contains("'c'") && e.contains("t_s, a, b"), "{e}");
        let e = read_record(&p, &["b"]).unwrap_err().to_string();
        assert!(
            e.contains("line 2") && e.contains("'x' is not a number"),
            "{e}"
        );
    }
}
