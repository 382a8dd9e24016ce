//! Helpers shared by integration tests (`mod common;`): the `maglev` binary run in a temporary
//! folder or the package root, the paths of the bundled scenarios, argument lists several tests
//! share, and readers of its tables (the end-to-end tests of each command), synthetic records
//! with known modes for the modal identification tests, and the pinned Python environment of the
//! cross-checks ([`python`]).

#![allow(dead_code)] // each test file uses its own part

pub mod python;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use arrow_array::cast::AsArray;
use arrow_array::types::Float64Type;
use arrow_array::{Array, RecordBatch};

/// The package root: the working directory of `cargo test`, holding the bundled `scenarios/`.
pub fn package_root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The path of the bundled scenario `scenarios/<name>`, as an argument.
pub fn scenario_path(name: &str) -> String {
    package_root()
        .join("scenarios")
        .join(name)
        .to_string_lossy()
        .into_owned()
}

/// Every bundled scenario (`scenarios/*.toml`), sorted.
pub fn bundled_scenarios() -> Vec<PathBuf> {
    let dir = package_root().join("scenarios");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("scenarios/ exists")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
}

/// The `maglev` binary to be run in `dir`, ignoring any `MAGLEV_SPECTRA_DIR` of the caller (for a
/// test that sets more of its environment; else [`maglev`]).
pub fn maglev_command(dir: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_maglev"));
    c.current_dir(dir).env_remove("MAGLEV_SPECTRA_DIR");
    c
}

/// Runs the `maglev` binary with `args` in `dir`, ignoring any `MAGLEV_SPECTRA_DIR` of the caller.
pub fn maglev(args: &[&str], dir: &Path) -> Output {
    maglev_command(dir)
        .args(args)
        .output()
        .expect("the binary runs")
}

/// [`maglev`] in the [`package_root`], for arguments that are absolute paths.
pub fn maglev_in_root(args: &[&str]) -> Output {
    maglev(args, package_root())
}

/// The standard error of a finished command, as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A temporary folder (removed when the guard drops) and its path.
pub fn tmp() -> (tempfile::TempDir, PathBuf) {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().to_path_buf();
    (d, p)
}

/// `maglev irregularity` of 3 km of `german_low_vertical` (Δx = 0.125 m, λ = 1–80 m) into `out`,
/// then `extra`. Indices 2, 4 and 6 are the spectrum, the length and Δx.
pub fn irregularity_args<'a>(out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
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

/// `maglev psd` of the profile `p.parquet` (as [`irregularity_args`] writes it) along `x_m`, into
/// `out`.
pub fn profile_psd_args(out: &str) -> [&str; 8] {
    [
        "psd",
        "p.parquet",
        "--column",
        "irregularity_m",
        "--x-column",
        "x_m",
        "--out",
        out,
    ]
}

/// `maglev run small.toml` over `count` realisations from `first`, into `out`.
pub fn small_run(dir: &Path, threads: &str, first: u64, count: u64, out: &str) -> String {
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

/// The vendored steel-frame record (Weimar, measurement 1).
pub const STEEL_FRAME: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/steel-frame-weimar/measurement_1.parquet"
);

/// `maglev frequency` on the steel-frame record, all channels but `ref_z` (as the source), then
/// `extra`.
pub fn steel_frame_args<'a>(extra: &[&'a str]) -> Vec<&'a str> {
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

/// The vendored steel-frame record must be there: a test that skips is a defect (§13.6).
pub fn require_steel_frame() {
    assert!(
        Path::new(STEEL_FRAME).exists(),
        "{STEEL_FRAME} is missing: the vendored test record (tests/data/steel-frame-weimar/) must be present"
    );
}

/// A reader of the Parquet file `path` (the parquet crate's own, not ours): schema, metadata.
pub fn parquet_reader(
    path: &Path,
) -> parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder<std::fs::File> {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(file).unwrap()
}

/// Every row of the (small) Parquet file `path` as one record batch.
pub fn read_table(path: &Path) -> RecordBatch {
    let batches: Vec<RecordBatch> = parquet_reader(path)
        .with_batch_size(1 << 20)
        .build()
        .unwrap()
        .map(|b| b.unwrap())
        .collect();
    assert_eq!(
        batches.len(),
        1,
        "{}: the tables here are far below 2^20 rows",
        path.display()
    );
    batches.into_iter().next().unwrap()
}

/// A `modal` table, its metadata validated.
pub fn read_modal(path: &Path) -> RecordBatch {
    let reader = parquet_reader(path);
    maglev_stochastic::output::validate_metadata(reader.schema()).unwrap();
    assert_eq!(reader.schema().metadata()["file_kind"], "modal");
    read_table(path)
}

/// A utf8 column.
pub fn strings(batch: &RecordBatch, name: &str) -> Vec<String> {
    let c = batch.column_by_name(name).unwrap().as_string::<i32>();
    (0..c.len()).map(|i| c.value(i).to_string()).collect()
}

/// Nullable f64 column.
pub fn numbers(batch: &RecordBatch, name: &str) -> Vec<Option<f64>> {
    let c = batch
        .column_by_name(name)
        .unwrap()
        .as_primitive::<Float64Type>();
    (0..c.len())
        .map(|i| c.is_valid(i).then(|| c.value(i)))
        .collect()
}

