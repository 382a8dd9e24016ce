use super::*;
use crate::vehicle::{EventKind, SampledBodyForces};

fn rigid_rail(offsets: &[f64], x_ref: f64, r_m: f64) -> Rail {
    let mut rail = Rail::zeros(offsets.len());
    for (i, s) in offsets.iter().enumerate() {
        (rail.x_m[i], rail.r_m[i]) = (x_ref + s, r_m);
    }
    rail
}

/// Runs the car on rigid ground with a uniform irregularity `r_m` for `steps` steps; returns the
/// car and the RMS of the carriage acceleration over the second half.
fn run_rigid(car: &mut MaglevCar, dt: f64, steps: usize, r_m: f64) -> f64 {
    car.prepare(dt).unwrap();
    let rail = rigid_rail(car.point_offsets_m(), -100.0, r_m);
    let mut f = vec![0.0; rail.len()];
    let mut sum2 = 0.0;
    for n in 0..steps {
        let t = n as f64 * dt;
        car.compute_forces(t, &rail, &mut f).unwrap();
        car.advance(t).unwrap();
        if n >= steps / 2 {
            sum2 += car.car_accel_m_s2().powi(2);
        }
    }
    (sum2 / (steps - steps / 2) as f64).sqrt()
}

#[test]
fn geometry_and_static_load_match_spec() {
    let p = MaglevCarParams::paper002();
    let s = p.magnet_offsets_m();
    assert_eq!(s.len(), 20);
    // Magnet 1 leads at 6.30 + 0.575; magnet 4 is bogie 1's rearmost; loaded length 13.75 m.
    assert!((s[0] - 6.875).abs() < 1e-12 && (s[3] - 5.725).abs() < 1e-12);
    assert!((s[0] - s[19] - 13.75).abs() < 1e-12);
    assert!(s.windows(2).all(|w| w[0] > w[1]));
    // Spec §3.3: F_s = 10 570.3 N.
    assert!((p.static_magnet_force_n() - 10_570.3).abs() < 0.05);
}

#[test]
fn stays_in_equilibrium_on_smooth_rigid_ground() {
    let mut car = MaglevCar::new(MaglevCarParams::paper002()).unwrap();
    let _ = run_rigid(&mut car, 5e-5, 2000, 0.0);
    // Residual force imbalance is round-off of sums of ~1e5 N: |Q| ≲ 1e-10 N.
    assert!(
        car.state().iter().all(|v| v.abs() < 1e-12),
        "{:?}",
        car.state()
    );
    assert!(car.events().is_empty());
}

/// conventions.md §2.3 at car level: a uniform +1 mm rise of the rail surface (which opens the
/// gaps) lifts every bogie and the carriage by exactly +1 mm in the steady state (F = F_s needs
/// h = h_eq; air springs back at their preload). Slowest mode: carriage bounce, decay
/// ζω = 0.388·2π·1.974 = 4.8 1/s, so after 6 s the transient is < e^{−28}.
#[test]
fn car_follows_a_positive_rail_step() {
    let mut car = MaglevCar::new(MaglevCarParams::paper002()).unwrap();
    let r = 1e-3;
    let _ = run_rigid(&mut car, 1e-4, 60_000, r);
    let y = car.state();
    for i in 0..5 {
        assert!(
            (y[2 + 2 * i] - r).abs() < 1e-9,
            "bogie {i}: {}",
            y[2 + 2 * i]
        );
        assert!(y[3 + 2 * i].abs() < 1e-9);
    }
    assert!((y[0] - r).abs() < 1e-9, "carriage {}", y[0]);
}

/// §3.8: the band-limited body forces are interpolated from their own grid, so the forcing is
/// the same function of time for every integrator Δt, and halving Δt changes the carriage
/// response only by the integrator's error. Its leading term is the first-order lag of the
/// backward-difference spring and magnet rates, relative size ωΔt/2 at the highest forcing
/// frequency: 2π·20 Hz·5e-5 s/2 = 3.1e-3 (far below the Monte Carlo error of an RMS).
#[test]
fn mass_excitation_response_is_independent_of_dt() {
    let grid_dt = 1.0 / (4.0 * 50.0);
    let n = (3.0 / grid_dt) as usize;
    let series: Vec<f64> = (0..n)
        .map(|k| {
            let t = k as f64 * grid_dt;
            (1..=20)
                .map(|j| 500.0 * (2.0 * std::f64::consts::PI * j as f64 * t + 0.7 * j as f64).sin())
                .sum()
        })
        .collect();
    let bf = SampledBodyForces::new(grid_dt, vec![series]).unwrap();
    let rms = |dt: f64| {
        let mut car = MaglevCar::new(MaglevCarParams::paper002())
            .unwrap()
            .with_body_forces(Box::new(bf.clone()));
        run_rigid(&mut car, dt, (2.5 / dt) as usize, 0.0)
    };
    let (a, b) = (rms(5e-5), rms(2.5e-5));
    assert!(a > 1e-3, "the excitation must move the carriage: {a}");
    let bound = 2.0 * std::f64::consts::PI * 20.0 * 5e-5 / 2.0;
    assert!((a - b).abs() < bound * a, "{a} vs {b}");
}

