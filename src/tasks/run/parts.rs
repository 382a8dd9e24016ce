//! Merging many runs: the runs (or a folder of parts such as `DIR/parts/part-*`) are first checked
//! from their `state.parquet` footers — complete, of one scenario, seed and analysis, over ranges
//! that are disjoint and, for a folder of parts, tile the realisation range exactly (any gap or
//! overlap is named) — then merged in a balanced binary tree in range order, one part read at a
//! time. Memory holds at most ⌈log₂ P⌉ + 1 partial merges of P parts; since the dyadic sums do
//! not depend on the order of merging (see [`crate::analysis::dyadic`]), the result is
//! bit-identical to a single run over the union, and each passage row is moved O(log P) times
//! instead of O(P).

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};

use super::reduce::SpeedResult;
use super::state;
use crate::error::{Error, Result};
use crate::output::table::Table;

/// A completed run folder and the realisation ranges its state records.
#[derive(Debug, Clone, PartialEq)]
pub struct RunPart {
    /// The run's output folder.
    pub dir: PathBuf,
    /// Its realisation ranges, ascending and disjoint (one for a part of a cluster job).
    pub ranges: Vec<Range<u64>>,
}

/// Parses a `realization_range` metadata value, `a..b` ranges joined by commas, ascending.
pub fn parse_ranges(text: &str) -> Option<Vec<Range<u64>>> {
    let mut out: Vec<Range<u64>> = Vec::new();
    for piece in text.split(',') {
        let (a, b) = piece.trim().split_once("..")?;
        let r = a.parse().ok()?..b.parse().ok()?;
        if r.is_empty() || out.last().is_some_and(|l| l.end > r.start) {
            return None;
        }
        out.push(r);
    }
    Some(out)
}

/// `a..b` joined by commas.
pub fn format_ranges(ranges: &[Range<u64>]) -> String {
    ranges
        .iter()
        .map(|r| format!("{}..{}", r.start, r.end))
        .collect::<Vec<_>>()
        .join(",")
}

/// The advice every refusal of an incomplete part ends with.
const RERUN: &str = "the run was killed or failed before its end, or the file is damaged: \
                     rerun it (for a part of a cluster job: maglev cluster resume)";

/// The completed run in `dir`, checked from the footer of its `state.parquet` (present,
/// readable, of kind `run_state`, with its realisation range) and the presence of
/// `maxima.parquet`; returns it with the state's metadata. An incomplete run is an error naming it.
pub fn completed_run(dir: &Path) -> Result<(RunPart, BTreeMap<String, String>)> {
    let path = dir.join("state.parquet");
    if !path.is_file() {
        return Err(Error::bad_file(
            dir,
            "state.parquet",
            format!("missing, so this run is incomplete: {RERUN}"),
        ));
    }
    let md = Table::read_metadata(&path).map_err(|e| {
        Error::bad_file(
            &path,
            "-",
            format!("unreadable, so this run is incomplete ({e}): {RERUN}"),
        )
    })?;
    if md.get("file_kind").map(String::as_str) != Some("run_state") {
        return Err(Error::bad_file(
            &path,
            "file_kind",
            "is not run_state: not the state of a maglev run",
        ));
    }
    let ranges = md
        .get("realization_range")
        .and_then(|t| parse_ranges(t))
        .ok_or_else(|| {
            Error::bad_file(
                &path,
                "realization_range",
                format!(
                    "= {:?}: expected ascending ranges a..b joined by commas",
                    md.get("realization_range")
                        .map_or("(missing)", String::as_str)
                ),
            )
        })?;
    if !dir.join("maxima.parquet").is_file() {
        return Err(Error::bad_file(
            dir,
            "maxima.parquet",
            format!("missing, so this run is incomplete: {RERUN}"),
        ));
    }
    Ok((
        RunPart {
            dir: dir.to_path_buf(),
            ranges,
        },
        md,
    ))
}

fn is_hidden(p: &Path) -> bool {
    p.file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| n.starts_with('.'))
}

