//! First-mode identification on the real steel-frame record (analysis.md §13.6), vendored in
//! `tests/data/steel-frame-weimar/` with its provenance; the tests fail when it is missing.

use std::path::PathBuf;

use maglev_stochastic::analysis::modal::estimate::MIN_PEAK_SHARE;
use maglev_stochastic::analysis::modal::{
    Band, PeakEstimate, PeakSettings, identify_anpsd, identify_fdd,
};
use maglev_stochastic::analysis::{Average, Detrend, WelchConfig, WelchPlan, Window};
use maglev_stochastic::output::read_record;

/// Published modal frequencies of the frame (multi-setup SSI, the data set's README), Hz.
const PUBLISHED_HZ: [f64; 8] = [1.229, 1.436, 2.100, 4.017, 4.769, 6.683, 7.614, 9.664];
const FS: f64 = 256.0;
/// All channels except `ref_z`, which the source excludes.
const CHANNELS: [&str; 5] = ["vib_l", "vib_r", "vib_t", "ref_x", "ref_y"];

fn record() -> Vec<Vec<f64>> {
    let p = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/steel-frame-weimar/measurement_1.parquet"
    ));
    assert!(
        p.exists(),
        "{} is missing: the vendored test record must be present",
        p.display()
    );
    read_record(&p, &CHANNELS).unwrap().columns
}

/// nperseg 8192: Δf = 0.03125 Hz ≤ 0.04 Hz as §13.6 asks.
fn config(n: usize) -> WelchConfig {
    WelchConfig::new(
        n,
        8192,
        0.5,
        None,
        Window::HannPeriodic,
        Detrend::Constant,
        Average::Mean,
    )
    .unwrap()
}

fn settings() -> PeakSettings {
    PeakSettings {
        band: Band::default_for(FS, 8192),
        prominence_user_db: 3.0,
        min_peak_share: MIN_PEAK_SHARE,
        confidence_level: 0.95,
        n_bootstrap: 999,
        seed: 0,
    }
}

fn check(name: &str, est: &PeakEstimate) {
    let f1 = PUBLISHED_HZ[0];
    let half_width = 0.5 * (est.ci_hz.1 - est.ci_hz.0);
    eprintln!(
        "{name}: f = {:.5} Hz (bin {:.5}), CI [{:.5}, {:.5}], Δf {}, prominence {:.2} dB \
         (threshold {:.2}), K {}, ν {:.2}, B_r {:?}, resolution_ok {}, {:?}",
        est.frequency_hz,
        est.f_bin_hz,
        est.ci_hz.0,
        est.ci_hz.1,
        est.resolution_hz,
        est.prominence_db,
        est.prominence_threshold_db,
        est.n_segments,
        est.edof,
        est.half_power_bandwidth_hz,
        est.resolution_ok,
        est.mode_check
    );
    assert!(est.resolution_hz <= 0.04);
    assert!(
        (est.frequency_hz - f1).abs() <= half_width.max(est.resolution_hz / 2.0),
        "{name}: {} Hz is not within max(Δf/2, CI half-width) of {f1} Hz",
        est.frequency_hz
    );
    assert!(
        est.ci_hz.0 <= f1 && f1 <= est.ci_hz.1,
        "{name}: CI {:?} misses {f1}",
        est.ci_hz
    );
    // not the larger neighbouring modes
    assert!(est.ci_hz.1 < PUBLISHED_HZ[1]);
    assert!(est.prominence_db >= est.prominence_threshold_db);
}

#[test]
fn anpsd_returns_the_published_first_mode() {
    let cols = record();
    let ch: Vec<&[f64]> = cols.iter().map(Vec::as_slice).collect();
    let est = identify_anpsd(&ch, FS, config(ch[0].len()), &settings()).unwrap();
    check("anpsd", &est);
    assert!(est.mode_check.is_none());
}

#[test]
fn fdd_returns_the_published_first_mode_with_a_clean_mac() {
    let cols = record();
    let ch: Vec<&[f64]> = cols.iter().map(Vec::as_slice).collect();
    let est = identify_fdd(&ch, FS, config(ch[0].len()), &settings()).unwrap();
    check("fdd", &est);
    let m = est.mode_check.unwrap();
    assert!(m.mac >= 0.9, "{m:?}");
}

/// The trap of §13.1: the largest Welch peak of a single accelerometer channel is a higher mode,
/// in the default band and in 0.5–3 Hz (where the README's 1.44 and 2.09 Hz appear).
#[test]
fn naive_largest_peak_of_one_channel_is_a_higher_mode() {
    let cols = record();
    let mut plan = WelchPlan::new(config(cols[0].len()));
    let nearest_published = |f: f64| {
        PUBLISHED_HZ
            .iter()
            .copied()
            .min_by(|a, b| (a - f).abs().total_cmp(&(b - f).abs()))
            .unwrap()
    };
    for (name, x) in CHANNELS.iter().zip(&cols).skip(3) {
        let e = plan.estimate(x, FS).unwrap();
        for band in [
            Band::default_for(FS, 8192),
            Band {
                f_min_hz: 0.5,
                f_max_hz: 3.0,
            },
        ] {
            let k = band
                .bins(e.bin_spacing(), e.psd.len())
                .max_by(|&a, &b| e.psd[a].total_cmp(&e.psd[b]))
                .unwrap();
            let f = e.frequency[k];
            let mode = nearest_published(f);
            eprintln!("{name} {band:?}: largest peak {f} Hz, nearest published mode {mode}");
            assert!(
                mode > PUBLISHED_HZ[0] && (f - mode).abs() <= e.resolution(),
                "{name}: {f}"
            );
        }
    }
}
