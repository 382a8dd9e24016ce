//! SSI-cov (`--method auto`) on synthetic records with known modes (methods.md §1 oracles, issue
//! 10): the 5-storey shear frame, two close modes 2.5 % apart, and a strong harmonic below the
//! first mode in coloured noise.

mod common;

use std::path::PathBuf;

use maglev_stochastic::analysis::modal::ModalRow;
use maglev_stochastic::tasks::frequency::{FrequencyMethod, FrequencyRequest};
use maglev_stochastic::tasks::psd::Sampling;
use nalgebra::DMatrix;
use rand::RngExt;
use rand_distr::StandardNormal;

const FS: f64 = 20.0;

fn request(columns: usize, n_bootstrap: usize, seed: u64) -> FrequencyRequest {
    let mut r = FrequencyRequest::new(
        PathBuf::from("synthetic"),
        (0..columns).map(|c| format!("ch{c}")).collect(),
        Sampling::RateHz(FS),
        FrequencyMethod::Auto,
    );
    r.n_bootstrap = n_bootstrap;
    r.seed = seed;
    r
}

fn first(rows: &[ModalRow]) -> &ModalRow {
    rows.iter()
        .find(|r| r.is_first_mode == Some(true))
        .expect("a first mode")
}

fn ssi_frequencies(rows: &[ModalRow]) -> Vec<f64> {
    rows.iter()
        .filter(|r| r.method.as_str() == "ssi_cov")
        .map(|r| r.frequency_hz)
        .collect()
}

/// Records per test and the misses allowed: for a 95 % interval, P(more than 2 misses of 20) =
/// 0.075; the issue asks for ≥ 18 of 20.
const N_RECORDS: u64 = 20;
const MAX_MISSES: usize = 2;

/// The 5-storey shear frame (f1 = 1.2 Hz, ζ = 2 %), floor accelerations over 1800 s (2160 cycles
/// of f1) at 20 Hz: `auto` reports f1 as the first mode, inside its bootstrap interval in ≥ 18 of
/// 20 records, and finds the higher modes within 1 %.
#[test]
fn auto_finds_the_first_mode_of_the_shear_frame_within_its_interval() {
    let (f, phi) = common::shear_frame(5, 1.2);
    let n = (1800.0 * FS) as usize;
    let mut misses = 0;
    for seed in 0..N_RECORDS {
        let acc = common::modal_accelerations(&f, &[0.02; 5], &phi, FS, n, 100 + seed);
        let report = request(5, 199, seed).identify(acc, FS).unwrap();
        let r = first(&report.rows);
        let (lo, hi) = (r.ci_lower_hz.unwrap(), r.ci_upper_hz.unwrap());
        let found = ssi_frequencies(&report.rows);
        eprintln!(
            "seed {seed}: f1 {:.5} [{lo:.5}, {hi:.5}] zeta {:.4}, modes {found:?}, warnings {:?}",
            r.frequency_hz,
            r.damping_ratio.unwrap(),
            report.warnings
        );
        assert_eq!(r.method.as_str(), "ssi_cov");
        assert_eq!(r.mode_index, 1);
        assert!((r.frequency_hz / f[0] - 1.0).abs() < 0.01, "seed {seed}");
        if !(lo <= f[0] && f[0] <= hi) {
            misses += 1;
        }
        for fm in &f[1..4] {
            assert!(
                found.iter().any(|x| (x / fm - 1.0).abs() < 0.01),
                "seed {seed}: mode {fm} Hz not in {found:?}"
            );
        }
        assert!(r.mac_to_fdd.unwrap() > 0.9, "{:?}", r.mac_to_fdd);
    }
    assert!(
        misses <= MAX_MISSES,
        "f1 outside its interval in {misses} of {N_RECORDS}"
    );
}

/// Two modes 2.5 % apart (2.00 and 2.05 Hz, ζ = 1 %, half-power bandwidth 0.04 Hz) with distinct
/// shapes, and a third at 4.7 Hz, seen by 3 channels over 3600 s: both close modes are reported,
/// each within 0.5 %, the first at 2.00 Hz.
#[test]
fn close_modes_are_separated() {
    let f = [2.0, 2.05, 4.7];
    let phi = DMatrix::from_row_slice(3, 3, &[1.0, 0.2, 0.5, 0.5, -1.0, -0.8, -0.3, 0.8, 1.0]);
    let n = (3600.0 * FS) as usize;
    for seed in 0..3 {
        let acc = common::modal_accelerations(&f, &[0.01, 0.01, 0.015], &phi, FS, n, 7 + seed);
        let report = request(3, 49, seed).identify(acc, FS).unwrap();
        let found = ssi_frequencies(&report.rows);
        eprintln!("seed {seed}: {found:?} {:?}", report.warnings);
        for fm in f {
            assert!(
                found.iter().any(|x| (x / fm - 1.0).abs() < 0.005),
                "seed {seed}: {fm} Hz not separated: {found:?}"
            );
        }
        assert!((first(&report.rows).frequency_hz / 2.0 - 1.0).abs() < 0.005);
    }
}

/// The shear frame plus a strong sinusoid at 0.8 Hz (below f1 = 1.2 Hz; RMS twice that of each
/// floor's response) and AR(1) coloured noise (ρ = 0.95, 30 % of each floor's RMS): the
/// harmonic is not reported as a mode and f1 is still the first mode.
#[test]
fn a_harmonic_below_the_first_mode_is_rejected() {
    let (f, phi) = common::shear_frame(5, 1.2);
    let n = (1800.0 * FS) as usize;
    for seed in 0..3 {
        let mut acc = common::modal_accelerations(&f, &[0.02; 5], &phi, FS, n, 40 + seed);
        let mut rng = maglev_stochastic::rng::realization_rng(1000 + seed, 0).unwrap();
        for (c, x) in acc.iter_mut().enumerate() {
            let rms = (x.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
            let rho: f64 = 0.95;
            let mut ar = 0.0;
            let phase = 0.7 * c as f64;
            for (k, v) in x.iter_mut().enumerate() {
                let e: f64 = rng.sample(StandardNormal);
                ar = rho * ar + (1.0 - rho * rho).sqrt() * e;
                let t = k as f64 / FS;
                *v +=
                    2.0 * rms * 2f64.sqrt() * (2.0 * std::f64::consts::PI * 0.8 * t + phase).sin()
                        + 0.3 * rms * ar;
            }
        }
        let report = request(5, 49, seed).identify(acc, FS).unwrap();
        let found = ssi_frequencies(&report.rows);
        eprintln!("seed {seed}: {found:?}\n{:?}", report.warnings);
        assert!(
            found.iter().all(|x| (x / 0.8 - 1.0).abs() > 0.02),
            "seed {seed}: the 0.8 Hz harmonic was reported as a mode: {found:?}"
        );
        let r = first(&report.rows);
        assert!(
            (r.frequency_hz / f[0] - 1.0).abs() < 0.01,
            "seed {seed}: first mode {} Hz",
            r.frequency_hz
        );
    }
}
