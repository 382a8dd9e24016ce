//! `maglev cluster submit|status|resume`: a Monte Carlo run scaled out on a Slurm cluster as a
//! job array over contiguous realisation ranges, merged exactly.
//!
//! Layout of a job folder `DIR`: `job.toml` (the request and every submission, [`job`]),
//! `scenario.toml` (the scenario copy every task reads), `slurm/array.sbatch` and
//! `slurm/merge.sbatch` (plain scripts, [`script`]), `slurm/logs/`, `parts/part-XXXXX/` (one
//! `maglev run` output per array task, range from [`split`]) and `result/` (`maglev merge` of
//! the parts: the files `maglev run` writes, bit-identical to one run over the whole range).
//! A part counts as done only when its run is complete over exactly its range
//! ([`status::check_complete`]); a killed or failed part is never merged.

pub mod job;
pub mod resume;
pub mod script;
pub mod slurm;
pub mod split;
pub mod status;
pub mod submit;

pub use job::{JobRecord, SlurmOptions};
pub use resume::ResumeRequest;
pub use status::{StatusReport, StatusRequest};
pub use submit::{SubmitReport, SubmitRequest};
