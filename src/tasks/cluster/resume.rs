//! `maglev cluster resume DIR`: resubmits only the parts that failed (not done and no longer
//! queued) and a new merge after them and after any older array still queued; a merge left
//! waiting on a failed array is cancelled first.

use std::path::PathBuf;

use super::job::JobRecord;
use super::slurm;
use super::status::{MergeState, PartState, StatusRequest};
use super::submit::{SubmitReport, submit, write_scripts};
use crate::error::{Error, Result};

/// A `maglev cluster resume` request.
#[derive(Debug, Clone, PartialEq)]
pub struct ResumeRequest {
    /// The job folder.
    pub dir: PathBuf,
}

impl ResumeRequest {
    /// Resubmits what is missing; refuses while the queue cannot be read.
    pub fn run(&self) -> Result<SubmitReport> {
        let status = StatusRequest {
            dir: self.dir.clone(),
        }
        .run()?;
        if let Some((p, PartState::Unknown(why))) = status
            .parts
            .iter()
            .find(|(_, s)| matches!(s, PartState::Unknown(_)))
        {
            return Err(Error::invalid(
                "squeue",
                why,
                format!(
                    "resume must know which parts are still queued ({} is not done)",
                    p.name()
                ),
            ));
        }
        let failed = status.failed();
        let mut job: JobRecord = status.job.clone();
        let dir = std::path::absolute(&self.dir).map_err(|e| Error::io(&self.dir, e))?;
        let counts = (
            failed.len(),
            failed.iter().map(|&t| job.parts[t as usize].count).sum(),
        );
        let report = |submission| SubmitReport {
            dir: dir.clone(),
            tasks: slurm::array_list(&failed),
            counts,
            submission,
            files: Vec::new(),
            note: None,
        };
        let nothing_to_do =
            failed.is_empty() && matches!(status.merge, MergeState::Done | MergeState::Queued(..));
        if nothing_to_do {
            let mut r = report(None);
            r.note = Some(match &status.merge {
                MergeState::Done => "nothing to resume: every part is done and merged".to_string(),
                _ => "nothing to resume: no part failed and the merge is queued".to_string(),
            });
            return Ok(r);
        }
        if let MergeState::Queued(id, _) = &status.merge {
            slurm::scancel(std::slice::from_ref(id))?;
        }
        // the merge also waits for the arrays of which tasks are still queued
        let queued_arrays: Vec<String> = {
            let mut ids: Vec<String> = status
                .parts
                .iter()
                .filter_map(|(_, s)| match s {
                    PartState::Running(id) | PartState::Pending(id, _) => {
                        id.split('_').next().map(str::to_string)
                    }
                    _ => None,
                })
                .collect();
            ids.sort();
            ids.dedup();
            ids
        };
        // the scripts are rewritten from the record (they may have been deleted or edited badly)
        if !dir
            .join(super::script::SLURM_DIR)
            .join(super::script::ARRAY_SCRIPT)
            .is_file()
        {
            write_scripts(&job, &dir)?;
        }
        let list = slurm::array_list(&failed);
        let submission = submit(&mut job, &dir, Some(&list), &queued_arrays)?;
        Ok(report(Some(submission)))
    }
}
