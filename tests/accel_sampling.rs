//! The recorded deck accelerations are anti-aliased (src/coupled/antialias.rs): a passage
//! recorded every 1 ms, low-passed by scipy at the deck cut-off, is the same passage recorded
//! every 0.1 ms (the same Δt) at every tenth sample, to 2e-3 of the peak
//! (tests/interop/check_accel_sampling.py). Point samples of the per-step accelerations were
//! 4.4 % off. Fails, not skips, when Python, numpy or scipy is missing.

mod common;

use std::process::Command;

use common::{maglev_in_root, scenario_path};

#[test]
fn deck_accelerations_of_a_1_ms_record_equal_the_0_1_ms_record_low_passed() {
    let dir = tempfile::tempdir().unwrap();
    let shipped = std::fs::read_to_string(scenario_path("lowspeed-tongji-5span.toml")).unwrap();
    let two_spans = shipped.replace("spans = 5\n", "spans = 2\n");
    assert!(two_spans.contains("spans = 2\n") && two_spans.contains("output_interval_s = 0.001\n"));
    let mut records = Vec::new();
    for (name, interval) in [("coarse", "0.001"), ("fine", "0.0001")] {
        let text = two_spans.replace(
            "output_interval_s = 0.001\n",
            &format!("output_interval_s = {interval}\n"),
        );
        let path = dir.path().join(format!("{name}.toml"));
        std::fs::write(&path, text).unwrap();
        let out = dir.path().join(name);
        let run = maglev_in_root(&[
            "simulate",
            path.to_str().unwrap(),
            "--speed-km-h",
            "80",
            "--irregularity-seed",
            "1",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(run.status.success(), "{}", common::stderr(&run));
        let head = String::from_utf8_lossy(&run.stdout)
            .lines()
            .next()
            .unwrap()
            .to_string();
        assert!(
            head.contains("Δt = 5.0000e-5 s"),
            "both records at one Δt: {head}"
        );
        records.push(out.join("timeseries.parquet"));
    }
    // the analysis window starts where the 160 m lead-in taper (2 λ_max) has been passed
    let t_from = (160.0 / (80.0 / 3.6)).to_string();
    let script = common::package_root().join("tests/interop/check_accel_sampling.py");
    let out = Command::new(common::python::python())
        .arg(script)
        .args(&records)
        .args(["3.15e10", "4600", "24", &t_from])
        .output()
        .expect("the venv's python runs");
    let text = common::python::printed(&out);
    eprintln!("{text}");
    assert!(out.status.success(), "{text}");
    assert_eq!(
        text.matches("_mid_accel_m_s2: cut-off 64.23 Hz").count(),
        2,
        "{text}"
    );
}
