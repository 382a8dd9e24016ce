//! Closed-form validation of the coupled runner (model-vfife.md §4.3, §5). The halving study of
//! the element length and the time step is in `tests/convergence.rs`.

use super::*;
use crate::guideway::moving_load_series::MovingLoadSeries;
use crate::guideway::{Guideway, GuidewayParams, SpanModel};
use crate::vehicle::{MaglevCar, MaglevCarParams, MovingForces, Vehicle};
use std::f64::consts::PI;

const W_N: f64 = 211_405.5;

fn one_span(le: f64, damping_ratio: f64) -> GuidewayParams {
    GuidewayParams {
        spans: 1,
        damping_ratio,
        ..GuidewayParams::paper002(le)
    }
}

/// VFIFE passage of one force over one span, recorded at every step, force entering at t = 0.
fn force_passage(p: &GuidewayParams, alpha: f64, dt_factor: f64, free_s: f64) -> PassageResult {
    let f1 = p.omega_bare_rad_s(1) / (2.0 * PI);
    let v = alpha * 2.0 * f1 * p.span_length_m;
    let dt = choose_time_step_s(p, None, 0.8 * dt_factor).unwrap();
    let mut g = Guideway::new(p.clone(), dt).unwrap();
    let mut veh = MovingForces::new(W_N, 1, 0.0).unwrap();
    let cfg = PassageConfig {
        speed_m_s: v,
        start_clearance_m: 0.0,
        lead_in_m: 0.0,
        free_vibration_s: free_s,
        output_interval_s: 0.0,
        rigid_ground_multirate: false,
    };
    run_passage(&mut g, &mut veh, &Smooth, &cfg).unwrap()
}

fn min_of(x: &[f64]) -> f64 {
    x.iter().copied().fold(f64::MAX, f64::min)
}

/// Done-means: maximum mid-span deflection of a constant force crossing one span vs Frýba's
/// series (40 modes; truncation ~ 1/40⁴), undamped and damped, α = 0.1, 0.5, 1.0, within 1 %.
/// Window: the crossing plus 2 periods of free vibration (the α = 0.5 extreme lies after exit).
#[test]
fn moving_force_matches_fryba() {
    for damping in [0.0, 0.035] {
        let p = one_span(1.0, damping);
        let t1 = 2.0 * PI / p.omega_bare_rad_s(1);
        for alpha in [0.1, 0.5, 1.0] {
            let res = force_passage(&p, alpha, 1.0, 2.0 * t1);
            let v = alpha * p.omega_bare_rad_s(1) / PI * p.span_length_m;
            let fr = MovingLoadSeries::new(&p, v, 0.0, &[0.0], &[W_N], 40).unwrap();
            let exact: Vec<f64> = res
                .t_s
                .iter()
                .map(|&t| fr.span_response(0, t).mid_displacement_m)
                .collect();
            let got = min_of(res.channel("span1_mid_disp_m").unwrap());
            let want = min_of(&exact);
            let err = (got - want).abs() / want.abs();
            eprintln!(
                "Frýba ξ={damping} α={alpha}: VFIFE {got:.6e} m, series {want:.6e} m, rel. error {err:.2e}"
            );
            assert!(err < 0.01, "ξ={damping} α={alpha}: {got:e} vs {want:e}");
        }
    }
}

