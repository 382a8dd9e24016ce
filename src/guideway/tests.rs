use super::*;

/// Exactly zero (the supports and sleeping spans are set, not computed).
fn zero(v: f64) -> bool {
    v.abs() < f64::MIN_POSITIVE
}

fn single_span(le: f64, damping_ratio: f64) -> GuidewayParams {
    GuidewayParams {
        spans: 1,
        damping_ratio,
        ..GuidewayParams::paper002(le)
    }
}

/// Done-means: undamped, force-free guideway conserves energy over 10⁵ steps.
///
/// Started at rest in the exact discrete mode 1 with 10 µm mid-span amplitude (the geometric
/// bending–axial coupling, ∝ amplitude², is then ~1e-14 relative; at 1 mm it measurably adds
/// 4e-4·s² through the high-frequency axial modes), the central difference makes E_n = E₀[1 − s² sin²(ω̃t_n)] with
/// s = ω₁Δt/2 exactly: E_n never exceeds E₀, its deficit never exceeds s² and reaches s²
/// whenever sin² ≈ 1; no secular drift.
#[test]
fn undamped_free_vibration_conserves_energy() {
    let p = single_span(1.0, 0.0);
    let model = SpanModel::new(&p).unwrap();
    let mode1 = model
        .bare_modes()
        .unwrap()
        .into_iter()
        .find(|m| m.kind == BareModeKind::Bending)
        .unwrap();
    let dt = 0.8 * critical_time_step_s(&p).unwrap();
    let mut g = Guideway::new(p.clone(), dt).unwrap();
    let n = p.elements_per_span() + 1;
    let amp = 1e-5 / mode1.shape[3 * (n / 2) + 1].abs();
    let pick = |k: usize| -> Vec<f64> { (0..n).map(|i| amp * mode1.shape[3 * i + k]).collect() };
    g.start_from_rest(&pick(0), &pick(1), &pick(2)).unwrap();
    let s = 2.0 * std::f64::consts::PI * mode1.frequency_hz * dt / 2.0;
    let s2 = s * s;
    let mut older = (g.ux_prev.clone(), g.uy_prev.clone(), g.beta_prev.clone());
    let mut e0 = None;
    let (mut max_deficit, mut max_excess) = (0.0f64, 0.0f64);
    for _ in 0..100_000 {
        let strain = g.strain_energy_j();
        let (ux, uy, b) = (g.ux.clone(), g.uy.clone(), g.beta.clone());
        g.advance();
        let e = strain + g.kinetic_energy_central_j((&older.0, &older.1, &older.2));
        let e0 = *e0.get_or_insert(e);
        max_deficit = max_deficit.max((e0 - e) / e0);
        max_excess = max_excess.max((e - e0) / e0);
        older = (ux, uy, b);
    }
    // Round-off over 1e5 steps of O(1e-16) relative each: < 1e-10.
    assert!(max_excess < 1e-10, "excess {max_excess:e}");
    assert!(
        max_deficit < s2 * (1.0 + 1e-4) + 1e-10,
        "deficit {max_deficit:e} vs s² {s2:e}"
    );
    assert!(
        max_deficit > 0.99 * s2,
        "deficit {max_deficit:e} vs s² {s2:e}"
    );
}

/// Dynamic relaxation (critically damped mode 1) of the VFIFE span under a central point load
/// converges to the linear static solution −PL³/(48EI): the reverse-motion forces are the frame
/// stiffness. Residual of mode j after t: ~ e^{−a₀t/2}; at t = 0.6 s that is < 1e-11.
#[test]
fn relaxation_under_point_load_reaches_static_deflection() {
    let p = single_span(1.0, 0.99);
    let dt = 0.8 * critical_time_step_s(&p).unwrap();
    let mut g = Guideway::new(p.clone(), dt).unwrap();
    let load = 1.0e5;
    let steps = (0.6 / dt) as usize;
    for _ in 0..steps {
        g.add_point_load(12.0, -load);
        g.advance();
    }
    let want = -load * 24f64.powi(3) / (48.0 * p.ei_n_m2);
    let got = g.mid_displacement_m(0);
    // Geometric nonlinearity at strain ~1e-5: ~1e-6 relative.
    assert!(
        (got - want).abs() < 1e-5 * want.abs(),
        "{got:e} vs {want:e}"
    );
    // End rotations ∓PL²/(16EI).
    let rot = load * 24f64.powi(2) / (16.0 * p.ei_n_m2);
    assert!((g.start_rotation_rad(0) + rot).abs() < 1e-5 * rot);
    assert!((g.end_rotation_rad(0) - rot).abs() < 1e-5 * rot);
}

