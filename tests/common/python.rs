//! A Python interpreter with the pinned cross-check packages, for any integration test.
//!
//! [`python`] creates a virtual environment `py-venv` in Cargo's target folder on first use
//! (`python3 -m venv`, then `pip install -r tests/interop/requirements.txt`) and reuses it while the
//! requirements file is unchanged (a stamp file holds the requirements it was built from).
//! Concurrent test processes are serialised by an exclusive lock on `py-venv.lock`. Failures
//! (no `python3`, no `venv` module, pip cannot reach the package index) panic with a message
//! saying what to do; nothing is skipped.

use std::fs::{self, File};
use std::path::{Path, PathBuf};
use std::process::Command;

const REQUIREMENTS: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/interop/requirements.txt"
);

/// The target folder (the parent of `CARGO_TARGET_TMPDIR`, which Cargo sets for integration tests).
fn target_dir() -> PathBuf {
    let tmp = Path::new(env!("CARGO_TARGET_TMPDIR"));
    tmp.parent().unwrap_or(tmp).to_path_buf()
}

/// Runs `cmd`, panicking with its output and `advice` when it fails.
fn run(mut cmd: Command, advice: &str) {
    let shown = format!("{cmd:?}");
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot start {shown}: {e}\n{advice}"));
    assert!(
        out.status.success(),
        "{shown} failed ({}):\n{}{}\n{advice}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The venv's interpreter, with numpy, scipy and pyarrow at the pinned versions.
pub fn python() -> PathBuf {
    let target = target_dir();
    fs::create_dir_all(&target).expect("target folder is writable");
    let venv = target.join("py-venv");
    let interpreter = venv.join("bin").join("python");
    let stamp = venv.join("maglev-requirements.txt");
    let wanted = fs::read_to_string(REQUIREMENTS).expect("tests/interop/requirements.txt");
    let lock = File::create(target.join("py-venv.lock")).expect("lock file is writable");
    lock.lock().expect("lock the Python environment");
    if interpreter.exists() && fs::read_to_string(&stamp).is_ok_and(|s| s == wanted) {
        return interpreter;
    }
    if venv.exists() {
        fs::remove_dir_all(&venv).expect("remove the outdated Python environment");
    }
    let mut create = Command::new("python3");
    create.args(["-m", "venv"]).arg(&venv);
    run(
        create,
        "the Python cross-checks need python3 with its venv module (Debian: apt-get install python3-venv)",
    );
    let mut install = Command::new(&interpreter);
    install
        .args([
            "-m",
            "pip",
            "install",
            "--quiet",
            "--disable-pip-version-check",
            "--timeout",
            "60",
            "-r",
            REQUIREMENTS,
        ])
        .env_remove("PYTHONPATH");
    run(
        install,
        "pip could not install the pinned packages of tests/interop/requirements.txt: is the \
         Python package index reachable (or PIP_INDEX_URL set to a mirror)?",
    );
    fs::write(&stamp, &wanted).expect("write the environment stamp");
    interpreter
}

/// What a finished script printed: its stdout, then its stderr.
pub fn printed(out: &std::process::Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}
