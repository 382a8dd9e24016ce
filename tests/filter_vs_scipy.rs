//! The zero-phase Butterworth low-pass equals scipy.signal (butter/sosfilt_zi/sosfilt/sosfiltfilt)
//! to 1e-10 on records of odd and even length, orders 2, 3 and 4 and several cut-offs and sample
//! rates (tests/interop/check_filter.py). Fails, not skips, when Python, numpy or scipy is missing.

mod common;

use std::path::Path;
use std::process::Command;

use maglev_stochastic::analysis::filter::{ButterworthLowpass, Padding, ZeroPhase};
use serde_json::json;

/// Runs `script args` in the pinned Python environment (tests/common/python.rs) and returns its
/// stdout and stderr; panics, naming the cause, if it fails.
fn run_python(script: &Path, args: &[&Path]) -> String {
    let out = Command::new(common::python::python())
        .arg(script)
        .args(args)
        .output()
        .expect("the venv's python runs");
    let text = common::python::printed(&out);
    assert!(out.status.success(), "filter differs from scipy:\n{text}");
    text
}

/// A record with offset, drift, two tones and broadband noise (xorshift64*), so that the padding
/// and the edge values matter.
fn record(n: usize, fs: f64, seed: u64) -> Vec<f64> {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    (0..n)
        .map(|i| {
            s ^= s >> 12;
            s ^= s << 25;
            s ^= s >> 27;
            let u = (s.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64;
            let t = i as f64 / fs;
            0.7 - 0.2 * t
                + (2.0 * std::f64::consts::PI * 4.3 * t).sin()
                + 0.5 * (2.0 * std::f64::consts::PI * 0.37 * fs * t + 1.0).sin()
                + (u - 0.5)
        })
        .collect()
}

#[test]
fn filter_matches_scipy_butter_sosfilt_sosfiltfilt() {
    let cases = [
        (4, 30.0, 1000.0, 2048),
        (4, 30.0, 981.354_268, 1001),
        (2, 30.0, 1000.0, 1001),
        (2, 45.0, 100.0, 256),
        (4, 10.7, 500.0, 4097),
        (3, 64.0, 1000.0, 777),
        (4, 400.0, 1000.0, 300),
    ];
    let dir = tempfile::tempdir().unwrap();
    let json_cases: Vec<_> = cases
        .iter()
        .enumerate()
        .map(|(k, &(order, fc, fs, n))| {
            let x = record(n, fs, k as u64 + 1);
            let filter = ButterworthLowpass::design(order, fc, fs).unwrap();
            let mut forward = x.clone();
            let mut rest = vec![[0.0; 2]; filter.sos().len()];
            filter.filter_in_place(&mut forward, &mut rest);
            let mut scipy_pad = x.clone();
            ZeroPhase::new(filter.clone(), Padding::Scipy)
                .apply(&mut scipy_pad)
                .unwrap();
            let mut default = ZeroPhase::new(filter.clone(), Padding::default());
            let padlen = default.pad_len();
            assert!(padlen >= filter.scipy_default_padlen());
            let mut default_pad = x.clone();
            default.apply(&mut default_pad).unwrap();
            json!({
                "order": order, "cutoff_hz": fc, "fs_hz": fs, "x": x,
                "sos": filter.sos(), "zi": filter.steady_state(), "forward": forward,
                "zero_phase_scipy_pad": scipy_pad, "zero_phase_default_pad": default_pad,
                "padlen_default": padlen,
            })
        })
        .collect();
    let path = dir.path().join("cases.json");
    std::fs::write(&path, serde_json::to_string(&json_cases).unwrap()).unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/interop/check_filter.py");
    let text = run_python(&script, &[&path]);
    println!("{text}");
    assert!(text.contains("all filter checks passed"), "{text}");
    assert_eq!(text.matches(": ok").count(), cases.len(), "{text}");
}