#[test]
fn contact_is_an_error_naming_time_magnet_and_station() {
    let mut car = MaglevCar::new(MaglevCarParams::paper002()).unwrap();
    car.prepare(1e-4).unwrap();
    let mut rail = rigid_rail(car.point_offsets_m(), 50.0, 0.0);
    rail.w_m[6] = -9e-3; // magnet 7 sees the rail sag by more than the gap
    let mut f = vec![0.0; 20];
    let err = car.compute_forces(1.25, &rail, &mut f).unwrap_err();
    assert!(
        matches!(err, Error::Contact { magnet: 7, .. }),
        "a contact, not a divergence: {err:?}"
    );
    let e = err.to_string();
    assert!(
        e.contains("magnet 7") && e.contains("t = 1.25") && e.contains("x = 52.862"),
        "{e}"
    );
}

#[test]
fn invalid_gain_is_refused_with_range() {
    let mut p = MaglevCarParams::paper002();
    p.magnet.kp_a_m = 1500.0; // the swapped reading of Tab. 2 (§3.5): open-loop unstable
    let e = MaglevCar::new(p).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(
        e.to_string().contains("vehicle.kp_a_m") && e.to_string().contains("3028"),
        "{e}"
    );
}

/// §2.9: the car alone allows about 9e-4 s, set by 2m_b/(4c_m) of a bogie on its magnets. The
/// per-mode estimate is that, less the stiffness's share. Beyond it the root z < −1 of the bogie
/// bounce appears in the nonlinear car as a period-2 oscillation (bounded by the magnet law):
/// after a 0.1 mm rail step it has died out at 0.95 of the limit and persists at 1.05 (the
/// threshold is sharp at 1.0).
#[test]
fn rigid_ground_step_limit_holds_for_the_nonlinear_car() {
    let mut car = MaglevCar::new(MaglevCarParams::paper002()).unwrap();
    let limit = car.rigid_ground_step_limit_s().unwrap();
    let (k_m, c_m) = car
        .params()
        .magnet
        .linearised(car.equilibrium_gap_m(), car.static_magnet_force_n());
    let (m_b, k_a, c_a) = (2230.0, 1.6e5, 1.0e4);
    assert!(limit < 2.0 * m_b / (4.0 * c_m) && limit > 8.0e-4, "{limit}");
    let bounce = crate::vehicle::lagged_damping_step_limit_s(
        (4.0 * k_m + 2.0 * k_a) / m_b,
        (4.0 * c_m + 2.0 * c_a) / m_b,
    );
    assert_eq!(
        limit.to_bits(),
        bounce.to_bits(),
        "the bogie bounce governs"
    );
    // largest |Δh| between consecutive steps over the last half second of 1.5 s
    let mut period2_amplitude = |dt: f64| -> f64 {
        car.prepare(dt).unwrap();
        let rail = rigid_rail(car.point_offsets_m(), -100.0, 1e-4);
        let mut f = vec![0.0; rail.len()];
        let mut out = vec![0.0; car.channels().len()];
        let (mut prev, mut amplitude) = (0.0, 0.0f64);
        let steps = (1.5 / dt) as usize;
        for n in 0..steps {
            let t = n as f64 * dt;
            car.compute_forces(t, &rail, &mut f).unwrap();
            car.advance(t).unwrap();
            car.record(&mut out);
            if n > 2 * steps / 3 {
                amplitude = amplitude.max((out[6] - prev).abs());
            }
            prev = out[6];
        }
        amplitude
    };
    // measured: 9e-12 (the carriage still settling) at 0.95, 3e-7 at 1.0, 4.9e-6 at 1.05
    assert!(period2_amplitude(0.95 * limit) < 1e-10);
    assert!(period2_amplitude(1.05 * limit) > 1e-6);
}

/// The magnet pass gives the same bits at every vector level the CPU offers, for the PD law
/// (with a maximum current, over a rail wave that makes it clamp at 0 A and at the maximum) and
/// for the tangent law: every force, every recorded channel and the counted events over 3000
/// steps; and the events are counted (the wave does clamp).
#[test]
fn every_simd_level_gives_the_same_bits() {
    let dt = 5e-5;
    let run = |linearised: bool, simd: Simd| {
        let mut p = MaglevCarParams::paper002();
        p.magnet.max_current_a = Some(40.0);
        let mut car = if linearised {
            MaglevCar::linearised(p).unwrap()
        } else {
            MaglevCar::new(p).unwrap()
        };
        car.simd = simd;
        car.prepare(dt).unwrap();
        let mut rail = rigid_rail(car.point_offsets_m(), -100.0, 0.0);
        let (mut f, mut out) = (vec![0.0; rail.len()], vec![0.0; car.channels().len()]);
        let mut bits = Vec::new();
        for n in 0..3000 {
            let t = n as f64 * dt;
            for (m, r) in rail.r_m.iter_mut().enumerate() {
                *r = 1e-3 * (2.0 * std::f64::consts::PI * 30.0 * t + 0.4 * m as f64).sin();
            }
            car.compute_forces(t, &rail, &mut f).unwrap();
            car.advance(t).unwrap();
            car.record(&mut out);
            bits.extend(f.iter().chain(&out).map(|v| v.to_bits()));
        }
        (bits, car.events().to_vec())
    };
    for linearised in [false, true] {
        let (base, events) = run(linearised, Simd::baseline());
        let clamped = |kind| events.iter().any(|e| e.kind == kind);
        assert_eq!(clamped(EventKind::CurrentClampedAtZero), !linearised);
        assert_eq!(clamped(EventKind::CurrentClampedAtMax), !linearised);
        for simd in Simd::available() {
            assert_eq!(
                run(linearised, simd),
                (base.clone(), events.clone()),
                "{simd:?}"
            );
        }
    }
}
