//! Extreme eigenvalues of one span's linearised lumped model by Sturm bisection, in O(N_e) time
//! and memory: the highest circular frequency ω_max, which sets the critical time step
//! Δt_crit = 2/ω_max (model-vfife.md §2.9), and the first bending frequency ω₁, by which a
//! scaled particle rotational inertia is judged (§2.9 saving (2): report the shift of f₁ and keep
//! it under 0.1 %).
//!
//! A = M^{-1/2} K M^{-1/2} over the free DOFs is banded: with the DOFs in particle order an
//! element couples six consecutive ones (half-bandwidth 5). By Sylvester's law of inertia the
//! number of negative pivots of the LDLᵀ factorisation of A − σI is the number of eigenvalues
//! of A below σ (a Sturm count), so bisection on σ from [0, Gershgorin bound] brackets any
//! eigenvalue to a few ulps (Demmel, *Applied Numerical Linear Algebra*, §5.3.4). The linear
//! element stiffness does not couple u_x with (u_y, β), so the bending modes are the
//! eigenvalues of the (u_y, β) block alone. The dense eigen-solve that §2.9 offers for small
//! meshes costs O(N_e³): two minutes for one 924 m span of 1 m elements, a 29 GB matrix at the
//! mesh limit of 20 000 elements per span.

use super::linear::{particle_masses, section};
use super::params::GuidewayParams;
use crate::error::{Error, Result};

/// Half-bandwidth of A: the DOFs of an element's two particles are six consecutive ones.
const HALF_BANDWIDTH: usize = 5;

/// The largest shift of f₁ that a scaled rotational inertia may cause (§2.9): 0.1 %.
pub const MAX_INERTIA_SCALE_F1_SHIFT: f64 = 1e-3;

/// Critical time step Δt_crit = 2/ω_max of the undamped central-difference scheme (§2.9);
/// mass-proportional damping treated as in §2.7 leaves it unchanged. Errors also if the
/// rotational inertia scale, whose purpose is a longer Δt_crit, moves f₁ by more than 0.1 %
/// ([`check_inertia_scale`]).
pub fn critical_time_step_s(p: &GuidewayParams) -> Result<f64> {
    p.validate()?;
    check_inertia_scale(p)?;
    Ok(2.0 / omega_max_rad_s(p)?)
}

/// ω_max [rad/s] of one span with its supports (pin: u_x = u_y = 0 at particle 0, roller: u_y =
/// 0 at particle N_e): √ of the upper end of a bracket of λ_max about ε‖A‖ wide. Errors if the
/// parameters are invalid or the stiffness is not positive definite.
pub fn omega_max_rad_s(p: &GuidewayParams) -> Result<f64> {
    p.validate()?;
    let a = ScaledSpan::new(p, Dofs::All);
    Ok(a.eigenvalue(a.n())?.sqrt())
}

/// ω₁ [rad/s], the first bending mode of one span (the lowest eigenvalue of the (u_y, β) block),
/// to about n·ε‖A‖/λ₁ relative. Errors as [`omega_max_rad_s`].
pub fn first_bending_omega_rad_s(p: &GuidewayParams) -> Result<f64> {
    p.validate()?;
    lowest_bending_omega(p)
}

/// The relative shift f₁(s)/f₁(1) − 1 of the first bending frequency that the rotational inertia
/// scale s = `rotary_inertia_scale` causes, same rule and mesh (§2.9; negative for s > 1). For the
/// continuous Rayleigh beam with r² = s·l_e²/12 (the lumped-rod rule) it is
/// √((1 + (π/L)² l_e²/12)/(1 + (π/L)² s l_e²/12)) − 1. Exactly 0 for s = 1.
pub fn inertia_scale_f1_shift(p: &GuidewayParams) -> Result<f64> {
    p.validate()?;
    f1_shift_unchecked(p)
}

/// [`inertia_scale_f1_shift`] of parameters whose mesh is already known to be valid.
#[allow(clippy::float_cmp)] // exactly the default scale: nothing to solve, the shift is 0
fn f1_shift_unchecked(p: &GuidewayParams) -> Result<f64> {
    if p.rotary_inertia_scale == 1.0 {
        return Ok(0.0);
    }
    f1_shift_of_scale(p, p.rotary_inertia_scale, unscaled_bending_omega(p)?)
}

/// ω₁ of `p` with the rotational inertia unscaled (s = 1).
fn unscaled_bending_omega(p: &GuidewayParams) -> Result<f64> {
    lowest_bending_omega(&GuidewayParams {
        rotary_inertia_scale: 1.0,
        ..p.clone()
    })
}

/// f₁(s)/f₁(1) − 1 of `p` with the scale set to `scale`, given ω₁ at s = 1.
fn f1_shift_of_scale(p: &GuidewayParams, scale: f64, omega_unscaled: f64) -> Result<f64> {
    let scaled = GuidewayParams {
        rotary_inertia_scale: scale,
        ..p.clone()
    };
    Ok(lowest_bending_omega(&scaled)? / omega_unscaled - 1.0)
}

