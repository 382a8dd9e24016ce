//! End-to-end tests of `maglev stability` and `maglev curve-response` (paper 003 model).

mod common;

use common::{maglev, scenario_path};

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
        // an unknown key is named with its section, as in guideway scenarios
        ("[track]\nbank_degrees = 3.0\n", "track.bank_degrees"),
    ] {
        let path = dir.path().join("bad.toml");
        std::fs::write(&path, format!("{BASE}{extra}")).unwrap();
        let out = maglev(&["stability", path.to_str().unwrap()], dir.path());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains("bad.toml") && err.contains(key), "{err}");
    }
}

/// A scenario of the other kind is named as such, with the commands that take it.
#[test]
fn a_scenario_of_the_other_kind_is_named_with_its_commands() {
    let dir = tempfile::tempdir().unwrap();
    let curved = scenario_path("curved_vertical_crest_coil.toml");
    let vfife = scenario_path("tongji-3span-coarse.toml");
    for (args, is, give) in [
        (
            vec!["run", curved.as_str(), "--realizations", "2", "--out", "o"],
            "is a curved-track scenario",
            "`maglev stability` or `maglev curve-response`",
        ),
        (
            vec![
                "simulate",
                curved.as_str(),
                "--speed-km-h",
                "60",
                "--smooth",
            ],
            "is a curved-track scenario",
            "`maglev stability` or `maglev curve-response`",
        ),
        (
            vec!["stability", vfife.as_str()],
            "is a VFIFE guideway scenario",
            "`maglev modes`",
        ),
        (
            vec!["curve-response", vfife.as_str(), "--speed-km-h", "60"],
            "is a VFIFE guideway scenario",
            "`maglev modes`",
        ),
    ] {
        let out = maglev(&args, dir.path());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(is) && err.contains(give), "{args:?}: {err}");
        assert!(!dir.path().join("o").exists());
    }
}

