//! Exact comparisons below are intended (exact zeros, bit-identical reruns).
#![allow(clippy::float_cmp)]

use std::collections::BTreeMap;

use approx::assert_relative_eq;

use super::*;
use crate::analysis::{Average, Detrend, WelchConfig, WelchPlan, Window};
use crate::numerics::next_5_smooth;
use crate::rng::realization_rng;
use crate::spectra::Catalogue;

fn spectrum(id: &str) -> Spectrum {
    let p = BTreeMap::from([("a".to_string(), 1e-6)]);
    let e = Catalogue::bundled().unwrap().entry(id).unwrap().clone();
    let none = BTreeMap::new();
    e.instantiate(if e.scenario_params.is_empty() {
        &none
    } else {
        &p
    })
    .unwrap()
}

fn synth(id: &str, band: (f64, f64), length: f64, dx: f64, amp: Amplitudes) -> ProfileSynthesizer {
    let s = spectrum(id);
    let band = WavelengthBand::new(band.0, band.1).unwrap();
    ProfileSynthesizer::new(
        &s,
        &band,
        ProfileGrid::new(length, dx, 0.0).unwrap(),
        amp,
        false,
    )
    .unwrap()
}

/// G9: the inverse real FFT equals the direct sum of §5.1 (values and slopes), N ≤ 64.
#[test]
fn fft_matches_direct_summation_g9() {
    for (len, dx) in [(60.0, 1.0), (45.0, 1.0), (64.0, 1.0)] {
        let mut syn = synth(
            "german_low_vertical",
            (2.5, 40.0),
            len,
            dx,
            Amplitudes::Random,
        );
        let n = syn.grid().n;
        let mut rng = realization_rng(1, 2).unwrap();
        let p = syn.generate(&mut rng);
        let dw = syn.grid().d_omega_rad_m();
        let scale = p.values().iter().map(|v| v.abs()).fold(0.0, f64::max);
        let sscale = p.slopes().iter().map(|v| v.abs()).fold(0.0, f64::max);
        for j in 0..n {
            let xi = j as f64 * dx;
            let (mut r, mut dr) = (0.0, 0.0);
            for k in 1..n.div_ceil(2) {
                let (a, b) = (2.0 * syn.coef[k].re, -2.0 * syn.coef[k].im);
                let om = k as f64 * dw;
                r += a * (om * xi).cos() + b * (om * xi).sin();
                dr += om * (b * (om * xi).cos() - a * (om * xi).sin());
            }
            assert!((p.values()[j] - r).abs() <= 1e-12 * scale, "j={j}");
            assert!((p.slopes()[j] - dr).abs() <= 1e-12 * sscale, "j={j}");
        }
    }
}

/// G1: Σσ_k² equals the band variance (adaptive quadrature) for every entry over its valid band,
/// and over 1–80 m and 3–150 m for the German entries.
#[test]
fn weights_sum_to_band_variance_g1() {
    for e in Catalogue::bundled().unwrap().entries() {
        let mut bands = vec![(e.lambda_min_m, e.lambda_max_m)];
        if e.family == "german_high_speed" {
            bands.extend([(1.0, 80.0), (3.0, 150.0)]);
        }
        for band in bands {
            let syn = synth(&e.id, band, 8.0 * band.1, band.0 / 4.0, Amplitudes::Random);
            let target =
                spectrum(&e.id).band_variance(&WavelengthBand::new(band.0, band.1).unwrap());
            assert_relative_eq!(syn.variance(), target, max_relative = 1e-8);
            assert_eq!(syn.weights()[0], 0.0);
        }
    }
}

