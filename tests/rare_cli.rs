//! End-to-end tests of `maglev rare`: outputs, thread-count independence and bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn maglev(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_maglev"))
        .args(args)
        .current_dir(dir)
        .env_remove("MAGLEV_SPECTRA_DIR")
        .output()
        .expect("the binary runs")
}

fn scenario() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/rare-sprung-mass-1span.toml")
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
    let scen = scen.to_str().unwrap();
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
        let file = std::fs::File::open(dir.join("one").join(format!("{f}.parquet"))).unwrap();
        let b =
            parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(file).unwrap();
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
    let scen = scen.to_str().unwrap();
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
