//! End-to-end tests of `maglev cluster` and of `maglev merge` over a folder of parts, against a
//! real Slurm: the test starts its own `munged`, `slurmctld` and `slurmd` with a generated
//! single-node `slurm.conf` in a temporary folder (no service manager; as root, as on CI), and
//! stops exactly those daemons, by pid, when it ends — also when it fails (a `Drop` guard).
//! Slurm missing is provisioned from the distribution's packages (`slurm-wlm`, `munge`, as root
//! through apt-get, like the Python venv of the cross-checks); where that fails the test fails,
//! naming what to install, never skips.

mod common;

use common::{maglev_command, small_scenario};
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The Slurm programs the test needs.
const SLURM_PROGRAMS: [&str; 8] = [
    "munged",
    "mungekey",
    "slurmctld",
    "slurmd",
    "sbatch",
    "squeue",
    "scancel",
    "sinfo",
];

/// Longest wait for the jobs of one step (the whole CI run has 90 minutes).
const JOB_TIMEOUT: Duration = Duration::from_secs(600);

fn on_path(name: &str) -> bool {
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path).any(|d| d.join(name).is_file())
}

fn text(o: &Output) -> String {
    format!(
        "status {}\nstdout:\n{}\nstderr:\n{}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn run(cmd: &mut Command) -> Output {
    cmd.output().expect("the program runs")
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("a free local port")
        .port()
}

/// Installs Slurm and munge from the distribution's packages where a program is missing (a fresh
/// machine: the README's test command provisions what it needs).
fn provision() {
    if SLURM_PROGRAMS.into_iter().all(on_path) {
        return;
    }
    let apt = |args: &[&str]| {
        let o = run(Command::new("apt-get")
            .args(args)
            .env("DEBIAN_FRONTEND", "noninteractive"));
        assert!(
            o.status.success(),
            "Slurm is missing and `apt-get {}` failed (root and Debian's package mirrors are \
             needed; or install slurm-wlm and munge by hand): {}",
            args.join(" "),
            text(&o)
        );
    };
    apt(&["update", "-qq"]);
    apt(&["install", "-y", "-qq", "slurm-wlm", "munge"]);
}

/// A private single-node Slurm cluster; dropping it stops the daemons it started.
struct Slurm {
    dir: tempfile::TempDir,
    conf: PathBuf,
    /// (name, process), in start order.
    daemons: Vec<(&'static str, Child)>,
}

impl Slurm {
    fn start() -> Self {
        provision();
        let missing: Vec<&str> = SLURM_PROGRAMS.into_iter().filter(|p| !on_path(p)).collect();
        assert!(
            missing.is_empty(),
            "Slurm is not installed ({} not on PATH): install the Debian packages slurm-wlm and \
             munge",
            missing.join(", ")
        );
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path().to_path_buf();
        // munged wants its socket folder searchable by all
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&d, std::fs::Permissions::from_mode(0o755)).unwrap();
        let mut slurm = Slurm {
            conf: d.join("slurm.conf"),
            dir,
            daemons: Vec::new(),
        };
        let key = d.join("munge.key");
        let o = run(Command::new("mungekey")
            .arg("--create")
            .arg(format!("--keyfile={}", key.display())));
        assert!(o.status.success(), "mungekey: {}", text(&o));
        let socket = d.join("munge.socket");
        slurm.spawn(
            "munged",
            Command::new("munged")
                .arg("--foreground")
                .arg(format!("--key-file={}", key.display()))
                .arg(format!("--socket={}", socket.display()))
                .arg(format!("--pid-file={}", d.join("munged.pid").display()))
                .arg(format!("--seed-file={}", d.join("munged.seed").display())),
        );
        slurm.wait_for("the munge socket", || socket.exists());
        let host = String::from_utf8(run(Command::new("hostname").arg("-s")).stdout).unwrap();
        let host = host.trim();
        for sub in ["state", "spool"] {
            std::fs::create_dir(d.join(sub)).unwrap();
        }
        let conf = format!(
            "ClusterName=maglevtest\n\
             SlurmctldHost={host}(127.0.0.1)\n\
             SlurmctldPort={ctld}\n\
             SlurmdPort={slurmd}\n\
             AuthType=auth/munge\n\
             AuthInfo=socket={socket}\n\
             CredType=cred/munge\n\
             SlurmUser=root\n\
             SlurmdUser=root\n\
             StateSaveLocation={d}/state\n\
             SlurmdSpoolDir={d}/spool\n\
             SlurmctldPidFile={d}/slurmctld.pid\n\
             SlurmdPidFile={d}/slurmd.pid\n\
             SlurmctldLogFile={d}/slurmctld.log\n\
             SlurmdLogFile={d}/slurmd.log\n\
             ProctrackType=proctrack/linuxproc\n\
             TaskPlugin=task/none\n\
             JobAcctGatherType=jobacct_gather/none\n\
             AccountingStorageType=accounting_storage/none\n\
             JobCompType=jobcomp/none\n\
             SelectType=select/cons_tres\n\
             SelectTypeParameters=CR_CPU\n\
             MpiDefault=none\n\
             ReturnToService=2\n\
             NodeName=maglevci NodeHostname={host} NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN\n\
             PartitionName=ci Nodes=maglevci Default=YES MaxTime=INFINITE State=UP\n",
            ctld = free_port(),
            slurmd = free_port(),
            socket = socket.display(),
            d = d.display(),
        );
        std::fs::write(&slurm.conf, conf).unwrap();
        let conf = slurm.conf.clone();
        slurm.spawn(
            "slurmctld",
            Command::new("slurmctld").arg("-D").arg("-f").arg(&conf),
        );
        slurm.spawn(
            "slurmd",
            Command::new("slurmd")
                .arg("-D")
                .arg("-f")
                .arg(&conf)
                .args(["-N", "maglevci"]),
        );
        let mut sinfo = slurm.cmd("sinfo");
        sinfo.args(["-h", "-n", "maglevci", "-o", "%T"]);
        slurm.wait_for("the node to be idle", || {
            String::from_utf8_lossy(&run(&mut sinfo).stdout).trim() == "idle"
        });
        slurm
    }

    /// Starts a daemon in the foreground, its output in the cluster folder.
    fn spawn(&mut self, name: &'static str, cmd: &mut Command) {
        let log = std::fs::File::create(self.dir.path().join(format!("{name}.out"))).unwrap();
        let child = cmd
            .env("SLURM_CONF", &self.conf)
            .stdin(Stdio::null())
            .stdout(log.try_clone().unwrap())
            .stderr(log)
            .spawn()
            .unwrap_or_else(|e| panic!("{name} does not start: {e}"));
        self.daemons.push((name, child));
    }

    /// A Slurm (or maglev) command talking to this cluster.
    fn cmd(&self, program: impl AsRef<std::ffi::OsStr>) -> Command {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", &self.conf);
        c
    }

    /// The daemons' logs, for a failure message.
    fn logs(&self) -> String {
        [
            "munged.out",
            "slurmctld.out",
            "slurmd.out",
            "slurmctld.log",
            "slurmd.log",
        ]
        .iter()
        .map(|f| {
            let t = std::fs::read_to_string(self.dir.path().join(f)).unwrap_or_default();
            let tail: Vec<&str> = t.lines().rev().take(15).collect();
            format!(
                "--- {f}\n{}\n",
                tail.into_iter().rev().collect::<Vec<_>>().join("\n")
            )
        })
        .collect()
    }

    fn wait_for(&mut self, what: &str, mut ready: impl FnMut() -> bool) {
        let start = Instant::now();
        while !ready() {
            let dead = self.daemons.iter_mut().find_map(|(name, child)| {
                let status = child.try_wait().ok().flatten()?;
                Some(format!("{name} exited ({status})"))
            });
            if let Some(dead) = dead {
                panic!("{dead} while waiting for {what}\n{}", self.logs());
            }
            assert!(
                start.elapsed() < Duration::from_secs(60),
                "timed out waiting for {what}\n{}",
                self.logs()
            );
            std::thread::sleep(Duration::from_millis(200));
        }
    }
}

impl Drop for Slurm {
    fn drop(&mut self) {
        // cancel what is left in this cluster's queue, then stop our daemons, newest first
        if let Ok(o) = self.cmd("squeue").args(["-h", "-o", "%A"]).output() {
            let ids: Vec<String> = String::from_utf8_lossy(&o.stdout)
                .split_whitespace()
                .map(str::to_string)
                .collect();
            if !ids.is_empty() {
                let _ = self.cmd("scancel").args(&ids).status();
                std::thread::sleep(Duration::from_secs(2));
            }
        }
        for (_, child) in self.daemons.iter_mut().rev() {
            let _ = Command::new("kill")
                .args(["-TERM", &child.id().to_string()])
                .status();
            let start = Instant::now();
            while !matches!(child.try_wait(), Ok(Some(_))) {
                if start.elapsed() > Duration::from_secs(10) {
                    let _ = child.kill();
                    let _ = child.wait();
                    break;
                }
                std::thread::sleep(Duration::from_millis(100));
            }
        }
    }
}

fn submit_args<'a>(out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec![
        "cluster",
        "submit",
        "small.toml",
        "--realizations",
        "12",
        "--tasks",
        "4",
        "--seed",
        "5",
        "--out",
        out,
    ];
    a.extend_from_slice(extra);
    a
}