/// G2 and G3: deterministic amplitudes give exactly the target variance over one period, and
/// the full-period boxcar periodogram equals σ_k²/Δn at every bin.
#[test]
fn deterministic_amplitudes_are_exact_g2_g3() {
    for id in [
        "german_low_vertical",
        "tbt3352_vertical",
        "fra_class6_vertical",
    ] {
        let mut syn = synth(id, (2.0, 100.0), 900.0, 0.25, Amplitudes::Deterministic);
        let p = syn.generate(&mut realization_rng(4, 0).unwrap());
        let n = p.values().len();
        let var = p.values().iter().map(|v| v * v).sum::<f64>() / n as f64;
        assert_relative_eq!(var, syn.variance(), max_relative = 1e-10);
        let cfg = WelchConfig::new(
            n,
            n,
            0.0,
            None,
            Window::Boxcar,
            Detrend::None,
            Average::Mean,
        )
        .unwrap();
        let est = WelchPlan::new(cfg)
            .estimate(p.values(), 1.0 / 0.25)
            .unwrap();
        let dn = 1.0 / syn.grid().length_m();
        let peak = syn.weights().iter().cloned().fold(0.0, f64::max) / dn;
        for (k, &s2) in syn.weights().iter().enumerate() {
            let target = s2 / dn;
            assert!(
                (est.psd[k] - target).abs() <= 1e-9 * target.max(1e-6 * peak),
                "{id} bin {k}: {} vs {target}",
                est.psd[k]
            );
        }
    }
}

/// Kolmogorov–Smirnov p-value of a sample against Exp(1) (asymptotic Kolmogorov distribution
/// with Stephens' small-sample correction).
fn ks_exp1_p_value(mut x: Vec<f64>) -> f64 {
    x.sort_by(f64::total_cmp);
    let n = x.len() as f64;
    let d = x
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            let f = 1.0 - (-v).exp();
            (f - i as f64 / n).abs().max(((i + 1) as f64 / n - f).abs())
        })
        .fold(0.0, f64::max);
    let lam = (n.sqrt() + 0.12 + 0.11 / n.sqrt()) * d;
    (1..200)
        .map(|k| 2.0 * (-1f64).powi(k - 1) * (-2.0 * (k * k) as f64 * lam * lam).exp())
        .sum::<f64>()
        .clamp(0.0, 1.0)
}

/// G4: random amplitudes. Over R = 200 realisations the mean sample variance is within 3 s.e.
/// of the band variance, and the normalised periodogram ordinates P_k/(σ_k²/Δn) are Exp(1)
/// (χ²₂/2): mean 1, variance 1, KS p > 0.01.
#[test]
fn random_amplitudes_have_gaussian_scatter_g4() {
    let mut syn = synth(
        "german_low_vertical",
        (1.0, 80.0),
        640.0,
        0.125,
        Amplitudes::Random,
    );
    let n = syn.grid().n;
    let dn = 1.0 / syn.grid().length_m();
    let cfg = WelchConfig::new(
        n,
        n,
        0.0,
        None,
        Window::Boxcar,
        Detrend::None,
        Average::Mean,
    )
    .unwrap();
    let mut plan = WelchPlan::new(cfg);
    let mut values = vec![0.0; n];
    let mut variances = Vec::new();
    let mut ratios = Vec::new();
    for i in 0..200 {
        syn.generate_into(&mut realization_rng(77, i).unwrap(), &mut values, None);
        variances.push(values.iter().map(|v| v * v).sum::<f64>() / n as f64);
        let est = plan.estimate(&values, 8.0).unwrap();
        // every 7th interior cell of the band (cells far apart; all are independent anyway)
        for (k, &s2) in syn.weights().iter().enumerate().step_by(7) {
            if s2 > 0.0 {
                ratios.push(est.psd[k] / (s2 / dn));
            }
        }
    }
    let r = variances.len() as f64;
    let mean_var = variances.iter().sum::<f64>() / r;
    let sd = (variances
        .iter()
        .map(|v| (v - mean_var).powi(2))
        .sum::<f64>()
        / (r - 1.0))
        .sqrt();
    assert!(
        (mean_var - syn.variance()).abs() < 3.0 * sd / r.sqrt(),
        "{mean_var} vs {}",
        syn.variance()
    );
    let m = ratios.len() as f64;
    let mean = ratios.iter().sum::<f64>() / m;
    let var = ratios.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (m - 1.0);
    // s.e. of the mean of Exp(1) is 1/√m; of the variance √(μ4 − σ⁴)/√m = √8/√m
    assert!((mean - 1.0).abs() < 3.0 / m.sqrt(), "mean {mean}");
    assert!(
        (var - 1.0).abs() < 3.0 * 8f64.sqrt() / m.sqrt(),
        "variance {var}"
    );
    let p = ks_exp1_p_value(ratios);
    assert!(p > 0.01, "KS p = {p}");
}

