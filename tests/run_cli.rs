//! End-to-end tests of `maglev run` and `maglev merge`: a small Monte Carlo run (reproducible
//! across threads), exact merges, passages ending in contact, analysis limits and refused input.

mod common;

use common::{RUN_TABLES, maglev, read_table, small_run, small_scenario, stderr, strings, tmp};

/// A small Monte Carlo run (coarse mesh, one speed, 3 passages): every output exists and is
/// byte-identical with 1 and 2 threads.
#[test]
fn small_monte_carlo_run_is_reproducible_across_threads() {
    let (_d, dir) = tmp();
    small_scenario(&dir, "");
    let printed = small_run(&dir, "1", 0, 3, "a");
    assert!(
        printed.contains("car_accel_m_s2") && printed.contains("\n    80 "),
        "{printed}"
    );
    small_run(&dir, "2", 0, 3, "b");
    for f in RUN_TABLES
        .iter()
        .chain(&["psd.png", "exceedance.png", "maxima.png", "comfort.png"])
    {
        let a = std::fs::read(dir.join("a").join(f)).unwrap();
        let b = std::fs::read(dir.join("b").join(f)).unwrap();
        assert_eq!(a, b, "{f} differs between 1 and 2 threads");
    }
}

/// Done-means of issue 5: merge(run of 0..3, run of 3..5) is byte-identical to the run of 0..5,
/// whatever the order of the inputs; overlapping ranges, other seeds and non-run folders are
/// refused with exit code 2, naming the file and the reason.
#[test]
fn merged_runs_equal_the_run_over_the_union() {
    let (_d, dir) = tmp();
    small_scenario(&dir, "");
    small_run(&dir, "2", 0, 5, "whole");
    small_run(&dir, "2", 0, 3, "first");
    small_run(&dir, "1", 3, 2, "second");
    for (out, inputs) in [("m1", ["first", "second"]), ("m2", ["second", "first"])] {
        let o = maglev(&["merge", inputs[0], inputs[1], "--out", out], &dir);
        assert!(o.status.success(), "{}", stderr(&o));
        for f in RUN_TABLES {
            let a = std::fs::read(dir.join("whole").join(f)).unwrap();
            let b = std::fs::read(dir.join(out).join(f)).unwrap();
            assert!(a == b, "{out}/{f} differs from the single run");
        }
    }
    let o = maglev(&["merge", "whole", "second", "--out", "bad"], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("disjoint"), "{}", stderr(&o));
    let o = maglev(
        &[
            "run",
            "small.toml",
            "--realizations",
            "2",
            "--first-realization",
            "7",
            "--seed",
            "6",
            "--out",
            "other-seed",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = maglev(&["merge", "first", "other-seed", "--out", "bad"], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("other-seed") && stderr(&o).contains("seed"),
        "{}",
        stderr(&o)
    );
    let o = maglev(&["merge", "first", "nowhere", "--out", "bad"], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("nowhere"), "{}", stderr(&o));
    assert!(!dir.join("bad").join("psd.parquet").exists());
}

/// A rough guideway (ISO 8608 class B, 2–20 m) at 100 km/h: some passages end in magnet contact.
/// They are recorded (status, message with magnet and time), counted in the failure probability
/// and in every exceedance count, never dropped, and runs with failures still merge exactly.
#[test]
fn passages_ending_in_contact_are_recorded_counted_and_merged() {
    let (_d, dir) = tmp();
    small_scenario(&dir, "");
    let text = std::fs::read_to_string(dir.join("small.toml")).unwrap();
    let rough = text
        .replace(
            "spectrum = \"german_low_vertical\"",
            "spectrum = \"iso8608_b\"",
        )
        .replace("lambda_min_m = 4.0", "lambda_min_m = 2.0")
        .replace("speeds_km_h = [80.0]", "speeds_km_h = [100.0]")
        .lines()
        .filter(|l| !l.starts_with("placeholder_for"))
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(dir.join("small.toml"), rough).unwrap();
    small_run(&dir, "2", 0, 8, "whole");
    small_run(&dir, "2", 0, 4, "a");
    small_run(&dir, "1", 4, 4, "b");
    let o = maglev(&["merge", "a", "b", "--out", "m"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in RUN_TABLES {
        let x = std::fs::read(dir.join("whole").join(f)).unwrap();
        let y = std::fs::read(dir.join("m").join(f)).unwrap();
        assert!(x == y, "{f}: merge differs from the single run");
    }
    use arrow_array::cast::AsArray;
    let batch = |f: &str| read_table(&dir.join("whole").join(f));
    let maxima = batch("maxima.parquet");
    let text_col = |b: &arrow_array::RecordBatch, n: &str| -> Vec<String> {
        let c = b.column_by_name(n).unwrap().as_string::<i32>();
        (0..b.num_rows()).map(|i| c.value(i).to_string()).collect()
    };
    let (status, detail, channel) = (
        text_col(&maxima, "status"),
        text_col(&maxima, "status_detail"),
        text_col(&maxima, "channel"),
    );
    let failed: Vec<usize> = (0..status.len())
        .filter(|&i| status[i] == "contact" && channel[i] == "magnet1_gap_dev_m")
        .collect();
    assert!(
        !failed.is_empty() && failed.len() < 8,
        "the set-up should make some, not all, passages fail: {status:?}"
    );
    let magnet = maxima
        .column_by_name("contact_magnet")
        .unwrap()
        .as_primitive::<arrow_array::types::Int64Type>();
    let t_contact = maxima
        .column_by_name("contact_t_s")
        .unwrap()
        .as_primitive::<arrow_array::types::Float64Type>();
    for &i in &failed {
        let m = magnet.value(i);
        assert!((1..=20).contains(&m) && t_contact.value(i) > 0.0, "row {i}");
        assert!(
            detail[i].contains(&format!("magnet {m} ")) && detail[i].contains("t = "),
            "{}",
            detail[i]
        );
    }
    use arrow_array::Array;
    assert!((0..status.len()).all(|i| (status[i] == "ok") == magnet.is_null(i)));
    let summary = batch("summary.parquet");
    let f64_col = |b: &arrow_array::RecordBatch, n: &str, i: usize| {
        b.column_by_name(n)
            .unwrap()
            .as_primitive::<arrow_array::types::Float64Type>()
            .value(i)
    };
    let k = failed.len() as f64;
    assert_eq!(f64_col(&summary, "p_failed", 0), k / 8.0);
    assert!(f64_col(&summary, "p_failed_low", 0) < k / 8.0);
    assert!(f64_col(&summary, "p_failed_high", 0) > k / 8.0);
    let exceedance = batch("exceedance.parquet");
    let kx = exceedance
        .column_by_name("k_exceed")
        .unwrap()
        .as_primitive::<arrow_array::types::Int64Type>();
    let n_runs = exceedance
        .column_by_name("n_runs")
        .unwrap()
        .as_primitive::<arrow_array::types::Int64Type>();
    for i in 0..exceedance.num_rows() {
        assert_eq!(n_runs.value(i), 8, "failed passages are runs too");
        assert!(
            kx.value(i) >= failed.len() as i64,
            "a failure exceeds every level"
        );
    }
}

/// The run state is not a picture, and realisation indices beyond 2^63 are refused: exit 2 with
/// the file or flag named.
#[test]
fn plot_of_a_run_state_and_huge_first_realization_are_refused() {
    let (_d, dir) = tmp();
    small_scenario(&dir, "");
    small_run(&dir, "2", 0, 2, "r");
    let o = maglev(&["plot", "r/state.parquet", "--out", "s.png"], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("state.parquet") && stderr(&o).contains("maglev merge"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.join("s.png").exists());
    let o = maglev(
        &[
            "run",
            "small.toml",
            "--first-realization",
            "9223372036854775807",
            "--out",
            "never",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--first-realization") && stderr(&o).contains("2^63"),
        "{}",
        stderr(&o)
    );
}

/// Scenario limits become exceedance rows (barrier, exact counted crossings); a channel that does
/// not exist, a bad barrier and an out-of-range probability are exit code 2 naming the key.
#[test]
fn analysis_section_limits_and_bad_channels() {
    let (_d, dir) = tmp();
    small_scenario(
        &dir,
        r#"
[analysis]
channels = ["car_accel_m_s2"]
levels_sigma = [1.0, 2.0]
design_p_exceed = 0.1

[[analysis.limits]]
channel = "magnet1_gap_dev_m"
barrier = "abs"
threshold = 1.0e-5
"#,
    );
    small_run(&dir, "2", 0, 3, "lim");
    let batch = read_table(&dir.join("lim/exceedance.parquet"));
    use arrow_array::Array;
    use arrow_array::cast::AsArray;
    let channels = strings(&batch, "channel");
    let barriers = strings(&batch, "barrier");
    // 2 σ-levels for each of the two channels, then the limit
    assert_eq!(channels.len(), 5, "{channels:?}");
    let f = |n: &str| {
        batch
            .column_by_name(n)
            .unwrap()
            .as_primitive::<arrow_array::types::Float64Type>()
            .clone()
    };
    // the σ-levels of the gap channel are on its abs barrier too: the limit row has no level_sigma
    let k = (0..channels.len())
        .position(|i| {
            channels[i] == "magnet1_gap_dev_m"
                && barriers[i] == "abs"
                && f("level_sigma").is_null(i)
        })
        .expect("limit row");
    assert_eq!(f("threshold").value(k), 1.0e-5);
    assert!(f("level_sigma").is_null(k));
    // a 10 µm gap band is left many times per passage by a response of tens of µm
    assert!(f("upcrossing_rate_counted_hz").value(k) > 1.0);
    assert_eq!(f("p_mc").value(k), 1.0);
    for (extra, key) in [
        (
            "[analysis]\nchannels = [\"car_acel_m_s2\"]\n",
            "analysis.channels",
        ),
        (
            "[[analysis.limits]]\nchannel = \"gap\"\nbarrier = \"abs\"\nthreshold = 1.0\n",
            "analysis.limits[0].channel",
        ),
        (
            "[[analysis.limits]]\nchannel = \"car_disp_m\"\nbarrier = \"up\"\nthreshold = 1.0\n",
            "barrier",
        ),
        (
            "[analysis]\ndesign_p_exceed = 1.5\n",
            "analysis.design_p_exceed",
        ),
    ] {
        small_scenario(&dir, extra);
        let o = maglev(&["run", "small.toml", "--out", "never"], &dir);
        assert_eq!(o.status.code(), Some(2), "{extra}");
        let e = stderr(&o);
        assert!(e.contains("small.toml") && e.contains(key), "{extra}: {e}");
    }
    assert!(!dir.join("never").join("psd.parquet").exists());
}

#[test]
fn run_refuses_one_passage_and_a_scenario_without_irregularity() {
    let (_d, dir) = tmp();
    let o = maglev(&["run", "--realizations", "1", "--out", "r"], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--realizations") && stderr(&o).contains("at least 2"),
        "{}",
        stderr(&o)
    );
    let smooth = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/validation-moving-force-1span.toml"
    );
    let o = maglev(&["run", smooth, "--realizations", "2", "--out", "r2"], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("validation-moving-force-1span.toml")
            && stderr(&o).contains("irregularity"),
        "{}",
        stderr(&o)
    );
}