/// Every file of `reference` (tables, state and plots) is byte-identical in `other`.
fn assert_same_files(reference: &Path, other: &Path) {
    let mut n = 0;
    for entry in std::fs::read_dir(reference).unwrap() {
        let name = entry.unwrap().file_name();
        let a = std::fs::read(reference.join(&name)).unwrap();
        let b = std::fs::read(other.join(&name))
            .unwrap_or_else(|e| panic!("{}: {e}", other.join(&name).display()));
        assert!(
            a == b,
            "{} differs from the single run",
            other.join(&name).display()
        );
        n += 1;
    }
    assert!(n >= 6, "only {n} files in {}", reference.display());
}

/// Nothing left in the cluster's queue (the merge job has ended).
fn queue_is_empty(slurm: &Slurm) -> bool {
    let o = run(slurm.cmd("squeue").args(["-h", "-o", "%A"]));
    o.status.success() && o.stdout.iter().all(u8::is_ascii_whitespace)
}

/// Every file name of `reference` exists in `other` (the merge writes its plots after the state).
fn all_written(reference: &Path, other: &Path) -> bool {
    std::fs::read_dir(reference)
        .unwrap()
        .all(|e| other.join(e.unwrap().file_name()).is_file())
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &to.join(e.file_name()));
        } else {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}