#[test]
fn unloaded_spans_stay_at_rest_and_supports_hold() {
    let p = GuidewayParams::paper002(1.0);
    let dt = 0.8 * critical_time_step_s(&p).unwrap();
    let mut g = Guideway::new(p, dt).unwrap();
    for _ in 0..2000 {
        g.add_point_load(30.0, -1e5); // span 2 only
        g.advance();
    }
    let n_p = g.elements_per_span() + 1;
    let (ux, uy, _) = g.state();
    for k in [0, 2, 3, 4] {
        assert!(uy[k * n_p..(k + 1) * n_p].iter().all(|&v| zero(v)));
    }
    assert!(g.mid_displacement_m(1) < 0.0);
    assert!(zero(uy[n_p]));
    assert!(zero(ux[n_p]));
    assert!(zero(uy[2 * n_p - 1]));
    assert_eq!(g.deflection_and_slope(-1.0), (0.0, 0.0));
    assert_eq!(g.deflection_and_slope(120.0), (0.0, 0.0));
}

#[test]
fn time_step_above_limit_is_refused_with_the_limit() {
    let p = GuidewayParams::paper002(1.0);
    let dt_crit = critical_time_step_s(&p).unwrap();
    let e = Guideway::new(p, 1.01 * dt_crit).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains(&format!("{dt_crit:.4e}")), "{e}");
}

/// Joint rule of §2.10: x exactly at a joint belongs to the span that starts there.
#[test]
fn joints_belong_to_the_next_span() {
    let g = Guideway::new(GuidewayParams::paper002(1.0), 1e-5).unwrap();
    let mp = g.locate(24.0).unwrap();
    assert_eq!((mp.span, mp.particle), (1, 25));
    assert!(zero(mp.xi));
    let mp = g.locate(23.999_999).unwrap();
    assert_eq!((mp.span, mp.particle), (0, 23));
    assert!(g.locate(120.0).is_none() && g.locate(-1e-12).is_none());
}

/// `locate` gives the span, particle and ξ of the saturating-cast formula it replaced
/// (span = ⌊x/L⌋ as usize, e = ⌊x_l/l_e⌋ as usize, both capped), bit for bit: at every joint and
/// element end, one ulp either side, at ±0 and just inside both ends, with 1 m and 0.3 m elements
/// (whose quotients round).
#[test]
fn locate_equals_the_cast_formula_at_every_mesh_boundary() {
    for le in [1.0, 0.3] {
        let g = Guideway::new(GuidewayParams::paper002(le), 1e-6).unwrap();
        let (l, spans, n_e) = (g.params.span_length_m, g.params.spans, g.n_e);
        let by_casts = |x: f64| -> Option<(usize, usize, u64)> {
            if !(x >= 0.0 && x < g.length_m()) {
                return None;
            }
            let span = ((x / l) as usize).min(spans - 1);
            let s = (x - span as f64 * l) / g.element_length;
            let e = (s as usize).min(n_e - 1);
            Some((span, span * (n_e + 1) + e, (s - e as f64).to_bits()))
        };
        let mut xs = vec![
            -0.0,
            0.0,
            f64::MIN_POSITIVE,
            g.length_m().next_down(),
            g.length_m(),
        ];
        for k in 0..spans {
            for e in 0..=n_e {
                let x = k as f64 * l + e as f64 * g.params.element_length_m;
                xs.extend([x.next_down(), x, x.next_up()]);
            }
        }
        for x in xs {
            let got = g
                .locate(x)
                .map(|mp| (mp.span, mp.particle, mp.xi.to_bits()));
            assert_eq!(got, by_casts(x), "l_e = {le}, x = {x:e}");
        }
    }
}

