//! Small numerical building blocks shared by the physics: quadrature, Levenberg–Marquardt and
//! FFT-friendly sizes.

pub mod linear_sde;
pub mod lm;
pub mod optimize;
pub mod quadrature;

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smooth_numbers() {
        assert_eq!(next_5_smooth(1), 1);
        assert_eq!(next_5_smooth(7), 8);
        assert_eq!(next_5_smooth(11), 12);
        assert_eq!(next_5_smooth(10_000_001), 10_077_696);
        assert_eq!(next_5_smooth(1000), 1000);
    }
}