fn lowest_bending_omega(p: &GuidewayParams) -> Result<f64> {
    Ok(ScaledSpan::new(p, Dofs::Bending).eigenvalue(1)?.sqrt())
}

/// Checks that `p.rotary_inertia_scale` moves f₁ by at most [`MAX_INERTIA_SCALE_F1_SHIFT`];
/// the error names the field, the shift and the allowed end of the scales.
pub fn check_inertia_scale(p: &GuidewayParams) -> Result<()> {
    p.validate()?;
    let s = p.rotary_inertia_scale;
    let shift = f1_shift_unchecked(p)?;
    if shift.abs() <= MAX_INERTIA_SCALE_F1_SHIFT {
        return Ok(());
    }
    // The shift falls monotonically with s (more inertia, lower Rayleigh quotient); bisect on
    // log s for the allowed end on the side of s.
    let target = -MAX_INERTIA_SCALE_F1_SHIFT.copysign(s - 1.0);
    let omega_unscaled = unscaled_bending_omega(p)?;
    let (mut inside, mut outside) = (1.0f64, s);
    for _ in 0..40 {
        let mid = (inside * outside).sqrt();
        if (f1_shift_of_scale(p, mid, omega_unscaled)? - target) * (s - 1.0) >= 0.0 {
            inside = mid;
        } else {
            outside = mid;
        }
    }
    let allowed = if s > 1.0 {
        format!("at most {}", round_toward_one(inside))
    } else {
        format!("at least {}", round_toward_one(inside))
    };
    Err(Error::invalid(
        "guideway.rotary_inertia_scale",
        s,
        format!(
            "moves the first bending frequency f₁ of the mesh by {:+.3} %; model-vfife.md §2.9 \
             allows at most {} %, i.e. a scale {allowed} with these guideway parameters",
            100.0 * shift,
            100.0 * MAX_INERTIA_SCALE_F1_SHIFT
        ),
    ))
}

/// `x` rounded to 4 significant digits towards 1 (so that the printed bound is allowed).
fn round_toward_one(x: f64) -> f64 {
    let unit = 10f64.powi(x.log10().floor() as i32 - 3);
    let q = x / unit;
    (if x > 1.0 { q.floor() } else { q.ceil() }) * unit
}

/// The DOFs an A covers: all free ones, or the free bending ones (u_y, β).
#[derive(Clone, Copy, PartialEq)]
enum Dofs {
    All,
    Bending,
}

/// A = M^{-1/2} K M^{-1/2} of one span over its free DOFs, as the upper band:
/// `band[i][k]` = A(i, i + k), k ≤ [`HALF_BANDWIDTH`].
struct ScaledSpan {
    band: Vec<[f64; HALF_BANDWIDTH + 1]>,
}

