//! PEM against Monte Carlo on the linear systems (methods.md §2 oracles). The convergence in the
//! number of lines is in `tests/convergence.rs`.

use std::path::Path;

use super::*;
use crate::analysis::welch::chi2_interval;
use crate::tasks::NoProgress;

/// `spans` 24 m spans of 2 m elements, free vibration 0.3 s, German low-interference irregularity
/// over λ = `lambda_min`…20 m, and the given vehicle section.
fn scenario(vehicle: &str, spans: usize, lambda_min: f64) -> Scenario {
    let text = format!(
        r#"name = "pem-test"
gravity_m_s2 = 9.81
[guideway]
spans = {spans}
span_length_m = 24.0
ei_n_m2 = 3.15e10
mass_per_length_kg_m = 4600.0
ea_n = 6.348e10
damping_ratio = 0.035
element_length_m = 2.0
[vehicle]
{vehicle}
[simulation]
speeds_km_h = [100.0]
output_interval_s = 0.002
free_vibration_s = 0.3
[irregularity]
spectrum = "german_low_vertical"
lambda_min_m = {lambda_min}
lambda_max_m = 20.0
"#
    );
    Scenario::parse(Path::new("pem-test.toml"), &text).unwrap()
}

const SPRUNG_MASS: &str = r#"type = "sprung_mass"
mass_kg = 4310.0
stiffness_n_m = 6.806e5
damping_n_s_m = 1.083e4"#;

/// The bundled car's section (paper 002).
fn car_section() -> String {
    let t = crate::tasks::run::DEFAULT_SCENARIO;
    let start = t.find("[vehicle]\n").unwrap() + "[vehicle]\n".len();
    let end = t[start..].find("\n[").unwrap() + start;
    t[start..end].to_string()
}

/// σ²(t) of PEM (all cells: exact) against `n` Monte Carlo passages in 10 batches (their pooled
/// variance has n − 10 degrees of freedom): inside the pooled variance's 95 % χ² interval at
/// ≥ 85 % of the window's samples (the samples are strongly correlated in time, so the fraction
/// scatters far more than a binomial 95 % would: 0.89–1.00 over four seeds for the sprung mass),
/// and the window's integrated mean square within max(3 %, 3 standard errors) of the ensemble's,
/// the standard error from the scatter of the 10 batch values (about 2.5 % for 1000 passages of
/// the sprung mass, whose displacement is carried by a few long-wavelength cells).
fn check_against_monte_carlo(s: &Scenario, speed_km_h: f64, channels: &[&str], n: u64) {
    let cat = Catalogue::bundled().unwrap();
    let v = speed_km_h / 3.6;
    let names: Vec<String> = channels.iter().map(|c| c.to_string()).collect();
    let (setup, pem, _) = pem_response(s, &cat, v, 100_000, &names, &NoProgress).unwrap();
    assert_eq!(pem.lines.len(), setup.cells(), "every cell a line");
    let batches: Vec<EnsembleSigma> = (0..10)
        .map(|b| monte_carlo_sigma(s, &cat, v, 5, b * n / 10..(b + 1) * n / 10, &names).unwrap())
        .collect();
    assert_eq!(batches[0].t_s, pem.t_s, "the time grid of simulate");
    let k0 = pem
        .t_s
        .partition_point(|&t| t < setup.system.taper_length_m / v);
    let nu = (n - 10) as f64;
    for (c, name) in channels.iter().enumerate() {
        let pooled: Vec<f64> = (0..pem.t_s.len())
            .map(|k| batches.iter().map(|b| b.variance[c][k]).sum::<f64>() / 10.0)
            .collect();
        let inside = (k0..pem.t_s.len())
            .filter(|&k| {
                let (lo, hi) = chi2_interval(pooled[k], nu, 0.95);
                lo <= pem.variance[c][k] && pem.variance[c][k] <= hi
            })
            .count();
        let frac = inside as f64 / (pem.t_s.len() - k0) as f64;
        let ms = |x: &[f64]| x[k0..].iter().sum::<f64>();
        let (ms_pem, ms_mc) = (ms(&pem.variance[c]), ms(&pooled));
        let batch_ms: Vec<f64> = batches.iter().map(|b| ms(&b.variance[c]) / ms_mc).collect();
        let mean = batch_ms.iter().sum::<f64>() / 10.0;
        let se = (batch_ms.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 9.0 / 10.0).sqrt();
        let rel = ms_pem / ms_mc - 1.0;
        eprintln!("{name}: {frac:.3} inside, mean square {rel:+.4} (s.e. {se:.4})");
        assert!(frac >= 0.85, "{name}: {frac}");
        assert!(
            rel.abs() <= (3.0 * se).max(0.03),
            "{name}: {rel} (s.e. {se})"
        );
    }
}

#[test]
fn sprung_mass_over_the_span_agrees_with_monte_carlo() {
    let s = scenario(SPRUNG_MASS, 2, 1.0);
    check_against_monte_carlo(
        &s,
        100.0,
        &[
            "mass_disp_m",
            "mass_accel_m_s2",
            "span1_mid_disp_m",
            "span1_mid_accel_m_s2",
        ],
        1000,
    );
}

/// The car at 60 km/h over λ ≥ 2 m (currents clamp in 3e-7 of the magnet-steps). The magnet
/// force itself is where the tangent law differs from F = K_e(I/h)²: its mean square is 4–5 %
/// above PEM's over three seeds, so it is not among the checked channels.
#[test]
fn linearised_car_in_its_linear_range_agrees_with_monte_carlo() {
    let s = scenario(&car_section(), 1, 2.0);
    check_against_monte_carlo(
        &s,
        60.0,
        &[
            "car_accel_m_s2",
            "magnet1_gap_dev_m",
            "span1_mid_accel_m_s2",
        ],
        300,
    );
}
