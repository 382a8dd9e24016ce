//! End-to-end tests of `maglev rare`: outputs, thread-count independence and bad input.

mod common;

use common::{maglev, parquet_reader, read_table, scenario_path};

/// The bundled sprung mass on one span with a limit, as an argument.
fn scenario() -> String {
    scenario_path("rare-sprung-mass-1span.toml")
}

fn rare<'a>(scen: &'a str, out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec![
        "rare",
        scen,
        "--speed-km-h",
        "100",
        "--samples-per-level",
        "40",
        "--seed",
        "3",
        "--out",
        out,
    ];
    a.extend_from_slice(extra);
    a
}

/// A small run on the scenario's limit writes the level table, its plot and the design point's
/// profile, spectrum and passage, every file with valid metadata; one and two threads give the
/// same bytes.
#[test]
fn rare_writes_levels_and_the_design_point_for_any_thread_count() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    let scen = scenario();
    let scen = scen.as_str();
    let one = maglev(
        &[&["--threads", "1"][..], &rare(scen, "one", &[])].concat(),
        dir,
    );
    assert!(
        one.status.success(),
        "{}",
        String::from_utf8_lossy(&one.stderr)
    );
    let text = String::from_utf8_lossy(&one.stdout);
    assert!(text.contains("target 0: P(mass_accel_m_s2 abs"), "{text}");
    for f in [
        "rare.parquet",
        "rare.png",
        "rare.svg",
        "design_point_0_profile.parquet",
        "design_point_0_spectrum.parquet",
        "design_point_0_spectrum.png",
        "design_point_0_timeseries.parquet",
    ] {
        assert!(dir.join("one").join(f).is_file(), "{f} missing");
    }
    for f in ["rare", "design_point_0_profile", "design_point_0_spectrum"] {
        let b = parquet_reader(&dir.join("one").join(format!("{f}.parquet")));
        maglev_stochastic::output::validate_metadata(b.schema()).unwrap();
        let key = if f == "rare" { "p0" } else { "target_channel" };
        assert!(b.schema().metadata().contains_key(key), "{f}: {key}");
    }
    let two = maglev(
        &[&["--threads", "2"][..], &rare(scen, "two", &[])].concat(),
        dir,
    );
    assert!(two.status.success());
    assert_eq!(
        std::fs::read(dir.join("one/rare.parquet")).unwrap(),
        std::fs::read(dir.join("two/rare.parquet")).unwrap()
    );
}

/// Bad input exits with 2 and names what is wrong.
#[test]
fn bad_input_names_the_flag() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    let scen = scenario();
    let scen = scen.as_str();
    let target = |c: &'static str, b: &'static str, x: &'static str| {
        vec!["--channel", c, "--barrier", b, "--threshold", x]
    };
    for (extra, needle) in [
        (target("mass_accel_m_s2", "abs", "1e-9"), "nominal passage"),
        (target("no_such_channel", "upper", "1"), "--channel"),
        (vec!["--p0", "0.7"], "--p0"),
        (vec!["--p0", "0"], "--p0"),
        (vec!["--channel", "mass_disp_m"], "--barrier"),
        (vec!["--samples-per-level", "45"], "--samples-per-level"),
    ] {
        let o = maglev(&rare(scen, "bad", &extra), dir);
        assert_eq!(o.status.code(), Some(2), "{extra:?}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains(needle), "{extra:?}: {e}");
    }
}

fn f64_at(b: &arrow_array::RecordBatch, column: &str, row: usize) -> f64 {
    use arrow_array::cast::AsArray;
    b.column_by_name(column)
        .unwrap()
        .as_primitive::<arrow_array::types::Float64Type>()
        .value(row)
}

fn i64_at(b: &arrow_array::RecordBatch, column: &str, row: usize) -> i64 {
    use arrow_array::cast::AsArray;
    b.column_by_name(column)
        .unwrap()
        .as_primitive::<arrow_array::types::Int64Type>()
        .value(row)
}

/// The sprung mass on the VFIFE span (linear) at a level with p ≈ 1e-2: `maglev rare` (N = 500)
/// agrees with the crude Monte Carlo of `maglev run` over 3000 passages (another seed) at the
/// same limit, both read from the files users read: the difference is within 3 standard
/// deviations of the two estimates combined (subset CoV·p and the binomial σ), and run's 95 %
/// Wilson interval overlaps the subset-simulation interval. Both take the same statistic (the
/// 30 Hz low-passed body acceleration over the window after the lead-in taper).
#[test]
fn rare_agrees_with_the_crude_monte_carlo_of_maglev_run() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    let text = std::fs::read_to_string(scenario()).unwrap();
    let text = text.replace("threshold = 0.5", "threshold = 0.42");
    assert!(
        text.contains("threshold = 0.42"),
        "the scenario's limit moved"
    );
    let scen = dir.join("sprung.toml");
    std::fs::write(&scen, text).unwrap();
    let scen = scen.to_str().unwrap();
    let run = maglev(
        &[
            "run",
            scen,
            "--realizations",
            "3000",
            "--seed",
            "1001",
            "--out",
            "run",
        ],
        dir,
    );
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let ex = read_table(&dir.join("run/exceedance.parquet"));
    let row = (0..ex.num_rows())
        .find(|&i| {
            use arrow_array::Array;
            ex.column_by_name("level_sigma").unwrap().is_null(i)
        })
        .expect("the limit row");
    assert_eq!(f64_at(&ex, "threshold", row), 0.42);
    let (k, m) = (i64_at(&ex, "k_exceed", row), i64_at(&ex, "n_runs", row));
    assert_eq!(m, 3000);
    let p_mc = f64_at(&ex, "p_mc", row);
    assert!(
        p_mc > 3e-3 && p_mc < 3e-2,
        "p = {p_mc}: not the p ≈ 1e-2 regime"
    );
    let (w_lo, w_hi) = (
        f64_at(&ex, "wilson_low", row),
        f64_at(&ex, "wilson_high", row),
    );

    let rare = maglev(
        &[
            "rare",
            scen,
            "--speed-km-h",
            "100",
            "--samples-per-level",
            "500",
            "--seed",
            "7",
            "--out",
            "rare",
        ],
        dir,
    );
    assert!(
        rare.status.success(),
        "{}",
        String::from_utf8_lossy(&rare.stderr)
    );
    let r = read_table(&dir.join("rare/rare.parquet"));
    let last = r.num_rows() - 1;
    use arrow_array::cast::AsArray;
    assert!(
        r.column_by_name("is_final")
            .unwrap()
            .as_boolean()
            .value(last)
    );
    let (p, cov) = (f64_at(&r, "cumulative_p", last), f64_at(&r, "cov", last));
    let (lo, hi) = (f64_at(&r, "p_low", last), f64_at(&r, "p_high", last));
    let sd = ((cov * p).powi(2) + p_mc * (1.0 - p_mc) / m as f64).sqrt();
    eprintln!(
        "subset {p:.4e} (CoV {cov:.3}, [{lo:.3e}, {hi:.3e}]) vs run {p_mc:.4e} ({k}/{m}, Wilson [{w_lo:.3e}, {w_hi:.3e}])"
    );
    assert!((p - p_mc).abs() <= 3.0 * sd, "subset {p} vs run {p_mc}");
    assert!(w_lo <= hi && lo <= w_hi, "intervals do not overlap");
    assert!(
        i64_at(&r, "passages_spent", last) < m,
        "subset simulation spent more than crude MC"
    );
}
