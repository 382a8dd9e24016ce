//! The two kinds of scenario file — a VFIFE guideway scenario (paper 002) and a curved-track
//! scenario (paper 003) — told apart by their top-level tables, so that a file given to a
//! command of the other kind is named as such instead of failing on its first foreign key.

use std::path::Path;

use serde::de::DeserializeOwned;

use super::curved_keys::CURVED_KEYS;
use super::docs::{KEYS, KeyDoc, describe_in};
use super::toml_error::bad_toml_with;
use crate::error::{Error, Result};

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
    /// Both kinds.
    pub const ALL: [ScenarioKind; 2] = [ScenarioKind::Guideway, ScenarioKind::CurvedTrack];

    /// Every key of this kind's scenarios as text, under a heading (`maglev scenario keys`).
    pub fn render_keys(self) -> String {
        format!(
            "# Keys of {}\n{}",
            self.describe(),
            super::docs::render(self.keys())
        )
    }

    /// Every key a scenario of this kind may hold, documented.
    pub fn keys(self) -> &'static [KeyDoc] {
        match self {
            Self::Guideway => KEYS,
            Self::CurvedTrack => CURVED_KEYS,
        }
    }

    /// Parses scenario `text` (read from `path`) as TOML of this kind's shape `T`. An error names
    /// the file and the key with what the key holds (`expected: …`), or, for a file of the other
    /// kind, says so and which commands take it.
    pub fn parse_toml<T: DeserializeOwned>(self, path: &Path, text: &str) -> Result<T> {
        toml::from_str(text).map_err(|e| {
            let keys = self.keys();
            self.or_other_kind(
                path,
                text,
                bad_toml_with(path, text, &e, |k| describe_in(keys, k)),
            )
        })
    }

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

    /// Every key a bundled scenario holds is documented in its kind's table; a `<axis>` entry
    /// documents both axes and nothing else.
    #[test]
    fn every_bundled_key_is_documented_for_its_kind() {
        fn walk(prefix: &str, t: &toml::Table, out: &mut Vec<String>) {
            for (k, v) in t {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                match v {
                    toml::Value::Table(sub) => walk(&key, sub, out),
                    _ => out.push(key),
                }
            }
        }
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
        let mut checked = [0, 0];
        for e in std::fs::read_dir(dir).unwrap() {
            let path = e.unwrap().path();
            let text = std::fs::read_to_string(&path).unwrap();
            let kind = ScenarioKind::of(&text).unwrap();
            let mut keys = Vec::new();
            walk("", &text.parse().unwrap(), &mut keys);
            for k in keys {
                assert!(
                    describe_in(kind.keys(), &k).is_some(),
                    "{}: key {k} is not documented for {kind:?}",
                    path.display(),
                );
                checked[kind as usize] += 1;
            }
        }
        assert!(checked[0] > 100 && checked[1] > 50, "{checked:?}");
        let axis = CURVED_KEYS
            .iter()
            .find(|d| d.key == "control.<axis>.kp_v_m")
            .unwrap();
        assert!(
            axis.documents("control.lateral.kp_v_m") && axis.documents("control.vertical.kp_v_m")
        );
        assert!(!axis.documents("control.roll.kp_v_m") && !axis.documents("control.lateral"));
    }
}
