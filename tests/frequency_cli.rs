//! End-to-end tests of `maglev frequency`: the steel-frame record's first mode by every method,
//! bad input, the free-decay fit, and `--compare` with a scenario's model.

mod common;

use std::path::{Path, PathBuf};

use arrow_array::Array;
use arrow_array::cast::AsArray;
use common::{
    maglev, numbers, read_modal, require_steel_frame, stderr, steel_frame_args, strings, tmp,
};
use maglev_stochastic::scenario::Scenario;

/// Done-means of issue 5: the steel-frame record gives the published f1 = 1.229 Hz within the
/// reported uncertainty, not the larger 1.44 or 2.09 Hz peaks; the table has the required columns.
#[test]
fn frequency_of_the_steel_frame_is_the_published_first_mode() {
    require_steel_frame();
    let (_d, dir) = tmp();
    for method in ["auto", "ssi", "peak", "fdd"] {
        let out = format!("{method}.parquet");
        let o = maglev(
            &steel_frame_args(&["--method", method, "--reference-hz", "1.229", "--out", &out]),
            &dir,
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let text = String::from_utf8_lossy(&o.stdout).into_owned();
        eprintln!("{method}:\n{text}");
        let batch = read_modal(&dir.join(&out));
        // the row of the reported first mode
        let first: Vec<bool> = {
            use arrow_array::cast::AsArray;
            let c = batch.column_by_name("is_first_mode").unwrap().as_boolean();
            (0..c.len()).map(|i| c.is_valid(i) && c.value(i)).collect()
        };
        assert_eq!(first.iter().filter(|f| **f).count(), 1, "{method}");
        let i = first.iter().position(|f| *f).unwrap();
        let f64col = |name: &str| numbers(&batch, name)[i].unwrap();
        let text_col = |name: &str| strings(&batch, name)[i].clone();
        let (f, lo, hi, res) = (
            f64col("frequency_hz"),
            f64col("ci_lower_hz"),
            f64col("ci_upper_hz"),
            f64col("resolution_hz"),
        );
        assert!(lo <= 1.229 && 1.229 <= hi, "{method}: {lo} … {hi}");
        assert!(hi < 1.436, "not the 1.44 Hz mode");
        assert_eq!(text_col("source"), "measured");
        assert_eq!(text_col("channels"), "vib_l,vib_r,vib_t,ref_x,ref_y");
        assert_eq!(f64col("reference_f_hz"), 1.229);
        match method {
            "peak" | "fdd" => {
                assert!((f - 1.229).abs() <= (0.5 * (hi - lo)).max(res / 2.0), "{f}");
                assert_eq!(
                    text_col("method"),
                    if method == "peak" {
                        "anpsd_peak"
                    } else {
                        "fdd"
                    }
                );
                assert!(f64col("prominence_db") > 10.0);
                assert!(
                    text.contains("measured") && text.contains("1.231"),
                    "{text}"
                );
            }
            _ => {
                assert_eq!(text_col("method"), "ssi_cov");
                let mode = batch
                    .column_by_name("mode_index")
                    .unwrap()
                    .as_primitive::<arrow_array::types::Int64Type>()
                    .value(i);
                assert_eq!(mode, 1);
                let zeta = f64col("damping_ratio");
                assert!(zeta > 0.0 && zeta < 0.05, "{zeta}");
                assert!(f64col("mac_to_fdd") > 0.9);
                // the published higher modes below 5 Hz are found too
                let all: Vec<f64> = numbers(&batch, "frequency_hz")
                    .into_iter()
                    .flatten()
                    .collect();
                for fm in [1.436, 2.100, 4.017, 4.769] {
                    assert!(
                        all.iter().any(|x| (x / fm - 1.0).abs() < 0.01),
                        "{method}: {fm} Hz not in {all:?}"
                    );
                }
            }
        }
    }
}

fn frequency_err(args: &[&str], dir: &Path) -> String {
    let o = maglev(&[&["frequency"], args].concat(), dir);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!dir.join("m.parquet").exists());
    stderr(&o)
}

