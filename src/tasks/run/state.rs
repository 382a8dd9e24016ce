//! `state.parquet`: the mergeable reductions of a run, so that `maglev merge` can rebuild the run
//! over the union of realisation ranges bit-identically (conventions.md §6, "Merging").
//!
//! Long format, one value per row: `speed_m_s`, `channel`, `part`, `block_start`, `block_level`,
//! `n_contributed`, `index`, `value`. Parts: `window` (per speed: window start [s], fs [Hz],
//! samples, nperseg), `grid_level`/`grid_up`/`grid_down`/`grid_records` and the same for `limit_`
//! (crossing counters), `block` (one dyadic block of Σ[x(t) | x(t)² | d(t)² | Welch(x)]; an empty block is one
//! row with index −1), `comfort` (per passage, `block_start` = realisation: W_z, a_w). Counts are stored as float64, exact below 2⁵³. Window statistics,
//! statuses and current clamping of the passages are read back from `maxima.parquet`.

use std::collections::BTreeMap;
use std::path::Path;

use super::reduce::{
    ChannelReduction, ClampCount, ComfortIndices, PassageEnd, PassageStatus, SpeedResult,
    welch_config_with,
};
use crate::analysis::crossings::LevelCrossings;
use crate::analysis::dyadic::{Block, DyadicSum};
use crate::analysis::ensemble::{EnsembleChannel, WindowStats};
use crate::error::{Error, Result};
use crate::output::table::Table;
use crate::output::{Metadata, PER_ROW, RowTable};
use crate::units::unit;

/// One row of `state.parquet`: value `index` of one part of a channel's reduction at a speed
/// (block rows carry the dyadic block's start, level and count; index −1: an empty block).
struct StateRow<'a> {
    speed_m_s: f64,
    channel: &'a str,
    unit: &'a str,
    part: &'static str,
    block: [i64; 3],
    index: i64,
    value: f64,
}

/// The columns of `state.parquet`.
fn state_table<'a>() -> RowTable<'a, StateRow<'a>> {
    RowTable::new()
        .f64("speed_m_s", unit::M_PER_S, |r: &StateRow| r.speed_m_s)
        .text("channel", |r| r.channel.to_string())
        .text("quantity_unit", |r| r.unit.to_string())
        .text("part", |r| r.part.to_string())
        .i64("block_start", |r| r.block[0])
        .i64("block_level", |r| r.block[1])
        .i64("n_contributed", |r| r.block[2])
        .i64("index", |r| r.index)
        .f64("value", PER_ROW, |r| r.value)
}

/// The rows of one batch.
type Rows<'a> = Vec<StateRow<'a>>;

/// Appends `values` as rows 0, 1, … of `part` of (speed, channel, unit).
fn push<'a>(
    rows: &mut Rows<'a>,
    key: (f64, &'a str, &'a str),
    part: &'static str,
    block: [i64; 3],
    values: &[f64],
) {
    rows.extend(values.iter().enumerate().map(|(i, &value)| StateRow {
        speed_m_s: key.0,
        channel: key.1,
        unit: key.2,
        part,
        block,
        index: i as i64,
        value,
    }));
}

fn counts(c: &[u64]) -> Vec<f64> {
    c.iter().map(|&n| n as f64).collect()
}

/// A level counter as its parts `[levels, up, down, records]` (e.g. `grid_level`, …).
fn push_counter<'a>(
    rows: &mut Rows<'a>,
    key: (f64, &'a str, &'a str),
    parts: [&'static str; 4],
    c: &LevelCrossings,
) {
    push(rows, key, parts[0], [0; 3], c.levels());
    push(rows, key, parts[1], [0; 3], &counts(c.up()));
    push(rows, key, parts[2], [0; 3], &counts(c.down()));
    push(rows, key, parts[3], [0; 3], &[c.records() as f64]);
}

