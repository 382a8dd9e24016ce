//! One error type for the library.
//!
//! Every variant carries enough context for a user to fix the problem: the file, the key or
//! column, the offending value and what is allowed. [`Error::exit_code`] maps a user's mistake to
//! exit code 2 (the CLI convention) and an internal failure to 1.

use std::path::PathBuf;

/// Result alias used throughout the crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// All failures the library reports.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A value given by the user (CLI flag, scenario key, function argument) is out of range.
    #[error("invalid {what} = {value}: {allowed}")]
    InvalidInput {
        /// Which input (flag, key or argument name), e.g. `--dx-m`.
        what: String,
        /// The offending value as the user wrote it.
        value: String,
        /// What is allowed, phrased as advice.
        allowed: String,
    },
    /// A configuration or data file is malformed: names file, key and what is expected.
    #[error("{}: {key}: {message}", path.display())]
    BadFile {
        /// The file.
        path: PathBuf,
        /// The key, column or line that is wrong (`"-"` for the whole file).
        key: String,
        /// What is wrong and what is expected.
        message: String,
    },
    /// A named item (spectrum, column, channel, …) does not exist.
    #[error("unknown {kind} '{name}'; available: {available}")]
    Unknown {
        /// What kind of item, e.g. `spectrum`, `column`.
        kind: String,
        /// The name asked for.
        name: String,
        /// The available names, comma-separated.
        available: String,
    },
    /// An output file exists and `--force` was not given.
    #[error("{} exists; pass --force to overwrite it", .0.display())]
    OutputExists(PathBuf),
    /// An I/O failure on a named path.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A Parquet/Arrow failure while reading or writing a named file.
    #[error("{}: {message}", path.display())]
    Parquet {
        /// The file.
        path: PathBuf,
        /// What the Parquet or Arrow layer reported.
        message: String,
    },
    /// A numerical failure (divergence, non-finite value) that is not the user's fault.
    #[error("numerical failure: {0}")]
    Numerical(String),
    /// A magnet struck the rail (gap ≤ 0): the passage ends, since contact is not modelled. A
    /// Monte Carlo run records it as an outcome (analysis.md §11).
    #[error(
        "magnet {magnet} struck the rail (gap {gap_m:.3e} m ≤ 0) at t = {t_s:.6} s, station \
         x = {station_m:.3} m; contact is not modelled"
    )]
    Contact {
        /// Magnet number, 1-based in travel order.
        magnet: usize,
        /// Time [s].
        t_s: f64,
        /// Station of the magnet [m].
        station_m: f64,
        /// The gap at that step [m] (≤ 0 or NaN).
        gap_m: f64,
    },
    /// The simulated state left physical bounds (non-finite, or a jump no real motion makes in
    /// one step): a numerical blow-up, not an outcome of the model. A Monte Carlo run records it
    /// as a failed passage, distinct from [`Error::Contact`].
    #[error("the simulation diverged at t = {t_s:.6} s: {detail}")]
    Diverged {
        /// Time [s].
        t_s: f64,
        /// What left its bounds, where, and what to change.
        detail: String,
    },
}

impl Error {
    /// Re-labels an [`Error::InvalidInput`] as an [`Error::BadFile`] of `path`, the input's name
    /// (without a leading `--`) becoming the key; other errors pass unchanged.
    pub fn in_file(self, path: &std::path::Path) -> Error {
        match self {
            Error::InvalidInput {
                what,
                value,
                allowed,
            } => Error::bad_file(
                path,
                what.trim_start_matches("--"),
                format!("= {value}: {allowed}"),
            ),
            other => other,
        }
    }

    /// [`Error::in_file`] for an invalid input that is not a flag (a column, a sample, the record
    /// length): what a command found wrong inside the file the user gave; flags pass unchanged.
    pub fn about_record(self, path: &std::path::Path) -> Error {
        match &self {
            Error::InvalidInput { what, .. } if !what.starts_with("--") => self.in_file(path),
            _ => self,
        }
    }

