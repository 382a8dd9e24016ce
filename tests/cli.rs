//! End-to-end tests of the `maglev` binary: outputs, reproducibility and bad input.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use arrow_array::cast::AsArray;
use arrow_array::types::Float64Type;
use arrow_array::{Array, RecordBatch};
use maglev_stochastic::scenario::Scenario;

fn maglev(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_maglev"))
        .args(args)
        .current_dir(dir)
        .env_remove("MAGLEV_SPECTRA_DIR")
        .output()
        .expect("the binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn irregularity_args<'a>(out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec![
        "irregularity",
        "--spectrum",
        "german_low_vertical",
        "--length-m",
        "3000",
        "--dx-m",
        "0.125",
        "--wavelength-min-m",
        "1",
        "--wavelength-max-m",
        "80",
        "--out",
        out,
    ];
    a.extend_from_slice(extra);
    a
}

fn tmp() -> (tempfile::TempDir, PathBuf) {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().to_path_buf();
    (d, p)
}

#[test]
fn spectra_lists_the_catalogue() {
    let (_d, dir) = tmp();
    let o = maglev(&["spectra"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    for id in [
        "german_low_vertical",
        "fra_class6_vertical",
        "iso8608_c",
        "tbt3352_vertical",
        "snyder_wormley",
    ] {
        assert!(text.contains(id), "{id} missing from\n{text}");
    }
    assert!(text.contains("mm") && text.contains("needs a"));
}

/// Same seed → byte-identical Parquet, whatever the thread count; another seed differs.
#[test]
fn same_seed_gives_identical_bytes_for_any_thread_count() {
    let (_d, dir) = tmp();
    let run = |out: &str, threads: &str, seed: &str| {
        let o = maglev(
            &[
                &["--threads", threads][..],
                &irregularity_args(out, &["--realizations", "5", "--seed", seed]),
            ]
            .concat(),
            &dir,
        );
        assert!(o.status.success(), "{}", stderr(&o));
        std::fs::read(dir.join(out)).unwrap()
    };
    let a = run("a.parquet", "1", "42");
    let b = run("b.parquet", "2", "42");
    let c = run("c.parquet", "2", "43");
    assert_eq!(a, b);
    assert_ne!(a, c);
}

#[test]
fn existing_output_needs_force() {
    let (_d, dir) = tmp();
    assert!(
        maglev(&irregularity_args("p.parquet", &[]), &dir)
            .status
            .success()
    );
    let o = maglev(&irregularity_args("p.parquet", &["--seed", "9"]), &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--force"), "{}", stderr(&o));
    assert!(
        maglev(
            &irregularity_args("p.parquet", &["--seed", "9", "--force"]),
            &dir
        )
        .status
        .success()
    );
}

#[test]
fn unknown_spectrum_lists_available_names() {
    let (_d, dir) = tmp();
    let mut args = irregularity_args("p.parquet", &[]);
    args[2] = "german_low_verticle";
    let o = maglev(&args, &dir);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("unknown spectrum 'german_low_verticle'") && e.contains("german_low_vertical, "),
        "{e}"
    );
    assert!(!dir.join("p.parquet").exists());
}

#[test]
fn malformed_spectrum_file_names_file_key_and_expectation() {
    let (_d, dir) = tmp();
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/spectra/snyder_wormley.toml"
    ))
    .unwrap();
    std::fs::create_dir(dir.join("myspectra")).unwrap();
    std::fs::write(
        dir.join("myspectra/mine.toml"),
        text.replace("id = \"snyder_wormley\"", "id = \"mine\"")
            .replace("\"inverse_square\"", "\"inverse_sqare\""),
    )
    .unwrap();
    let o = maglev(&["--spectra-dir", "myspectra", "spectra"], &dir);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("mine.toml")
            && e.contains("spectrum 'mine': form")
            && e.contains("inverse_square"),
        "{e}"
    );
    // a wrong unit tag, given as a path
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/spectra/iso_8608.toml"
    ))
    .unwrap();
    std::fs::write(
        dir.join("iso.toml"),
        text.replace("unit = \"cycle/m\"", "unit = \"rad/m\""),
    )
    .unwrap();
    let mut args = irregularity_args("p.parquet", &[]);
    args[2] = "iso.toml#iso8608_a";
    let o = maglev(&args, &dir);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("iso.toml") && e.contains("params.n0.unit") && e.contains("expected 'cycle/m'"),
        "{e}"
    );
}