/// Writes the reductions of `results` to `path` with metadata `md` (file kind `run_state`).
pub fn write_state(path: &Path, results: &[SpeedResult], md: &Metadata, force: bool) -> Result<()> {
    let table = state_table();
    let mut w = table.create(path, md, force)?;
    // one batch per block and per channel's counters, so memory stays at a block's rows
    for s in results {
        let mut rows = Rows::new();
        let (cfg, fs) = s.welch;
        let n = s.channels.first().map_or(0, |c| c.ensemble.n_samples());
        push(
            &mut rows,
            (s.speed_m_s, "", ""),
            "window",
            [0; 3],
            &[s.window_start_s, fs, n as f64, cfg.nperseg as f64],
        );
        w.write(table.batch(&rows))?;
        for c in &s.channels {
            let key = (s.speed_m_s, c.name.as_str(), c.unit.as_str());
            let mut rows = Rows::new();
            push_counter(
                &mut rows,
                key,
                ["grid_level", "grid_up", "grid_down", "grid_records"],
                &c.grid,
            );
            push_counter(
                &mut rows,
                key,
                ["limit_level", "limit_up", "limit_down", "limit_records"],
                &c.limits,
            );
            for (i, ci) in &c.comfort {
                let tag = [*i as i64, 0, 1];
                push(
                    &mut rows,
                    key,
                    "comfort",
                    tag,
                    &[ci.sperling_wz, ci.iso_aw_m_s2],
                );
            }
            w.write(table.batch(&rows))?;
            for b in c.ensemble.sums().blocks() {
                let mut rows = Rows::new();
                let tag = [b.start as i64, i64::from(b.level), b.n_contributed as i64];
                match &b.sum {
                    Some(v) => push(&mut rows, key, "block", tag, v),
                    None => {
                        push(&mut rows, key, "block", tag, &[0.0]);
                        rows.last_mut().expect("pushed").index = -1;
                    }
                }
                w.write(table.batch(&rows))?;
            }
        }
    }
    w.finish()
}

/// The rows of one (speed, channel, part).
type Parts = BTreeMap<(u64, String, String), Vec<(i64, [i64; 3], f64)>>;

fn bad(path: &Path, what: &str) -> Error {
    Error::bad_file(path, "-", format!("not a maglev run state: {what}"))
}

fn values(parts: &Parts, path: &Path, speed: f64, channel: &str, part: &str) -> Result<Vec<f64>> {
    parts
        .get(&(speed.to_bits(), channel.to_string(), part.to_string()))
        .map(|rows| rows.iter().map(|r| r.2).collect())
        .ok_or_else(|| {
            bad(
                path,
                &format!("no '{part}' rows for {channel} at {speed} m/s"),
            )
        })
}

fn read_counter(
    parts: &Parts,
    path: &Path,
    speed: f64,
    ch: &str,
    p: &str,
) -> Result<LevelCrossings> {
    // a counter without levels has no level, up or down rows
    let get = |s: &str| {
        values(parts, path, speed, ch, &format!("{p}_{s}")).or_else(|e| match s {
            "records" => Err(e),
            _ => Ok(Vec::new()),
        })
    };
    let ints = |v: Vec<f64>| v.into_iter().map(|x| x as u64).collect();
    let records = get("records")?.first().copied().unwrap_or(0.0) as u64;
    LevelCrossings::from_counts(get("level")?, ints(get("up")?), ints(get("down")?), records)
}

/// Per-passage comfort indices: rows (index 0 = W_z, 1 = a_w) tagged with the realisation.
fn read_comfort(parts: &Parts, speed: f64, ch: &str) -> Vec<(u64, ComfortIndices)> {
    let rows = parts
        .get(&(speed.to_bits(), ch.to_string(), "comfort".to_string()))
        .map_or(&[][..], Vec::as_slice);
    rows.chunks(2)
        .filter(|r| r.len() == 2)
        .map(|r| {
            (
                r[0].1[0] as u64,
                ComfortIndices {
                    sperling_wz: r[0].2,
                    iso_aw_m_s2: r[1].2,
                },
            )
        })
        .collect()
}

/// One passage's row of `maxima.parquet`: realisation, status, statistics, clamping.
type PassageRow = (u64, PassageStatus, Option<WindowStats>, Option<ClampCount>);
/// Per-passage rows of `maxima.parquet`: (speed bits, channel) → rows.
type PassageRows = BTreeMap<(u64, String), Vec<PassageRow>>;

