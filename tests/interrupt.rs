//! Interrupting a command (issue 12): SIGINT or SIGTERM during `maglev run --force` over an
//! existing result leaves that result byte for byte as it was and no staging folder or temporary
//! file behind; SIGINT during `maglev irregularity` leaves no temporary file and no output.

mod common;

use common::small_scenario;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const MAGLEV: &str = env!("CARGO_BIN_EXE_maglev");

/// Every file below `dir` with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(snapshot(&p));
        } else {
            out.insert(p.clone(), std::fs::read(&p).unwrap());
        }
    }
    out
}

/// Names in `dir` that are temporaries or staging folders of this tool (leading dot).
fn leftovers(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect()
}

/// Sends `signal` to `child` once `ready` holds (failing if it does not within 20 s), then
/// waits for it to end.
fn interrupt(mut child: Child, signal: &str, ready: impl Fn() -> bool) -> std::process::ExitStatus {
    let start = Instant::now();
    while !ready() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the command ended before it could be interrupted"
        );
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "not ready to interrupt within 20 s"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(300));
    let sent = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(sent.success());
    let start = Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s;
        }
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "no exit 30 s after {signal}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn interrupted_run_leaves_the_previous_result_intact() {
    for signal in ["-INT", "-TERM"] {
        let d = tempfile::tempdir().unwrap();
        let dir = d.path();
        let scen = small_scenario(dir, "");
        let out = dir.join("r");
        let first = Command::new(MAGLEV)
            .args(["run", scen.to_str().unwrap(), "--realizations", "2"])
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(
            first.status.success(),
            "{}",
            String::from_utf8_lossy(&first.stderr)
        );
        let before = snapshot(&out);
        assert!(before.len() >= 6, "{before:?}");
        let child = Command::new(MAGLEV)
            .args(["--threads", "2", "run", scen.to_str().unwrap()])
            .args(["--realizations", "5000", "--seed", "9", "--force"])
            .arg("--out")
            .arg(&out)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        // interrupt while the passages run (the staging folder appears only at the end, so wait
        // a little: the run of 5000 passages takes minutes)
        let t0 = Instant::now();
        let status = interrupt(child, signal, || t0.elapsed() > Duration::from_secs(1));
        assert!(!status.success(), "{signal}: the run was not interrupted");
        assert_eq!(
            snapshot(&out),
            before,
            "{signal}: the previous result changed"
        );
        assert!(
            leftovers(dir).is_empty(),
            "{signal}: left {:?}",
            leftovers(dir)
        );
    }
}

#[test]
fn interrupted_irregularity_leaves_no_temporary_file() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    let child = Command::new(MAGLEV)
        .args(["irregularity", "--spectrum", "german_low_vertical"])
        .args(["--length-m", "2e6", "--dx-m", "0.05"])
        .args(["--wavelength-min-m", "1", "--wavelength-max-m", "80"])
        .args(["--realizations", "40", "--out", "p.parquet"])
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // wait until the temporary file is being written, then interrupt
    let status = interrupt(child, "-INT", || !leftovers(dir).is_empty());
    assert!(!status.success(), "the command was not interrupted");
    assert!(leftovers(dir).is_empty(), "left {:?}", leftovers(dir));
    assert!(!dir.join("p.parquet").exists(), "a half output appeared");
}