    /// Renames the input of an [`Error::InvalidInput`] from a library name to the flag or key
    /// the user wrote (`("nperseg", "--nperseg")` pairs); other errors pass unchanged.
    pub fn named_as(self, names: &[(&str, &str)]) -> Error {
        match self {
            Error::InvalidInput {
                what,
                value,
                allowed,
            } => Error::InvalidInput {
                what: names
                    .iter()
                    .find(|(from, _)| *from == what)
                    .map_or(what, |(_, to)| to.to_string()),
                value,
                allowed,
            },
            other => other,
        }
    }

    /// Exit code of the CLI for this error: 2 for a user's mistake (including a file that cannot be
    /// read or written where the user pointed), 1 for an internal failure.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Numerical(_)
            | Error::Contact { .. }
            | Error::Diverged { .. }
            | Error::Parquet { .. } => 1,
            _ => 2,
        }
    }

    /// Shorthand for [`Error::InvalidInput`].
    pub fn invalid(
        what: impl Into<String>,
        value: impl ToString,
        allowed: impl Into<String>,
    ) -> Self {
        Error::InvalidInput {
            what: what.into(),
            value: tidy_number(value.to_string()),
            allowed: allowed.into(),
        }
    }

    /// Shorthand for [`Error::BadFile`].
    pub fn bad_file(
        path: impl Into<PathBuf>,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Error::BadFile {
            path: path.into(),
            key: key.into(),
            message: message.into(),
        }
    }

    /// Shorthand for [`Error::Io`].
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}

/// `Ok` if 0 < v ≤ `max`, else the [`Error::InvalidInput`] of `key` naming the range in `unit`
/// (the physical bound of a scenario key: far beyond any real value, keeping matrices finite).
pub(crate) fn check_positive_at_most(key: String, v: f64, max: f64, unit: &str) -> Result<()> {
    if v.is_finite() && v > 0.0 && v <= max {
        Ok(())
    } else {
        Err(Error::invalid(
            key,
            v,
            format!("must be a number in (0, {max:e}] {unit}"),
        ))
    }
}

/// A float as a user would write it: the shorter of the plain and the exponent form (1e9, 0.25,
/// -4.032e-7).
pub(crate) fn tidy_f64(v: f64) -> String {
    let (plain, exponent) = (format!("{v}"), format!("{v:e}"));
    if plain.len() <= exponent.len() {
        plain
    } else {
        exponent
    }
}

/// A number as a user would write it: round-off of unit conversions removed (12 significant
/// digits) and huge or tiny magnitudes in exponent form (`1e308`, not 309 digits); other text
/// unchanged.
pub(crate) fn tidy_number(text: String) -> String {
    // integers are shown as written (a realisation index, a count)
    let digits = text.trim_start_matches('-');
    if digits.len() <= 20 && digits.bytes().all(|b| b.is_ascii_digit()) {
        return text;
    }
    let Ok(x) = text.parse::<f64>() else {
        return text;
    };
    if !x.is_finite() || text.len() <= 12 {
        return text;
    }
    let rounded: f64 = format!("{x:.11e}").parse().unwrap_or(x);
    tidy_f64(rounded)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Values read as the user wrote them; integers and short text untouched.
    #[test]
    fn numbers_are_shown_as_written() {
        assert_eq!(tidy_number("1000000000.0000001".into()), "1e9");
        assert_eq!(tidy_number(format!("{}", 1e308)), "1e308");
        assert_eq!(tidy_number("-0.0000004032".into()), "-4.032e-7");
        assert_eq!(tidy_number("0.123456789012345".into()), "0.123456789012");
        assert_eq!(
            tidy_number("9223372036854775807".into()),
            "9223372036854775807"
        );
        assert_eq!(tidy_number("0.25".into()), "0.25");
        assert_eq!(
            tidy_number("step 0.5 at index 3".into()),
            "step 0.5 at index 3"
        );
        assert_eq!(tidy_f64(1e9), "1e9");
        assert_eq!(tidy_f64(-2.5), "-2.5");
    }
}