/// The run folders named by `inputs`: a run folder stands for itself; a folder without a
/// `state.parquet` or any Parquet file but with subfolders is a folder of parts and stands for
/// every subfolder not starting with `.` (temporary folders), in name order. Returns them with
/// whether any input was a folder of parts.
pub fn expand_inputs(inputs: &[PathBuf]) -> Result<(Vec<PathBuf>, bool)> {
    let mut out = Vec::new();
    let mut any_folder = false;
    for input in inputs {
        match subfolders(input)? {
            Some(parts) => {
                if parts.is_empty() {
                    return Err(Error::bad_file(
                        input,
                        "-",
                        "is neither a run (no state.parquet) nor a folder of parts (no subfolder)",
                    ));
                }
                any_folder = true;
                out.extend(parts);
            }
            None => out.push(input.clone()),
        }
    }
    Ok((out, any_folder))
}

/// The non-hidden subfolders of `dir` if it is a folder of parts (a folder holding no Parquet
/// file), else `None`.
fn subfolders(dir: &Path) -> Result<Option<Vec<PathBuf>>> {
    if !dir.is_dir() || dir.join("state.parquet").exists() {
        return Ok(None);
    }
    let mut parts = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))? {
        let p = entry.map_err(|e| Error::io(dir, e))?.path();
        if p.extension().is_some_and(|e| e == "parquet") {
            return Ok(None);
        }
        if p.is_dir() && !is_hidden(&p) {
            parts.push(p);
        }
    }
    parts.sort();
    Ok(Some(parts))
}

/// Checks that the parts' ranges are disjoint and, when `tile` is given, that they cover it
/// exactly; without `tile`, `contiguous` requires them to tile their own hull. Any overlap or
/// gap is named with the realisations and the parts around it.
pub fn check_tiling(parts: &[RunPart], tile: Option<Range<u64>>, contiguous: bool) -> Result<()> {
    let mut segments: Vec<(Range<u64>, &Path)> = parts
        .iter()
        .flat_map(|p| p.ranges.iter().map(|r| (r.clone(), p.dir.as_path())))
        .collect();
    segments.sort_by_key(|s| (s.0.start, s.0.end));
    let Some(first) = segments.first() else {
        return Err(Error::invalid("maglev merge", 0, "give at least one run"));
    };
    let strict = contiguous || tile.is_some();
    let whole = tile.unwrap_or(first.0.start..segments.iter().map(|s| s.0.end).max().unwrap_or(0));
    let advice = format!(
        "the parts must tile {}..{} exactly: rerun the missing part (maglev cluster resume)",
        whole.start, whole.end
    );
    let mut cursor = whole.start;
    let mut previous: Option<&Path> = None;
    for (r, dir) in &segments {
        if r.start < whole.start || r.end > whole.end {
            return Err(Error::invalid(
                "realisation ranges",
                format!("{}..{} in {}", r.start, r.end, dir.display()),
                format!("lies outside {}..{}", whole.start, whole.end),
            ));
        }
        if let Some(prev) = previous.filter(|_| r.start < cursor) {
            return Err(Error::invalid(
                "realisation ranges",
                format!(
                    "{}..{} in both {} and {}",
                    r.start,
                    cursor.min(r.end),
                    prev.display(),
                    dir.display()
                ),
                "merged runs must cover disjoint realisation ranges",
            ));
        }
        if strict && r.start > cursor {
            let after = previous.map_or("the start".to_string(), |p| p.display().to_string());
            return Err(Error::invalid(
                "realisation ranges",
                format!(
                    "{cursor}..{} in no part (between {after} and {})",
                    r.start,
                    dir.display()
                ),
                advice,
            ));
        }
        cursor = r.end;
        previous = Some(dir);
    }
    if strict && cursor < whole.end {
        return Err(Error::invalid(
            "realisation ranges",
            format!(
                "{cursor}..{} in no part (after {})",
                whole.end,
                previous.expect("one segment").display()
            ),
            advice,
        ));
    }
    Ok(())
}

/// Reads the run of `part` in full and checks that its passages are exactly its recorded range
/// at every speed, with as many speeds as `speeds` (when known).
fn load(part: &RunPart, speeds: Option<usize>) -> Result<Vec<SpeedResult>> {
    let (results, _) = state::read_run(&part.dir)?;
    let state = part.dir.join("state.parquet");
    if speeds.is_some_and(|n| n != results.len()) {
        return Err(Error::bad_file(
            state,
            "speed_m_s",
            "the runs cover different speeds",
        ));
    }
    let expected = || part.ranges.iter().flat_map(Clone::clone);
    for s in &results {
        if !s.status.iter().map(|p| p.0).eq(expected()) {
            return Err(Error::bad_file(
                part.dir.join("maxima.parquet"),
                "realization",
                format!(
                    "does not hold exactly the realisations {} that state.parquet records at \
                     {} m/s: {RERUN}",
                    format_ranges(&part.ranges),
                    s.speed_m_s
                ),
            ));
        }
    }
    Ok(results)
}