/// §4.3 headline facts, undamped: at α = 1 the exit deflection is −v₀π/2 = −1.548·PL³/(48EI);
/// the mode-1 residual amplitude A₁ = 2v₀α|cos(π/2α)|/|1 − α²| vanishes at α = 1/3.
#[test]
fn resonance_and_residual_cancellation() {
    let p = one_span(1.0, 0.0);
    let static_mid = W_N * p.span_length_m.powi(3) / (48.0 * p.ei_n_m2);
    let v0 = 2.0 * W_N * p.span_length_m.powi(3) / (PI.powi(4) * p.ei_n_m2);
    let t1 = 2.0 * PI / p.omega_bare_rad_s(1);
    let res = force_passage(&p, 1.0, 1.0, 0.0);
    let got = min_of(res.channel("span1_mid_disp_m").unwrap());
    assert!(
        (got / static_mid + 1.548).abs() < 0.01 * 1.548,
        "{}",
        got / static_mid
    );

    let residual = |alpha: f64| {
        let res = force_passage(&p, alpha, 1.0, 2.0 * t1);
        let t_exit = res.t_s.last().unwrap() - 2.0 * t1;
        let d = res.channel("span1_mid_disp_m").unwrap();
        res.t_s
            .iter()
            .zip(d)
            .filter(|(t, _)| **t > t_exit)
            .map(|(_, u)| u.abs())
            .fold(0.0, f64::max)
    };
    let a1 =
        |alpha: f64| 2.0 * v0 * alpha * (PI / (2.0 * alpha)).cos().abs() / (1.0 - alpha * alpha);
    let (r3, r5) = (residual(1.0 / 3.0), residual(0.5));
    eprintln!(
        "residual: α=1/3 {r3:.3e} m, α=0.5 {r5:.3e} m (A₁ = {:.3e} m), v₀ = {v0:.3e} m",
        a1(0.5)
    );
    // α = 0.5: A₁ dominates; higher modes add < 1 % of v₀ at mid-span.
    assert!((r5 - a1(0.5)).abs() < 0.01 * v0, "{r5:e} vs {:e}", a1(0.5));
    // α = 1/3: A₁ = 0. What is left: mode 3 (A₃ ≲ 2v₀α/(3·9·8)·… ≈ 0.3 % v₀) and the shift of
    // the discrete f₁ (0.07 %, §5) times dA₁/dα = π/(α(1−α²)) = 10.6 v₀: 0.25 % v₀. Bound 1 % v₀.
    assert!(
        r3 < 0.01 * v0,
        "residual at α = 1/3: {r3:e} m = {} v₀",
        r3 / v0
    );
}

/// Spec §5: static mid-span u_y of span 3 with the car centred (20 loads P_y = −F_s) is
/// −1.593 mm, the superposition of u_y = −P b x (L² − b² − x²)/(6LEI) (x ≤ x_P). Checked three
/// ways: the closed form against the printed value, the linear FE solve (nodally exact) against
/// the closed form, and the VFIFE span relaxed to rest under the loads (done-means: 0.5 %).
#[test]
fn static_deflection_under_the_car() {
    let car = MaglevCarParams::paper002();
    let f_s = car.static_magnet_force_n();
    let p = one_span(1.0, 0.99);
    let (l, ei) = (p.span_length_m, p.ei_n_m2);
    let loads: Vec<f64> = car.magnet_offsets_m().iter().map(|s| l / 2.0 + s).collect();
    let x = l / 2.0;
    let closed: f64 = loads
        .iter()
        .map(|&xp| {
            let (a, b) = if x <= xp { (x, l - xp) } else { (l - x, xp) };
            -f_s * b * a * (l * l - b * b - a * a) / (6.0 * l * ei)
        })
        .sum();
    assert!((closed + 1.593e-3).abs() < 0.0005e-3, "{closed:e}");
    let fe = SpanModel::new(&p)
        .unwrap()
        .static_displacement(&loads.iter().map(|&xp| (xp, -f_s)).collect::<Vec<_>>())
        .unwrap();
    assert!((fe[3 * 12 + 1] - closed).abs() < 1e-9 * closed.abs());
    let dt = choose_time_step_s(&p, None, 0.8).unwrap();
    let mut g = Guideway::new(p, dt).unwrap();
    for _ in 0..(0.6 / dt) as usize {
        for &xp in &loads {
            g.add_point_load(xp, -f_s);
        }
        g.advance();
    }
    let got = g.mid_displacement_m(0);
    eprintln!("static mid-span u_y: VFIFE {got:.6e} m, closed form {closed:.6e} m");
    assert!((got - closed).abs() < 5e-3 * closed.abs());
}