/// `maglev cluster status DIR`, printed.
fn status(slurm: &Slurm, dir: &Path, job: &str) -> String {
    let o = run(slurm
        .cmd(env!("CARGO_BIN_EXE_maglev"))
        .current_dir(dir)
        .args(["cluster", "status", job]));
    assert!(o.status.success(), "status: {}", text(&o));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Polls the status of `job` until `done` holds for it.
fn wait_status(
    slurm: &Slurm,
    dir: &Path,
    job: &str,
    what: &str,
    done: impl Fn(&str) -> bool,
) -> String {
    let start = Instant::now();
    loop {
        let s = status(slurm, dir, job);
        if done(&s) {
            return s;
        }
        if start.elapsed() > JOB_TIMEOUT {
            let logs: String = std::fs::read_dir(dir.join(job).join("slurm/logs"))
                .map(|d| {
                    d.filter_map(|e| e.ok())
                        .map(|e| {
                            format!(
                                "--- {:?}\n{}",
                                e.file_name(),
                                std::fs::read_to_string(e.path()).unwrap_or_default()
                            )
                        })
                        .collect()
                })
                .unwrap_or_default();
            panic!(
                "timed out waiting for {what}; status:\n{s}\njob logs:\n{logs}\n{}",
                slurm.logs()
            );
        }
        std::thread::sleep(Duration::from_secs(1));
    }
}

/// The array job id printed by submit or resume.
fn array_job_id(printed: &str) -> String {
    printed
        .lines()
        .find_map(|l| l.strip_prefix("submitted array job "))
        .and_then(|l| l.split_whitespace().next())
        .unwrap_or_else(|| panic!("no array job id in\n{printed}"))
        .to_string()
}

/// Done-means of issue 13, against a live Slurm: N = 12 over K = 4 tasks merges byte-identical
/// to one `maglev run`; a cancelled task is reported failed, resumed and the result is again
/// identical; a part with a damaged or missing state.parquet is refused by merge, naming it;
/// a submission Slurm refuses exits 2 with Slurm's reason.
#[test]
fn a_slurm_job_array_merges_exactly_reports_failures_and_resumes() {
    let slurm = Slurm::start();
    let work = tempfile::tempdir().unwrap();
    let dir = work.path();
    small_scenario(dir, "");
    let o = run(maglev_command(dir).args([
        "--threads",
        "2",
        "run",
        "small.toml",
        "--realizations",
        "12",
        "--seed",
        "5",
        "--out",
        "whole",
    ]));
    assert!(o.status.success(), "{}", text(&o));

    // 1. the whole job array, then its merge
    let o = run(slurm
        .cmd(env!("CARGO_BIN_EXE_maglev"))
        .current_dir(dir)
        .args(submit_args("job1", &[])));
    assert!(o.status.success(), "submit: {}", text(&o));
    let printed = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(printed.contains("submitted merge job"), "{printed}");
    let s = wait_status(&slurm, dir, "job1", "job1 to be merged", |s| {
        s.contains("merged:")
            && all_written(&dir.join("whole"), &dir.join("job1/result"))
            && queue_is_empty(&slurm)
    });
    assert!(
        s.contains("parts: 4 done, 0 running, 0 pending, 0 failed")
            && s.contains("passages: 12 of 12"),
        "{s}"
    );
    assert_same_files(&dir.join("whole"), &dir.join("job1/result"));

    // 2. one task cancelled before it finishes (it waits for a core: 2 cores, 4 tasks)
    let o = run(slurm
        .cmd(env!("CARGO_BIN_EXE_maglev"))
        .current_dir(dir)
        .args(submit_args("job2", &[])));
    assert!(o.status.success(), "submit: {}", text(&o));
    let id = array_job_id(&String::from_utf8_lossy(&o.stdout));
    let o = run(slurm.cmd("scancel").arg(format!("{id}_3")));
    assert!(o.status.success(), "scancel: {}", text(&o));
    let s = wait_status(&slurm, dir, "job2", "the other tasks of job2", |s| {
        s.contains("0 running, 0 pending")
    });
    assert!(
        s.contains("parts: 3 done, 0 running, 0 pending, 1 failed")
            && s.contains("part-00003 [9..12) failed")
            && s.contains("passages: 9 of 12")
            && !s.contains("merged:"),
        "{s}"
    );
    // a killed run's leftovers in the part folder do not make it done
    let killed = dir.join("job2/parts/part-00003");
    std::fs::create_dir_all(&killed).unwrap();
    std::fs::copy(
        dir.join("job2/parts/part-00002/maxima.parquet"),
        killed.join("maxima.parquet"),
    )
    .unwrap();
    assert!(status(&slurm, dir, "job2").contains("part-00003 [9..12) failed"));
    let o = run(slurm
        .cmd(env!("CARGO_BIN_EXE_maglev"))
        .current_dir(dir)
        .args(["cluster", "resume", "job2"]));
    assert!(o.status.success(), "resume: {}", text(&o));
    let printed = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        printed.contains("(tasks 3: 1 parts, 3 realisations)"),
        "{printed}"
    );
    wait_status(&slurm, dir, "job2", "job2 to be merged after resume", |s| {
        s.contains("merged:")
            && all_written(&dir.join("whole"), &dir.join("job2/result"))
            && queue_is_empty(&slurm)
    });
    assert_same_files(&dir.join("whole"), &dir.join("job2/result"));
    let o = run(slurm
        .cmd(env!("CARGO_BIN_EXE_maglev"))
        .current_dir(dir)
        .args(["cluster", "resume", "job2"]));
    assert!(
        o.status.success() && text(&o).contains("nothing to resume"),
        "{}",
        text(&o)
    );

    // 3. a damaged or missing state.parquet in a part: merge refuses, naming the part
    for (part, damage) in [("part-00001", "truncate"), ("part-00002", "remove")] {
        let broken = dir.join(format!("broken-{damage}"));
        copy_dir(&dir.join("job2/parts"), &broken);
        let state = broken.join(part).join("state.parquet");
        match damage {
            "truncate" => {
                let bytes = std::fs::read(&state).unwrap();
                std::fs::write(&state, &bytes[..bytes.len() / 2]).unwrap();
            }
            _ => std::fs::remove_file(&state).unwrap(),
        }
        let o = run(maglev_command(dir).args([
            "merge",
            &format!("broken-{damage}"),
            "--out",
            "refused",
        ]));
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(part) && err.contains("state.parquet") && err.contains("incomplete"),
            "{err}"
        );
        assert!(!dir.join("refused/state.parquet").exists());
    }
    // a missing part is a gap, named
    let gap = dir.join("gap");
    copy_dir(&dir.join("job2/parts"), &gap);
    std::fs::remove_dir_all(gap.join("part-00002")).unwrap();
    let o = run(maglev_command(dir).args([
        "merge",
        "gap",
        "--realization-range",
        "0..12",
        "--out",
        "refused",
    ]));
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("6..9 in no part"), "{}", text(&o));

    // 4. a submission Slurm refuses: exit 2 with its reason
    let o = run(slurm
        .cmd(env!("CARGO_BIN_EXE_maglev"))
        .current_dir(dir)
        .args(submit_args("job3", &["--partition", "nosuch"])));
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("sbatch") && err.contains("refused") && err.contains("partition"),
        "{err}"
    );
}

