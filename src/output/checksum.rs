//! A checksum of every Parquet file's data, written by the crate and verified by every reader.
//!
//! parquet-rs 60 never writes the optional page-header CRC, so a byte overwritten inside a data
//! page would decode silently into wrong numbers. Every file the crate writes therefore carries
//! the footer key [`DATA_CHECKSUM_KEY`] = `"<crc32 as 8 hex digits>:<n bytes>"`: the CRC-32 (IEEE)
//! of the file's first `n` bytes, i.e. the magic and every row group, hashed while they are written.
//! The page indexes and the footer follow and are checked by the Parquet decoder itself.
//!
//! The key is footer-only (it covers bytes written after the Arrow schema was encoded) and is
//! removed from the metadata readers hand on, so a table read and written again gets a fresh one.
//! Files written elsewhere (pandas, polars) have no such key and are read as they are.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{self, Read, Write};
use std::path::Path;

use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

use crate::error::{Error, Result};

/// Footer key of the data checksum.
pub const DATA_CHECKSUM_KEY: &str = "data_crc32";

/// A writer that hashes every byte it passes on.
pub struct ChecksumWriter<W> {
    inner: W,
    hasher: crc32fast::Hasher,
    bytes: u64,
}

impl<W: Write> ChecksumWriter<W> {
    /// Wraps `inner`.
    pub fn new(inner: W) -> Self {
        Self {
            inner,
            hasher: crc32fast::Hasher::new(),
            bytes: 0,
        }
    }

    /// The checksum value of the bytes written so far, as stored under [`DATA_CHECKSUM_KEY`].
    pub fn checksum_value(&self) -> String {
        format_checksum(self.hasher.clone().finalize(), self.bytes)
    }
}

impl<W: Write> Write for ChecksumWriter<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.hasher.update(&buf[..n]);
        self.bytes += n as u64;
        Ok(n)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()
    }
}

fn format_checksum(crc: u32, bytes: u64) -> String {
    format!("{crc:08x}:{bytes}")
}

fn parse_checksum(value: &str) -> Option<(u32, u64)> {
    let (crc, bytes) = value.split_once(':')?;
    Some((u32::from_str_radix(crc, 16).ok()?, bytes.parse().ok()?))
}

/// Opens a Parquet file and decodes its footer only, without verifying the data checksum (for
/// what needs the schema and metadata alone, e.g. checking thousands of parts before a merge).
pub fn open_footer(path: &Path) -> Result<ParquetRecordBatchReaderBuilder<File>> {
    let file = File::open(path).map_err(|e| Error::io(path, e))?;
    ParquetRecordBatchReaderBuilder::try_new(file)
        .map_err(|e| Error::bad_file(path, "-", format!("not a readable Parquet file: {e}")))
}

/// Opens a Parquet file for reading, after verifying its data checksum where it has one.
///
/// A file that is not Parquet, or whose data no longer matches its checksum, is an error naming
/// the file (exit 2: it is the user's input).
pub fn open_parquet(path: &Path) -> Result<ParquetRecordBatchReaderBuilder<File>> {
    let builder = open_footer(path)?;
    let recorded = builder
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .and_then(|kv| kv.iter().find(|k| k.key == DATA_CHECKSUM_KEY))
        .map(|k| k.value.clone().unwrap_or_default());
    if let Some(value) = recorded {
        verify(path, &value)?;
    }
    Ok(builder)
}

/// The schema metadata of a file as the crate hands it on: every key but [`DATA_CHECKSUM_KEY`].
pub fn file_metadata(schema: &arrow_schema::Schema) -> BTreeMap<String, String> {
    schema
        .metadata()
        .iter()
        .filter(|(k, _)| k.as_str() != DATA_CHECKSUM_KEY)
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect()
}

fn verify(path: &Path, value: &str) -> Result<()> {
    let damaged = |why: String| {
        Error::bad_file(
            path,
            DATA_CHECKSUM_KEY,
            format!("the file is corrupted or was modified after it was written: {why}"),
        )
    };
    let (expected, bytes) =
        parse_checksum(value).ok_or_else(|| damaged(format!("unreadable checksum '{value}'")))?;
    let file = File::open(path).map_err(|e| Error::io(path, e))?;
    let mut reader = io::BufReader::with_capacity(1 << 20, file).take(bytes);
    let mut hasher = crc32fast::Hasher::new();
    let mut buf = vec![0u8; 1 << 20];
    let mut read = 0u64;
    loop {
        let n = reader.read(&mut buf).map_err(|e| Error::io(path, e))?;
        if n == 0 {
            break;
        }
        hasher.update(&buf[..n]);
        read += n as u64;
    }
    if read != bytes {
        return Err(damaged(format!(
            "{read} data bytes, the footer records {bytes}"
        )));
    }
    let actual = hasher.finalize();
    if actual != expected {
        return Err(damaged(format!(
            "the CRC-32 of its first {bytes} bytes is {actual:08x}, the footer records {expected:08x}"
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checksum_value_round_trips_and_matches_a_one_shot_crc() {
        let mut w = ChecksumWriter::new(Vec::new());
        w.write_all(b"PAR1").unwrap();
        w.write_all(b" some row groups").unwrap();
        let v = w.checksum_value();
        let (crc, n) = parse_checksum(&v).unwrap();
        assert_eq!(n, 20);
        assert_eq!(crc, crc32fast::hash(b"PAR1 some row groups"));
        // the IEEE CRC-32 check value of "123456789"
        assert_eq!(crc32fast::hash(b"123456789"), 0xcbf4_3926);
        assert_eq!(parse_checksum("zz:1"), None);
        assert_eq!(parse_checksum("0000abcd"), None);
    }
}
