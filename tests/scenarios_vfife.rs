//! Every bundled VFIFE scenario (a `[guideway]` section) through every command that accepts it:
//! `modes`, `simulate` (smooth, and over a random guideway), `run` with a few passages,
//! `sweep` over two speeds, `pem` with a few lines (a clear refusal for moving forces, which do
//! not feel the irregularity), `rare` beyond the run's design value of its first channel, and
//! `frequency --compare`. A validation scenario without an `[irregularity]` section gets one
//! for `simulate` and `run`, so that every vehicle type passes through the Monte Carlo job
//! (issue 11, defect 6). Scenarios are discovered from `scenarios/`, so a new one is covered.

mod common;

use std::path::{Path, PathBuf};

use arrow_array::Array;
use arrow_array::cast::AsArray;
use arrow_array::types::Float64Type;
use common::{bundled_scenarios, maglev_in_root, package_root, parquet_reader, read_table};

/// A short irregularity band for scenarios that have none (a rough, short-wave guideway would
/// only slow the test down).
const IRREGULARITY: &str = "\n[irregularity]\nspectrum = \"german_low_vertical\"\n\
                            lambda_min_m = 4.0\nlambda_max_m = 20.0\n";

fn bundled() -> Vec<PathBuf> {
    let files = bundled_scenarios();
    assert!(
        files.len() >= 4,
        "bundled scenarios missing from {}",
        package_root().join("scenarios").display()
    );
    files
}

/// `maglev --threads 2` with `args` (absolute paths) in the package root: whether it succeeded,
/// and what it printed (standard output, then standard error).
fn maglev(args: &[&str]) -> (bool, String) {
    let out = maglev_in_root(&[&["--threads", "2"], args].concat());
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    (out.status.success(), text)
}

fn ok(args: &[&str]) -> String {
    let (success, text) = maglev(args);
    assert!(success, "maglev {} failed:\n{text}", args.join(" "));
    text
}

/// The first row of a run's `summary.parquet`: channel, barrier and a level three standard
/// deviations of the extreme beyond the signed design value, on the barrier's side.
fn beyond_design_value(summary: &Path) -> (String, String, f64) {
    let batch = read_table(summary);
    let text = |n: &str| {
        batch
            .column_by_name(n)
            .unwrap()
            .as_string::<i32>()
            .value(0)
            .to_string()
    };
    let design = batch
        .column_by_name("design_value")
        .unwrap()
        .as_primitive::<Float64Type>();
    let spread = batch
        .column_by_name("std_extreme")
        .unwrap()
        .as_primitive::<Float64Type>()
        .value(0);
    assert!(!design.is_null(0), "{}: design value", summary.display());
    let side = if text("barrier") == "lower" {
        -1.0
    } else {
        1.0
    };
    let level = design.value(0) + side * 3.0 * spread;
    (text("channel"), text("barrier"), level)
}

/// The lowest speed of a scenario's `speeds_km_h`, as written.
fn lowest_speed(text: &str) -> String {
    let line = text
        .lines()
        .find(|l| l.trim_start().starts_with("speeds_km_h"))
        .expect("speeds_km_h");
    let list = line.split('[').nth(1).unwrap().split(']').next().unwrap();
    let mut v: Vec<f64> = list.split(',').map(|s| s.trim().parse().unwrap()).collect();
    v.sort_by(f64::total_cmp);
    v[0].to_string()
}

