//! First-mode identification on synthetic records with known answers (analysis.md §13.6,
//! synthetic test): a uniform 5-storey shear frame driven by independent white-noise floor forces,
//! recorded as floor accelerations, so that the first mode is weak in the lower floors.

use maglev_stochastic::analysis::modal::{Band, PeakSettings, identify_anpsd, identify_fdd};
use maglev_stochastic::analysis::{Average, Detrend, WelchConfig, WelchPlan, Window};

mod common;

const N_FLOORS: usize = 5;
const ZETA: f64 = 0.02;
const F1_HZ: f64 = 1.2;
const FS: f64 = 40.0;

/// Floor accelerations of the frame (see [`common::modal_accelerations`]).
fn floor_accelerations(n: usize, seed: u64) -> (Vec<f64>, Vec<Vec<f64>>) {
    let (f, phi) = common::shear_frame(N_FLOORS, F1_HZ);
    let out = common::modal_accelerations(&f, &[ZETA; N_FLOORS], &phi, FS, n, seed);
    (f, out)
}

/// Segment length: Δf = 40/8192 = 0.0049 Hz = B_r/9.8 (B_r = 2ζ f1 = 0.048 Hz), well inside the
/// rule Δf ≤ B_r/4 (analysis.md §5), so that the *estimated* B̂_r passes the check on every record.
/// (At nperseg = 4096, B_r/Δf = 4.9 and the noisy B̂_r fell below 4Δf in 1 of 20 records.)
const NPERSEG: usize = 8192;

fn config(n: usize) -> WelchConfig {
    WelchConfig::new(
        n,
        NPERSEG,
        0.5,
        None,
        Window::HannPeriodic,
        Detrend::Constant,
        Average::Mean,
    )
    .unwrap()
}

fn settings(seed: u64) -> PeakSettings {
    PeakSettings {
        band: Band::default_for(FS, NPERSEG),
        prominence_user_db: 3.0,
        min_peak_share: maglev_stochastic::analysis::modal::estimate::MIN_PEAK_SHARE,
        confidence_level: 0.95,
        n_bootstrap: 999,
        seed,
    }
}

/// Records per test: the interval is a 95 % interval, so coverage is checked over many records.
const N_RECORDS: u64 = 20;

/// Largest number of the 20 records allowed to miss: P(more than 4 misses | 95 % coverage) =
/// 1 − Σ_{i≤4} C(20, i) 0.05^i 0.95^(20−i) = 0.0026.
const MAX_MISSES: usize = 4;

/// Methods A and B, at Δf = B_r/9.8 and 9600 s (K = 92 segments, ν ≈ 174), return f1 inside their
/// bootstrap interval and within max(Δf/2, interval half-width) of it in at least 16 of 20
/// independent records (the 95 % interval's binomial bound above), with the resolution check met;
/// and on every record the naive largest peak of some floor's PSD is a higher mode.
#[test]
fn anpsd_and_fdd_find_the_weak_first_mode_of_a_shear_frame() {
    let n = (9600.0 * FS) as usize;
    let cfg = config(n);
    let band = Band::default_for(FS, NPERSEG);
    let mut plan = WelchPlan::new(cfg);
    let (mut misses_a, mut misses_b) = (0, 0);
    for seed in 0..N_RECORDS {
        let (f, acc) = floor_accelerations(n, seed);
        let ch: Vec<&[f64]> = acc.iter().map(Vec::as_slice).collect();
        for (name, est, misses) in [
            (
                "anpsd",
                identify_anpsd(&ch, FS, cfg, &settings(seed)).unwrap(),
                &mut misses_a,
            ),
            (
                "fdd",
                identify_fdd(&ch, FS, cfg, &settings(seed)).unwrap(),
                &mut misses_b,
            ),
        ] {
            let half_width = 0.5 * (est.ci_hz.1 - est.ci_hz.0);
            let inside = est.ci_hz.0 <= f[0] && f[0] <= est.ci_hz.1;
            let close = (est.frequency_hz - f[0]).abs() <= half_width.max(est.resolution_hz / 2.0);
            eprintln!(
                "seed {seed} {name}: f = {:.5} Hz (error {:+.5}), CI [{:.5}, {:.5}], Δf {:.5}, \
                 prominence {:.1} dB, B_r {:?}, ζ {:?}, {:?}",
                est.frequency_hz,
                est.frequency_hz - f[0],
                est.ci_hz.0,
                est.ci_hz.1,
                est.resolution_hz,
                est.prominence_db,
                est.half_power_bandwidth_hz,
                est.damping_ratio,
                est.mode_check
            );
            if !(inside && close) {
                *misses += 1;
            }
            assert!(
                est.resolution_ok,
                "seed {seed} {name}: Δf ≤ B_r/4 by construction"
            );
            if let Some(m) = est.mode_check {
                assert!(m.mac >= 0.9 && m.s2_over_s1 < 0.1, "seed {seed}: {m:?}");
            }
        }
        // the largest peak of each floor's PSD in the same band
        let largest: Vec<f64> = ch
            .iter()
            .map(|x| {
                let e = plan.estimate(x, FS).unwrap();
                let k = band
                    .bins(e.bin_spacing(), e.psd.len())
                    .max_by(|&a, &b| e.psd[a].total_cmp(&e.psd[b]))
                    .unwrap();
                e.frequency[k]
            })
            .collect();
        let higher_mode = largest
            .iter()
            .filter(|&&fp| f[1..].iter().any(|fm| (fp - fm).abs() < 0.05))
            .count();
        assert!(
            higher_mode >= 1,
            "seed {seed}: largest peaks {largest:?} all at f1"
        );
    }
    assert!(
        misses_a <= MAX_MISSES && misses_b <= MAX_MISSES,
        "missed f1 in {misses_a} (ANPSD) and {misses_b} (FDD) of {N_RECORDS} records"
    );
}
