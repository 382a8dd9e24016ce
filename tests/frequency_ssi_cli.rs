//! `maglev frequency --method auto|ssi` from the command line: bad SSI inputs exit 2 naming the
//! flag or column and the value; the stabilisation diagram is drawn by `--plot` and by
//! `maglev plot` on the modal table; warnings reach the table's notes.

mod common;

use std::path::Path;

use common::{maglev, stderr, steel_frame_args};

/// Exit code 2, the message, and no output file.
fn refused(args: &[&str], dir: &Path) -> String {
    let o = maglev(
        &[&["frequency"], args, &["--out", "m.parquet"]].concat(),
        dir,
    );
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    assert!(!dir.join("m.parquet").exists());
    stderr(&o)
}

/// A 3-channel CSV (fs = 50 Hz, `n` samples) of two lightly damped AR(2) modes at 2 and 5 Hz.
fn write_record(dir: &Path, n: usize, nan_at: Option<usize>) {
    let dt: f64 = 0.02;
    let mut q = [[0.0f64; 2]; 2];
    let mut state: u64 = 12345;
    let mut noise = || {
        // a small deterministic LCG is enough for a test signal
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    };
    let mut csv = String::from("a,b,c\n");
    for k in 0..n {
        for (m, (f, z)) in [(2.0f64, 0.02f64), (5.0, 0.02)].iter().enumerate() {
            let w = 2.0 * std::f64::consts::PI * f;
            let r = (-z * w * dt).exp();
            let a1 = 2.0 * r * (w * (1.0 - z * z).sqrt() * dt).cos();
            let next = a1 * q[m][0] - r * r * q[m][1] + noise();
            q[m] = [next, q[m][0]];
        }
        let (x, y) = (q[0][0], q[1][0]);
        let b = if Some(k) == nan_at {
            "NaN".to_string()
        } else {
            format!("{}", 0.5 * x - y)
        };
        csv.push_str(&format!("{},{b},{}\n", x + 0.3 * y, -0.2 * x + 0.8 * y));
    }
    std::fs::write(dir.join("r.csv"), csv).unwrap();
}

/// `--method ssi` on the record of [`write_record`].
const SSI_ON_RECORD: [&str; 7] = [
    "r.csv",
    "--columns",
    "a,b,c",
    "--fs",
    "50",
    "--method",
    "ssi",
];

#[test]
fn bad_ssi_inputs_exit_2_naming_flag_and_value() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    write_record(dir, 3000, None);
    let base = SSI_ON_RECORD;
    // too few samples for the block rows: 3000 samples < 20·2·100
    let e = refused(
        &[&base[..], &["--decimate", "1", "--block-rows", "100"]].concat(),
        dir,
    );
    assert!(
        e.contains("--block-rows") && e.contains("100") && e.contains("3000"),
        "{e}"
    );
    // an order above l(I − 1) = 3·9 = 27
    let e = refused(
        &[&base[..], &["--block-rows", "10", "--max-order", "40"]].concat(),
        dir,
    );
    assert!(
        e.contains("--max-order") && e.contains("40") && e.contains("27"),
        "{e}"
    );
    // a band beyond Nyquist
    let e = refused(&[&base[..], &["--band", "1,30"]].concat(), dir);
    assert!(
        e.contains("--band") && e.contains("1,30") && e.contains("25 Hz"),
        "{e}"
    );
    // a band beyond the Nyquist frequency after decimation
    let e = refused(
        &[&base[..], &["--band", "1,20", "--decimate", "2"]].concat(),
        dir,
    );
    assert!(e.contains("--band") && e.contains("12.5 Hz"), "{e}");
    // a vertical column that is not a channel
    let e = refused(&[&base[..], &["--vertical-columns", "z"]].concat(), dir);
    assert!(e.contains("--vertical-columns") && e.contains('z'), "{e}");
    // a stability threshold outside (0, 1)
    let e = refused(&[&base[..], &["--stab-mac", "1.5"]].concat(), dir);
    assert!(e.contains("--stab-mac") && e.contains("1.5"), "{e}");
    // NaN in a channel: names the file, the column and the row
    write_record(dir, 3000, Some(17));
    let e = refused(&base, dir);
    assert!(
        e.contains("r.csv") && e.contains("column 'b'") && e.contains("row 17"),
        "{e}"
    );
}

