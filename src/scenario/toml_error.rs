//! Turning a TOML/serde error into [`Error::BadFile`] naming file, key and what is allowed.

use std::path::Path;

use crate::error::Error;

/// The `[section]` header in effect at byte `pos` of `src` (empty at top level).
fn section_at(src: &str, pos: usize) -> String {
    let mut section = String::new();
    let mut offset = 0;
    for line in src.split_inclusive('\n') {
        if offset > pos {
            break;
        }
        let t = line.trim();
        if t.starts_with('[') {
            section = t.trim_matches(|c| c == '[' || c == ']').trim().to_string();
        }
        offset += line.len();
    }
    section
}

/// The first `name` between backticks in a serde message.
fn backticked(message: &str) -> Option<&str> {
    let start = message.find('`')? + 1;
    let len = message[start..].find('`')?;
    Some(&message[start..start + len])
}

/// Maps a parse error to `BadFile { path, key, message }`, with key = `section.field` when the
/// message names a field (missing or unknown field), else the key on the offending line
/// (`section.type` for an unknown variant without one), and what `describe` says the key holds.
pub fn bad_toml_with(
    path: &Path,
    src: &str,
    err: &toml::de::Error,
    describe: impl Fn(&str) -> Option<String>,
) -> Error {
    let msg = err.message().trim().to_string();
    let pos = err.span().map_or(0, |s| s.start);
    let section = section_at(src, pos);
    let join = |k: &str| {
        if section.is_empty() {
            k.to_string()
        } else {
            format!("{section}.{k}")
        }
    };
    // the key written before '=' on the offending line, if any
    let line_key = err.span().and_then(|span| {
        let line_start = src[..span.start.min(src.len())]
            .rfind('\n')
            .map_or(0, |i| i + 1);
        let name = src[line_start..].split('=').next().unwrap_or("").trim();
        (!name.is_empty() && !name.starts_with('[')).then(|| join(name))
    });
    let key = if msg.starts_with("missing field") || msg.starts_with("unknown field") {
        backticked(&msg).map_or_else(|| join("-"), join)
    } else if msg.starts_with("unknown variant") {
        line_key.unwrap_or_else(|| join("type"))
    } else if err.span().is_some() {
        line_key.unwrap_or_else(|| join("-"))
    } else {
        "-".to_string()
    };
    let hint = describe(&key)
        .map(|d| format!(" (expected: {d})"))
        .unwrap_or_default();
    Error::bad_file(path, key, format!("{msg}{hint}"))
}