#[test]
fn every_vfife_scenario_runs_through_every_command() {
    let work = tempfile::tempdir().unwrap();
    let mut covered = 0;
    for path in bundled() {
        let text = std::fs::read_to_string(&path).unwrap();
        if !text.lines().any(|l| l.trim() == "[guideway]") {
            // the curved-track scenarios have their own matrix test
            assert!(
                text.lines().any(|l| l.trim() == "[scan]"),
                "{} is neither a VFIFE ([guideway]) nor a curved-track ([scan]) scenario",
                path.display()
            );
            continue;
        }
        covered += 1;
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        let dir = work.path().join(&name);
        std::fs::create_dir_all(&dir).unwrap();
        let random = if text.lines().any(|l| l.trim() == "[irregularity]") {
            path.clone()
        } else {
            let p = dir.join("with_irregularity.toml");
            std::fs::write(&p, format!("{text}{IRREGULARITY}")).unwrap();
            p
        };
        let (s, r) = (path.to_str().unwrap(), random.to_str().unwrap());
        let d = |sub: &str| dir.join(sub).to_str().unwrap().to_string();
        let v = lowest_speed(&text);
        ok(&["modes", s, "--out", &d("modes.parquet")]);
        ok(&[
            "simulate",
            s,
            "--speed-km-h",
            &v,
            "--smooth",
            "--out",
            &d("smooth"),
        ]);
        ok(&[
            "simulate",
            r,
            "--speed-km-h",
            &v,
            "--irregularity-seed",
            "5",
            "--realization",
            "1",
            "--out",
            &d("random"),
        ]);
        let printed = ok(&[
            "run",
            r,
            "--realizations",
            "2",
            "--seed",
            "5",
            "--out",
            &d("run"),
        ]);
        for table in ["psd", "maxima", "exceedance", "summary", "comfort", "state"] {
            let f = dir.join("run").join(format!("{table}.parquet"));
            assert!(
                f.is_file(),
                "{name}: run wrote no {table}.parquet\n{printed}"
            );
        }
        for plot in ["psd", "maxima", "exceedance"] {
            let f = dir.join("run").join(format!("{plot}.png"));
            assert!(f.is_file(), "{name}: run drew no {plot}.png");
        }
        let speed: f64 = v.parse().unwrap();
        ok(&[
            "sweep",
            s,
            "--speeds",
            &format!("{speed}:{}:5", speed + 5.0),
            "--smooth",
            "--out",
            &d("sweep"),
        ]);
        assert!(dir.join("sweep/sweep.parquet").is_file(), "{name}: sweep");
        let pem = [
            "pem",
            r,
            "--speed-km-h",
            &v,
            "--lines",
            "6",
            "--out",
            &d("pem"),
        ];
        if text.contains("type = \"moving_force\"") {
            let (success, said) = maglev(&pem);
            assert!(!success && said.contains("vehicle.type"), "{name}: {said}");
        } else {
            ok(&pem);
            for f in ["sigma", "evolutionary_psd", "exceedance"] {
                let f = dir.join("pem").join(format!("{f}.parquet"));
                assert!(f.is_file(), "{name}: pem wrote no {}", f.display());
                // the speed a reader sees is the one asked for (60, not 60.00000000000001)
                let said = &parquet_reader(&f).schema().metadata()["speed_km_h"].clone();
                assert_eq!(
                    said.parse::<f64>().unwrap(),
                    v.parse::<f64>().unwrap(),
                    "{name}"
                );
            }
        }
        // a design-level event beyond the run's design value
        let (channel, barrier, level) = beyond_design_value(&dir.join("run/summary.parquet"));
        let rare = [
            "rare",
            r,
            "--speed-km-h",
            &v,
            "--channel",
            &channel,
            "--barrier",
            &barrier,
            "--threshold",
            &format!("{level}"),
            "--samples-per-level",
            "20",
            "--seed",
            "2",
            "--out",
            &d("rare"),
        ];
        if text.contains("type = \"moving_force\"") {
            // the guideway under moving forces is deterministic: refused, the irregularity unread
            let (success, said) = maglev(&rare);
            assert!(!success && said.contains("vehicle.type"), "{name}: {said}");
        } else {
            ok(&rare);
            assert!(dir.join("rare/rare.parquet").is_file(), "{name}: rare");
        }
        // the model's frequencies beside a measured record (a clean 7 Hz free decay)
        let record = dir.join("decay.csv");
        let mut csv = String::from("t_s,accel\n");
        for k in 0..2000 {
            let t = k as f64 / 200.0;
            let w = 2.0 * std::f64::consts::PI * 7.0;
            csv += &format!("{t},{}\n", (-0.02 * w * t).exp() * (w * t).cos());
        }
        std::fs::write(&record, csv).unwrap();
        let compared = ok(&[
            "frequency",
            record.to_str().unwrap(),
            "--columns",
            "accel",
            "--time-column",
            "t_s",
            "--method",
            "decay",
            "--compare",
            s,
        ]);
        assert!(compared.contains("model_bare"), "{name}: {compared}");
    }
    assert!(covered >= 4, "only {covered} VFIFE scenarios found");
}