fn read_maxima(path: &Path) -> Result<PassageRows> {
    let t = Table::read(path)?;
    let (speed, real, channel) = (
        t.f64("speed_m_s")?,
        t.i64("realization")?,
        t.utf8("channel")?,
    );
    let (status, detail) = (t.utf8("status")?, t.utf8("status_detail")?);
    let (end_t, end_x) = (t.f64_opt("contact_t_s")?, t.f64_opt("contact_station_m")?);
    let end_magnet = t.i64_opt("contact_magnet")?;
    let (clamp_events, clamped_magnets) =
        (t.i64_opt("clamp_events")?, t.i64_opt("clamped_magnets")?);
    let cols: Vec<Vec<Option<f64>>> = [
        "max",
        "t_of_max_s",
        "min",
        "t_of_min_s",
        "rms",
        "window_duration_s",
    ]
    .iter()
    .map(|c| t.f64_opt(c))
    .collect::<Result<_>>()?;
    let mut out = PassageRows::new();
    for k in 0..speed.len() {
        let end = match (end_t[k], end_magnet[k], end_x[k]) {
            (Some(t_s), Some(m), Some(station_m)) => Some(PassageEnd {
                t_s,
                magnet: m as usize,
                station_m,
            }),
            _ => None,
        };
        let st = PassageStatus::parse(&status[k], &detail[k], end)
            .ok_or_else(|| bad(path, &format!("status '{}'", status[k])))?;
        let stats = match (
            cols[0][k], cols[1][k], cols[2][k], cols[3][k], cols[4][k], cols[5][k],
        ) {
            (Some(max), Some(t_of_max_s), Some(min), Some(t_of_min_s), Some(rms), Some(d)) => {
                Some(WindowStats {
                    max,
                    t_of_max_s,
                    min,
                    t_of_min_s,
                    rms,
                    duration_s: d,
                })
            }
            _ => None,
        };
        let clamps = match (clamp_events[k], clamped_magnets[k]) {
            (Some(e), Some(m)) => Some(ClampCount {
                events: e as u64,
                magnets: m as u64,
            }),
            _ => None,
        };
        out.entry((speed[k].to_bits(), channel[k].clone()))
            .or_default()
            .push((real[k] as u64, st, stats, clamps));
    }
    Ok(out)
}

/// Reads the reductions of the run in `dir` (its `state.parquet` and `maxima.parquet`), with the
/// state file's metadata.
pub fn read_run(dir: &Path) -> Result<(Vec<SpeedResult>, BTreeMap<String, String>)> {
    let path = dir.join("state.parquet");
    let t = Table::read(&path)?;
    if t.meta("file_kind")? != "run_state" {
        return Err(bad(&path, "file_kind is not run_state"));
    }
    // the low-pass cut-offs and comfort points the passages were digested with
    let analysis =
        serde_json::from_str::<crate::scenario::AnalysisConfig>(t.meta("analysis_json")?)
            .map_err(|e| bad(&path, &format!("analysis_json unreadable: {e}")))?;
    let (speed, channel, cunit, part) = (
        t.f64("speed_m_s")?,
        t.utf8("channel")?,
        t.utf8("quantity_unit")?,
        t.utf8("part")?,
    );
    let (bs, bl, bn) = (
        t.i64("block_start")?,
        t.i64("block_level")?,
        t.i64("n_contributed")?,
    );
    let (index, value) = (t.i64("index")?, t.f64("value")?);
    let mut parts = Parts::new();
    let mut speeds: Vec<f64> = Vec::new();
    let mut channels: Vec<(f64, String, String)> = Vec::new();
    for k in 0..speed.len() {
        if part[k] == "window" && !speeds.contains(&speed[k]) {
            speeds.push(speed[k]);
        }
        if !channel[k].is_empty()
            && !channels
                .iter()
                .any(|c| c.0.to_bits() == speed[k].to_bits() && c.1 == channel[k])
        {
            channels.push((speed[k], channel[k].clone(), cunit[k].clone()));
        }
        parts
            .entry((speed[k].to_bits(), channel[k].clone(), part[k].clone()))
            .or_default()
            .push((index[k], [bs[k], bl[k], bn[k]], value[k]));
    }
    let maxima = read_maxima(&dir.join("maxima.parquet"))?;
    let mut results = Vec::new();
    for &v in &speeds {
        let w = values(&parts, &path, v, "", "window")?;
        let [window_start_s, fs, n, nperseg] = w[..] else {
            return Err(bad(&path, "window part"));
        };
        let n = n as usize;
        let cfg = welch_config_with(n, nperseg as usize)
            .map_err(|_| bad(&path, "Welch segment length out of range"))?;
        let mut reductions = Vec::new();
        let mut status = Vec::new();
        let mut clamps = Vec::new();
        for (_, name, unit_s) in channels.iter().filter(|c| c.0.to_bits() == v.to_bits()) {
            let mut sums = DyadicSum::new(EnsembleChannel::sums_width(n, cfg.n_bins()));
            let rows = parts
                .get(&(v.to_bits(), name.clone(), "block".to_string()))
                .map_or(&[][..], Vec::as_slice);
            let mut k = 0;
            while k < rows.len() {
                let tag = rows[k].1;
                let end = k + rows[k..].iter().take_while(|r| r.1 == tag).count();
                let sum = (rows[k].0 >= 0).then(|| rows[k..end].iter().map(|r| r.2).collect());
                sums.insert(Block {
                    start: tag[0] as u64,
                    level: tag[1] as u32,
                    n_contributed: tag[2] as u64,
                    sum,
                })?;
                k = end;
            }
            let passages = maxima
                .get(&(v.to_bits(), name.clone()))
                .ok_or_else(|| bad(&path, &format!("{name} has no rows in maxima.parquet")))?;
            if status.is_empty() {
                status = passages.iter().map(|p| (p.0, p.1.clone())).collect();
                clamps = passages
                    .iter()
                    .filter_map(|p| p.3.map(|c| (p.0, c)))
                    .collect();
            }
            let ok = passages
                .iter()
                .filter_map(|p| p.2.map(|s| (p.0, s)))
                .collect();
            let comfort_point = analysis.comfort_points.get(name).cloned();
            let comfort = read_comfort(&parts, v, name);
            if comfort_point.is_none() && !comfort.is_empty() {
                return Err(bad(
                    &path,
                    &format!(
                        "comfort indices of {name} without its comfort point in analysis_json \
                         (written by an earlier version: run the parts again)"
                    ),
                ));
            }
            reductions.push(ChannelReduction {
                name: name.clone(),
                unit: unit_s.clone(),
                ensemble: EnsembleChannel::from_parts(n, sums, ok)?,
                grid: read_counter(&parts, &path, v, name, "grid")?,
                limits: read_counter(&parts, &path, v, name, "limit")?,
                comfort_point,
                comfort,
                lowpass_hz: analysis.lowpass_hz.get(name).copied(),
            });
        }
        results.push(SpeedResult {
            speed_m_s: v,
            channels: reductions,
            status,
            clamps,
            welch: (cfg, fs),
            window_start_s,
        });
    }
    Ok((results, t.metadata().clone()))
}

