//! The highest circular frequency ω_max of one span's linearised lumped model, which sets the
//! critical time step Δt_crit = 2/ω_max (model-vfife.md §2.9), in O(N_e) time and memory.
//!
//! A = M^{-1/2} K M^{-1/2} over the free DOFs is banded: with the DOFs in particle order an
//! element couples six consecutive ones (half-bandwidth 5). By Sylvester's law of inertia the
//! number of negative pivots of the LDLᵀ factorisation of A − σI is the number of eigenvalues
//! of A below σ (a Sturm count), so bisection on σ from [0, Gershgorin bound] brackets λ_max to
//! a few ulps (Demmel, *Applied Numerical Linear Algebra*, §5.3.4). The dense eigen-solve that
//! §2.9 offers for small meshes costs O(N_e³): two minutes for one 924 m span of 1 m elements,
//! a 29 GB matrix at the mesh limit of 20 000 elements per span.

use super::linear::{particle_masses, section};
use super::params::GuidewayParams;
use crate::error::{Error, Result};

/// Half-bandwidth of A: the DOFs of an element's two particles are six consecutive ones.
const HALF_BANDWIDTH: usize = 5;

/// Critical time step Δt_crit = 2/ω_max of the undamped central-difference scheme (§2.9);
/// mass-proportional damping treated as in §2.7 leaves it unchanged.
pub fn critical_time_step_s(p: &GuidewayParams) -> Result<f64> {
    Ok(2.0 / omega_max_rad_s(p)?)
}

