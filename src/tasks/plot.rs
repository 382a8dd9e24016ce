//! `maglev plot`: a figure of any table the tool writes, chosen by the table's `file_kind`
//! ([`crate::plot`]).

use std::path::PathBuf;

use crate::error::Result;
use crate::plot::{PlotOptions, check_output, default_output, plot_file_with};

/// A `maglev plot` request.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotRequest {
    /// A Parquet file written by the tool.
    pub file: PathBuf,
    /// Output image (.png or .svg; default: the input with .png).
    pub out: Option<PathBuf>,
    /// Time series only: the channels to draw (default: all).
    pub channels: Option<Vec<String>>,
    /// Overwrite an existing image.
    pub force: bool,
}

/// The picture written.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotReport {
    /// Its path.
    pub out: PathBuf,
}

impl PlotRequest {
    /// Checks the output, then draws the file.
    pub fn run(self) -> Result<PlotReport> {
        let out = self.out.unwrap_or_else(|| default_output(&self.file));
        check_output(&out, self.force)?;
        plot_file_with(
            &self.file,
            &out,
            &PlotOptions {
                channels: self.channels,
            },
        )?;
        Ok(PlotReport { out })
    }
}

impl PlotReport {
    /// `wrote PATH`.
    pub fn render(&self) -> String {
        format!("wrote {}\n", self.out.display())
    }
}