/// The tables of a `maglev run` folder (besides its plots).
pub const RUN_TABLES: [&str; 6] = [
    "psd.parquet",
    "maxima.parquet",
    "exceedance.parquet",
    "summary.parquet",
    "comfort.parquet",
    "state.parquet",
];

/// The bundled scenario made small (2 spans, 2 m elements, one speed, 4–20 m waves) plus `extra`
/// TOML, written to `dir/small.toml` (returned).
pub fn small_scenario(dir: &std::path::Path, extra: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(scenario_path("lowspeed-tongji-5span.toml")).unwrap();
    let small = text
        .replace("spans = 5", "spans = 2")
        .replace("element_length_m = 1.0", "element_length_m = 2.0")
        .replace("speeds_km_h = [60.0, 80.0, 100.0]", "speeds_km_h = [80.0]")
        .replace("lambda_min_m = 3.0", "lambda_min_m = 4.0")
        .replace("lambda_max_m = 80.0", "lambda_max_m = 20.0");
    assert!(
        small.contains("lambda_min_m = 4.0") && small.contains("speeds_km_h = [80.0]"),
        "the bundled scenario changed: update small_scenario"
    );
    let p = dir.join("small.toml");
    std::fs::write(&p, small + extra).unwrap();
    p
}

use nalgebra::DMatrix;
use rand::RngExt;
use rand_distr::StandardNormal;
use std::f64::consts::PI;

/// Eigenfrequencies (Hz) and mass-normalised mode shapes (columns) of a uniform shear frame of
/// `n_floors` with m = 1 and k chosen so that its first frequency is `f1_hz`; checked against
/// the closed form ω_m = 2√(k/m) sin((2m − 1)π/(2(2N + 1))).
pub fn shear_frame(n_floors: usize, f1_hz: f64) -> (Vec<f64>, DMatrix<f64>) {
    let s1 = (PI / (2.0 * (2 * n_floors + 1) as f64)).sin();
    let k = (2.0 * PI * f1_hz / (2.0 * s1)).powi(2);
    let mut stiff = DMatrix::<f64>::zeros(n_floors, n_floors);
    for i in 0..n_floors {
        stiff[(i, i)] = if i + 1 < n_floors { 2.0 * k } else { k };
        if i + 1 < n_floors {
            stiff[(i, i + 1)] = -k;
            stiff[(i + 1, i)] = -k;
        }
    }
    let eig = stiff.symmetric_eigen();
    let mut order: Vec<usize> = (0..n_floors).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let f: Vec<f64> = order
        .iter()
        .map(|&i| eig.eigenvalues[i].sqrt() / (2.0 * PI))
        .collect();
    for (m, fm) in f.iter().enumerate() {
        let closed = 2.0 * k.sqrt() * (((2 * m + 1) as f64) * s1.asin()).sin() / (2.0 * PI);
        assert!(
            (fm / closed - 1.0).abs() < 1e-12,
            "mode {m}: {fm} vs {closed}"
        );
    }
    let phi = DMatrix::from_fn(n_floors, n_floors, |i, m| eig.eigenvectors[(i, order[m])]);
    (f, phi)
}

/// Channel accelerations Σ_m φ_cm q̈_m of modal coordinates q̈ + 2ζω q̇ + ω² q = p(t), each driven
/// by an independent unit-variance force held over each step (random stream (seed, 0)),
/// integrated exactly for that zero-order-hold input:
/// s_{k+1} = e^{AΔt} s_k + A⁻¹(e^{AΔt} − I) b p_k; the acceleration sample is p_k − 2ζω q̇_k − ω² q_k.
/// A burn-in of 10 time constants of the slowest decaying mode precedes the record.
pub fn modal_accelerations(
    f: &[f64],
    zeta: &[f64],
    phi: &DMatrix<f64>,
    fs: f64,
    n: usize,
    seed: u64,
) -> Vec<Vec<f64>> {
    let dt = 1.0 / fs;
    let mut rng = maglev_stochastic::rng::realization_rng(seed, 0).unwrap();
    let mut out = vec![vec![0.0; n]; phi.nrows()];
    let burn = f
        .iter()
        .zip(zeta)
        .map(|(f, z)| (10.0 / (z * 2.0 * PI * f) * fs) as usize)
        .max()
        .unwrap_or(0);
    for (m, (fm, &z)) in f.iter().zip(zeta).enumerate() {
        let w = 2.0 * PI * fm;
        let wd = w * (1.0 - z * z).sqrt();
        let e = (-z * w * dt).exp();
        let (c, s) = ((wd * dt).cos(), (wd * dt).sin());
        let p00 = e * (c + z * w / wd * s);
        let p01 = e * s / wd;
        let p10 = -e * w * w / wd * s;
        let p11 = e * (c - z * w / wd * s);
        let g0 = (1.0 - p11 - 2.0 * z * w * p01) / (w * w);
        let g1 = p01;
        let (mut q, mut v) = (0.0, 0.0);
        for k in 0..burn + n {
            let p: f64 = rng.sample(StandardNormal);
            if k >= burn {
                let a = p - 2.0 * z * w * v - w * w * q;
                for (i, o) in out.iter_mut().enumerate() {
                    o[k - burn] += phi[(i, m)] * a;
                }
            }
            (q, v) = (p00 * q + p01 * v + g0 * p, p10 * q + p11 * v + g1 * p);
        }
    }
    out
}