/// ω_max [rad/s] of one span with its supports (pin: u_x = u_y = 0 at particle 0, roller: u_y =
/// 0 at particle N_e): √ of the upper end of a bracket of λ_max about ε‖A‖ wide. Errors if the
/// parameters are invalid or the stiffness is not positive definite.
pub fn omega_max_rad_s(p: &GuidewayParams) -> Result<f64> {
    p.validate()?;
    let a = ScaledSpan::new(p);
    let bound = a.gershgorin_bound();
    let tiny = f64::EPSILON * bound;
    let mut work = Factor::new(a.n());
    if a.eigenvalues_below(0.0, tiny, &mut work) != 0 {
        return Err(Error::Numerical(
            "span stiffness is not positive definite".into(),
        ));
    }
    let (mut lo, mut hi) = (0.0, bound);
    // every eigenvalue is below hi; λ_max ∈ (lo, hi] throughout
    loop {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi || hi - lo <= 4.0 * f64::EPSILON * hi {
            break;
        }
        if a.eigenvalues_below(mid, tiny, &mut work) == a.n() {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok(hi.sqrt())
}

/// A = M^{-1/2} K M^{-1/2} of one span over its free DOFs, as the upper band:
/// `band[i][k]` = A(i, i + k), k ≤ [`HALF_BANDWIDTH`].
struct ScaledSpan {
    band: Vec<[f64; HALF_BANDWIDTH + 1]>,
}

impl ScaledSpan {
    fn new(p: &GuidewayParams) -> Self {
        let n_e = p.elements_per_span();
        let n_dof = 3 * (n_e + 1);
        let constrained = [0, 1, 3 * n_e + 1];
        // position of each particle DOF among the free ones
        let mut free = vec![None; n_dof];
        let mut n = 0;
        for (i, slot) in free.iter_mut().enumerate() {
            if !constrained.contains(&i) {
                *slot = Some(n);
                n += 1;
            }
        }
        let masses = particle_masses(p);
        let scale = |i: usize| {
            let m = if i % 3 == 2 {
                masses.inertia_kg_m2[i / 3]
            } else {
                masses.mass_kg[i / 3]
            };
            1.0 / m.sqrt()
        };
        let ke = section(p).linear_stiffness();
        let mut band = vec![[0.0; HALF_BANDWIDTH + 1]; n];
        for e in 0..n_e {
            for (a, row) in ke.iter().enumerate() {
                for (b, &k) in row.iter().enumerate() {
                    let (i, j) = (3 * e + a, 3 * e + b);
                    if let (Some(r), Some(c)) = (free[i], free[j])
                        && r <= c
                    {
                        band[r][c - r] += k * scale(i) * scale(j);
                    }
                }
            }
        }
        Self { band }
    }

    fn n(&self) -> usize {
        self.band.len()
    }

    /// A(i, j) for j ≤ i ≤ j + [`HALF_BANDWIDTH`].
    #[inline(always)]
    fn lower(&self, i: usize, j: usize) -> f64 {
        self.band[j][i - j]
    }

    /// max_i Σ_j |A(i, j)|: no eigenvalue lies above it.
    fn gershgorin_bound(&self) -> f64 {
        (0..self.n())
            .map(|i| {
                let left: f64 = (i.saturating_sub(HALF_BANDWIDTH)..i)
                    .map(|j| self.lower(i, j).abs())
                    .sum();
                left + self.band[i].iter().map(|v| v.abs()).sum::<f64>()
            })
            .fold(0.0, f64::max)
    }

    /// The number of eigenvalues of A below `sigma`: the negative pivots d_i of the banded
    /// LDLᵀ of A − σI (no pivoting; a pivot smaller than `tiny` in size counts as −`tiny`, the
    /// usual guard of Sturm counts).
    fn eigenvalues_below(&self, sigma: f64, tiny: f64, f: &mut Factor) -> usize {
        const W: usize = HALF_BANDWIDTH;
        let mut negative = 0;
        for i in 0..self.n() {
            let first = i.saturating_sub(W);
            // L(i, j) for j in first..i, stored at f.l[i][i - 1 - j]
            for j in first..i {
                let mut s = self.lower(i, j);
                for k in first..j {
                    s -= f.l[i][i - 1 - k] * f.l[j][j - 1 - k] * f.d[k];
                }
                f.l[i][i - 1 - j] = s / f.d[j];
            }
            let mut d = self.band[i][0] - sigma;
            for k in first..i {
                let l = f.l[i][i - 1 - k];
                d -= l * l * f.d[k];
            }
            if d.abs() < tiny || d.is_nan() {
                d = -tiny;
            }
            negative += usize::from(d < 0.0);
            f.d[i] = d;
        }
        negative
    }
}

/// Work space of the LDLᵀ factorisation: pivots d_i and the rows of L within the band.
struct Factor {
    d: Vec<f64>,
    l: Vec<[f64; HALF_BANDWIDTH]>,
}

impl Factor {
    fn new(n: usize) -> Self {
        Self {
            d: vec![0.0; n],
            l: vec![[0.0; HALF_BANDWIDTH]; n],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::guideway::SpanModel;
    use crate::guideway::params::RotaryInertia;

    /// ω_max of the dense eigen-solve of the same matrix (all modes, ascending).
    fn dense_omega_max(p: &GuidewayParams) -> f64 {
        let modes = SpanModel::new(p).unwrap().bare_modes().unwrap();
        2.0 * std::f64::consts::PI * modes.last().unwrap().frequency_hz
    }

    /// The Sturm bisection and the dense eigen-solve agree to round-off on spans of 2 to 192
    /// elements, with both inertia rules and a scaled inertia; the bisection's bracket closes
    /// from above, so it is never below λ_max by more than the dense solver's own error.
    #[test]
    fn sturm_bisection_equals_the_dense_eigen_solve() {
        let mut cases = Vec::new();
        for le in [12.0, 4.0, 1.0, 0.5, 0.125] {
            cases.push(GuidewayParams::paper002(le));
        }
        let mut section = GuidewayParams::paper002(1.0);
        section.rotary_inertia = RotaryInertia::Section;
        cases.push(section);
        let mut scaled = GuidewayParams::paper002(0.5);
        scaled.rotary_inertia_scale = 3.0;
        cases.push(scaled);
        for p in cases {
            let (sturm, dense) = (omega_max_rad_s(&p).unwrap(), dense_omega_max(&p));
            let n = 3.0 * p.elements_per_span() as f64;
            // the dense solver's eigenvalues are exact to about n·ε‖A‖; ω = √λ halves it
            let tol = n * f64::EPSILON;
            let rel = (sturm - dense) / dense;
            eprintln!(
                "l_e = {} m: ω_max {sturm} rad/s, dense {dense}, rel. difference {rel:e}",
                p.element_length_m
            );
            assert!(
                rel.abs() < tol,
                "l_e = {}: {sturm} vs {dense} ({rel:e})",
                p.element_length_m
            );
        }
    }

    /// A long span needs no O(N_e³) solve: one 960 m span of 1 m elements has the ω_max of a
    /// 24 m span of the same elements to within 1e-4 (the highest mode is element-scale), and
    /// the mesh limit of 20 000 elements per span is solved too.
    #[test]
    fn long_spans_have_the_element_scale_omega_max() {
        let short = omega_max_rad_s(&GuidewayParams::paper002(1.0)).unwrap();
        let mut long = GuidewayParams::paper002(1.0);
        long.span_length_m = 960.0;
        let rel = (omega_max_rad_s(&long).unwrap() - short) / short;
        assert!(rel.abs() < 1e-4, "{rel:e}");
        let mut finest = GuidewayParams::paper002(0.05);
        finest.span_length_m = 1000.0;
        assert_eq!(finest.elements_per_span(), 20_000);
        let w = omega_max_rad_s(&finest).unwrap();
        // §2.9: ω_rot = 12√(EI/m)/l_e² with the default inertia, to about 1 %
        let estimate =
            12.0 * (finest.ei_n_m2 / finest.mass_per_length_kg_m).sqrt() / 0.05f64.powi(2);
        assert!(
            ((w - estimate) / estimate).abs() < 0.01,
            "{w} vs {estimate}"
        );
    }

    /// §2.9 table: Δt_crit = l_e²/(6√(EI/m)) with the default inertia.
    #[test]
    fn critical_time_step_matches_estimate() {
        for (le, want) in [(1.0, 6.37e-5), (0.5, 1.59e-5)] {
            let dt = critical_time_step_s(&GuidewayParams::paper002(le)).unwrap();
            // Printed to 3 digits; the estimate is exact for the rotation mode up to ~1 %.
            assert!((dt - want).abs() / want < 0.01, "{le}: {dt:e}");
        }
        let mut p = GuidewayParams::paper002(1.0);
        p.rotary_inertia = RotaryInertia::Section;
        let dt = critical_time_step_s(&p).unwrap();
        assert!((dt - 1.10e-4).abs() / 1.10e-4 < 0.01, "{dt:e}");
    }
}