/// §4.2 limit v → 0: the sprung mass tends to the static load P = m_v g. At v = 2 m/s
/// (α = v/(2f₁L) = 0.0058) the dynamic increment of the mid-span deflection is O(α) (Frýba,
/// §4.3) and the mass's 2 Hz bounce is excited only by the slowly varying deflection; bound 1 %.
#[test]
fn slow_sprung_mass_gives_the_static_deflection() {
    use crate::vehicle::{SprungMass, SprungMassParams};
    let p = one_span(1.0, 0.035);
    let dt = choose_time_step_s(&p, None, 0.8).unwrap();
    let mut g = Guideway::new(p.clone(), dt).unwrap();
    let sp = SprungMassParams {
        mass_kg: 4310.0,
        stiffness_n_m: 6.806e5,
        damping_n_s_m: 1.083e4,
        gravity_m_s2: 9.81,
    };
    let mut veh = SprungMass::new(sp).unwrap();
    let cfg = PassageConfig {
        free_vibration_s: 0.0,
        ..PassageConfig::standard(2.0, 0.0)
    };
    let res = run_passage(&mut g, &mut veh, &Smooth, &cfg).unwrap();
    let got = min_of(res.channel("span1_mid_disp_m").unwrap());
    let want = -sp.mass_kg * 9.81 * p.span_length_m.powi(3) / (48.0 * p.ei_n_m2);
    eprintln!("slow sprung mass: {got:.6e} m vs static {want:.6e} m");
    assert!(
        (got - want).abs() < 0.01 * want.abs(),
        "{got:e} vs {want:e}"
    );
    assert!(res.events.is_empty(), "no loss of contact expected");
}

/// §2.9: the coupled nonlinear run is stable just below Δt_crit (0.98·Δt_crit).
#[test]
fn coupled_run_is_stable_just_below_the_limit() {
    let p = one_span(1.0, 0.035);
    let dt = choose_time_step_s(&p, None, 0.98).unwrap();
    let mut g = Guideway::new(p, dt).unwrap();
    let mut car = MaglevCar::new(MaglevCarParams::paper002()).unwrap();
    let cfg = PassageConfig {
        free_vibration_s: 0.5,
        ..PassageConfig::standard(100.0 / 3.6, 1e-3)
    };
    let r = run_passage(&mut g, &mut car, &Smooth, &cfg).unwrap();
    let u = min_of(r.channel("span1_mid_disp_m").unwrap());
    assert!(u > -2.0e-3 && u < -1.5e-3, "{u}");
}

/// Done-means (issue 14): the paper-002 car's 20 levitation forces, as a `moving_force` layout of
/// constant F_s = W/20 at the magnet offsets, over 5 spans with 1 m elements, ζ = 0.035, at
/// 60 km/h, against the closed-form modal series (mode-acceleration form, 24 modes per span):
/// every span's mid-span deflection and end rotations within 3e-4 of the channel's peak over the
/// whole run, free vibration included.
#[test]
fn twenty_force_layout_matches_the_modal_series() {
    let p = GuidewayParams::paper002(1.0);
    let car = MaglevCarParams::paper002();
    let offsets = MaglevCar::new(car.clone())
        .unwrap()
        .point_offsets_m()
        .to_vec();
    let forces = vec![car.static_magnet_force_n(); offsets.len()];
    assert_eq!(offsets.len(), 20);
    let v = 60.0 / 3.6;
    let dt = choose_time_step_s(&p, None, 0.8).unwrap();
    let mut veh = MovingForces::with_layout(offsets.clone(), forces.clone()).unwrap();
    let cfg = PassageConfig::standard(v, 1e-3);
    let res = run_passage(
        &mut Guideway::new(p.clone(), dt).unwrap(),
        &mut veh,
        &Smooth,
        &cfg,
    )
    .unwrap();
    let series = MovingLoadSeries::new(&p, v, res.start_position_m, &offsets, &forces, 24).unwrap();
    let exact: Vec<Vec<_>> = (0..p.spans)
        .map(|k| {
            res.t_s
                .iter()
                .map(|&t| series.span_response(k, t))
                .collect()
        })
        .collect();
    let mut worst: f64 = 0.0;
    for (k, exact) in exact.iter().enumerate() {
        type Pick = fn(&crate::guideway::moving_load_series::SpanResponse) -> f64;
        let picks: [(&str, Pick); 3] = [
            ("mid_disp_m", |r| r.mid_displacement_m),
            ("start_rot_rad", |r| r.start_rotation_rad),
            ("end_rot_rad", |r| r.end_rotation_rad),
        ];
        for (name, pick) in picks {
            let got = res.channel(&format!("span{}_{name}", k + 1)).unwrap();
            let want: Vec<f64> = exact.iter().map(pick).collect();
            let peak = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let err = got
                .iter()
                .zip(&want)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
                / peak;
            eprintln!(
                "span{} {name}: peak {peak:.4e}, max error / peak {err:.2e}",
                k + 1
            );
            worst = worst.max(err);
        }
    }
    assert!(worst <= 3e-4, "{worst:e}");
}