/// Without Slurm's commands, an existing folder, or a split that cannot work: exit 2 with the
/// reason, before anything is written; `--dry-run` writes readable scripts and submits nothing.
#[test]
fn submit_refuses_what_cannot_work_and_a_dry_run_only_writes() {
    let work = tempfile::tempdir().unwrap();
    let dir = work.path();
    small_scenario(dir, "");
    let o = run(maglev_command(dir)
        .env("PATH", "/nonexistent")
        .args(submit_args("job", &[])));
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("sbatch") && text(&o).contains("not found on PATH"),
        "{}",
        text(&o)
    );
    assert!(!dir.join("job").exists());

    let o = run(maglev_command(dir).args([
        "cluster",
        "submit",
        "small.toml",
        "--realizations",
        "3",
        "--tasks",
        "4",
        "--out",
        "job",
    ]));
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--tasks"), "{}", text(&o));

    let o = run(maglev_command(dir)
        .env("PATH", "/nonexistent")
        .args(submit_args("job", &["--dry-run", "--time", "00:10:00"])));
    assert!(o.status.success(), "{}", text(&o));
    let script = std::fs::read_to_string(dir.join("job/slurm/array.sbatch")).unwrap();
    assert!(
        script.contains("#SBATCH --array=0-3") && script.contains("#SBATCH --time=00:10:00"),
        "{script}"
    );
    assert!(
        std::fs::read_to_string(dir.join("job/slurm/merge.sbatch"))
            .unwrap()
            .contains("merge")
    );
    let record = std::fs::read_to_string(dir.join("job/job.toml")).unwrap();
    assert!(
        record.contains("seed = 5") && record.contains("scenario_sha256"),
        "{record}"
    );
    let o = run(maglev_command(dir)
        .env("PATH", "/nonexistent")
        .args(["cluster", "status", "job"]));
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains("part-00000 [0..3) not submitted"),
        "{}",
        text(&o)
    );

    let o = run(maglev_command(dir).args(submit_args("job", &["--dry-run"])));
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("exists; pass --force"), "{}", text(&o));
    let o = run(maglev_command(dir).args(submit_args("job", &["--dry-run", "--force"])));
    assert!(o.status.success(), "{}", text(&o));
}
