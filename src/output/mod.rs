//! Output: Parquet tables with the metadata every file carries (conventions.md §8), written
//! atomically, and readers for the records the analysis commands take (Parquet, CSV).

pub mod checksum;
pub mod cleanup;
pub mod dir;
pub mod metadata;
pub mod parquet;
pub mod read;
pub mod rows;
pub mod scenario_hash;
pub mod table;

pub use checksum::{file_metadata, open_parquet};
pub use dir::OutputDir;
pub use metadata::{Metadata, PsdAxis, RunInfo, validate_metadata};
pub use parquet::{ColumnData, ColumnSpec, TableWriter};
pub use read::{Record, column_names, read_record};
pub use rows::{PER_ROW, RowTable};
