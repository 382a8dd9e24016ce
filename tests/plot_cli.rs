//! End-to-end tests of `maglev plot`: PNG and SVG pictures of profiles and spectra, a missing
//! input. (The refused plot of a run state is in `run_cli.rs`.)

mod common;

use common::{irregularity_args, maglev, profile_psd_args, stderr, tmp};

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
    let o = maglev(&profile_psd_args("s.parquet"), &dir);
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
