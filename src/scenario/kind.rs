//! The two kinds of scenario file — a VFIFE guideway scenario (paper 002) and a curved-track
//! scenario (paper 003) — told apart by their top-level tables, so that a file given to a
//! command of the other kind is named as such instead of failing on its first foreign key.

use std::path::Path;

use crate::error::Error;

/// A kind of scenario file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScenarioKind {
    /// `[guideway]`, `[vehicle]`, `[simulation]` …: modes, simulate, run, sweep, pem, rare.
    Guideway,
    /// `[magnet]`, `[control]`, `[track]`, `[aero]` …: stability, curve-response.
    CurvedTrack,
}

/// Top-level tables and keys only a curved-track scenario has.
const CURVED_ONLY: [&str; 7] = [
    "mode", "magnet", "control", "lateral", "track", "aero", "scan",
];

impl ScenarioKind {
    /// The kind `text` is written as, if it is TOML of either kind.
    pub fn of(text: &str) -> Option<Self> {
        let table: toml::Table = text.parse().ok()?;
        if table.contains_key("guideway") {
            Some(Self::Guideway)
        } else if CURVED_ONLY.iter().any(|k| table.contains_key(*k)) {
            Some(Self::CurvedTrack)
        } else {
            None
        }
    }

    fn describe(self) -> &'static str {
        match self {
            Self::Guideway => "a VFIFE guideway scenario (paper 002: [guideway], [vehicle])",
            Self::CurvedTrack => {
                "a curved-track scenario (paper 003: [magnet], [control], [track], [aero])"
            }
        }
    }

    fn commands(self) -> &'static str {
        match self {
            Self::Guideway => {
                "`maglev modes`, `simulate`, `run`, `sweep`, `pem`, `rare` or `frequency --compare`"
            }
            Self::CurvedTrack => "`maglev stability` or `maglev curve-response`",
        }
    }

    /// `parse_error` of a file read as a scenario of kind `self`, or, when `text` is a scenario
    /// of the other kind, an error saying so and which commands take it.
    pub fn or_other_kind(self, path: &Path, text: &str, parse_error: Error) -> Error {
        match Self::of(text) {
            Some(other) if other != self => Error::bad_file(
                path,
                "-",
                format!(
                    "is {}, but this command takes {}; give it to {}",
                    other.describe(),
                    self.describe(),
                    other.commands()
                ),
            ),
            _ => parse_error,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_bundled_scenario_is_of_the_kind_its_name_says() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
        let mut n = 0;
        for e in std::fs::read_dir(dir).unwrap() {
            let path = e.unwrap().path();
            let text = std::fs::read_to_string(&path).unwrap();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            let want = if name.starts_with("curved_") {
                ScenarioKind::CurvedTrack
            } else {
                ScenarioKind::Guideway
            };
            assert_eq!(ScenarioKind::of(&text), Some(want), "{name}");
            n += 1;
        }
        assert!(n >= 13);
        assert_eq!(ScenarioKind::of("name = \"x\""), None);
        assert_eq!(ScenarioKind::of("not toml ["), None);
    }
}
