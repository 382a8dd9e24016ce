//! The PEM oracle of methods.md §2: one line through a linear SDOF on rigid ground.

use super::*;
use crate::coupled::PassageConfig;
use crate::excitation::ProfileGrid;
use crate::guideway::{Guideway, GuidewayParams};
use crate::vehicle::{SprungMass, SprungMassParams};
use realfft::num_complex::Complex64;

/// A sprung mass (2 Hz, ζ = 0.5) runs 6 s on the rigid ground ahead of a one-span guideway over
/// one line A cos Ωξ (no taper; samples at every station the mass visits, so the Hermite
/// interpolation is exact there). Once the transient has died out (e^{−ζωt} < 1e-11),
/// σ²(t) = A²|H|² with H the steady-state transfer function of the integrator itself:
/// m P Z = −(k + cD)(Z − U), D = (1 − e^{−iθ})/Δt (backward-difference rates),
/// P = (2cos θ − 2)/Δt² (central difference), θ = vΩΔt; and σ_ẏ² = A²|H|²|(e^{iθ'} −
/// e^{−iθ'})/2Δt_r|² for the central-difference rate on the recorded grid (θ' = vΩΔt_r).
#[test]
fn one_line_on_a_linear_sdof_equals_the_stationary_response() {
    let (v, dt) = (20.0, 1.25e-4);
    let p = SprungMassParams {
        mass_kg: 1000.0,
        stiffness_n_m: 1000.0 * (std::f64::consts::TAU * 2.0).powi(2),
        damping_n_s_m: 0.5 * 2.0 * 1000.0 * std::f64::consts::TAU * 2.0,
        gravity_m_s2: 9.81,
    };
    let gp = GuidewayParams {
        spans: 1,
        element_length_m: 2.0,
        ..GuidewayParams::paper002(2.0)
    };
    let cfg = PassageConfig {
        speed_m_s: v,
        start_clearance_m: 0.0,
        lead_in_m: 6.0 * v,
        free_vibration_s: 0.0,
        output_interval_s: 8.0 * dt,
        rigid_ground_multirate: false,
    };
    let tl = cfg.timeline(&[0.0], 24.0);
    let dx = v * dt;
    let grid = ProfileGrid::new(tl.x_max_m - tl.x_min_m + 2.0 * dx, dx, tl.x_min_m).unwrap();
    let system = PemSystem {
        guideway: Guideway::new(gp, dt).unwrap(),
        vehicle: Box::new(move || Ok(Box::new(SprungMass::new(p)?))),
        cfg,
        grid,
        taper_length_m: 0.0,
    };
    let (omega, var) = (std::f64::consts::TAU / 7.0, 2.5e-7);
    let line = Line {
        first_cell: 1,
        last_cell: 1,
        omega_rad_m: omega,
        variance_m2: var,
        width_rad_m: 0.01,
    };
    let opts = PemOptions {
        channels: vec!["mass_disp_m".into()],
        epsd_channels: vec![0],
        epsd_every: 10,
    };
    let r = pseudo_excitation(&system, &[line], &opts, &|_| {}).unwrap();
    let theta = v * omega * dt;
    let e = Complex64::from_polar(1.0, -theta);
    let d = (Complex64::new(1.0, 0.0) - e) / dt;
    let pp = (2.0 * theta.cos() - 2.0) / (dt * dt);
    let kc = Complex64::new(p.stiffness_n_m, 0.0) + p.damping_n_s_m * d;
    let h2 = (kc / (kc + p.mass_kg * pp)).norm_sqr();
    let dt_r = 8.0 * dt;
    let rate_gain = ((v * omega * dt_r).sin() / dt_r).powi(2);
    let mut checked = 0;
    for (k, &t) in r.t_s.iter().enumerate() {
        if (5.0..5.9).contains(&t) {
            let (s2, r2) = (r.variance[0][k], r.rate_variance[0][k]);
            assert!(
                (s2 - var * h2).abs() <= 1e-10 * var * h2,
                "t = {t}: {s2} vs {}",
                var * h2
            );
            let want = var * h2 * rate_gain;
            assert!((r2 - want).abs() <= 1e-9 * want, "t = {t}: {r2} vs {want}");
            checked += 1;
        }
    }
    assert!(checked > 100);
    // the continuous H differs by O(ωΔt) only
    let w = v * omega;
    let hc = Complex64::new(p.stiffness_n_m, p.damping_n_s_m * w)
        / Complex64::new(p.stiffness_n_m - p.mass_kg * w * w, p.damping_n_s_m * w);
    assert!((hc.norm_sqr() / h2 - 1.0).abs() < 5.0 * w * dt);
}