#[test]
fn frequency_bad_input_exits_2_with_a_clear_message() {
    let (_d, dir) = tmp();
    let t: Vec<String> = (0..400).map(|k| format!("{}", k as f64 * 0.01)).collect();
    let csv: String = std::iter::once("t_s,a,b".to_string())
        .chain(t.iter().enumerate().map(|(k, t)| {
            let b = if k == 7 {
                "n/a".to_string()
            } else {
                format!("{}", (k as f64).sin())
            };
            format!("{t},{},{b}", (0.3 * k as f64).cos())
        }))
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(dir.join("r.csv"), &csv).unwrap();
    let common = ["--time-column", "t_s", "--out", "m.parquet"];
    // a missing column: names it and lists the available ones
    let e = frequency_err(
        &[&["r.csv", "--columns", "a,c"], &common[..]].concat(),
        &dir,
    );
    assert!(
        e.contains("r.csv") && e.contains("'c'") && e.contains("t_s, a, b"),
        "{e}"
    );
    // a non-numeric value: names the column, the line and the value
    let e = frequency_err(
        &[&["r.csv", "--columns", "a,b"], &common[..]].concat(),
        &dir,
    );
    assert!(
        e.contains("r.csv") && e.contains("column 'b'") && e.contains("'n/a' is not a number"),
        "{e}"
    );
    // a non-uniform time column: names the file, the column and the first bad index
    let bumped = csv.replacen("\n0.05,", "\n0.056,", 1);
    std::fs::write(dir.join("u.csv"), bumped).unwrap();
    let e = frequency_err(&[&["u.csv", "--columns", "a"], &common[..]].concat(), &dir);
    assert!(
        e.contains("u.csv") && e.contains("t_s") && e.contains("index 4"),
        "{e}"
    );
    // a band beyond Nyquist (fs = 100 Hz): names the flag, the value and the limit
    let e = frequency_err(
        &[&["r.csv", "--columns", "a", "--band", "1,60"], &common[..]].concat(),
        &dir,
    );
    assert!(
        e.contains("--band") && e.contains("1,60") && e.contains("fs/2 = 50 Hz"),
        "{e}"
    );
    // a non-numeric Parquet column
    use maglev_stochastic::output::{ColumnData, ColumnSpec, Metadata, RunInfo};
    let md = Metadata::for_run("summary", &RunInfo::new("t", &1, None, 1));
    maglev_stochastic::output::parquet::write_table(
        &dir.join("s.parquet"),
        &[ColumnSpec::f64("a", "m"), ColumnSpec::utf8("label")],
        vec![
            ColumnData::F64(vec![1.0; 50]),
            ColumnData::Utf8(vec!["x".into(); 50]),
        ],
        &md,
        false,
    )
    .unwrap();
    let e = frequency_err(&["s.parquet", "--columns", "a,label", "--fs", "8"], &dir);
    assert!(
        e.contains("s.parquet")
            && e.contains("column 'label'")
            && e.contains("expected a numeric column"),
        "{e}"
    );
}

