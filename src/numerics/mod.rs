//! Small numerical building blocks shared by the physics: quadrature, Levenberg–Marquardt,
//! FFT-friendly sizes and the run-time choice of vector instructions.

pub mod eigen;
pub mod linear_sde;
pub mod lm;
pub mod optimize;
pub mod quadrature;
pub mod simd;

/// Median of `v` (the mean of the two middle values for an even count); sorts `v`.
pub fn median(v: &mut [f64]) -> f64 {
    v.sort_unstable_by(f64::total_cmp);
    median_of_sorted(v)
}

/// Median of `v`, already sorted ascending.
pub fn median_of_sorted(v: &[f64]) -> f64 {
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The smallest 5-smooth integer (2^a·3^b·5^c) ≥ `n` (spectra.md §5.2, analysis.md §15).
///
/// FFTs of such lengths are fast; an awkward length costs 6–13×.
pub fn next_5_smooth(n: usize) -> usize {
    let mut m = n.max(1);
    loop {
        let mut r = m;
        for p in [2, 3, 5] {
            while r.is_multiple_of(p) {
                r /= p;
            }
        }
        if r == 1 {
            return m;
        }
        m += 1;
    }
}

/// The integer-valued `v` ∈ [−0, 2⁵²) as usize, exactly: adding 2⁵² puts the integer in the
/// mantissa bits. Unlike `as`, it has no saturation or NaN to handle, so a loop of it
/// vectorises (an index computed in f64, e.g. from `trunc`).
#[inline(always)]
pub(crate) fn small_index(v: f64) -> usize {
    const TWO_52: f64 = 4_503_599_627_370_496.0;
    debug_assert!((0.0..TWO_52).contains(&v) && v.fract() == 0.0, "{v}");
    ((v + TWO_52).to_bits() - TWO_52.to_bits()) as usize
}

/// Division by a fixed divisor d, as x·(1/d) when d is a power of two, else as x/d.
///
/// For d = 2^k the reciprocal 2^−k is exact, so x·(1/d) and x/d are the correctly rounded value of
/// the same real number x·2^−k: bit-identical, without the division's latency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Divisor {
    d: f64,
    exact_inverse: Option<f64>,
}

impl Divisor {
    /// The divisor `d`; its reciprocal is used only if d is a normal power of two.
    pub fn new(d: f64) -> Self {
        const MANTISSA: u64 = (1 << 52) - 1;
        let pow2 = d.is_normal() && d.to_bits() & MANTISSA == 0;
        Self {
            d,
            exact_inverse: pow2.then(|| 1.0 / d),
        }
    }
}

/// x/d, bit-identical to the division by the f64 d.
impl std::ops::Div<Divisor> for f64 {
    type Output = f64;

    #[inline(always)]
    fn div(self, d: Divisor) -> f64 {
        match d.exact_inverse {
            Some(inv) => self * inv,
            None => self / d.d,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// x / Divisor::new(d) equals x/d bit for bit: powers of two (reciprocal path, down to the subnormal
    /// results of tiny x and the overflow of huge x) and other divisors (division path).
    #[test]
    fn divisor_is_bit_identical_to_division() {
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(7);
        let divisors = [
            0.125,
            0.5,
            1.0,
            2.0,
            1024.0,
            2f64.powi(-1022),
            2f64.powi(1023),
            -0.25,
        ];
        let others = [24.0, 0.1, 3.0, 1.0 + f64::EPSILON, f64::MIN_POSITIVE / 2.0];
        for &d in &divisors {
            assert!(Divisor::new(d).exact_inverse.is_some(), "{d}");
        }
        for &d in &others {
            assert!(Divisor::new(d).exact_inverse.is_none(), "{d}");
        }
        for &d in divisors.iter().chain(&others) {
            let q = Divisor::new(d);
            for _ in 0..20_000 {
                let x = f64::from_bits(rng.next_u64());
                if x.is_nan() {
                    continue;
                }
                assert_eq!((x / q).to_bits(), (x / d).to_bits(), "{x:e} / {d:e}");
            }
            for x in [0.0, -0.0, 1.0, 3.7, 1e-310, f64::MAX, f64::INFINITY] {
                assert_eq!((x / q).to_bits(), (x / d).to_bits(), "{x:e} / {d:e}");
            }
        }
    }

    #[test]
    fn small_index_is_the_integer() {
        for v in [0usize, 1, 2, 7, 24, 1 << 20, 20_001_000, (1 << 52) - 1] {
            assert_eq!(small_index(v as f64), v);
        }
        assert_eq!(small_index(-0.0), 0);
    }

    #[test]
    fn smooth_numbers() {
        assert_eq!(next_5_smooth(1), 1);
        assert_eq!(next_5_smooth(7), 8);
        assert_eq!(next_5_smooth(11), 12);
        assert_eq!(next_5_smooth(10_000_001), 10_077_696);
        assert_eq!(next_5_smooth(1000), 1000);
    }
}
