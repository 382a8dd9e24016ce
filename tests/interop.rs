//! Runs the Python interoperability checks (pyarrow reads every output; `maglev psd` equals
//! scipy.signal.welch to 1e-10) in the pinned environment of `tests/common/python.rs`.

mod common;

use std::process::Command;

#[test]
fn python_reads_outputs_and_psd_matches_scipy() {
    let dir = tempfile::tempdir().unwrap();
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/interop/check_outputs.py"
    );
    let out = Command::new(common::python::python())
        .args([
            script,
            env!("CARGO_BIN_EXE_maglev"),
            dir.path().to_str().unwrap(),
        ])
        .env_remove("MAGLEV_SPECTRA_DIR")
        .output()
        .expect("the venv's python runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "interop checks failed:\n{text}");
    assert!(text.contains("all checks passed"), "{text}");
}
