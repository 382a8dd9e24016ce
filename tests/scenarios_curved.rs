//! Every bundled curved-track scenario (`scenarios/*.toml` with a top-level `mode`, the key the
//! curved schema requires) runs through `maglev stability --out` and `maglev curve-response --out`
//! at a few speeds, and every file it writes is read back with the library's reader and checked
//! to be complete: all tables present, valid metadata, rows for every axis that responds and the
//! reason for every axis that does not.

mod common;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use common::bundled_scenarios;
use maglev_stochastic::output::table::Table;

/// Speeds of `curve-response` [km/h]: at rest, a medium and a high speed (inside and outside the
/// existence and stability ranges of the bundled scenarios).
const SPEEDS_KM_H: [&str; 3] = ["0", "200", "450"];
const PATHS: &str = "40";

fn curved_scenarios() -> Vec<PathBuf> {
    bundled_scenarios()
        .into_iter()
        .filter(|p| {
            let text = std::fs::read_to_string(p).unwrap();
            let value: toml::Table = text
                .parse()
                .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            value.contains_key("mode")
        })
        .collect()
}

/// Runs `maglev` with `args` in `dir` (see [`common::maglev`]); it must succeed.
fn maglev_ok(args: &[&str], dir: &Path) {
    let out = common::maglev(args, dir);
    assert!(
        out.status.success(),
        "maglev {}: exit {:?}\n{}",
        args.join(" "),
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
}

fn read(path: &Path) -> Table {
    let t = Table::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    for key in ["crate_version", "scenario_hash", "file_kind", "seed"] {
        t.meta(key).unwrap();
    }
    t
}

/// The axes of a curve-response folder with rows, checked against the skipped ones.
fn check_curve_response(dir: &Path, label: &str) {
    let files = ["covariance", "psd", "target_psd", "exceedance"];
    let tables: Vec<Table> = files
        .iter()
        .map(|f| read(&dir.join(format!("{f}.parquet"))))
        .collect();
    let [cov, psd, target, exc] = &tables[..] else {
        unreachable!()
    };
    let skipped = cov.meta("axes_skipped").unwrap().to_string();
    for t in &tables {
        assert_eq!(t.meta("axes_skipped").unwrap(), skipped, "{label}");
    }
    let axes: BTreeSet<String> = cov.utf8("axis").unwrap().into_iter().collect();
    for axis in ["lateral", "vertical"] {
        let is_skipped = skipped.contains(&format!("{axis}: "));
        assert_ne!(
            axes.contains(axis),
            is_skipped,
            "{label}: axis {axis} must have rows or be skipped with a reason ({skipped})"
        );
    }
    // covariance: the upper triangle of an n-state block per axis
    let cov_axis = cov.utf8("axis").unwrap();
    let lyap = cov.f64("lyapunov").unwrap();
    let mc = cov.f64("monte_carlo").unwrap();
    for axis in &axes {
        let rows: Vec<usize> = (0..cov_axis.len())
            .filter(|&i| &cov_axis[i] == axis)
            .collect();
        let states: BTreeSet<String> = rows
            .iter()
            .map(|&i| cov.utf8("row").unwrap()[i].clone())
            .collect();
        let n = states.len();
        assert!(n >= 2, "{label}");
        assert_eq!(rows.len(), n * (n + 1) / 2, "{label}: {axis}");
        // the gap variance is positive in both estimates
        assert!(lyap[rows[0]] > 0.0 && mc[rows[0]] > 0.0, "{label}: {axis}");
    }
    // PSDs: both channels of every responding axis on the full frequency grid
    let nfft: usize = psd.meta("nfft").unwrap().parse().unwrap();
    for t in [psd, target] {
        let channels = t.utf8("channel").unwrap();
        let psd_values = t.f64("psd").unwrap();
        assert!(psd_values.iter().all(|v| *v >= 0.0), "{label}");
        for axis in &axes {
            for state in ["gap_dev_m", "gap_rate_m_s"] {
                let c = format!("{axis}.{state}");
                let bins = channels.iter().filter(|x| **x == c).count();
                assert_eq!(bins, nfft / 2 + 1, "{label}: {c}");
            }
        }
        assert_eq!(channels.len(), axes.len() * 2 * (nfft / 2 + 1), "{label}");
    }
    // exceedance: the σ-levels and at least the default gap limit per responding axis
    let channel = exc.utf8("channel").unwrap();
    let source = exc.utf8("level_source").unwrap();
    let p_mc = exc.f64("p_mc").unwrap();
    let (lo, hi) = (exc.f64("cp_low").unwrap(), exc.f64("cp_high").unwrap());
    let vm = exc.f64("p_vanmarcke_stationary").unwrap();
    let n_runs = exc.i64("n_runs").unwrap();
    for axis in &axes {
        let c = format!("{axis}.gap_dev_m");
        let rows: Vec<usize> = (0..channel.len()).filter(|&i| channel[i] == c).collect();
        assert_eq!(
            rows.iter().filter(|&&i| source[i] == "sigma_grid").count(),
            9,
            "{label}: {c}"
        );
        assert!(rows.iter().any(|&i| source[i] == "limit"), "{label}: {c}");
        for &i in &rows {
            assert_eq!(n_runs[i], PATHS.parse::<i64>().unwrap());
            assert!(lo[i] <= p_mc[i] && p_mc[i] <= hi[i], "{label}: row {i}");
            assert!((0.0..=1.0).contains(&vm[i]), "{label}: row {i}");
        }
    }
    assert_eq!(
        channel.len(),
        axes.iter()
            .map(|a| channel
                .iter()
                .filter(|c| **c == format!("{a}.gap_dev_m"))
                .count())
            .sum::<usize>()
    );
}

#[test]
fn every_bundled_curved_scenario_runs_through_stability_and_curve_response() {
    let scenarios = curved_scenarios();
    assert!(
        scenarios.len() >= 8,
        "expected the 8 bundled curved scenarios, found {scenarios:?}"
    );
    let work = tempfile::tempdir().unwrap();
    let mut responding = 0;
    for path in &scenarios {
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let scenario = path.to_str().unwrap();
        let stab = work.path().join(format!("{name}-stability"));
        maglev_ok(
            &["stability", scenario, "--out", stab.to_str().unwrap()],
            work.path(),
        );
        let eig = read(&stab.join("eigenvalues.parquet"));
        let crit = read(&stab.join("critical_speeds.parquet"));
        let axes: BTreeSet<String> = crit.utf8("axis").unwrap().into_iter().collect();
        assert_eq!(axes.len(), 2, "{name}: every axis has a critical-speed row");
        assert_eq!(
            crit.utf8("status_at_v0").unwrap().len(),
            crit.utf8("kind").unwrap().len()
        );
        assert!(
            !eig.f64("re").unwrap().is_empty(),
            "{name}: no eigenvalue rows"
        );
        for v in SPEEDS_KM_H {
            let out = work.path().join(format!("{name}-{v}"));
            maglev_ok(
                &[
                    "curve-response",
                    scenario,
                    "--speed-km-h",
                    v,
                    "--paths",
                    PATHS,
                    "--out",
                    out.to_str().unwrap(),
                ],
                work.path(),
            );
            check_curve_response(&out, &format!("{name} at {v} km/h"));
            let cov = read(&out.join("covariance.parquet"));
            responding += usize::from(!cov.utf8("axis").unwrap().is_empty());
        }
    }
    // most (scenario, speed) cases have a responding axis: the check above is not vacuous
    assert!(responding >= scenarios.len(), "{responding}");
}
