//! A guideway so rough that most passages, or all of them, end early at a speed: `maglev run`
//! still writes a complete run (p_failed = 1 where nothing completed), read back here with the
//! parquet crate's own reader, and runs over parts merge into the same bytes.

use std::collections::BTreeMap;
use std::path::Path;

use arrow_array::RecordBatch;
use arrow_array::cast::AsArray;
use arrow_array::types::Int64Type;

mod common;

use common::{RUN_TABLES, maglev, numbers, read_table, scenario_path, strings};

/// The bundled scenario on 2 spans with a rough FRA class-1 spectrum down to 0.5 m waves, at
/// 60 km/h (every passage completes), 100 km/h (one of the first eight) and 160 km/h (none).
fn rough_scenario(dir: &Path) {
    rough_scenario_with(dir, "rough.toml", |l| l.to_string());
}

/// [`rough_scenario`] with every line passed through `edit` as well.
fn rough_scenario_with(dir: &Path, name: &str, edit: impl Fn(&str) -> String) {
    let text = std::fs::read_to_string(scenario_path("lowspeed-tongji-5span.toml")).unwrap();
    let mut out = String::new();
    for line in text.lines() {
        let line = match line {
            l if l.starts_with("spans = ") => "spans = 2".to_string(),
            l if l.starts_with("speeds_km_h = ") => "speeds_km_h = [60.0, 100.0, 160.0]".into(),
            l if l.starts_with("spectrum = ") => {
                "spectrum = \"fra_class1_vertical\"\nallow_extrapolation = true".into()
            }
            l if l.starts_with("lambda_min_m = ") => "lambda_min_m = 0.5".into(),
            l if l.starts_with("placeholder_for = ") => continue,
            l => edit(l),
        };
        out += &line;
        out.push('\n');
    }
    std::fs::write(dir.join(name), out).unwrap();
}

fn ints(b: &RecordBatch, name: &str) -> Vec<i64> {
    let a = b.column_by_name(name).unwrap().as_primitive::<Int64Type>();
    (0..a.len()).map(|i| a.value(i)).collect()
}

#[test]
fn a_speed_where_every_passage_fails_gives_p_failed_1_and_merges_exactly() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    rough_scenario(dir);
    let run = |args: &[&str]| {
        let o = maglev(args, dir);
        assert!(
            o.status.success(),
            "maglev {args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        String::from_utf8(o.stdout).unwrap()
    };
    let report = run(&["run", "rough.toml", "--realizations", "8", "--out", "whole"]);
    assert!(
        report.contains("at 160 km/h 8 of 8 passages ended early")
            && report.contains("none completed"),
        "{report}"
    );

    let summary = read_table(&dir.join("whole/summary.parquet"));
    let speed = numbers(&summary, "speed_km_h");
    let (n_ok, n_failed) = (ints(&summary, "n_ok"), ints(&summary, "n_failed"));
    let (p, p_low, p_high) = (
        numbers(&summary, "p_failed"),
        numbers(&summary, "p_failed_low"),
        numbers(&summary, "p_failed_high"),
    );
    let (mean, std, design) = (
        numbers(&summary, "mean_extreme"),
        numbers(&summary, "std_extreme"),
        numbers(&summary, "design_value"),
    );
    let method = strings(&summary, "design_method");
    let mut per_speed: BTreeMap<i64, i64> = BTreeMap::new();
    for i in 0..summary.num_rows() {
        let v = speed[i].unwrap();
        per_speed.insert(v as i64, n_ok[i]);
        assert_eq!(n_ok[i] + n_failed[i], 8);
        let fraction = n_failed[i] as f64 / 8.0;
        assert_eq!(p[i], Some(fraction));
        match n_ok[i] {
            0 => {
                // Clopper–Pearson at 95 % for 8 of 8: [(α/2)^(1/8), 1]
                assert!((p_low[i].unwrap() - 0.025f64.powf(1.0 / 8.0)).abs() < 1e-12);
                assert_eq!(p_high[i], Some(1.0));
                assert_eq!((mean[i], std[i], design[i]), (None, None, None));
                assert_eq!(method[i], "none");
            }
            1 => {
                assert!(mean[i].is_some() && design[i].is_some());
                assert_eq!(std[i], None, "one passage has no sample deviation");
            }
            _ => assert!(mean[i].is_some() && std[i].is_some() && design[i].is_some()),
        }
    }
    assert_eq!(
        per_speed,
        BTreeMap::from([(60, 8), (100, 1), (160, 0)]),
        "the scenario no longer covers all three pilot cases (two, one and no complete passage)"
    );

    // every passage at 160 km/h is listed as failed, with no extremes
    let maxima = read_table(&dir.join("whole/maxima.parquet"));
    let (mv, status, max) = (
        numbers(&maxima, "speed_km_h"),
        strings(&maxima, "status"),
        numbers(&maxima, "max"),
    );
    let at_160: Vec<usize> = (0..maxima.num_rows())
        .filter(|&i| mv[i] == Some(160.0))
        .collect();
    assert!(!at_160.is_empty());
    for i in at_160 {
        assert!(
            status[i] == "contact" || status[i] == "diverged",
            "{}",
            status[i]
        );
        assert_eq!(max[i], None);
    }
    // PSDs and exceedance exist for the speeds with complete passages only
    for f in ["psd.parquet", "exceedance.parquet"] {
        let speeds: Vec<Option<f64>> =
            numbers(&read_table(&dir.join("whole").join(f)), "speed_km_h");
        assert!(
            speeds.contains(&Some(60.0)) && speeds.contains(&Some(100.0)),
            "{f}"
        );
        assert!(!speeds.contains(&Some(160.0)), "{f}");
    }

    // the same realisations in two parts merge into the same bytes
    run(&["run", "rough.toml", "--realizations", "3", "--out", "a"]);
    run(&[
        "run",
        "rough.toml",
        "--realizations",
        "5",
        "--first-realization",
        "3",
        "--out",
        "b",
    ]);
    run(&["merge", "a", "b", "--out", "m"]);
    for f in RUN_TABLES {
        let x = std::fs::read(dir.join("whole").join(f)).unwrap();
        let y = std::fs::read(dir.join("m").join(f)).unwrap();
        assert!(x == y, "{f}: the merged parts differ from the single run");
    }
}

#[test]
fn a_guideway_that_fails_even_the_nominal_passage_is_refused_naming_the_speed() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    // a guideway 150 times softer: the car's own weight brings the magnets onto the rail
    rough_scenario_with(dir, "soft.toml", |l| {
        if l.starts_with("ei_n_m2 = ") {
            "ei_n_m2 = 2.0e8".into()
        } else {
            l.to_string()
        }
    });
    let o = maglev(
        &["run", "soft.toml", "--realizations", "4", "--out", "o"],
        dir,
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("soft.toml")
            && err.contains("simulation.speeds_km_h: = 60:")
            && err.contains("the nominal one without irregularity ends early"),
        "{err}"
    );
    assert!(!dir.join("o").exists(), "nothing is written");
}