#[test]
fn stability_and_curve_response_write_their_tables() {
    let dir = tempfile::tempdir().unwrap();
    let out = maglev(
        &[
            "stability",
            &scenario_path("curved_vertical_crest_coil.toml"),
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
    let sag = scenario_path("curved_vertical_sag_quasi_static.toml");
    let response = |extra: &[&str]| {
        let args = [
            "curve-response",
            sag.as_str(),
            "--speed-km-h",
            "200",
            "--paths",
            "50",
            "--seed",
            "9",
            "--out",
            "o2",
        ];
        maglev(&[&args[..], extra].concat(), dir.path())
    };
    let out = response(&[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // an output folder holds one command's set (a folder is replaced as a whole)
    let set = [
        "covariance.parquet",
        "psd.parquet",
        "target_psd.parquet",
        "exceedance.parquet",
    ];
    let first: Vec<Vec<u8>> = set
        .iter()
        .map(|f| std::fs::read(dir.path().join("o2").join(f)).unwrap())
        .collect();
    // the same command again: refused without --force, and with it the same set replaces the
    // folder (it once refused its own exceedance.parquet as a foreign file)
    // the same command again: refused without --force; with it the same set replaces the folder
    // (it once refused its own exceedance.parquet as a foreign file)
    assert_eq!(response(&[]).status.code(), Some(2));
    let out = response(&["--force"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for (f, bytes) in set.iter().zip(&first) {
        assert!(
            &std::fs::read(dir.path().join("o2").join(f)).unwrap() == bytes,
            "{f} differs after --force"
        );
    }
    let out = maglev(
        &[
            "stability",
            &scenario_path("curved_vertical_crest_coil.toml"),
            "--out",
            "o",
            "--force",
        ],
        dir.path(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // A speed where the vertical crest loses its equilibrium is reported, not a crash.
    let out = maglev(
        &[
            "curve-response",
            &scenario_path("curved_vertical_crest_coil.toml"),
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
    let sag = scenario_path("curved_vertical_sag_quasi_static.toml");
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

/// Defect 7 (issue 11), end to end: `curve-response` writes `exceedance.parquet`; where Monte
/// Carlo has hits (0.05 ≤ p_mc ≤ 0.95) on the Gaussian (additive-noise) vertical axis, the
/// Vanmarcke estimate from the exact stationary moments agrees with it within a factor 2, and
/// the non-stationary columns repeat the stationary ones (the response is stationary).
#[test]
fn curve_response_exceedance_agrees_with_vanmarcke_where_monte_carlo_has_hits() {
    use maglev_stochastic::output::table::Table;
    let dir = tempfile::tempdir().unwrap();
    let out = maglev(
        &[
            "curve-response",
            &scenario_path("curved_lateral_bank_quasi_static.toml"),
            "--speed-km-h",
            "250",
            "--paths",
            "400",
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
    let t = Table::read(&dir.path().join("o").join("exceedance.parquet")).unwrap();
    assert!(t.meta("notes").unwrap().contains("nonstationary"));
    let channel = t.utf8("channel").unwrap();
    let p_mc = t.f64("p_mc").unwrap();
    let vm = t.f64("p_vanmarcke_stationary").unwrap();
    let vm_ns = t.f64("p_vanmarcke_nonstationary").unwrap();
    let po = t.f64("p_poisson_stationary").unwrap();
    let po_ns = t.f64("p_poisson_nonstationary").unwrap();
    let mut compared = 0;
    for i in 0..channel.len() {
        assert_eq!(vm[i].to_bits(), vm_ns[i].to_bits());
        assert_eq!(po[i].to_bits(), po_ns[i].to_bits());
        if channel[i] == "vertical.gap_dev_m" && (0.05..=0.95).contains(&p_mc[i]) {
            let ratio = vm[i] / p_mc[i];
            assert!(
                (0.5..=2.0).contains(&ratio),
                "row {i}: Vanmarcke {} vs Monte Carlo {}",
                vm[i],
                p_mc[i]
            );
            compared += 1;
        }
    }
    assert!(
        compared >= 3,
        "only {compared} levels with Monte Carlo hits"
    );
}

/// `maglev plot` draws every curved table by its kind, and refuses an unsupported image format
/// (exit 2, naming the flag and the supported extensions) before writing anything.
#[test]
fn curved_tables_plot_by_kind_and_unsupported_formats_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| {
        let out = maglev(args, dir.path());
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    run(&[
        "stability",
        &scenario_path("curved_vertical_crest_coil.toml"),
        "--out",
        "s",
    ]);
    run(&[
        "curve-response",
        &scenario_path("curved_lateral_bank_quasi_static.toml"),
        "--speed-km-h",
        "250",
        "--paths",
        "40",
        "--out",
        "c",
    ]);
    for f in [
        "s/eigenvalues",
        "s/critical_speeds",
        "c/covariance",
        "c/psd",
        "c/target_psd",
        "c/exceedance",
    ] {
        run(&["plot", &format!("{f}.parquet")]);
        let png = std::fs::read(dir.path().join(format!("{f}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{f}");
    }
    for ext in ["pdf", "jpg"] {
        let target = format!("x.{ext}");
        let out = maglev(&["plot", "c/psd.parquet", "--out", &target], dir.path());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(
            err.contains("--out") && err.contains(".png") && err.contains(".svg"),
            "{err}"
        );
        assert!(!dir.path().join(&target).exists());
    }
}

/// `maglev scenario keys` lists every key of each kind with its unit and default, from the
/// tables the loaders use for their error hints; a bad kind exits 2.
#[test]
fn scenario_keys_lists_both_kinds() {
    let dir = tempfile::tempdir().unwrap();
    let out = maglev(&["scenario", "keys", "curved-track"], dir.path());
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.starts_with("# Keys of a curved-track scenario"),
        "{text}"
    );
    assert!(
        text.contains("track.bank_deg") && text.contains("[deg] default 0"),
        "{text}"
    );
    assert!(text.contains("control.<axis>.kp_v_m") && !text.contains("guideway.ei_n_m2"));
    let both = maglev(&["scenario", "keys"], dir.path());
    let both = String::from_utf8(both.stdout).unwrap();
    assert!(both.contains("guideway.ei_n_m2") && both.contains("track.bank_deg"));
    assert_eq!(both.matches("# Keys of").count(), 2);
    let bad = maglev(&["scenario", "keys", "straight"], dir.path());
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("guideway, curved-track"));
}
