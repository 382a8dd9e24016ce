//! End-to-end checks of `maglev modes` / `maglev simulate` on bad scenarios: exit code 2 and a
//! message naming the file, the key and the allowed range.

mod common;

use std::path::{Path, PathBuf};

use common::{maglev_in_root, scenario_path};

fn shipped() -> String {
    std::fs::read_to_string(scenario_path("lowspeed-tongji-5span.toml")).unwrap()
}

fn write(dir: &Path, text: &str) -> PathBuf {
    let p = dir.join("bad.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn fails_with(args: &[&str], needles: &[&str]) {
    let out = maglev_in_root(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    for n in needles {
        assert!(err.contains(n), "missing '{n}' in: {err}");
    }
}

#[test]
fn bad_scenarios_exit_with_code_2_naming_file_key_and_range() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(String, &[&str]); 4] = [
        (
            shipped().replace("ei_n_m2 = 3.15e10\n", ""),
            &["bad.toml", "guideway.ei_n_m2", "missing", "> 0"],
        ),
        (
            shipped().replace("kd_a_s_m = 1500.0", "kd_a_s_m = -1500.0"),
            &["bad.toml", "vehicle.kd_a_s_m", "-1500", "(0, 1e9]"],
        ),
        (
            shipped().replace("type = \"maglev_car\"", "type = \"monorail\""),
            &[
                "bad.toml",
                "vehicle.type",
                "maglev_car",
                "moving_force",
                "sprung_mass",
            ],
        ),
        (
            shipped().replace("time_step_safety_factor = 0.8", "time_step_s = 1.0e-4"),
            &[
                "bad.toml",
                "simulation.time_step_s",
                "stability limit",
                "6.3690e-5",
            ],
        ),
    ];
    for (text, needles) in cases {
        let p = write(dir.path(), &text);
        let p = p.to_str().unwrap();
        fails_with(&["modes", p], needles);
        let out = dir.path().join("out");
        fails_with(
            &[
                "simulate",
                p,
                "--speed-km-h",
                "60",
                "--out",
                out.to_str().unwrap(),
            ],
            needles,
        );
    }
}

#[test]
fn modes_prints_the_loaded_first_frequency() {
    let p = scenario_path("lowspeed-tongji-5span.toml");
    let out = maglev_in_root(&["modes", &p]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("loaded first frequency: 6.6"), "{text}");
}

/// A mesh too fine for the dense eigen-solve of the bare modes (one 1000 m span of 0.05 m
/// elements: 60 003 DOFs) is refused with exit 2 naming the element length and the memory it
/// would take, not attempted (the critical time step of the same mesh needs no dense solve).
#[test]
fn modes_of_a_mesh_too_fine_for_a_dense_solve_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let text = shipped()
        .replace("spans = 5", "spans = 1")
        .replace("span_length_m = 24.0", "span_length_m = 1000.0")
        .replace("element_length_m = 1.0 ", "element_length_m = 0.05 ");
    assert!(text.contains("element_length_m = 0.05"), "{text}");
    let p = write(dir.path(), &text);
    fails_with(
        &["modes", p.to_str().unwrap()],
        &[
            "bad.toml",
            "guideway.element_length_m",
            "0.05",
            "memory limit",
            "60003",
        ],
    );
}
