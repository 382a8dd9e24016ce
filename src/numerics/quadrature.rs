//! Quadrature rules.
//!
//! Node and weight tables are quoted to the digits of the standard tables.
//!
//! - [`gauss_legendre_8`]: fixed 8-point Gauss–Legendre on one interval (the cell rule of
//!   spectra.md §5.2).
//! - [`adaptive_gauss_kronrod`]: adaptive 7/15-point Gauss–Kronrod with interval bisection, used
//!   as the independent reference for band variances and analytic spectral moments.

/// 8-point Gauss–Legendre nodes on [−1, 1] (positive half; the rule is symmetric).
#[allow(clippy::excessive_precision)]
const GL8_NODES: [f64; 4] = [
    0.183_434_642_495_649_8,
    0.525_532_409_916_329_0,
    0.796_666_477_413_626_7,
    0.960_289_856_497_536_3,
];
/// Weights matching [`GL8_NODES`].
#[allow(clippy::excessive_precision)]
const GL8_WEIGHTS: [f64; 4] = [
    0.362_683_783_378_362_0,
    0.313_706_645_877_887_3,
    0.222_381_034_453_374_5,
    0.101_228_536_290_376_3,
];

/// ∫_a^b f(x) dx by 8-point Gauss–Legendre (exact for polynomials of degree ≤ 15).
pub fn gauss_legendre_8(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let mid = 0.5 * (a + b);
    let half = 0.5 * (b - a);
    let mut sum = 0.0;
    for (x, w) in GL8_NODES.iter().zip(GL8_WEIGHTS) {
        sum += w * (f(mid - half * x) + f(mid + half * x));
    }
    sum * half
}

/// Kronrod 15-point nodes on [0, 1] (odd indices are the embedded 7-point Gauss nodes).
#[allow(clippy::excessive_precision)]
const K15_NODES: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
#[allow(clippy::excessive_precision)]
const K15_WEIGHTS: [f64; 8] = [
    0.022_935_322_010_529_2,
    0.063_092_092_629_979_0,
    0.104_790_010_322_250_2,
    0.140_653_259_715_525_9,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_8,
];
#[allow(clippy::excessive_precision)]
const G7_WEIGHTS: [f64; 4] = [
    0.129_484_966_168_869_7,
    0.279_705_391_489_276_7,
    0.381_830_050_505_118_9,
    0.417_959_183_673_469_4,
];

/// One Gauss–Kronrod 7/15 panel: (Kronrod estimate, |Kronrod − Gauss|).
fn gk15(f: &impl Fn(f64) -> f64, a: f64, b: f64) -> (f64, f64) {
    let mid = 0.5 * (a + b);
    let half = 0.5 * (b - a);
    let fc = f(mid);
    let mut k = K15_WEIGHTS[7] * fc;
    let mut g = G7_WEIGHTS[3] * fc;
    for i in 0..7 {
        let dx = half * K15_NODES[i];
        let s = f(mid - dx) + f(mid + dx);
        k += K15_WEIGHTS[i] * s;
        if i % 2 == 1 {
            g += G7_WEIGHTS[i / 2] * s;
        }
    }
    (k * half, ((k - g) * half).abs())
}

/// ∫_a^b f(x) dx by adaptive Gauss–Kronrod 7/15 to relative tolerance `rel_tol`.
///
/// Panels are bisected (worst error first) until the summed error estimate is below
/// `rel_tol·|I|` or 10 000 panels exist. Integrable end-point singularities are not expected
/// here; callers split the interval at known breakpoints.
pub fn adaptive_gauss_kronrod(f: impl Fn(f64) -> f64, a: f64, b: f64, rel_tol: f64) -> f64 {
    let (i0, e0) = gk15(&f, a, b);
    let mut panels = vec![(a, b, i0, e0)];
    loop {
        let total: f64 = panels.iter().map(|p| p.2).sum();
        let err: f64 = panels.iter().map(|p| p.3).sum();
        if err <= rel_tol * total.abs() || panels.len() >= 10_000 {
            return total;
        }
        let worst = panels
            .iter()
            .enumerate()
            .max_by(|x, y| x.1.3.total_cmp(&y.1.3))
            .map(|(i, _)| i)
            .unwrap_or(0);
        let (pa, pb, _, _) = panels.swap_remove(worst);
        let pm = 0.5 * (pa + pb);
        let (il, el) = gk15(&f, pa, pm);
        let (ir, er) = gk15(&f, pm, pb);
        panels.push((pa, pm, il, el));
        panels.push((pm, pb, ir, er));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn gauss_legendre_is_exact_for_degree_15() {
        let f = |x: f64| x.powi(15) + 3.0 * x.powi(14) - x + 2.0;
        let exact = |x: f64| x.powi(16) / 16.0 + 3.0 * x.powi(15) / 15.0 - x * x / 2.0 + 2.0 * x;
        assert_relative_eq!(
            gauss_legendre_8(f, -0.3, 1.7),
            exact(1.7) - exact(-0.3),
            max_relative = 1e-13
        );
    }

    #[test]
    fn adaptive_integrates_a_peaked_function() {
        // ∫_0^∞-like: ∫_0^100 1/(1+x²) dx = atan(100)
        let v = adaptive_gauss_kronrod(|x| 1.0 / (1.0 + x * x), 0.0, 100.0, 1e-12);
        assert_relative_eq!(v, 100f64.atan(), max_relative = 1e-11);
        let v = adaptive_gauss_kronrod(|x| (-x * x / 2e-4).exp(), -1.0, 1.0, 1e-12);
        assert_relative_eq!(
            v,
            (2e-4 * std::f64::consts::PI).sqrt(),
            max_relative = 1e-11
        );
    }
}
