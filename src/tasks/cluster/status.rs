//! `maglev cluster status DIR`: each part done, running, pending or failed — from the part
//! folders (a part is done only when its run is complete over exactly its range, see
//! [`crate::tasks::run::parts::completed_run`]) and from `squeue` (and `sacct` where accounting is
//! on) — with the passages done, an ETA and the state of the merge.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::job::JobRecord;
use super::script::{PARTS_DIR, RESULT_DIR, SLURM_DIR};
use super::slurm::{self, Queued};
use super::split::PartRange;
use crate::error::Result;
use crate::tasks::run::parts::{completed_run, format_ranges};

/// Where a part stands.
#[derive(Debug, Clone, PartialEq)]
pub enum PartState {
    /// Its run is complete over exactly its range.
    Done,
    /// Its array task is running (job id).
    Running(String),
    /// Its array task waits in the queue (job id, reason).
    Pending(String, String),
    /// Not done and not queued: killed, cancelled or failed (what is known of why).
    Failed(String),
    /// Never submitted (after `--dry-run`).
    NotSubmitted,
    /// Not done, and the queue cannot be read (why).
    Unknown(String),
}

/// The merge's state.
#[derive(Debug, Clone, PartialEq)]
pub enum MergeState {
    /// `DIR/result` holds the complete run over the whole range.
    Done,
    /// The merge job is queued or running (job id, state, reason).
    Queued(String, Queued),
    /// Neither.
    NotDone,
}

/// A `maglev cluster status` request.
#[derive(Debug, Clone, PartialEq)]
pub struct StatusRequest {
    /// The job folder.
    pub dir: PathBuf,
}

/// The state of a cluster job.
#[derive(Debug, Clone)]
pub struct StatusReport {
    /// The job folder.
    pub dir: PathBuf,
    /// Its record.
    pub job: JobRecord,
    /// Every part with its state, in task order.
    pub parts: Vec<(PartRange, PartState)>,
    /// The merge.
    pub merge: MergeState,
    /// Seconds to the end of the parts at the throughput since the first submission, if known.
    pub eta_s: Option<f64>,
}

/// Whether the run in `dir` is complete over exactly `first..end`; otherwise why not.
pub fn check_complete(dir: &Path, first: u64, end: u64) -> std::result::Result<(), String> {
    let (part, _) = completed_run(dir).map_err(|e| e.to_string())?;
    if part.ranges.len() == 1 && part.ranges[0] == (first..end) {
        Ok(())
    } else {
        Err(format!(
            "{} holds realisations {}, not {first}..{end}",
            dir.display(),
            format_ranges(&part.ranges)
        ))
    }
}

/// The latest submission's job id for array task `task`, and for the merge.
fn latest_ids(job: &JobRecord, task: u64) -> Option<String> {
    job.submissions.iter().rev().find_map(|s| {
        let listed = s
            .array_tasks
            .split(',')
            .any(|piece| match piece.split_once('-') {
                Some((a, b)) => {
                    a.parse().is_ok_and(|a: u64| a <= task)
                        && b.parse().is_ok_and(|b: u64| task <= b)
                }
                None => piece.parse() == Ok(task),
            });
        s.array_job_id.clone().filter(|_| listed)
    })
}

impl StatusRequest {
    /// Reads the record, the part folders and the queue.
    pub fn run(&self) -> Result<StatusReport> {
        let job = JobRecord::read(&self.dir)?;
        let queue = if job.submissions.is_empty() {
            Ok(BTreeMap::new())
        } else {
            slurm::queue()
        };
        let mut parts = Vec::with_capacity(job.parts.len());
        let mut unfinished = Vec::new();
        for p in &job.parts {
            let dir = self.dir.join(PARTS_DIR).join(p.name());
            let why = match check_complete(&dir, p.first, p.end()) {
                Ok(()) => {
                    parts.push((*p, PartState::Done));
                    continue;
                }
                Err(why) => why,
            };
            let state = match (latest_ids(&job, p.task), &queue) {
                (None, _) => PartState::NotSubmitted,
                (Some(_), Err(e)) => PartState::Unknown(e.clone()),
                (Some(id), Ok(q)) => {
                    let key = format!("{id}_{}", p.task);
                    match q.get(&key) {
                        Some(t) if slurm::is_pending(&t.state) => {
                            PartState::Pending(key, t.reason.clone())
                        }
                        Some(t) if slurm::is_running(&t.state) => PartState::Running(key),
                        _ => {
                            unfinished.push(key);
                            PartState::Failed(why)
                        }
                    }
                }
            };
            parts.push((*p, state));
        }
        // where accounting is on, say how the failed tasks ended
        let ended = slurm::accounting(&unfinished);
        for (p, state) in &mut parts {
            if let PartState::Failed(why) = state
                && let Some(id) = latest_ids(&job, p.task)
                && let Some(st) = ended.get(&format!("{id}_{}", p.task))
            {
                *why = format!("Slurm: {st}; {why}");
            }
        }
        let merge =
            match check_complete(&self.dir.join(RESULT_DIR), job.first_realization, job.end()) {
                Ok(()) => MergeState::Done,
                Err(_) => job
                    .submissions
                    .iter()
                    .rev()
                    .find_map(|s| s.merge_job_id.clone())
                    .and_then(|id| {
                        let q = queue.as_ref().ok()?.get(&id)?.clone();
                        Some(MergeState::Queued(id, q))
                    })
                    .unwrap_or(MergeState::NotDone),
            };
        let eta_s = eta(&job, &parts);
        Ok(StatusReport {
            dir: self.dir.clone(),
            job,
            parts,
            merge,
            eta_s,
        })
    }
}