/// The steel frame with `--plot`: the diagram is written (PNG and SVG), the table keeps it in
/// its metadata, and `maglev plot` redraws it from the table.
#[test]
fn stabilisation_diagram_from_frequency_and_from_the_table() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    let o = maglev(
        &steel_frame_args(&[
            "--bootstrap",
            "49",
            "--plot",
            "stab.svg",
            "--out",
            "m.parquet",
        ]),
        dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let svg = std::fs::read_to_string(dir.join("stab.svg")).unwrap();
    assert!(
        svg.contains("model order") && svg.contains("<circle"),
        "{}",
        &svg[..200]
    );
    let o = maglev(&["plot", "m.parquet", "--out", "again.png"], dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let png = std::fs::read(dir.join("again.png")).unwrap();
    assert!(png.len() > 10_000 && png.starts_with(b"\x89PNG"));
}

/// A constant channel is left out with a warning in the notes; a decay fit on an ambient record
/// warns that it does not decay.
#[test]
fn warnings_reach_the_notes() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    write_record(dir, 20_000, None);
    let text = std::fs::read_to_string(dir.join("r.csv")).unwrap();
    let with_constant: String = text
        .lines()
        .enumerate()
        .map(|(k, l)| format!("{l},{}\n", if k == 0 { "flat" } else { "1.5" }))
        .collect();
    std::fs::write(dir.join("c.csv"), with_constant).unwrap();
    let o = maglev(
        &[
            "frequency",
            "c.csv",
            "--columns",
            "a,b,c,flat",
            "--fs",
            "50",
            "--bootstrap",
            "49",
        ],
        dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("warning: channel 'flat' is constant"), "{out}");
    assert!(out.contains("ssi_cov") && out.contains("2.0"), "{out}");
    let o = maglev(
        &[
            "frequency",
            "r.csv",
            "--columns",
            "a",
            "--fs",
            "50",
            "--method",
            "decay",
        ],
        dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("does not decay"), "{out}");
}

/// Issue 25 item 3: with `--decimate Q` and no `--band`, the default band stays below
/// 0.8·fs/(2Q) (build 1818858 built it before the decimation, from 8× the FDD peak = 16 Hz, and
/// refused its own band with exit 2, naming a `--band` the user never gave); a band the user gives
/// that is too wide for Q is still refused.
#[test]
fn default_band_follows_the_decimation_in_effect() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    write_record(dir, 30_000, None);
    let base = [&SSI_ON_RECORD[..], &["--decimate", "4"]].concat();
    let args = [
        &["frequency"],
        &base[..],
        &["--bootstrap", "99", "--out", "m.parquet"],
    ]
    .concat();
    let o = maglev(&args, dir);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let batch = common::read_modal(&dir.join("m.parquet"));
    let first = common::numbers(&batch, "frequency_hz")[0].unwrap();
    assert!((first / 2.0 - 1.0).abs() < 0.01, "{first}");
    let md = common::parquet_reader(&dir.join("m.parquet"))
        .schema()
        .metadata()
        .clone();
    let hi: f64 = md["band_f_max_hz"].parse().unwrap();
    assert!(hi <= 0.8 * 50.0 / 8.0 + 1e-12, "{hi}");
    std::fs::remove_file(dir.join("m.parquet")).unwrap();
    let e = refused(&[&base[..], &["--band", "1,10"]].concat(), dir);
    assert!(e.contains("--band") && e.contains("6.25 Hz"), "{e}");
}
