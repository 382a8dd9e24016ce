//! End-to-end tests of `maglev spectra` and `maglev irregularity`: the catalogue listing, user
//! spectrum files and their errors, byte-identical profiles for any thread count, `--force`, and
//! the checks of the length and Δx.

mod common;

use common::{irregularity_args, maglev, stderr, tmp};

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
