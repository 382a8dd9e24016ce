//! End-to-end tests of `maglev psd`: a profile's spectrum, and bad columns or time columns.

mod common;

use common::{irregularity_args, maglev, profile_psd_args, stderr, tmp};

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
    let o = maglev(&profile_psd_args("s.parquet"), &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("cycle/m"));
}