impl ScaledSpan {
    fn new(p: &GuidewayParams, dofs: Dofs) -> Self {
        let n_e = p.elements_per_span();
        let n_dof = 3 * (n_e + 1);
        let constrained = [0, 1, 3 * n_e + 1];
        // position of each particle DOF among the covered ones
        let mut free = vec![None; n_dof];
        let mut n = 0;
        for (i, slot) in free.iter_mut().enumerate() {
            let axial = i % 3 == 0;
            if !(constrained.contains(&i) || dofs == Dofs::Bending && axial) {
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

    /// The upper end of a bracket of the k-th smallest eigenvalue λ_k (k = 1 … n), about
    /// ε‖A‖ wide: bisection keeping fewer than k eigenvalues below its lower end and at least k
    /// below its upper end. Errors if A is not positive definite.
    fn eigenvalue(&self, k: usize) -> Result<f64> {
        let bound = self.gershgorin_bound();
        let tiny = f64::EPSILON * bound;
        let mut work = Factor::new(self.n());
        if self.eigenvalues_below(0.0, tiny, &mut work) != 0 {
            return Err(Error::Numerical(
                "span stiffness is not positive definite".into(),
            ));
        }
        let (mut lo, mut hi) = (0.0, bound);
        loop {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi || hi - lo <= 4.0 * f64::EPSILON * hi {
                return Ok(hi);
            }
            if self.eigenvalues_below(mid, tiny, &mut work) >= k {
                hi = mid;
            } else {
                lo = mid;
            }
        }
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

    /// Meshes of the paper-002 span with elements `lengths_m`, then the section inertia at 1 m
    /// and a 3× scaled inertia at 0.5 m (f₁ −0.036 %).
    fn dense_cases(lengths_m: &[f64]) -> Vec<GuidewayParams> {
        let mut cases: Vec<_> = lengths_m
            .iter()
            .map(|&le| GuidewayParams::paper002(le))
            .collect();
        let mut section = GuidewayParams::paper002(1.0);
        section.rotary_inertia = RotaryInertia::Section;
        cases.push(section);
        let mut scaled = GuidewayParams::paper002(0.5);
        scaled.rotary_inertia_scale = 3.0;
        cases.push(scaled);
        cases
    }

    /// The Sturm bisection and the dense eigen-solve agree to round-off on spans of 2 to 192
    /// elements, with both inertia rules and a scaled inertia; the bisection's bracket closes
    /// from above, so it is never below λ_max by more than the dense solver's own error.
    #[test]
    fn sturm_bisection_equals_the_dense_eigen_solve() {
        for p in dense_cases(&[12.0, 4.0, 1.0, 0.5, 0.125]) {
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

    /// ω₁ by Sturm bisection on the bending block equals the first bending mode of the dense
    /// solve of the whole span. Both are exact to about n·ε‖A‖ absolute on λ, so n·ε·λ_max/λ₁
    /// relative on λ₁ (halved for ω, once for each of the two).
    #[test]
    fn first_bending_omega_equals_the_dense_eigen_solve() {
        for p in dense_cases(&[12.0, 4.0, 1.0, 0.5]) {
            let modes = SpanModel::new(&p).unwrap().bare_modes().unwrap();
            let first = modes
                .iter()
                .find(|m| m.kind == crate::guideway::BareModeKind::Bending)
                .unwrap();
            let dense = 2.0 * std::f64::consts::PI * first.frequency_hz;
            let sturm = first_bending_omega_rad_s(&p).unwrap();
            let n = 3.0 * p.elements_per_span() as f64;
            let tol = n * f64::EPSILON * (omega_max_rad_s(&p).unwrap() / dense).powi(2);
            let rel = (sturm - dense) / dense;
            eprintln!(
                "l_e = {} m: ω₁ {sturm} rad/s, dense {dense}, rel. difference {rel:e} (bound {tol:e})",
                p.element_length_m
            );
            assert!(rel.abs() < tol, "l_e = {}: {rel:e}", p.element_length_m);
        }
    }

    /// The f₁ shift of a scaled lumped-rod inertia against the continuous Rayleigh beam with
    /// r² = s·l_e²/12: √((1 + κ l_e²/12)/(1 + κ s l_e²/12)) − 1, κ = (π/L)². The particles'
    /// rotation sum of a sine mode is exact on the mesh (trapezoid rule over a half-wave), so
    /// the mesh enters only through the mode shape's O(h²) error, h = π l_e/L, weighted by the
    /// rotary term: tolerance |shift|·max(1, s)·h² relative.
    #[test]
    fn inertia_scale_shift_is_the_rayleigh_beam_shift() {
        for (le, s) in [(1.0, 2.0), (1.0, 0.25), (0.5, 5.0), (0.25, 20.0)] {
            let mut p = GuidewayParams::paper002(le);
            p.rotary_inertia_scale = s;
            let k = (std::f64::consts::PI / p.span_length_m).powi(2);
            let want = ((1.0 + k * le * le / 12.0) / (1.0 + k * s * le * le / 12.0)).sqrt() - 1.0;
            let got = inertia_scale_f1_shift(&p).unwrap();
            let h2 = (std::f64::consts::PI * le / p.span_length_m).powi(2);
            let tol = want.abs() * s.max(1.0) * h2;
            eprintln!("l_e = {le} m, s = {s}: shift {got:e}, Rayleigh beam {want:e}");
            assert!(
                ((got - want) / want).abs() < tol,
                "{le}, {s}: {got:e} vs {want:e}"
            );
        }
    }

    /// A scale that moves f₁ by more than 0.1 % is refused, naming the field and the allowed
    /// end of the scales; that end is allowed, and one unit of its last printed digit beyond it
    /// is not. Coarse elements (2 m) are refused below 1 too: the lumped-rod inertia itself
    /// lowers f₁ by (π l_e/L)²/24 = 0.29 % there, and removing it raises f₁ by as much.
    #[test]
    fn inertia_scales_beyond_a_0p1_percent_f1_shift_are_refused() {
        for (le, s, side) in [
            (1.0, 3.0, "at most "),
            (0.5, 50.0, "at most "),
            (2.0, 0.1, "at least "),
        ] {
            let mut p = GuidewayParams::paper002(le);
            p.rotary_inertia_scale = s;
            let msg = critical_time_step_s(&p).unwrap_err().to_string();
            let printed = msg
                .split(&format!("a scale {side}"))
                .nth(1)
                .and_then(|rest| rest.split_whitespace().next())
                .unwrap_or_else(|| panic!("{msg}"));
            assert!(msg.contains("guideway.rotary_inertia_scale"), "{msg}");
            let bound: f64 = printed.parse().unwrap();
            p.rotary_inertia_scale = bound;
            let shift = inertia_scale_f1_shift(&p).unwrap();
            assert!(
                shift.abs() <= MAX_INERTIA_SCALE_F1_SHIFT,
                "{bound}: {shift:e}"
            );
            let digits = printed.split('.').nth(1).map_or(0, str::len);
            let step = 10f64.powi(-(digits as i32));
            p.rotary_inertia_scale = if s > 1.0 { bound + step } else { bound - step };
            assert!(
                check_inertia_scale(&p).is_err(),
                "{} passes",
                p.rotary_inertia_scale
            );
            eprintln!("l_e = {le} m: scale {s} refused; allowed {side}{printed}");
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
