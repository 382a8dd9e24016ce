//! End-to-end tests of `maglev stability` and `maglev curve-response` (paper 003 model).

use std::path::Path;
use std::process::{Command, Output};

fn maglev(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_maglev"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

fn scenario(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name)
        .to_string_lossy()
        .into_owned()
}

const BASE: &str = "name = \"bad\"\nmode = \"coil\"\n[control.lateral]\nkp_v_m = 5000.0\n[control.vertical]\nkp_v_m = 18000.0\n";

/// Each bad input: exit code 2 and a message naming the file and the key.
#[test]
fn bad_scenarios_exit_with_code_2_and_name_the_key() {
    let dir = tempfile::tempdir().unwrap();
    for (extra, key) in [
        ("[vehicle]\nmass_kg = 0.0\n", "vehicle.mass_kg"),
        ("[magnet]\nnominal_gap_mm = -1.0\n", "magnet.nominal_gap_mm"),
        (
            "[sweep]\nparameter = \"speed\"\nvalues = [1.0]\n",
            "sweep.parameter",
        ),
        (
            "[scan]\nv_max_km_h = 100.0\ndv_km_h = 200.0\n",
            "scan.dv_km_h",
        ),
    ] {
        let path = dir.path().join("bad.toml");
        std::fs::write(&path, format!("{BASE}{extra}")).unwrap();
        let out = maglev(&["stability", path.to_str().unwrap()], dir.path());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains("bad.toml") && err.contains(key), "{err}");
    }
}

#[test]
fn stability_and_curve_response_write_their_tables() {
    let dir = tempfile::tempdir().unwrap();
    let out = maglev(
        &[
            "stability",
            &scenario("curved_vertical_crest_coil.toml"),
            "--out",
            "o",
        ],
        dir.path(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("hopf stable->unstable 89.238"), "{text}");
    for f in ["eigenvalues.parquet", "critical_speeds.parquet"] {
        assert!(dir.path().join("o").join(f).exists());
    }
    let out = maglev(
        &[
            "curve-response",
            &scenario("curved_vertical_sag_quasi_static.toml"),
            "--speed-km-h",
            "200",
            "--paths",
            "50",
            "--seed",
            "9",
            "--out",
            "o2",
        ],
        dir.path(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // an output folder holds one command's set (a folder is replaced as a whole)
    for f in ["covariance.parquet", "psd.parquet", "target_psd.parquet"] {
        assert!(dir.path().join("o2").join(f).exists());
    }
    // A speed where the vertical crest loses its equilibrium is reported, not a crash.
    let out = maglev(
        &[
            "curve-response",
            &scenario("curved_vertical_crest_coil.toml"),
            "--speed-km-h",
            "600",
            "--paths",
            "4",
        ],
        dir.path(),
    );
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("skipped"));
}

#[test]
fn bad_curve_response_flags_exit_with_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let sag = scenario("curved_vertical_sag_quasi_static.toml");
    for (args, what) in [
        (vec!["--speed-km-h", "-5"], "--speed-km-h"),
        (vec!["--speed-km-h", "100", "--paths", "1"], "--paths"),
    ] {
        let mut all = vec!["curve-response", sag.as_str()];
        all.extend(args);
        let out = maglev(&all, dir.path());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains(what), "{err}");
    }
}
