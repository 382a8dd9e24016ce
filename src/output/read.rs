//! Reading numeric columns of records: Parquet (any float or integer column), CSV with a header
//! line, and NumPy `.npy` 1-D/2-D arrays (columns `col0`, `col1`, … or `0`, `1`, …). Errors name
//! the file and column, and list the available columns.

use std::path::Path;

use arrow_array::Array;
use arrow_array::cast::AsArray;
use arrow_array::types::{Float32Type, Float64Type, Int32Type, Int64Type};
use arrow_schema::DataType;
use parquet::arrow::ProjectionMask;

use super::checksum::{open_footer, open_parquet};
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

/// The column names of a `.parquet` or `.csv` file (of Parquet, from the footer alone: the data
/// checksum is verified where the data is read).
pub fn column_names(path: &Path) -> Result<Vec<String>> {
    match path.extension().and_then(|e| e.to_str()) {
        Some("parquet") => {
            let builder = open_footer(path)?;
            Ok(builder
                .schema()
                .fields()
                .iter()
                .map(|f| f.name().clone())
                .collect())
        }
        Some("npy") => Ok(npy_column_names(read_npy_header(path)?.1.cols)),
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
        Some("npy") => read_npy(path, names),
        other => Err(Error::invalid(
            "input file",
            path.display(),
            format!(
                "unsupported extension {:?}; expected .parquet, .csv or .npy",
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
    let builder = open_parquet(path)?;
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
        if fields.len() != available.len() {
            return Err(Error::bad_file(
                path,
                format!("line {}", line_no + 1),
                format!(
                    "{} fields where the header has {} ({}); every row needs one value per column",
                    fields.len(),
                    available.len(),
                    available.join(",")
                ),
            ));
        }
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

/// Layout of a `.npy` array: element type, order and shape (rows × cols).
#[derive(Debug, Clone, Copy, PartialEq)]
struct NpyLayout {
    /// `f8`, `f4`, `i8` or `i4`, little-endian; its size in bytes.
    kind: u8,
    size: usize,
    fortran: bool,
    rows: usize,
    cols: usize,
}

fn npy_column_names(cols: usize) -> Vec<String> {
    (0..cols).map(|c| format!("col{c}")).collect()
}

/// Parses the NumPy format header (versions 1–3): magic `\x93NUMPY`, version, header length
/// (u16 LE for v1, u32 LE otherwise), then a Python dict literal with `descr`, `fortran_order`
/// and `shape`. Returns the bytes and the layout.
fn read_npy_header(path: &Path) -> Result<(Vec<u8>, NpyLayout, usize)> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let bad = |m: String| Error::bad_file(path, "-", m);
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(bad(
            "not a NumPy .npy file (magic \\x93NUMPY missing)".into()
        ));
    }
    let (len, start) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 if bytes.len() >= 12 => (
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        ),
        v => return Err(bad(format!("unsupported .npy format version {v}"))),
    };
    let header = bytes
        .get(start..start + len)
        .and_then(|h| std::str::from_utf8(h).ok())
        .ok_or_else(|| bad("truncated .npy header".into()))?;
    let value_of = |key: &str| -> Option<&str> {
        let i = header.find(&format!("'{key}'"))? + key.len() + 2;
        Some(header[i..].trim_start().strip_prefix(':')?.trim_start())
    };
    let descr = value_of("descr")
        .and_then(|v| v.strip_prefix('\''))
        .and_then(|v| v.split('\'').next())
        .ok_or_else(|| bad("no 'descr' in the .npy header".into()))?;
    let (kind, size) = match descr {
        "<f8" => (b'f', 8),
        "<f4" => (b'f', 4),
        "<i8" => (b'i', 8),
        "<i4" => (b'i', 4),
        other => {
            return Err(bad(format!(
                "dtype '{other}' is not supported; expected little-endian float64/float32/int64/int32"
            )));
        }
    };
    let fortran = value_of("fortran_order").is_some_and(|v| v.starts_with("True"));
    let shape: Vec<usize> = value_of("shape")
        .and_then(|v| v.strip_prefix('('))
        .and_then(|v| v.split(')').next())
        .ok_or_else(|| bad("no 'shape' in the .npy header".into()))?
        .split(',')
        .map(str::trim)
        .filter(|d| !d.is_empty())
        .map(|d| d.parse::<usize>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| bad("unreadable 'shape' in the .npy header".into()))?;
    let (rows, cols) = match shape[..] {
        [n] => (n, 1),
        [n, c] => (n, c),
        _ => return Err(bad(format!("shape {shape:?}: expected a 1-D or 2-D array"))),
    };
    let data = start + len;
    if bytes.len() < data + rows * cols * size {
        return Err(bad(format!("data shorter than shape {shape:?} needs")));
    }
    let layout = NpyLayout {
        kind,
        size,
        fortran,
        rows,
        cols,
    };
    Ok((bytes, layout, data))
}

fn read_npy(path: &Path, names: &[&str]) -> Result<Record> {
    let (bytes, l, data) = read_npy_header(path)?;
    let available = npy_column_names(l.cols);
    let mut columns = Vec::with_capacity(names.len());
    for n in names {
        let c = n
            .strip_prefix("col")
            .unwrap_or(n)
            .parse::<usize>()
            .ok()
            .filter(|&c| c < l.cols)
            .ok_or_else(|| missing(path, n, &available))?;
        let value = |r: usize| -> f64 {
            let idx = if l.fortran {
                c * l.rows + r
            } else {
                r * l.cols + c
            };
            let b = &bytes[data + idx * l.size..data + (idx + 1) * l.size];
            match (l.kind, l.size) {
                (b'f', 8) => f64::from_le_bytes(b.try_into().expect("8 bytes")),
                (b'f', _) => f32::from_le_bytes(b.try_into().expect("4 bytes")) as f64,
                (_, 8) => i64::from_le_bytes(b.try_into().expect("8 bytes")) as f64,
                _ => i32::from_le_bytes(b.try_into().expect("4 bytes")) as f64,
            }
        };
        columns.push((0..l.rows).map(value).collect());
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

    /// A hand-made v1 header of a (3, 2) array in both orders, and the bad cases.
    #[test]
    fn npy_columns_and_errors() {
        let dir = tempfile::tempdir().unwrap();
        let write = |name: &str, header: &str, values: &[f64]| {
            let mut h = header.to_string();
            while !(10 + h.len() + 1).is_multiple_of(64) {
                h.push(' ');
            }
            h.push('\n');
            let mut b = b"\x93NUMPY\x01\x00".to_vec();
            b.extend((h.len() as u16).to_le_bytes());
            b.extend(h.as_bytes());
            for v in values {
                b.extend(v.to_le_bytes());
            }
            let p = dir.path().join(name);
            std::fs::write(&p, b).unwrap();
            p
        };
        let c = write(
            "c.npy",
            "{'descr': '<f8', 'fortran_order': False, 'shape': (3, 2), }",
            &[1.0, 10.0, 2.0, 20.0, 3.0, 30.0],
        );
        let r = read_record(&c, &["col1", "0"]).unwrap();
        assert_eq!(r.columns, vec![vec![10.0, 20.0, 30.0], vec![1.0, 2.0, 3.0]]);
        assert_eq!(column_names(&c).unwrap(), vec!["col0", "col1"]);
        let f = write(
            "f.npy",
            "{'descr': '<f8', 'fortran_order': True, 'shape': (3, 2), }",
            &[1.0, 2.0, 3.0, 10.0, 20.0, 30.0],
        );
        assert_eq!(
            read_record(&f, &["col1"]).unwrap().columns[0],
            vec![10.0, 20.0, 30.0]
        );
        let e = read_record(&c, &["col2"]).unwrap_err().to_string();
        assert!(
            e.contains("c.npy") && e.contains("'col2'") && e.contains("col0, col1"),
            "{e}"
        );
        let s = write(
            "s.npy",
            "{'descr': '<U3', 'fortran_order': False, 'shape': (2,), }",
            &[],
        );
        let e = read_record(&s, &["col0"]).unwrap_err().to_string();
        assert!(
            e.contains("s.npy") && e.contains("'<U3' is not supported"),
            "{e}"
        );
    }

    /// The real record's .npy equals its Parquet twin (skipped when the data are absent).
    #[test]
    fn steel_frame_npy_equals_parquet() {
        let d = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../shared/data/steel-frame-weimar"
        );
        let (npy, pq) = (
            Path::new(d).join("measurement_1.npy"),
            Path::new(d).join("measurement_1.parquet"),
        );
        if !npy.exists() || !pq.exists() {
            eprintln!("skipped: {d} is absent");
            return;
        }
        let a = read_record(&npy, &["col0", "col4"]).unwrap();
        let b = read_record(&pq, &["vib_l", "ref_y"]).unwrap();
        assert_eq!(a.columns[0].len(), 61440);
        assert_eq!(a.columns, b.columns);
    }
}
