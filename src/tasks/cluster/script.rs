//! The two batch scripts of a cluster job, plain and editable: `DIR/slurm/array.sbatch` (a job
//! array, task j running `maglev run` over its range of [`super::split`]) and
//! `DIR/slurm/merge.sbatch` (`maglev merge` of every part into `DIR/result`). The array script
//! computes its range with the same integer formula as [`super::split::split`], so a user may
//! resubmit any task by hand (`sbatch --array=3 array.sbatch`).

use std::path::Path;

use super::job::JobRecord;

/// Folder of the scripts and logs, inside the job folder.
pub const SLURM_DIR: &str = "slurm";
/// Array script name.
pub const ARRAY_SCRIPT: &str = "array.sbatch";
/// Merge script name.
pub const MERGE_SCRIPT: &str = "merge.sbatch";
/// Folder of the parts, inside the job folder.
pub const PARTS_DIR: &str = "parts";
/// Folder of the merged result, inside the job folder.
pub const RESULT_DIR: &str = "result";

/// `s` quoted for a POSIX shell (single quotes; `'` written as `'\''`).
pub fn shell_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

fn quote_path(p: &Path) -> String {
    shell_quote(&p.to_string_lossy())
}

/// `#SBATCH` lines common to both scripts, after the job-specific ones.
fn resource_lines(job: &JobRecord) -> String {
    let s = &job.slurm;
    let mut out = String::new();
    for (flag, value) in [
        ("partition", &s.partition),
        ("time", &s.time),
        ("mem", &s.mem),
    ] {
        if let Some(v) = value {
            out += &format!("#SBATCH --{flag}={v}\n");
        }
    }
    for a in &s.sbatch_args {
        out += &format!("#SBATCH {a}\n");
    }
    out
}

/// The maglev command with its global options.
fn maglev(job: &JobRecord) -> String {
    let mut cmd = quote_path(&job.binary);
    if let Some(d) = &job.spectra_dir {
        cmd += &format!(" --spectra-dir {}", quote_path(d));
    }
    cmd
}

/// The array script of `job` in folder `dir` (absolute).
pub fn array_script(job: &JobRecord, dir: &Path) -> String {
    let tasks = job.parts.len();
    let logs = dir.join(SLURM_DIR).join("logs");
    format!(
        r#"#!/bin/bash
# maglev cluster job array: scenario "{name}", seed {seed}, realisations [{k0}, {end}) over {tasks} tasks.
# Task j runs `maglev run` over its contiguous range into {parts}/part-<j in 5 digits>/.
# Written by `maglev cluster submit` (maglev {version}). Edit freely; submit with
#   sbatch {script}            (all tasks)   or   sbatch --array=3,5 {script}   (some)
#SBATCH --job-name=maglev-parts
#SBATCH --array=0-{last}
#SBATCH --cpus-per-task={cpus}
#SBATCH --output={logs}/part-%5a-job%A.out
#SBATCH --chdir={workdir}
{resources}
set -euo pipefail

MAGLEV={maglev}
JOB={job_dir}
SEED={seed}
FIRST={k0}     # first realisation of the job, K0
TOTAL={n}     # realisations of the job, N
TASKS={tasks}     # array tasks, K

# task j: floor(N/K) realisations, the first N mod K tasks one more, in index order
j=${{SLURM_ARRAY_TASK_ID:?submit this script with sbatch: it is a job array}}
q=$(( TOTAL / TASKS )); r=$(( TOTAL % TASKS ))
first=$(( FIRST + j * q + (j < r ? j : r) ))
count=$(( q + (j < r ? 1 : 0) ))
part=$(printf '%s/{parts_name}/part-%05d' "$JOB" "$j")

echo "maglev part $j: realisations [$first, $(( first + count ))) into $part on $(hostname)"
exec $MAGLEV --threads "${{SLURM_CPUS_PER_TASK:-1}}" run "$JOB/{scenario}" \
    --seed "$SEED" --first-realization "$first" --realizations "$count" \
    --out "$part" --force
"#,
        name = job.scenario_name.replace(['\n', '"'], " "),
        seed = job.seed,
        k0 = job.first_realization,
        end = job.end(),
        n = job.realizations,
        tasks = tasks,
        last = tasks.saturating_sub(1),
        parts = dir.join(PARTS_DIR).display(),
        version = job.maglev_version,
        script = dir.join(SLURM_DIR).join(ARRAY_SCRIPT).display(),
        cpus = job.slurm.cpus_per_task,
        logs = logs.display(),
        workdir = job.workdir.display(),
        resources = resource_lines(job),
        maglev = maglev(job),
        job_dir = quote_path(dir),
        parts_name = PARTS_DIR,
        scenario = job.scenario_copy,
    )
}