/// German low vertical, 2–40 m, over 320 m at Δx = 0.25 m, random amplitudes: the profile of the
/// interpolation tests.
fn german_low_320m() -> ProfileSynthesizer {
    synth(
        "german_low_vertical",
        (2.0, 40.0),
        320.0,
        0.25,
        Amplitudes::Random,
    )
}

/// Hermite interpolation reproduces a band-limited profile between nodes (Δx = λ_min/8) to
/// < 0.1 % of its amplitude (spectra.md §5.6), checked against the direct sum at mid-cell points.
#[test]
fn hermite_interpolation_accuracy() {
    let mut syn = german_low_320m();
    let p = syn.generate(&mut realization_rng(8, 0).unwrap());
    let dw = syn.grid().d_omega_rad_m();
    let n = syn.grid().n;
    let amp = p.values().iter().map(|v| v.abs()).fold(0.0, f64::max);
    for j in (0..n - 1).step_by(37) {
        let x = (j as f64 + 0.5) * 0.25;
        let mut r = 0.0;
        for k in 1..n.div_ceil(2) {
            let (a, b) = (2.0 * syn.coef[k].re, -2.0 * syn.coef[k].im);
            r += a * (k as f64 * dw * x).cos() + b * (k as f64 * dw * x).sin();
        }
        let (v, _) = p.value_and_slope(x).unwrap();
        assert!((v - r).abs() < 1e-3 * amp, "x={x}: {v} vs {r}");
    }
}

/// The monomial cells evaluate the cubic Hermite interpolant of spectra.md §5.6 in its basis
/// form (h00 r_j + h10 m_j + h01 r_{j+1} + h11 m_{j+1}, and its derivative), to round-off, on
/// random stations, on nodes (exactly r_j, r′_j) and in the last (periodic) cell; also after the
/// lead-in taper has changed the samples.
#[test]
fn monomial_cells_equal_the_hermite_basis() {
    use rand::{RngExt, SeedableRng, rngs::ChaCha8Rng};
    let mut syn = german_low_320m();
    let mut p = syn.generate(&mut realization_rng(8, 0).unwrap());
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for tapered in [false, true] {
        if tapered {
            p.apply_lead_in_taper(80.0).unwrap();
        }
        let (r, dr, n, h) = (p.values(), p.slopes(), p.grid().n, 0.25);
        let (x0, x1) = p.domain_m();
        let scale = r.iter().chain(dr).fold(0.0f64, |m, v| m.max(v.abs()));
        let mut xs: Vec<f64> = (0..300).map(|_| rng.random_range(x0..x1)).collect();
        xs.extend([x1 - 0.3 * h, x1.next_down(), x0 + 7.0 * h]);
        for x in xs {
            let u = (x - x0) / h;
            let j = (u.floor() as usize).min(n - 1);
            let (t, k) = (u - j as f64, (j + 1) % n);
            let (m0, m1) = (h * dr[j], h * dr[k]);
            let (t2, t3) = (t * t, t * t * t);
            let want = (2.0 * t3 - 3.0 * t2 + 1.0) * r[j]
                + (t3 - 2.0 * t2 + t) * m0
                + (3.0 * t2 - 2.0 * t3) * r[k]
                + (t3 - t2) * m1;
            let want_slope = ((6.0 * t2 - 6.0 * t) * r[j]
                + (3.0 * t2 - 4.0 * t + 1.0) * m0
                + (6.0 * t - 6.0 * t2) * r[k]
                + (3.0 * t2 - 2.0 * t) * m1)
                / h;
            let (v, s) = p.value_and_slope(x).unwrap();
            assert!((v - want).abs() <= 1e-14 * scale, "x = {x}: {v} vs {want}");
            assert!(
                (s - want_slope).abs() <= 1e-13 * scale / h,
                "x = {x}: {s} vs {want_slope}"
            );
        }
        let (v, s) = p.value_and_slope(x0 + 7.0 * h).unwrap();
        assert_eq!((v, s), (r[7], dr[7]));
    }
}