/// Consecutive active spans advanced as one chain give every particle the bits of advancing
/// each span alone: spans 1, 2, 4, 5 active (two chains), loaded near the joints, 50 steps.
#[test]
fn chained_spans_advance_as_each_span_alone() {
    let p = GuidewayParams::paper002(1.0);
    let dt = 0.8 * critical_time_step_s(&p).unwrap();
    let mut chained = Guideway::new(p, dt).unwrap();
    let n_p = chained.elements_per_span() + 1;
    deform_every_span(&mut chained, 70);
    chained.active = vec![true, true, false, true, true];
    let mut alone = chained.clone();
    let start = chained.clone();
    for n in 0..50 {
        for g in [&mut chained, &mut alone] {
            g.add_point_load(47.9 - 0.01 * n as f64, -2e5);
            g.add_point_load(72.0 + 0.01 * n as f64, -1e5);
        }
        chained.advance();
        for k in [0, 1, 3, 4] {
            alone.advance_spans(k..k + 1);
        }
        std::mem::swap(&mut alone.ux, &mut alone.ux_prev);
        std::mem::swap(&mut alone.uy, &mut alone.uy_prev);
        std::mem::swap(&mut alone.beta, &mut alone.beta_prev);
    }
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for (a, b) in [
        (&chained.ux, &alone.ux),
        (&chained.uy, &alone.uy),
        (&chained.beta, &alone.beta),
    ] {
        assert_eq!(bits(a), bits(b));
    }
    assert_eq!(chained.span_updates(), 4 * 50);
    for k in [0, 1, 3, 4] {
        let span = k * n_p..(k + 1) * n_p;
        assert!(chained.uy[span.clone()] != start.uy[span], "span {k} moves");
    }
    let span3 = 2 * n_p..3 * n_p;
    assert_eq!(
        bits(&chained.uy[span3.clone()]),
        bits(&start.uy_prev[span3]),
        "span 3 stays"
    );
}

/// Random span state X of `n_p` particles: small displacements (inside the fast path's range)
/// plus, at two particles, a large vertical and a large axial offset (outside it).
fn random_deformed_span(n_p: usize, seed: u64) -> [Vec<f64>; 3] {
    use rand::{RngExt, SeedableRng, rngs::ChaCha8Rng};
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut draw = |scale: f64| -> Vec<f64> {
        (0..n_p)
            .map(|_| scale * rng.random_range(-1.0..1.0))
            .collect()
    };
    let (mut ux, mut uy, beta) = (draw(1e-5), draw(2e-3), draw(3e-3));
    // Far outside, where the truncated series would be off by ~1e-5 relative: |sin φ| ≈ 0.3 on
    // elements 4 and 5, |y| ≈ 0.1 on elements 11 and 12.
    uy[5] += 0.3;
    ux[12] += 0.05;
    [ux, uy, beta]
}

/// Every span of `g` in a [`random_deformed_span`] state (seeds `seed`, `seed` + 1, …), at
/// rest: X_{n−1} = X_n.
fn deform_every_span(g: &mut Guideway, seed: u64) {
    let n_p = g.elements_per_span() + 1;
    let spans: Vec<_> = (0..g.params.spans)
        .map(|k| random_deformed_span(n_p, seed + k as u64))
        .collect();
    for d in 0..3 {
        let all: Vec<f64> = spans.iter().flat_map(|s| s[d].clone()).collect();
        let (x, x_prev) = match d {
            0 => (&mut g.ux, &mut g.ux_prev),
            1 => (&mut g.uy, &mut g.uy_prev),
            _ => (&mut g.beta, &mut g.beta_prev),
        };
        x.copy_from_slice(&all);
        x_prev.copy_from_slice(&all);
    }
}

/// The vectorised element pass equals the per-element `Section::particle_forces` (fast series
/// or exact formulas per element) on a state with elements on both sides of the fast range.
#[test]
fn element_pass_matches_per_element_forces() {
    let p = single_span(1.0, 0.035);
    let sec = linear::section(&p);
    let n_e = p.elements_per_span();
    let x = random_deformed_span(n_e + 1, 11);
    let dofs = |e: usize| {
        [
            x[0][e],
            x[1][e],
            x[2][e],
            x[0][e + 1],
            x[1][e + 1],
            x[2][e + 1],
        ]
    };
    let outside = (0..n_e)
        .filter(|&e| !sec.deformation_fast(&dofs(e)).1)
        .count();
    assert!(outside >= 4 && outside < n_e, "{outside} of {n_e} outside");
    let mut f = SpanForces::new(n_e + 1);
    element_pass(&sec, [&x[0], &x[1], &x[2]], &mut f);
    let (pad, last) = (0, n_e + 1);
    for v in [&f.fx, &f.fy, &f.neg_m1, &f.m2] {
        assert!(zero(v[pad]) && zero(v[last]));
    }
    for e in 0..n_e {
        let want = sec.particle_forces(&dofs(e));
        let got = [f.fx[e + 1], f.fy[e + 1], f.neg_m1[e + 1]];
        let got = [got[0], got[1], got[2], -got[0], -got[1], -f.m2[e + 1]];
        let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..6 {
            assert!(
                (got[i] - want[i]).abs() <= 1e-12 * scale,
                "element {e}, dof {i}: {} vs {}",
                got[i],
                want[i]
            );
        }
    }
}

