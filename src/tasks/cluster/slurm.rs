//! The Slurm client commands the cluster tasks call — `sbatch --parsable`, `squeue`, `sacct`,
//! `scancel` — found on `PATH` and run with the caller's environment (so `SLURM_CONF` applies).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::error::{Error, Result};

/// `name` on `PATH`, if there.
pub fn find_program(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join(name))
        .find(|p| p.is_file())
}

/// `name` on `PATH`, or an error saying that Slurm's client commands are needed.
pub fn require(name: &str) -> Result<PathBuf> {
    find_program(name).ok_or_else(|| {
        Error::invalid(
            name,
            "not found on PATH",
            "maglev cluster needs Slurm's client commands: run it on a login node of a Slurm \
             cluster (or pass --dry-run and submit the scripts by hand)",
        )
    })
}

/// Runs `program args`, returning its stdout, or its stderr as the error text.
fn output(program: &Path, args: &[String]) -> std::result::Result<String, String> {
    let out = Command::new(program)
        .args(args)
        .output()
        .map_err(|e| format!("{}: {e}", program.display()))?;
    if out.status.success() {
        Ok(String::from_utf8_lossy(&out.stdout).into_owned())
    } else {
        let err = String::from_utf8_lossy(&out.stderr);
        Err(format!("{} ({})", err.trim(), out.status))
    }
}

/// Submits `script` with `options` before it (`sbatch --parsable OPTIONS SCRIPT`); returns the
/// job id. A refused submission is an error with Slurm's message.
pub fn sbatch(script: &Path, options: &[String]) -> Result<String> {
    let sbatch = require("sbatch")?;
    let mut args = vec!["--parsable".to_string()];
    args.extend_from_slice(options);
    args.push(script.to_string_lossy().into_owned());
    let out = output(&sbatch, &args).map_err(|message| {
        Error::invalid(
            format!("sbatch {}", script.display()),
            message,
            "Slurm refused the submission: check --partition, --time, --mem and --sbatch-arg",
        )
    })?;
    // `--parsable` prints `jobid` or `jobid;cluster`
    let id = out.trim().split(';').next().unwrap_or_default().to_string();
    if id.is_empty() || !id.bytes().all(|b| b.is_ascii_digit()) {
        return Err(Error::invalid(
            format!("sbatch {}", script.display()),
            out.trim(),
            "expected a job id from sbatch --parsable",
        ));
    }
    Ok(id)
}

/// A queued job or array task: its state and reason as `squeue` reports them.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Queued {
    /// Slurm state (`PENDING`, `RUNNING`, …).
    pub state: String,
    /// Reason (e.g. `Dependency`, `Resources`, `None`).
    pub reason: String,
}

/// Parses `squeue -h -r -o '%i|%T|%r'`: job id (`123` or `123_4` for an array task) → state.
pub fn parse_queue(text: &str) -> BTreeMap<String, Queued> {
    text.lines()
        .filter_map(|l| {
            let mut f = l.trim().splitn(3, '|');
            let (id, state) = (f.next()?, f.next()?);
            Some((
                id.to_string(),
                Queued {
                    state: state.to_string(),
                    reason: f.next().unwrap_or_default().to_string(),
                },
            ))
        })
        .collect()
}

/// Every job and array task in the queue, or why the queue cannot be read.
pub fn queue() -> std::result::Result<BTreeMap<String, Queued>, String> {
    let squeue = find_program("squeue").ok_or("squeue not found on PATH")?;
    let args = ["-h", "-r", "-o", "%i|%T|%r"].map(String::from);
    output(&squeue, &args).map(|t| parse_queue(&t))
}

/// Final states of the jobs `ids` from Slurm's accounting (`sacct`), job id or `id_task` →
/// state; empty when accounting is disabled or unreachable (it is optional).
pub fn accounting(ids: &[String]) -> BTreeMap<String, String> {
    let Some(sacct) = find_program("sacct").filter(|_| !ids.is_empty()) else {
        return BTreeMap::new();
    };
    let args = ["-n", "-P", "-X", "-o", "JobID,State", "-j", &ids.join(",")].map(String::from);
    output(&sacct, &args)
        .map(|t| {
            t.lines()
                .filter_map(|l| l.split_once('|'))
                .map(|(id, st)| (id.to_string(), st.to_string()))
                .collect()
        })
        .unwrap_or_default()
}

/// Cancels the jobs `ids`.
pub fn scancel(ids: &[String]) -> Result<()> {
    if ids.is_empty() {
        return Ok(());
    }
    let scancel = require("scancel")?;
    output(&scancel, ids).map(|_| ()).map_err(|message| {
        Error::invalid(
            format!("scancel {}", ids.join(" ")),
            message,
            "Slurm refused to cancel the job",
        )
    })
}

/// Whether a queue state is still waiting to start.
pub fn is_pending(state: &str) -> bool {
    matches!(
        state,
        "PENDING" | "REQUEUED" | "REQUEUE_HOLD" | "REQUEUE_FED"
    )
}

/// Whether a queue state is started and not yet ended.
pub fn is_running(state: &str) -> bool {
    matches!(
        state,
        "RUNNING"
            | "COMPLETING"
            | "CONFIGURING"
            | "SUSPENDED"
            | "STAGE_OUT"
            | "RESIZING"
            | "SIGNALING"
    )
}

/// Task indices as `--array` spells them: ascending runs fused, `0-3,7,9-10`.
pub fn array_list(tasks: &[u64]) -> String {
    let mut runs: Vec<(u64, u64)> = Vec::new();
    for &t in tasks {
        match runs.last_mut() {
            Some(r) if r.1 + 1 == t => r.1 = t,
            _ => runs.push((t, t)),
        }
    }
    runs.iter()
        .map(|&(a, b)| {
            if a == b {
                a.to_string()
            } else {
                format!("{a}-{b}")
            }
        })
        .collect::<Vec<_>>()
        .join(",")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn task_lists_fuse_runs() {
        assert_eq!(array_list(&[0, 1, 2, 3]), "0-3");
        assert_eq!(array_list(&[1, 3, 4, 5, 9]), "1,3-5,9");
        assert_eq!(array_list(&[]), "");
    }

    #[test]
    fn queue_lines_parse_into_states_and_reasons() {
        let q = parse_queue("12_2|PENDING|Resources\n12_0|RUNNING|None\n13|PENDING|Dependency\n");
        assert_eq!(q.len(), 3);
        assert_eq!(q["12_2"].state, "PENDING");
        assert_eq!(q["13"].reason, "Dependency");
        assert!(is_pending(&q["13"].state) && is_running(&q["12_0"].state));
        assert!(!is_running("COMPLETED") && !is_pending("CANCELLED"));
    }
}
