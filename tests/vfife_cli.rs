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

/// `guideway.rotary_inertia_scale` (model-vfife.md §2.9 saving (2)): a scale that lowers f₁ by
/// more than 0.1 % is refused by every command that reads the guideway, naming the allowed end;
/// an allowed one is reported on the console and in the metadata, where the shift read back by
/// the parquet crate is the continuous Rayleigh beam's, √((1 + κl_e²/12)/(1 + κ s l_e²/12)) − 1
/// with κ = (π/L)², to |shift|·s·(π l_e/L)² relative (the mesh term). Its point, a longer Δt:
/// §2.9 gives Δt_crit(s)/Δt_crit(1) = min(√s, ω_rot/ω_tr) = 1.55 at s = 2.4, less the rounding
/// of Δt to divide the 1 ms output interval (1 ms/13 against 1 ms/20: at most a factor 13/14).
#[test]
fn inertia_scale_beyond_a_0p1_percent_f1_shift_is_refused_and_an_allowed_one_reported() {
    let dir = tempfile::tempdir().unwrap();
    let scaled = |s: &str| {
        shipped().replace(
            "rotary_inertia = \"lumped_rod\"\n",
            &format!("rotary_inertia = \"lumped_rod\"\nrotary_inertia_scale = {s}\n"),
        )
    };
    let p = write(dir.path(), &scaled("3.0"));
    let p = p.to_str().unwrap();
    let needles = [
        "bad.toml",
        "guideway.rotary_inertia_scale",
        "-0.142 %",
        "at most 2.404",
    ];
    fails_with(&["modes", p], &needles);
    let out = dir.path().join("refused");
    fails_with(
        &[
            "simulate",
            p,
            "--speed-km-h",
            "60",
            "--smooth",
            "--out",
            out.to_str().unwrap(),
        ],
        &needles,
    );
    assert!(!out.exists(), "a refused scenario wrote {}", out.display());

    let (s, le, l) = (2.4, 1.0, 24.0);
    let mut time_steps = Vec::new();
    for text in [shipped(), scaled("2.4")] {
        let text = text.replace("spans = 5", "spans = 1");
        let p = write(dir.path(), &text);
        let out = dir.path().join("out");
        let run = maglev_in_root(&[
            "simulate",
            p.to_str().unwrap(),
            "--speed-km-h",
            "100",
            "--smooth",
            "--out",
            out.to_str().unwrap(),
            "--force",
        ]);
        let stdout = String::from_utf8_lossy(&run.stdout);
        assert!(run.status.success(), "{}", common::stderr(&run));
        let reader = common::parquet_reader(&out.join("timeseries.parquet"));
        let md = reader.schema().metadata();
        let shift: f64 = md["inertia_scale_f1_shift"].parse().unwrap();
        time_steps.push(md["time_step_s"].parse::<f64>().unwrap());
        if text.contains("rotary_inertia_scale") {
            let k = (std::f64::consts::PI / l).powi(2);
            let want = ((1.0 + k * le * le / 12.0) / (1.0 + k * s * le * le / 12.0)).sqrt() - 1.0;
            let tol = want.abs() * s * (std::f64::consts::PI * le / l).powi(2);
            assert!((shift - want).abs() < tol, "{shift:e} vs {want:e}");
            let line = format!("f₁ moves by {:+.4} %", 100.0 * shift);
            assert!(stdout.contains(&line), "missing '{line}' in {stdout}");
        } else {
            assert_eq!(shift, 0.0);
            assert!(!stdout.contains("f₁ moves"), "{stdout}");
        }
    }
    let ratio = time_steps[1] / time_steps[0];
    assert!(
        (1.55 * 13.0 / 14.0..=1.55).contains(&ratio),
        "{time_steps:?}"
    );
}