/// `--method decay` on a CSV whose free decay starts at t = 5 s (before it, a forced, non-decaying
/// signal): f_n = 2.5 Hz, ζ = 0.015 lie in the reported intervals. A weak 22.3 Hz tone (amplitude
/// 1e-3, below the fit's mode threshold) stands in for noise, so the residual is not zero.
#[test]
fn frequency_decay_fits_the_free_vibration_after_t_start() {
    let (_d, dir) = tmp();
    let (fs, f, z) = (200.0, 2.5, 0.015);
    let w = 2.0 * std::f64::consts::PI * f;
    let mut csv = String::from("t_s,w_mid_m,other\n");
    for k in 0..(20.0 * fs) as usize {
        let t = k as f64 / fs;
        let y = if t < 5.0 {
            (2.0 * std::f64::consts::PI * 3.7 * t).sin()
        } else {
            let tau = t - 5.0;
            (-z * w * tau).exp() * (w * (1.0 - z * z).sqrt() * tau + 0.3).cos()
                + 1e-3 * (37.0 * k as f64).sin()
        };
        csv.push_str(&format!("{t},{y},0\n"));
    }
    std::fs::write(dir.join("d.csv"), csv).unwrap();
    let base = [
        "frequency",
        "d.csv",
        "--time-column",
        "t_s",
        "--method",
        "decay",
        "--t-start",
        "5",
    ];
    let o = maglev(
        &[&base[..], &["--columns", "w_mid_m", "--out", "m.parquet"]].concat(),
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        text.contains("free_decay") && text.contains("2.500"),
        "{text}"
    );
    let batch = read_modal(&dir.join("m.parquet"));
    let col = |name: &str| numbers(&batch, name)[0].unwrap();
    assert!(col("ci_lower_hz") <= f && f <= col("ci_upper_hz"));
    assert!(col("damping_ci_lower") <= z && z <= col("damping_ci_upper"));
    assert!((col("t_start_s") - 5.0).abs() < 1e-12);
    std::fs::remove_file(dir.join("m.parquet")).unwrap();
    // two columns, or a window outside the record: exit 2
    let e = frequency_err(
        &[&base[1..], &["--columns", "w_mid_m,other"]].concat(),
        &dir,
    );
    assert!(e.contains("--columns") && e.contains("exactly one"), "{e}");
    let mut late = base.to_vec();
    late[7] = "25";
    let e = frequency_err(&[&late[1..], &["--columns", "w_mid_m"]].concat(), &dir);
    assert!(
        e.contains("--t-start") && e.contains("25") && e.contains("d.csv"),
        "{e}"
    );
}

// --- `maglev frequency FILE --compare SCENARIO` (seed 002's Table 3) ---

/// Paper-002 car on 3 × 24 m spans, l_e = 2 m, 60 km/h, smooth.
const SCENARIO: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/scenarios/tongji-3span-coarse.toml"
);

