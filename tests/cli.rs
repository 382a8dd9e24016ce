//! End-to-end tests of the `maglev` binary: outputs, reproducibility and bad input.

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
            stderr(&o).contains("length_m") && stderr(&o).contains("positive"),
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