#[cfg(test)]
mod tests {
    use super::super::context::RunContext;
    use super::super::reduce::sine_passage;
    use super::super::tables::{RunFiles, write_all};
    use super::*;
    use crate::output::RunInfo;
    use crate::scenario::AnalysisConfig;

    /// The comfort point of a channel travels in the state's `analysis_json`; a state whose
    /// comfort indices have none there (written before it was recorded) is refused, naming the
    /// channel, instead of merging without its comfort rows.
    #[test]
    fn comfort_indices_need_their_comfort_point() {
        let channel = "car_accel_m_s2";
        let passages: Vec<_> = (0..4)
            .map(|i| sine_passage(channel, "m/s^2", 1.0 + i as f64))
            .collect();
        let mut analysis = AnalysisConfig {
            channels: Some(vec![channel.into()]),
            psd_resolution_hz: 0.5,
            ..AnalysisConfig::default()
        };
        analysis
            .comfort_points
            .insert(channel.into(), "centre".into());
        let s = SpeedResult::of_passages(&analysis, &passages, 0..4);
        assert_eq!(s.channels[0].comfort.len(), 4);
        let dir = tempfile::tempdir().unwrap();
        let write = |a: &AnalysisConfig| {
            let ctx = RunContext {
                info: RunInfo::new("t", &serde_json::json!({}), Some(1), 4),
                analysis: a.clone(),
                extra: Vec::new(),
            };
            let results = std::slice::from_ref(&s);
            write_all(
                &RunFiles::named(|n| dir.path().join(n)),
                results,
                &ctx,
                true,
            )?;
            let mut md = ctx.metadata("run_state");
            md.set("analysis_json", serde_json::to_string(a).unwrap());
            write_state(&dir.path().join("state.parquet"), results, &md, true)
        };
        write(&analysis).unwrap();
        let (back, _) = read_run(dir.path()).unwrap();
        assert_eq!(back[0].channels[0].comfort_point.as_deref(), Some("centre"));
        assert_eq!(back[0].channels[0].comfort, s.channels[0].comfort);
        let earlier = AnalysisConfig {
            comfort_points: Default::default(),
            ..analysis.clone()
        };
        write(&earlier).unwrap();
        let e = read_run(dir.path()).unwrap_err();
        assert_eq!(e.exit_code(), 2, "{e}");
        let msg = e.to_string();
        assert!(
            msg.contains(channel) && msg.contains("earlier version"),
            "{msg}"
        );
        assert!(msg.contains("state.parquet"), "{msg}");
    }
}