/// Adds `right` (a run over later realisations) to `left`, speed by speed.
fn merge_into(left: &mut [SpeedResult], right: &[SpeedResult], right_dir: &Path) -> Result<()> {
    for (a, b) in left.iter_mut().zip(right) {
        a.merge(b)
            .map_err(|e| e.in_file(&right_dir.join("state.parquet")))?;
    }
    Ok(())
}

/// Merges `parts` (already checked disjoint) in a balanced binary tree in range order: a stack
/// of partial merges where two of equal size combine as soon as both exist, as in a binary
/// counter, so at most ⌈log₂ P⌉ + 1 are held at once.
pub fn tree_merge(parts: &[RunPart]) -> Result<Vec<SpeedResult>> {
    let mut order: Vec<&RunPart> = parts.iter().collect();
    order.sort_by_key(|p| p.ranges.first().map(|r| r.start));
    let mut stack: Vec<(u32, Vec<SpeedResult>)> = Vec::new();
    let mut speeds = None;
    for part in order {
        let mut node = (0, load(part, speeds)?);
        speeds = Some(node.1.len());
        while stack.last().is_some_and(|top| top.0 == node.0) {
            let (level, mut left) = stack.pop().expect("checked");
            merge_into(&mut left, &node.1, &part.dir)?;
            node = (level + 1, left);
        }
        stack.push(node);
    }
    let (_, mut acc) = stack
        .pop()
        .ok_or_else(|| Error::invalid("maglev merge", 0, "give at least one run"))?;
    while let Some((_, mut left)) = stack.pop() {
        merge_into(&mut left, &acc, &parts[0].dir)?;
        acc = left;
    }
    Ok(acc)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn part(name: &str, ranges: &[(u64, u64)]) -> RunPart {
        RunPart {
            dir: PathBuf::from(name),
            ranges: ranges.iter().map(|&(a, b)| a..b).collect(),
        }
    }

    fn message(r: Result<()>) -> String {
        r.expect_err("refused").to_string()
    }

    #[test]
    fn ranges_round_trip_and_bad_ones_are_refused() {
        let r = parse_ranges("0..3,5..9").unwrap();
        assert_eq!(r, vec![0..3, 5..9]);
        assert_eq!(format_ranges(&r), "0..3,5..9");
        for bad in ["", "3", "3..3", "5..9,0..3", "0..4,3..6", "a..b", "0..-1"] {
            assert_eq!(parse_ranges(bad), None, "{bad}");
        }
    }

    #[test]
    fn parts_that_tile_the_range_pass_in_any_order() {
        let parts = [
            part("b", &[(3, 6)]),
            part("a", &[(0, 3)]),
            part("c", &[(6, 12)]),
        ];
        check_tiling(&parts, Some(0..12), true).unwrap();
        check_tiling(&parts, None, true).unwrap();
    }

    #[test]
    fn a_gap_is_named_with_the_parts_around_it() {
        let parts = [
            part("p0", &[(0, 3)]),
            part("p2", &[(6, 9)]),
            part("p3", &[(9, 12)]),
        ];
        let m = message(check_tiling(&parts, Some(0..12), true));
        assert!(m.contains("3..6 in no part (between p0 and p2)"), "{m}");
        // a plain list of runs may leave gaps
        check_tiling(&parts, None, false).unwrap();
        let m = message(check_tiling(&parts[1..2], Some(6..12), false));
        assert!(m.contains("9..12 in no part (after p2)"), "{m}");
        let m = message(check_tiling(&parts[1..], Some(0..12), false));
        assert!(
            m.contains("0..6 in no part (between the start and p2)"),
            "{m}"
        );
    }

    #[test]
    fn an_overlap_or_a_range_outside_is_named() {
        let parts = [part("p0", &[(0, 4)]), part("p1", &[(3, 6)])];
        let m = message(check_tiling(&parts, None, false));
        assert!(
            m.contains("3..4 in both p0 and p1") && m.contains("disjoint"),
            "{m}"
        );
        let m = message(check_tiling(&[part("p0", &[(0, 7)])], Some(0..6), true));
        assert!(
            m.contains("0..7 in p0") && m.contains("outside 0..6"),
            "{m}"
        );
    }
}