/// G12: no wrap-around; grid errors name the largest allowed Δx and the shortest length.
#[test]
fn grid_and_domain_errors() {
    let s = spectrum("german_low_vertical");
    let band = WavelengthBand::new(1.0, 80.0).unwrap();
    let grid = ProfileGrid::new(1000.0, 0.5, 0.0).unwrap();
    let e = ProfileSynthesizer::new(&s, &band, grid, Amplitudes::Random, false)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("largest allowed dx_m is 0.4997"), "{e}");
    let grid = ProfileGrid::new(30.0, 0.1, 0.0).unwrap();
    let e = ProfileSynthesizer::new(&s, &band, grid, Amplitudes::Random, false)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("at least λ_max/2 = 40 m"), "{e}");
    assert!(ProfileGrid::new(-1.0, 0.1, 0.0).is_err());
    assert!(ProfileGrid::new(10.0, 0.0, 0.0).is_err());
    let mut syn = ProfileSynthesizer::new(
        &s,
        &band,
        ProfileGrid::new(200.0, 0.125, 10.0).unwrap(),
        Amplitudes::Random,
        false,
    )
    .unwrap();
    let p = syn.generate(&mut realization_rng(0, 0).unwrap());
    assert_eq!(p.domain_m(), (10.0, 10.0 + p.grid().length_m()));
    assert!(p.value_and_slope(9.999).is_err());
    assert!(p.value_and_slope(10.0 + p.grid().length_m()).is_err());
    assert!(p.value_and_slope(10.0 + p.grid().length_m() - 1e-6).is_ok());
}

#[test]
fn taper_ramps_from_zero() {
    let mut syn = synth(
        "german_low_vertical",
        (1.0, 80.0),
        800.0,
        0.125,
        Amplitudes::Random,
    );
    let mut p = syn.generate(&mut realization_rng(0, 3).unwrap());
    let untapered = p.clone();
    p.apply_lead_in_taper(160.0).unwrap();
    assert_eq!(p.values()[0], 0.0);
    let j = (200.0 / 0.125) as usize;
    assert_eq!(p.values()[j], untapered.values()[j]);
    assert!(
        p.values()[100].abs() < untapered.values()[100].abs() || untapered.values()[100] == 0.0
    );
}

/// Fraction of bins whose target lies inside the estimate's χ² interval, and the median ratio
/// estimate/target, over bins from `lo` to `hi` (both exclusive of 2 resolution widths).
fn chi2_band_check(
    est: &crate::analysis::PsdEstimate,
    target: impl Fn(f64) -> f64,
    lo: f64,
    hi: f64,
) -> (f64, f64, usize) {
    let (cl, ch) = est.confidence_intervals(0.95).unwrap();
    let guard = 2.0 * est.resolution();
    let mut inside = 0;
    let mut ratios = Vec::new();
    for (k, &f) in est.frequency.iter().enumerate() {
        if f < lo + guard || f > hi - guard {
            continue;
        }
        let t = target(f);
        inside += usize::from(cl[k] <= t && t <= ch[k]);
        ratios.push(est.psd[k] / t);
    }
    ratios.sort_by(f64::total_cmp);
    let n = ratios.len();
    (inside as f64 / n as f64, ratios[n / 2], n)
}