/// Remaining realisations over the throughput since the first submission (queue waits included).
fn eta(job: &JobRecord, parts: &[(PartRange, PartState)]) -> Option<f64> {
    let t0 = job.submissions.first()?.submitted_unix_s;
    let elapsed = super::submit::now_unix_s().saturating_sub(t0).max(1) as f64;
    let done = realizations_where(parts, |s| *s == PartState::Done);
    let queued = realizations_where(parts, |s| {
        matches!(s, PartState::Running(_) | PartState::Pending(..))
    });
    (done > 0 && queued > 0).then(|| queued as f64 * elapsed / done as f64)
}

fn realizations_where(parts: &[(PartRange, PartState)], pred: impl Fn(&PartState) -> bool) -> u64 {
    parts
        .iter()
        .filter(|(_, s)| pred(s))
        .map(|(p, _)| p.count)
        .sum()
}

impl StatusReport {
    /// The parts not done (those to resubmit when failed).
    pub fn failed(&self) -> Vec<u64> {
        self.parts
            .iter()
            .filter(|(_, s)| matches!(s, PartState::Failed(_) | PartState::NotSubmitted))
            .map(|(p, _)| p.task)
            .collect()
    }

    /// Counts of parts: done, running, pending, failed (incl. not submitted), unknown.
    pub fn counts(&self) -> [usize; 5] {
        let mut c = [0; 5];
        for (_, s) in &self.parts {
            c[match s {
                PartState::Done => 0,
                PartState::Running(_) => 1,
                PartState::Pending(..) => 2,
                PartState::Failed(_) | PartState::NotSubmitted => 3,
                PartState::Unknown(_) => 4,
            }] += 1;
        }
        c
    }

    /// The printed status: counts, passages, ETA, every part not done, the merge.
    pub fn render(&self) -> String {
        let j = &self.job;
        let [done, running, pending, failed, unknown] = self.counts();
        let mut out = format!(
            "{}: scenario \"{}\", seed {}, realisations {}..{} over {} parts\n",
            self.dir.display(),
            j.scenario_name,
            j.seed,
            j.first_realization,
            j.end(),
            j.parts.len()
        );
        out += &format!(
            "parts: {done} done, {running} running, {pending} pending, {failed} failed{}\n",
            if unknown > 0 {
                format!(", {unknown} unknown")
            } else {
                String::new()
            }
        );
        let done_n = realizations_where(&self.parts, |s| *s == PartState::Done);
        out += &format!(
            "passages: {} of {} done ({} realisations x {} speeds)\n",
            done_n * j.speeds,
            j.realizations * j.speeds,
            j.realizations,
            j.speeds
        );
        if let Some(s) = self.eta_s {
            out += &format!("ETA: {:.0} s at the throughput since submission\n", s);
        }
        for (p, s) in &self.parts {
            let what = match s {
                PartState::Done => continue,
                PartState::Running(id) => format!("running (job {id})"),
                PartState::Pending(id, reason) => format!("pending (job {id}, {reason})"),
                PartState::Failed(why) => format!("failed: {why}"),
                PartState::NotSubmitted => "not submitted".to_string(),
                PartState::Unknown(e) => format!("not done; queue unknown: {e}"),
            };
            out += &format!("  {} [{}..{}) {what}\n", p.name(), p.first, p.end());
        }
        out += &match &self.merge {
            MergeState::Done => format!("merged: {}\n", self.dir.join(RESULT_DIR).display()),
            MergeState::Queued(id, q) => format!("merge: job {id} {} ({})\n", q.state, q.reason),
            MergeState::NotDone => "merge: not done\n".to_string(),
        };
        if failed > 0 {
            out += &format!(
                "resubmit the failed parts and the merge with: maglev cluster resume {}\n\
                 (logs in {})\n",
                self.dir.display(),
                self.dir.join(SLURM_DIR).join("logs").display()
            );
        }
        out
    }
}