/// The merge script of `job` in folder `dir` (absolute).
pub fn merge_script(job: &JobRecord, dir: &Path) -> String {
    let logs = dir.join(SLURM_DIR).join("logs");
    format!(
        r#"#!/bin/bash
# maglev cluster merge: every part of {parts} into {result}
# (the files `maglev run` writes), refused if the parts do not tile [{k0}, {end}) or one is incomplete.
# Written by `maglev cluster submit` (maglev {version}); submit after the array with
#   sbatch --dependency=afterok:<array job id> {script}
#SBATCH --job-name=maglev-merge
#SBATCH --cpus-per-task=1
#SBATCH --output={logs}/merge-job%j.out
#SBATCH --chdir={workdir}
{resources}
set -euo pipefail

exec {maglev} merge {parts_q} --realization-range {k0}..{end} --out {result_q} --force
"#,
        parts = dir.join(PARTS_DIR).display(),
        result = dir.join(RESULT_DIR).display(),
        k0 = job.first_realization,
        end = job.end(),
        version = job.maglev_version,
        script = dir.join(SLURM_DIR).join(MERGE_SCRIPT).display(),
        logs = logs.display(),
        workdir = job.workdir.display(),
        resources = resource_lines(job),
        maglev = maglev(job),
        parts_q = quote_path(&dir.join(PARTS_DIR)),
        result_q = quote_path(&dir.join(RESULT_DIR)),
    )
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;

    use super::super::job::SlurmOptions;
    use super::super::split::split;
    use super::*;

    fn job(n: u64, k: u64) -> JobRecord {
        JobRecord {
            maglev_version: "0.1.0".into(),
            binary: PathBuf::from("/opt/my maglev/maglev"),
            scenario_name: "tiny".into(),
            scenario_source: "bundled:x".into(),
            scenario_copy: "scenario.toml".into(),
            scenario_sha256: "00".into(),
            workdir: PathBuf::from("/home/me"),
            spectra_dir: None,
            seed: 7,
            first_realization: 5,
            realizations: n,
            speeds: 1,
            slurm: SlurmOptions {
                partition: Some("short".into()),
                time: Some("00:30:00".into()),
                cpus_per_task: 4,
                mem: None,
                sbatch_args: vec!["--qos=debug".into()],
            },
            parts: split(5, n, k).unwrap(),
            submissions: Vec::new(),
        }
    }

    #[test]
    fn shell_quoting_survives_quotes_and_spaces() {
        assert_eq!(shell_quote("a b"), "'a b'");
        assert_eq!(shell_quote("it's"), r"'it'\''s'");
    }

    #[test]
    fn the_array_script_has_the_directives_and_the_run_command() {
        let text = array_script(&job(14, 4), Path::new("/scratch/job"));
        for line in [
            "#!/bin/bash\n",
            "\n#SBATCH --array=0-3\n",
            "\n#SBATCH --cpus-per-task=4\n",
            "\n#SBATCH --output=/scratch/job/slurm/logs/part-%5a-job%A.out\n",
            "\n#SBATCH --partition=short\n#SBATCH --time=00:30:00\n#SBATCH --qos=debug\n",
            "\nMAGLEV='/opt/my maglev/maglev'\nJOB='/scratch/job'\nSEED=7\nFIRST=5 ",
            "exec $MAGLEV --threads \"${SLURM_CPUS_PER_TASK:-1}\" run \"$JOB/scenario.toml\"",
            "--out \"$part\" --force\n",
        ] {
            assert!(text.contains(line), "missing {line:?} in\n{text}");
        }
        assert!(!text.contains("--mem"), "{text}");
        // every directive comes before the first command, or sbatch ignores it
        let first_command = text.find("set -euo").unwrap();
        assert!(text.rfind("#SBATCH").unwrap() < first_command);
    }

    #[test]
    fn the_merge_script_merges_the_parts_folder_over_the_whole_range() {
        let text = merge_script(&job(14, 4), Path::new("/scratch/job"));
        assert!(
            text.contains(
                "exec '/opt/my maglev/maglev' merge '/scratch/job/parts' --realization-range \
                 5..19 --out '/scratch/job/result' --force\n"
            ),
            "{text}"
        );
        assert!(text.contains("#SBATCH --cpus-per-task=1\n") && !text.contains("--array"));
    }

    /// The shell arithmetic of the script gives every task the range `split` gives it.
    #[test]
    fn the_script_computes_the_same_ranges_as_split() {
        for (n, k) in [(12, 4), (14, 4), (101, 10), (9, 1)] {
            let j = job(n, k);
            let text = array_script(&j, Path::new("/x"));
            let start = text.find("q=$((").unwrap();
            let end = text.find("part=$(").unwrap();
            let arithmetic = &text[start..end];
            for p in &j.parts {
                let program = format!(
                    "FIRST=5 TOTAL={n} TASKS={k} j={}\n{arithmetic}echo $first $count",
                    p.task
                );
                let out = std::process::Command::new("bash")
                    .args(["-c", &program])
                    .output()
                    .expect("bash runs");
                let got = String::from_utf8_lossy(&out.stdout);
                assert_eq!(
                    got.trim(),
                    format!("{} {}", p.first, p.count),
                    "n={n} k={k}"
                );
            }
        }
    }
}
