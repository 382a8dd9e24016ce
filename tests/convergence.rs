//! Convergence (halving) studies, in their own binary so that they run on their own: the coupled
//! passage under a halved element length and a halved time step (model-vfife.md §5), and the PEM
//! peak σ(t) under a halved line spacing (methods.md §2). Written against the public API only.
//!
//! `cargo test --release --test convergence` runs them.

use std::path::Path;

use maglev_stochastic::coupled::{PassageConfig, Smooth, choose_time_step_s, run_passage};
use maglev_stochastic::guideway::{Guideway, GuidewayParams};
use maglev_stochastic::scenario::Scenario;
use maglev_stochastic::spectra::Catalogue;
use maglev_stochastic::tasks::NoProgress;
use maglev_stochastic::tasks::pem::pem_response;
use maglev_stochastic::vehicle::{MaglevCar, MaglevCarParams};

// --- coupled passage: element length and time step ---

fn one_span(le: f64, damping_ratio: f64) -> GuidewayParams {
    GuidewayParams {
        spans: 1,
        damping_ratio,
        ..GuidewayParams::paper002(le)
    }
}

fn min_of(x: &[f64]) -> f64 {
    x.iter().copied().fold(f64::MAX, f64::min)
}

fn car_on_one_span(le: f64, dt_factor: f64, speed_m_s: f64) -> f64 {
    let p = one_span(le, 0.035);
    let dt = choose_time_step_s(&p, None, 0.8 * dt_factor).unwrap();
    let mut g = Guideway::new(p, dt).unwrap();
    let mut car = MaglevCar::new(MaglevCarParams::paper002()).unwrap();
    let cfg = PassageConfig {
        free_vibration_s: 0.2,
        ..PassageConfig::standard(speed_m_s, 0.0)
    };
    let res = run_passage(&mut g, &mut car, &Smooth, &cfg).unwrap();
    min_of(res.channel("span1_mid_disp_m").unwrap())
}

/// Done-means: halving the element length, and separately the time step, changes the maximum
/// mid-span deflection of the car passage (100 km/h, one span) by < 0.1 %.
#[test]
fn mesh_and_time_step_convergence() {
    let v = 100.0 / 3.6;
    let base = car_on_one_span(1.0, 1.0, v);
    let fine_mesh = car_on_one_span(0.5, 1.0, v);
    let fine_dt = car_on_one_span(1.0, 0.5, v);
    let dm = (fine_mesh - base).abs() / base.abs();
    let dt = (fine_dt - base).abs() / base.abs();
    eprintln!("max mid-span u_y {base:.6e} m; Δ mesh {dm:.2e}, Δ dt {dt:.2e}");
    assert!(dm < 1e-3 && dt < 1e-3, "mesh {dm:e}, dt {dt:e}");
}

// --- PEM: number of lines ---

/// Halving the line spacing (36 lines → every one of the 72 cells its own line, the exact σ)
/// changes the window's peak σ(t) by less than 0.5 %; 18 lines are within 3 %.
#[test]
fn peak_sigma_converges_in_the_number_of_lines() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/pem-sprung-mass-1span.toml");
    let s = Scenario::load(&path).unwrap();
    let cat = Catalogue::bundled().unwrap();
    let v = 100.0 / 3.6;
    let names = vec![
        "mass_accel_m_s2".to_string(),
        "span1_mid_accel_m_s2".to_string(),
    ];
    let peak = |lines: usize| {
        let (setup, r, q) = pem_response(&s, &cat, v, lines, &names, &NoProgress).unwrap();
        let k0 = r
            .t_s
            .partition_point(|&t| t < setup.system.taper_length_m / v);
        let p: Vec<f64> = (0..names.len())
            .map(|c| {
                r.variance[c][k0..]
                    .iter()
                    .copied()
                    .fold(0.0, f64::max)
                    .sqrt()
            })
            .collect();
        (q, r.lines.len(), p)
    };
    let (q1, m1, coarse) = peak(18);
    let (q2, m2, fine) = peak(36);
    let (_, m_exact, exact) = peak(100_000);
    eprintln!(
        "q {q1:.3} ({m1} lines) {coarse:?}; q {q2:.3} ({m2}) {fine:?}; exact ({m_exact}) {exact:?}"
    );
    for c in 0..names.len() {
        assert!((coarse[c] / exact[c] - 1.0).abs() < 0.03, "{}", names[c]);
        let change = (exact[c] / fine[c] - 1.0).abs();
        assert!(change < 0.005, "{}: {change}", names[c]);
    }
}
