//! Runs the Python interoperability checks (pyarrow reads every output; `maglev psd` equals
//! scipy.signal.welch to 1e-10; SSI-cov poles equal an independent numpy implementation to 1e-8).
//! Runs in the pinned Python environment of `tests/common/python.rs` (created on first use).

mod common;

use std::process::Command;

#[test]
fn python_reads_outputs_and_psd_matches_scipy() {
    let python = common::python::python();
    for script in [
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/interop/check_outputs.py"
        ),
        concat!(env!("CARGO_MANIFEST_DIR"), "/tests/interop/check_ssi.py"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let out = Command::new(&python)
            .args([
                script,
                env!("CARGO_BIN_EXE_maglev"),
                dir.path().to_str().unwrap(),
            ])
            .env_remove("MAGLEV_SPECTRA_DIR")
            .output()
            .expect("the venv's python runs");
        let text = common::python::printed(&out);
        assert!(out.status.success(), "interop checks failed:\n{text}");
        assert!(text.contains("all checks passed"), "{script}: {text}");
    }
}
