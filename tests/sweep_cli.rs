//! End-to-end checks of `maglev sweep`: the same bytes for 1 and 2 threads (smooth and with
//! realisations), the plots, and bad input with exit code 2.

mod common;

use common::{maglev_in_root, numbers, read_table, scenario_path};

#[test]
fn sweep_is_identical_for_any_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario_path("validation-moving-force-1span.toml");
    let run = |threads: &str, sub: &str, extra: &[&str]| {
        let out_dir = dir.path().join(sub);
        let out = out_dir.display().to_string();
        let mut args = vec!["--threads", threads, "sweep", &s, "--speeds", "300:700:100"];
        args.extend(extra);
        args.extend(["--out", &out]);
        let o = maglev_in_root(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(String::from_utf8_lossy(&o.stdout).contains("resonance"));
        for f in ["sweep.png", "sweep.svg"] {
            assert!(out_dir.join(f).metadata().unwrap().len() > 1000, "{f}");
        }
        std::fs::read(out_dir.join("sweep.parquet")).unwrap()
    };
    assert_eq!(run("1", "a", &["--smooth"]), run("2", "b", &[]));

    // a few realisations per speed on a rough 1-span car scenario
    let rough = std::fs::read_to_string(scenario_path("lowspeed-tongji-5span.toml"))
        .unwrap()
        .replace("spans = 5", "spans = 1")
        .replace("lambda_max_m = 80.0", "lambda_max_m = 10.0")
        .replace("free_vibration_s = 1.0", "free_vibration_s = 0.1");
    let rough_path = dir.path().join("rough.toml");
    std::fs::write(&rough_path, rough).unwrap();
    let r = rough_path.display().to_string();
    let run_rough = |threads: &str, sub: &str| {
        let out = dir.path().join(sub).display().to_string();
        let args = [
            "--threads",
            threads,
            "sweep",
            &r,
            "--speeds",
            "80:100:20",
            "--realizations",
            "2",
            "--seed",
            "5",
            "--out",
            &out,
        ];
        let o = maglev_in_root(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read(dir.path().join(sub).join("sweep.parquet")).unwrap()
    };
    assert_eq!(run_rough("1", "c"), run_rough("2", "d"));
}

/// The speeds a user reads in `sweep.parquet` are the grid as written (242 km/h, not
/// 241.99999999999997: km/h → m/s → km/h does not round-trip), like every other table's.
#[test]
fn sweep_speeds_are_the_grid_as_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s");
    let s = scenario_path("validation-moving-force-1span.toml");
    let o = maglev_in_root(&[
        "sweep",
        &s,
        "--speeds",
        "20:500:37",
        "--smooth",
        "--out",
        &out.display().to_string(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let batch = read_table(&out.join("sweep.parquet"));
    let mut speeds: Vec<f64> = numbers(&batch, "speed_km_h")
        .into_iter()
        .flatten()
        .collect();
    speeds.dedup();
    let grid: Vec<f64> = (0..13).map(|k| 20.0 + 37.0 * k as f64).collect();
    assert_eq!(speeds, grid);
    for (kmh, ms) in numbers(&batch, "speed_km_h")
        .iter()
        .zip(numbers(&batch, "speed_m_s"))
    {
        assert!((kmh.unwrap() / 3.6 - ms.unwrap()).abs() < 1e-12);
    }
}

#[test]
fn bad_sweeps_exit_with_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().display().to_string();
    let s = scenario_path("validation-moving-force-1span.toml");
    for (args, needle) in [
        (
            vec!["sweep", &s, "--speeds", "500:100:1", "--out", &out],
            "--speeds",
        ),
        (
            vec!["sweep", &s, "--speeds", "100:500", "--out", &out],
            "--speeds",
        ),
        (
            vec![
                "sweep",
                &s,
                "--speeds",
                "100:200:50",
                "--realizations",
                "2",
                "--out",
                &out,
            ],
            "irregularity",
        ),
    ] {
        let o = maglev_in_root(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains(needle), "missing '{needle}' in {err}");
    }
}