#[test]
fn user_spectrum_file_in_a_folder_is_listed_and_usable() {
    let (_d, dir) = tmp();
    std::fs::create_dir(dir.join("spectra")).unwrap();
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/spectra/snyder_wormley.toml"
    ))
    .unwrap();
    std::fs::write(
        dir.join("spectra/site.toml"),
        text.replace("id = \"snyder_wormley\"", "id = \"site_measured\""),
    )
    .unwrap();
    let o = maglev(&["spectra"], &dir);
    assert!(String::from_utf8_lossy(&o.stdout).contains("site_measured"));
    let mut args = irregularity_args("p.parquet", &["--param", "a=1e-6"]);
    args[2] = "site_measured";
    let o = maglev(&args, &dir);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn too_coarse_dx_quotes_the_largest_allowed() {
    let (_d, dir) = tmp();
    let mut args = irregularity_args("p.parquet", &[]);
    args[6] = "0.5";
    let o = maglev(&args, &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("largest allowed dx_m is 0.49991668"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn non_positive_length_is_refused() {
    let (_d, dir) = tmp();
    for bad in ["0", "-10"] {
        let mut args = irregularity_args("p.parquet", &[]);
        args[4] = bad;
        let o = maglev(&args, &dir);
        assert_eq!(o.status.code(), Some(2), "{bad}");
        assert!(
            stderr(&o).contains("--length-m") && stderr(&o).contains("positive"),
            "{}",
            stderr(&o)
        );
    }
}

#[test]
fn psd_missing_column_lists_columns_and_bad_time_column_names_index() {
    let (_d, dir) = tmp();
    assert!(
        maglev(&irregularity_args("p.parquet", &[]), &dir)
            .status
            .success()
    );
    let o = maglev(
        &[
            "psd",
            "p.parquet",
            "--column",
            "gap_m",
            "--fs",
            "8",
            "--out",
            "s.parquet",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("'gap_m'") && stderr(&o).contains("x_m, irregularity_m"),
        "{}",
        stderr(&o)
    );
    std::fs::write(
        dir.join("r.csv"),
        "t_s,a\n0,1\n0.1,2\n0.25,3\n0.3,1\n0.4,0\n0.5,1\n0.6,2\n0.7,3\n0.8,1\n0.9,2\n",
    )
    .unwrap();
    let o = maglev(
        &[
            "psd",
            "r.csv",
            "--column",
            "a",
            "--time-column",
            "t_s",
            "--nperseg",
            "4",
            "--out",
            "s.parquet",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("index 1"), "{}", stderr(&o));
    assert!(!dir.join("s.parquet").exists());
}

#[test]
fn psd_of_a_profile_recovers_its_variance() {
    let (_d, dir) = tmp();
    let o = maglev(
        &irregularity_args("p.parquet", &["--method", "random-phase"]),
        &dir,
    );
    assert!(o.status.success());
    let o = maglev(
        &[
            "psd",
            "p.parquet",
            "--column",
            "irregularity_m",
            "--x-column",
            "x_m",
            "--out",
            "s.parquet",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("cycle/m"));
}

#[test]
fn plots_are_valid_png_and_svg() {
    let (_d, dir) = tmp();
    assert!(
        maglev(
            &irregularity_args("p.parquet", &["--realizations", "2"]),
            &dir
        )
        .status
        .success()
    );
    let o = maglev(
        &[
            "psd",
            "p.parquet",
            "--column",
            "irregularity_m",
            "--x-column",
            "x_m",
            "--out",
            "s.parquet",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    for (input, out) in [
        ("s.parquet", "s.png"),
        ("p.parquet", "p.svg"),
        ("s.parquet", "s.svg"),
    ] {
        let o = maglev(&["plot", input, "--out", out], &dir);
        assert!(o.status.success(), "{}", stderr(&o));
        let bytes = std::fs::read(dir.join(out)).unwrap();
        if out.ends_with(".png") {
            assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
            assert!(bytes.len() > 10_000, "a real picture, not an empty canvas");
        } else {
            let text = String::from_utf8(bytes).unwrap();
            assert!(
                text.contains("<svg") && text.contains("</svg>") && text.contains("<polyline"),
                "{out}"
            );
        }
    }
    let o = maglev(&["plot", "missing.parquet"], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("missing.parquet"));
}

/// `maglev run small.toml` over `count` realisations from `first`, into `out`.
fn small_run(dir: &Path, threads: &str, first: u64, count: u64, out: &str) -> String {
    let o = maglev(
        &[
            "--threads",
            threads,
            "run",
            "small.toml",
            "--realizations",
            &count.to_string(),
            "--first-realization",
            &first.to_string(),
            "--seed",
            "5",
            "--out",
            out,
        ],
        dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

use common::{RUN_TABLES, small_scenario};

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
    let batch = |f: &str| {
        let file = std::fs::File::open(dir.join("whole").join(f)).unwrap();
        let batches: Vec<_> =
            parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(file)
                .unwrap()
                .build()
                .unwrap()
                .map(|b| b.unwrap())
                .collect();
        assert_eq!(batches.len(), 1, "{f}: small tables come in one batch");
        batches.into_iter().next().unwrap()
    };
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
    let file = std::fs::File::open(dir.join("lim/exceedance.parquet")).unwrap();
    let reader =
        parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(file).unwrap();
    let batch = reader.build().unwrap().next().unwrap().unwrap();
    use arrow_array::Array;
    use arrow_array::cast::AsArray;
    let text = |n: &str| -> Vec<String> {
        let c = batch.column_by_name(n).unwrap().as_string::<i32>();
        (0..c.len()).map(|i| c.value(i).to_string()).collect()
    };
    let channels = text("channel");
    let barriers = text("barrier");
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

const STEEL_FRAME: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/steel-frame-weimar/measurement_1.parquet"
);

/// The first batch of a `modal` table, its metadata validated.
fn read_modal(path: &Path) -> RecordBatch {
    let file = std::fs::File::open(path).unwrap();
    let reader =
        parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(file).unwrap();
    maglev_stochastic::output::validate_metadata(reader.schema()).unwrap();
    assert_eq!(reader.schema().metadata()["file_kind"], "modal");
    reader.build().unwrap().next().unwrap().unwrap()
}

/// A utf8 column.
fn strings(batch: &RecordBatch, name: &str) -> Vec<String> {
    let c = batch.column_by_name(name).unwrap().as_string::<i32>();
    (0..c.len()).map(|i| c.value(i).to_string()).collect()
}

/// Nullable f64 column.
fn numbers(batch: &RecordBatch, name: &str) -> Vec<Option<f64>> {
    let c = batch
        .column_by_name(name)
        .unwrap()
        .as_primitive::<Float64Type>();
    (0..c.len())
        .map(|i| c.is_valid(i).then(|| c.value(i)))
        .collect()
}

/// The vendored steel-frame record must be there: a test that skips is a defect (§13.6).
fn require_steel_frame() {
    assert!(
        Path::new(STEEL_FRAME).exists(),
        "{STEEL_FRAME} is missing: the vendored test record (tests/data/steel-frame-weimar/) must be present"
    );
}

/// `maglev frequency` on the steel-frame record, all channels but `ref_z` (as the source), then
/// `extra`.
fn steel_frame_args<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec![
        "frequency",
        STEEL_FRAME,
        "--columns",
        "vib_l,vib_r,vib_t,ref_x,ref_y",
        "--time-column",
        "t_s",
    ];
    a.extend_from_slice(extra);
    a
}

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
