//! Runs the Python interoperability checks (pyarrow reads every output; `maglev psd` equals
//! scipy.signal.welch to 1e-10; SSI-cov poles equal an independent numpy implementation to 1e-8).
//! Needs `pip install pyarrow scipy numpy` (done by `.ci/run`).

use std::process::Command;

#[test]
fn python_reads_outputs_and_psd_matches_scipy() {
    for script in [
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/interop/check_outputs.py"
        ),
        concat!(env!("CARGO_MANIFEST_DIR"), "/tests/interop/check_ssi.py"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let out = Command::new("python3")
            .args([
                script,
                env!("CARGO_BIN_EXE_maglev"),
                dir.path().to_str().unwrap(),
            ])
            .env_remove("MAGLEV_SPECTRA_DIR")
            .output()
            .expect("python3 is installed");
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            out.status.success(),
            "interop checks failed (missing packages? pip install pyarrow scipy numpy):\n{text}"
        );
        assert!(text.contains("all checks passed"), "{script}: {text}");
    }
}