/// The steel-frame record (f1 ≈ 1.23 Hz, ANPSD) beside the model of the small 3-span scenario.
///
/// - model_bare: the closed form f₁ = (π/2L²)√(EI/m) less the discretisation error. The
///   lumped-rod rotary inertia (J = M_p l_e²/12) lowers f by the Rayleigh factor ≈ 1 − θ²/24,
///   θ = πl_e/L: the dispersion relation of the Hermite mesh with lumped translational mass alone
///   is exact to O(θ⁴); with the rod inertia its remainder is positive and far below θ⁴/24
///   (9e-6 against 2e-4 at l_e = 2 m), so the deficit lies in [θ²/24 − θ⁴/24, θ²/24]
///   (0.266–0.286 % at l_e = 2 m).
/// - model_free_vibration: after the rear magnet has left span 2 the span is bare, so its
///   undamped f_n equals the bare eigenvalue within the fit's CI, and its ζ equals the
///   mass-proportional a₀/(2ω₁) within ζ's CI. The damped bare f₁√(1 − ζ²) (4.4 mHz lower, more
///   than the CI half-width) lies outside: the row reports f_n, not f_d. The loaded value lies
///   outside too.
/// - model_loaded: below the bare value (the bogie masses ride on the stiff magnets).
#[test]
fn frequency_compare_puts_the_model_beside_the_steel_frame() {
    require_steel_frame();
    let (_d, dir) = tmp();
    let o = maglev(
        &steel_frame_args(&[
            "--method",
            "peak",
            "--compare",
            SCENARIO,
            "--out",
            "m.parquet",
        ]),
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let printed = String::from_utf8_lossy(&o.stdout).into_owned();
    eprintln!("{printed}");
    let b = read_modal(&dir.join("m.parquet"));
    assert_eq!(
        strings(&b, "source"),
        [
            "measured",
            "model_bare",
            "model_loaded",
            "model_free_vibration"
        ]
    );
    assert_eq!(
        strings(&b, "method"),
        ["anpsd_peak", "eigen", "eigen", "free_decay"]
    );
    assert_eq!(
        strings(&b, "channels")[1..],
        ["span2", "span2 + car at 36 m", "span2_mid_disp_m"]
    );
    let f: Vec<f64> = numbers(&b, "frequency_hz").into_iter().flatten().collect();
    let (lo, hi) = (numbers(&b, "ci_lower_hz"), numbers(&b, "ci_upper_hz"));
    let (zeta, zlo, zhi) = (
        numbers(&b, "damping_ratio"),
        numbers(&b, "damping_ci_lower"),
        numbers(&b, "damping_ci_upper"),
    );
    let rel = numbers(&b, "rel_diff_to_measured");
    assert_eq!(rel[0], None);
    for i in 1..4 {
        assert_eq!(rel[i], Some((f[i] - f[0]) / f[0]));
        assert!(
            printed.contains(&format!("{:+.2} %", 100.0 * rel[i].unwrap())),
            "{printed}"
        );
    }
    assert!(lo[0].unwrap() < f[0] && f[0] < hi[0].unwrap() && f[0] < 1.3);

    let gp = Scenario::load(Path::new(SCENARIO)).unwrap().guideway;
    let f_closed = (std::f64::consts::PI / (2.0 * gp.span_length_m.powi(2)))
        * (gp.ei_n_m2 / gp.mass_per_length_kg_m).sqrt();
    let theta2 = (std::f64::consts::PI * gp.element_length_m / gp.span_length_m).powi(2);
    let deficit = (f_closed - f[1]) / f_closed;
    eprintln!(
        "closed form {f_closed} Hz, bare deficit {deficit:.5} vs θ²/24 = {}",
        theta2 / 24.0
    );
    assert!(
        (theta2 / 24.0 - theta2 * theta2 / 24.0..=theta2 / 24.0).contains(&deficit),
        "{deficit}"
    );

    let ci_fv = lo[3].unwrap()..=hi[3].unwrap();
    let z_bare = zeta[1].unwrap();
    assert!(ci_fv.contains(&f[1]), "bare {} not in {ci_fv:?}", f[1]);
    assert!(!ci_fv.contains(&(f[1] * (1.0 - z_bare * z_bare).sqrt())));
    assert!(!ci_fv.contains(&f[2]) && f[2] < f[1]);
    assert!((zlo[3].unwrap()..=zhi[3].unwrap()).contains(&z_bare));

    // The fit starts at the first sample after t_exit = (2L + 2·6.875 m + 0.05 m)/v: the rear
    // magnet 6.875 m behind the centre, the front one 6.875 m ahead and 0.05 m before x = 0 at
    // t = 0 (model-vfife.md §3.7); samples every 1 ms.
    let t_exit = (2.0 * gp.span_length_m + 2.0 * 6.875 + 0.05) / (60.0 / 3.6);
    let t0 = numbers(&b, "t_start_s")[3].unwrap();
    assert!((t_exit..t_exit + 1e-3).contains(&t0), "{t0} vs {t_exit}");
}

fn write_cosine_csv(dir: &Path) -> PathBuf {
    let rows: Vec<String> = (0..400)
        .map(|k| format!("{},{}", k as f64 * 0.01, (0.3 * k as f64).cos()))
        .collect();
    let p = dir.join("r.csv");
    std::fs::write(&p, format!("t_s,a\n{}\n", rows.join("\n"))).unwrap();
    p
}

/// A missing file, a curved-track (not VFIFE) scenario and malformed TOML: exit 2, the message
/// names the scenario file, and no output is written.
#[test]
fn frequency_compare_with_a_bad_scenario_exits_2_naming_the_file() {
    let (_d, dir) = tmp();
    let csv = write_cosine_csv(&dir);
    std::fs::write(dir.join("broken.toml"), "name = \"x\"\n[guideway\n").unwrap();
    let curved = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/curved_lateral_pair_coil.toml"
    );
    for scenario in ["absent.toml", curved, "broken.toml"] {
        let o = maglev(
            &[
                "frequency",
                csv.to_str().unwrap(),
                "--columns",
                "a",
                "--time-column",
                "t_s",
                "--compare",
                scenario,
                "--out",
                "m.parquet",
            ],
            &dir,
        );
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{scenario}: {e}");
        assert!(e.contains(scenario), "{e}");
        assert!(!dir.join("m.parquet").exists());
    }
}