/// One `advance` equals X_{n+1} = c₁(2X_n + Δt²(F_ext + F_int)/M) − c₂X_{n−1} with F_int
/// assembled from the per-element `Section::particle_forces` (§2.6–2.7), supports imposed, on
/// every span.
#[test]
fn advance_matches_per_element_assembly() {
    let p = GuidewayParams::paper002(1.0);
    let dt = 0.8 * critical_time_step_s(&p).unwrap();
    let mut g = Guideway::new(p.clone(), dt).unwrap();
    let n_p = g.elements_per_span() + 1;
    let spans: Vec<_> = (0..p.spans)
        .map(|k| random_deformed_span(n_p, 20 + k as u64))
        .collect();
    let all = |d: usize| -> Vec<f64> { spans.iter().flat_map(|s| s[d].clone()).collect() };
    let (ux, uy, beta) = (all(0), all(1), all(2));
    g.ux.copy_from_slice(&ux);
    g.uy.copy_from_slice(&uy);
    g.beta.copy_from_slice(&beta);
    g.ux_prev.copy_from_slice(&uy);
    g.uy_prev.copy_from_slice(&beta);
    g.beta_prev.copy_from_slice(&ux);
    g.active.fill(true);
    g.add_point_load(30.3, -2e5);
    g.add_point_load(71.9, -1e5);
    let mut want = g.clone();
    want.accumulate_internal_forces();
    let (c1, c2) = (g.c1, g.c2);
    let next = |x: &[f64], prev: &[f64], f: &[f64], dt2_m: &[f64]| -> Vec<f64> {
        (0..x.len())
            .map(|i| c1 * (2.0 * x[i] + dt2_m[i] * f[i]) - c2 * prev[i])
            .collect()
    };
    let mut w_ux = next(&want.ux, &want.ux_prev, &want.fx, &want.dt2_over_m);
    let mut w_uy = next(&want.uy, &want.uy_prev, &want.fy, &want.dt2_over_m);
    let w_beta = next(&want.beta, &want.beta_prev, &want.mz, &want.dt2_over_j);
    for k in 0..p.spans {
        w_ux[k * n_p] = 0.0;
        w_uy[k * n_p] = 0.0;
        w_uy[(k + 1) * n_p - 1] = 0.0;
    }
    g.advance();
    let (ux1, uy1, beta1) = g.state();
    for (got, want) in [(ux1, &w_ux), (uy1, &w_uy), (beta1, &w_beta)] {
        for i in 0..got.len() {
            let tol = 1e-12 * (want[i].abs() + ux[i].abs() + uy[i].abs() + beta[i].abs());
            assert!(
                (got[i] - want[i]).abs() <= tol,
                "{i}: {} vs {}",
                got[i],
                want[i]
            );
        }
    }
    assert!(g.fx.iter().chain(&g.fy).chain(&g.mz).all(|&v| zero(v)));
}

/// Every vector level the CPU offers gives the baseline's bits: 200 steps of all five spans
/// from a state with elements on both sides of the fast range, under moving point loads.
#[test]
fn every_simd_level_gives_the_same_bits() {
    let p = GuidewayParams::paper002(1.0);
    let dt = 0.8 * critical_time_step_s(&p).unwrap();
    let mut base = Guideway::new(p, dt).unwrap();
    deform_every_span(&mut base, 40);
    base.active.fill(true);
    base.simd = Simd::baseline();
    let levels = Simd::available();
    assert!(levels.contains(&Simd::detect()));
    let mut others: Vec<Guideway> = levels
        .into_iter()
        .skip(1)
        .map(|simd| Guideway {
            simd,
            ..base.clone()
        })
        .collect();
    for n in 0..200 {
        for g in std::iter::once(&mut base).chain(others.iter_mut()) {
            g.add_point_load(30.3 + 0.01 * n as f64, -2e5);
            g.add_point_load(71.9 - 0.02 * n as f64, -1e5);
            g.advance();
        }
    }
    let bits = |g: &Guideway| -> Vec<u64> {
        let (ux, uy, beta) = g.state();
        ux.iter()
            .chain(uy)
            .chain(beta)
            .map(|v| v.to_bits())
            .collect()
    };
    assert!(base.uy.iter().any(|v| v.abs() > 1e-4), "the state moves");
    for g in &others {
        assert_eq!(bits(g), bits(&base), "{:?}", g.simd);
    }
}