/// G5: the Welch estimate of a generated sample (one realisation, random amplitudes) lies within
/// its overlap-corrected 95 % χ² interval of the target S(n) in ≥ 93 % of the bins inside the band
/// (2 resolution widths excluded at each edge), and the median ratio is within ±5 %. One entry of
/// every catalogue file. With n ≥ 250 bins the fraction has s.d. ≈ √(0.05·0.95/n) ≤ 0.014, so a
/// correct generator fails the 0.93 bound with probability ≈ 8 % at worst, less for more bins
/// (neighbouring Hann bins are correlated, which widens this a little); the seed is fixed.
#[test]
fn welch_of_generated_sample_matches_target_g5() {
    for (id, band) in [
        ("german_low_vertical", (1.0, 150.0)),
        ("fra_class6_vertical", (1.524, 304.8)),
        ("fryba_fra_class6_vertical", (1.524, 304.8)),
        ("tbt3352_vertical", (2.0, 120.0)),
        ("china_trunk_left_vertical", (2.0, 50.0)),
        ("iso8608_c", (1.0 / 2.83, 1.0 / 0.011)),
        ("snyder_wormley", (1.0, 300.0)),
    ] {
        let dx: f64 = band.0 / 4.0;
        // segments of ≥ 2 λ_max and ≥ 300 bins across the band
        let bins_300: f64 = 300.0 / ((1.0 / band.0 - 1.0 / band.1) * dx);
        let nperseg = next_5_smooth((2.0 * band.1 / dx).max(bins_300) as usize);
        let mut syn = synth(id, band, 30.0 * nperseg as f64 * dx, dx, Amplitudes::Random);
        let p = syn.generate(&mut realization_rng(2024, 0).unwrap());
        let cfg = WelchConfig::new(
            p.values().len(),
            nperseg,
            0.5,
            None,
            Window::HannPeriodic,
            Detrend::Constant,
            Average::Mean,
        )
        .unwrap();
        let est = WelchPlan::new(cfg).estimate(p.values(), 1.0 / dx).unwrap();
        let s = spectrum(id);
        let (frac, median, n) = chi2_band_check(&est, |n| s.s_n(n), 1.0 / band.1, 1.0 / band.0);
        assert!(n >= 250, "{id}: only {n} bins");
        assert!(
            frac >= 0.93,
            "{id}: {frac} of {n} bins inside the 95 % interval"
        );
        assert!((median - 1.0).abs() <= 0.05, "{id}: median ratio {median}");
    }
}

/// G6: the time series seen by a point moving at v, sampled at Δt (not a multiple of Δx/v, so
/// the Hermite interpolation is exercised), has the Welch PSD W(f) = S(f/v)/v.
#[test]
fn moving_point_series_has_time_domain_target_g6() {
    use crate::excitation::MovingPointSampler;
    let band = (1.0, 80.0);
    let mut syn = synth(
        "german_low_vertical",
        band,
        60_000.0,
        0.125,
        Amplitudes::Random,
    );
    let p = syn.generate(&mut realization_rng(5, 1).unwrap());
    let v = 100.0 / 3.6;
    let dt = 0.003;
    let n_steps = ((p.grid().length_m() - 1.0) / v / dt) as usize;
    let series = MovingPointSampler::new(&p, &[0.0], v, 0.0)
        .unwrap()
        .sample(dt, n_steps)
        .unwrap();
    let nperseg = 8192; // resolution 0.041 Hz against a band of 0.35–27.8 Hz
    let cfg = WelchConfig::new(
        n_steps,
        nperseg,
        0.5,
        None,
        Window::HannPeriodic,
        Detrend::Constant,
        Average::Mean,
    )
    .unwrap();
    let est = WelchPlan::new(cfg)
        .estimate(&series.values[0], 1.0 / dt)
        .unwrap();
    let s = spectrum("german_low_vertical");
    let (frac, median, n) = chi2_band_check(&est, |f| s.w_f(f, v), v / band.1, v / band.0);
    assert!(n >= 20);
    assert!(frac >= 0.93, "{frac} of {n} bins");
    assert!((median - 1.0).abs() <= 0.05, "median ratio {median}");
}

/// The profile of given standard normals is the random-amplitude profile of the stream the
/// normals were drawn from, bit for bit (subset simulation's entry point, methods.md §3);
/// random phases and a wrong count are refused.
#[test]
fn profile_of_given_normals_equals_the_stream_draw() {
    use rand_distr::{Distribution, StandardNormal};
    let mut s = synth(
        "german_low_vertical",
        (1.0, 80.0),
        300.0,
        0.125,
        Amplitudes::Random,
    );
    let needed = s.normals_needed();
    let harmonics = s.weights().iter().filter(|&&w| w > 0.0).count();
    assert_eq!(needed, 2 * harmonics);
    let from_stream = s.generate(&mut realization_rng(42, 7).unwrap());
    let mut rng = realization_rng(42, 7).unwrap();
    let u: Vec<f64> = (0..needed)
        .map(|_| StandardNormal.sample(&mut rng))
        .collect();
    let given = s.generate_from_normals(&u).unwrap();
    assert_eq!(from_stream, given);
    assert!(s.generate_from_normals(&u[1..]).is_err());
    let mut d = synth(
        "german_low_vertical",
        (1.0, 80.0),
        300.0,
        0.125,
        Amplitudes::Deterministic,
    );
    assert!(d.generate_from_normals(&u).is_err());
}
