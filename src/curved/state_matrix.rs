//! Per-axis equilibria, state matrices and eigenvalues (model-curved.md §4.5, §5.1, §7).
//!
//! The axes decouple (§4.5), so each axis has its own block:
//! - quasi-static, single magnet or pair: 2×2 on [x, ẋ], `[[0, 1], [−k_ep/m, −k_ed/m]]`;
//! - coil, single magnet: 3×3 on [x, ẋ, Δi] (§5.1);
//! - coil, opposed pair: 4×4 on [x, ẋ, Δi_i, Δi_o] (§7).
//!
//! The full quasi-static state matrix of the paper, blockdiag(lateral, vertical), is the direct
//! sum of these blocks; nothing couples them.

use nalgebra::{Complex, DMatrix, Dim, Matrix, Matrix2, Matrix3, Matrix4, StorageMut};

use super::loads::LoadQuadratic;
use super::magnet::MagnetPoint;
use super::params::{Axis, CurvedModel, LateralMagnets, Mode};
use crate::units::unit;

/// Equilibrium of one axis at one speed: one magnet, or the opposed lateral pair (§7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AxisEquilibrium {
    /// A single magnet carrying the whole load P > 0.
    Single(MagnetPoint),
    /// Opposed pair: inner magnet F_i0 = F_b + P_y/2, outer F_o0 = F_b − P_y/2, both > 0.
    Pair {
        /// Magnet pulling inward (gap δ₀ + x).
        inner: MagnetPoint,
        /// Magnet pulling outward (gap δ₀ − x).
        outer: MagnetPoint,
    },
}

/// True if `axis` is carried by the opposed pair in `model`.
fn pair_bias_n(model: &CurvedModel, axis: Axis) -> Option<f64> {
    match (axis, model.lateral_magnets) {
        (Axis::Lateral, LateralMagnets::OpposedPair { bias_force_n }) => Some(bias_force_n),
        _ => None,
    }
}

/// Existence margin \[N\]: P(V) for a single magnet, 2F_b − |P_y(V)| for the pair. An equilibrium
/// exists iff the margin is > 0 (§4.2, §7); it is continuous in V, so its zeros are the
/// existence boundaries.
pub fn existence_margin_n(model: &CurvedModel, axis: Axis, speed_m_s: f64) -> f64 {
    let p = LoadQuadratic::of(model, axis).load_n(speed_m_s);
    match pair_bias_n(model, axis) {
        Some(f_b) => 2.0 * f_b - p.abs(),
        None => p,
    }
}

impl AxisEquilibrium {
    /// Equilibrium of `axis` at `speed_m_s`; `None` if none exists.
    pub fn at(model: &CurvedModel, axis: Axis, speed_m_s: f64) -> Option<Self> {
        let p = LoadQuadratic::of(model, axis).load_n(speed_m_s);
        let gains = model.gains(axis);
        match pair_bias_n(model, axis) {
            None => MagnetPoint::new(&model.magnet, gains, p).map(AxisEquilibrium::Single),
            Some(f_b) => {
                let inner = MagnetPoint::new(&model.magnet, gains, f_b + 0.5 * p)?;
                let outer = MagnetPoint::new(&model.magnet, gains, f_b - 0.5 * p)?;
                Some(AxisEquilibrium::Pair { inner, outer })
            }
        }
    }

    /// Axis stiffness k_ep (single) or k_ep,pair = k_ep(i_i0) + k_ep(i_o0) \[N/m\] (§4.4, §7).
    pub fn stiffness_n_m(&self) -> f64 {
        match self {
            AxisEquilibrium::Single(p) => p.stiffness_n_m,
            AxisEquilibrium::Pair { inner, outer } => inner.stiffness_n_m + outer.stiffness_n_m,
        }
    }

    /// Axis damping k_ed (single) or k_ed,pair \[N·s/m\] (§4.4, §7).
    pub fn damping_n_s_m(&self) -> f64 {
        match self {
            AxisEquilibrium::Single(p) => p.damping_n_s_m,
            AxisEquilibrium::Pair { inner, outer } => inner.damping_n_s_m + outer.damping_n_s_m,
        }
    }
}

/// State matrix of one axis (fixed size, so building and solving it allocates nothing).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AxisBlock {
    /// Quasi-static mode: [x, ẋ].
    Two(Matrix2<f64>),
    /// Coil mode, single magnet: [x, ẋ, Δi].
    Three(Matrix3<f64>),
    /// Coil mode, opposed pair: [x, ẋ, Δi_i, Δi_o].
    Four(Matrix4<f64>),
}

/// Eigenvalues of a block, sorted by descending Re λ, then descending Im λ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Eigenvalues {
    values: [Complex<f64>; 4],
    len: usize,
}

impl Eigenvalues {
    fn sorted(values: &[Complex<f64>]) -> Self {
        let mut out = [Complex::new(0.0, 0.0); 4];
        out[..values.len()].copy_from_slice(values);
        out[..values.len()].sort_by(|a, b| b.re.total_cmp(&a.re).then(b.im.total_cmp(&a.im)));
        Eigenvalues {
            values: out,
            len: values.len(),
        }
    }

    /// The eigenvalues, in the documented order.
    pub fn as_slice(&self) -> &[Complex<f64>] {
        &self.values[..self.len]
    }

    /// Spectral abscissa g = max Re λ \[1/s\] (§9 step 2).
    pub fn max_re(&self) -> f64 {
        self.values[0].re
    }

    /// The eigenvalue nearest the imaginary axis (the critical one at a crossing, §9 step 5).
    pub fn nearest_imaginary_axis(&self) -> Complex<f64> {
        *self
            .as_slice()
            .iter()
            .min_by(|a, b| a.re.abs().total_cmp(&b.re.abs()))
            .expect("a block has at least two eigenvalues")
    }
}

/// Name and unit of each state of a block, for covariance tables.
pub fn state_names(dim: usize) -> &'static [(&'static str, &'static str)] {
    const NAMES: [(&str, &str); 4] = [
        ("gap_dev_m", unit::M),
        ("gap_rate_m_s", unit::M_PER_S),
        ("current_dev_a", unit::A),
        ("current_dev_outer_a", unit::A),
    ];
    const PAIR: [(&str, &str); 4] = [
        ("gap_dev_m", unit::M),
        ("gap_rate_m_s", unit::M_PER_S),
        ("current_dev_inner_a", unit::A),
        ("current_dev_outer_a", unit::A),
    ];
    if dim == 4 { &PAIR } else { &NAMES[..dim] }
}

impl AxisBlock {
    /// The block of `axis` at its equilibrium `eq`, in the model's mode (§4.5, §5.1, §7).
    pub fn new(model: &CurvedModel, axis: Axis, eq: &AxisEquilibrium) -> Self {
        let m = model.vehicle.mass_kg;
        let d0 = model.magnet.nominal_gap_m;
        let l0 = model.magnet.inductance_h();
        let r = model.magnet.resistance_ohm;
        let gains = model.gains(axis);
        let (kp, kd) = (gains.kp_v_m, gains.kd_v_s_m);
        match (model.mode, eq) {
            (Mode::QuasiStatic, _) => Self::Two(Matrix2::new(
                0.0,
                1.0,
                -eq.stiffness_n_m() / m,
                -eq.damping_n_s_m() / m,
            )),
            (Mode::Coil, AxisEquilibrium::Single(p)) => Self::Three(Matrix3::new(
                0.0,
                1.0,
                0.0,
                2.0 * p.load_n / (d0 * m),
                0.0,
                -2.0 * p.load_n / (p.current_a * m),
                kp / l0,
                (kd + l0 * p.current_a / d0) / l0,
                -r / l0,
            )),
            (Mode::Coil, AxisEquilibrium::Pair { inner, outer }) => {
                let (fi, fo) = (inner.load_n, outer.load_n);
                let (ii, io) = (inner.current_a, outer.current_a);
                Self::Four(Matrix4::new(
                    0.0,
                    1.0,
                    0.0,
                    0.0,
                    (2.0 * fi / d0 + 2.0 * fo / d0) / m,
                    0.0,
                    -2.0 * fi / (ii * m),
                    2.0 * fo / (io * m),
                    kp / l0,
                    (kd + l0 * ii / d0) / l0,
                    -r / l0,
                    0.0,
                    -kp / l0,
                    -(kd + l0 * io / d0) / l0,
                    0.0,
                    -r / l0,
                ))
            }
        }
    }

    /// The block of `axis` at `speed_m_s`; `None` where no equilibrium exists.
    pub fn at(model: &CurvedModel, axis: Axis, speed_m_s: f64) -> Option<Self> {
        AxisEquilibrium::at(model, axis, speed_m_s).map(|eq| Self::new(model, axis, &eq))
    }

    /// Number of states.
    pub fn dim(&self) -> usize {
        match self {
            Self::Two(_) => 2,
            Self::Three(_) => 3,
            Self::Four(_) => 4,
        }
    }

    /// The block as a dynamic matrix (for the stochastic layer, built once per speed).
    pub fn to_dmatrix(&self) -> DMatrix<f64> {
        match self {
            Self::Two(a) => DMatrix::from_column_slice(2, 2, a.as_slice()),
            Self::Three(a) => DMatrix::from_column_slice(3, 3, a.as_slice()),
            Self::Four(a) => DMatrix::from_column_slice(4, 4, a.as_slice()),
        }
    }

    /// Eigenvalues, sorted as [`Eigenvalues`] documents: the block is balanced (Parlett–Reinsch,
    /// [`balance`]) and then reduced to real Schur form (nalgebra). Balancing matters for the coil
    /// blocks, whose entries span four decades (back-EMF gain ≈ 1.8e3 s⁻¹ against O(1) terms);
    /// without it the eigenvalues lose about 6 digits.
    pub fn eigenvalues(&self) -> Eigenvalues {
        let mut a = self.to_dmatrix();
        balance(&mut a);
        // Bounded: a stall of every attempt gives NaN eigenvalues, which every caller refuses
        // (no finite growth rate, no table row) instead of looping.
        let n = a.nrows();
        let values = crate::numerics::eigen::complex_eigenvalues(&a, "state matrix")
            .unwrap_or_else(|_| vec![Complex::new(f64::NAN, f64::NAN); n]);
        Eigenvalues::sorted(&values)
    }
}

/// Sweep cap of [`balance`].
const BALANCE_SWEEPS: usize = 100;

/// Parlett–Reinsch balancing D⁻¹AD with D a diagonal of powers of 2 (exact in floating point):
/// equalises the off-diagonal row and column 1-norms, leaving the eigenvalues unchanged. At most
/// [`BALANCE_SWEEPS`] sweeps (a few suffice; extreme entries such as gains near f64::MAX could
/// otherwise cycle), and no scaling that would overflow.
pub fn balance<D: Dim, S: StorageMut<f64, D, D>>(a: &mut Matrix<f64, D, D, S>) {
    const RADIX: f64 = 2.0;
    let n = a.nrows();
    for _ in 0..BALANCE_SWEEPS {
        let mut converged = true;
        for i in 0..n {
            let (mut c, mut r) = (0.0, 0.0);
            for j in 0..n {
                if j != i {
                    c += a[(j, i)].abs();
                    r += a[(i, j)].abs();
                }
            }
            if c == 0.0 || r == 0.0 || !(c + r).is_finite() {
                continue;
            }
            let s = c + r;
            let mut f = 1.0;
            let (mut c_s, mut r_s) = (c, r);
            while c_s < r_s / RADIX {
                c_s *= RADIX;
                r_s /= RADIX;
                f *= RADIX;
            }
            while c_s >= r_s * RADIX {
                c_s /= RADIX;
                r_s *= RADIX;
                f /= RADIX;
            }
            let scaled_fits =
                (0..n).all(|j| (a[(i, j)] / f).is_finite() && (a[(j, i)] * f).is_finite());
            if (c_s + r_s) < 0.95 * s && scaled_fits {
                converged = false;
                for j in 0..n {
                    a[(i, j)] /= f;
                    a[(j, i)] *= f;
                }
            }
        }
        if converged {
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Roots of τs³ + s² + c s + k = 0 by Newton-polished Cardano-free deflation: the real root by
    /// bisection + Newton on the monotone-bracketed cubic, then the quadratic factor.
    fn cubic_roots(tau: f64, c: f64, k: f64) -> [Complex<f64>; 3] {
        let f = |s: f64| ((tau * s + 1.0) * s + c) * s + k;
        let df = |s: f64| (3.0 * tau * s + 2.0) * s + c;
        // A real root exists in [−(1 + |c| + |k|)/τ − 1, 1 + |c| + |k|] (Cauchy bound).
        let bound = 1.0 + (1.0 + c.abs() + k.abs()) / tau;
        let (mut lo, mut hi) = (-bound, bound);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if f(lo) * f(mid) <= 0.0 {
                hi = mid
            } else {
                lo = mid
            }
        }
        let mut s = 0.5 * (lo + hi);
        for _ in 0..5 {
            s -= f(s) / df(s);
        }
        // τs³ + s² + cs + k = (s − s₁)(τs² + b s + e): b = 1 + τs₁, e = c + b s₁.
        let b = 1.0 + tau * s;
        let e = c + b * s;
        let disc = Complex::new(b * b - 4.0 * tau * e, 0.0).sqrt();
        [
            Complex::new(s, 0.0),
            (-b + disc) / (2.0 * tau),
            (-b - disc) / (2.0 * tau),
        ]
    }

    fn assert_same_spectrum(got: &Eigenvalues, want: &[Complex<f64>]) {
        assert_eq!(got.as_slice().len(), want.len());
        for w in want {
            let nearest = got
                .as_slice()
                .iter()
                .map(|g| (g - w).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(
                nearest <= 1e-10 * w.norm(),
                "eigenvalue {w} missing from {got:?}"
            );
        }
    }

    /// §10: eigenvalues of both modes at V = 0, straight level track, vertical axis, against the
    /// closed forms (quadratic roots; cubic of §5.2) to relative 1e-10, and the printed digits.
    #[test]
    fn eigenvalues_at_rest_match_section_10() {
        for (kp, qs_printed, coil_printed) in [
            (
                20_000.0,
                [-4.59787, -50.22537],
                [(1.34097, 7.07695), (-3.45906, 0.0)],
            ),
            (
                18_000.0,
                [-0.21309, -54.61016],
                [(-0.21286, 0.0), (-0.28213, 6.51189)],
            ),
        ] {
            let qs = CurvedModel::paper_table1(kp, Mode::QuasiStatic);
            let eq = AxisEquilibrium::at(&qs, Axis::Vertical, 0.0).unwrap();
            let (k, c) = (eq.stiffness_n_m() / 2.1e4, eq.damping_n_s_m() / 2.1e4);
            let disc = (c * c - 4.0 * k).sqrt();
            let want = [
                Complex::new((-c + disc) / 2.0, 0.0),
                Complex::new((-c - disc) / 2.0, 0.0),
            ];
            let got = AxisBlock::new(&qs, Axis::Vertical, &eq).eigenvalues();
            assert_same_spectrum(&got, &want);
            for (g, p) in got.as_slice().iter().zip(qs_printed) {
                assert!((g.re - p).abs() <= 5e-6, "{g} vs printed {p}");
            }

            let coil = CurvedModel::paper_table1(kp, Mode::Coil);
            let tau = coil.magnet.time_constant_s();
            let want = cubic_roots(tau, c, k);
            let got = AxisBlock::at(&coil, Axis::Vertical, 0.0)
                .unwrap()
                .eigenvalues();
            assert_same_spectrum(&got, &want);
            for (re, im) in coil_printed {
                let w = Complex::new(re, im);
                assert!(
                    got.as_slice().iter().any(|g| (g - w).norm() < 1e-5),
                    "{w} vs {got:?}"
                );
            }
        }
    }

    /// §10: a single lateral magnet on straight level track has no equilibrium.
    #[test]
    fn straight_track_lateral_single_magnet_has_no_equilibrium() {
        let model = CurvedModel::paper_table1(20_000.0, Mode::QuasiStatic);
        assert!(AxisEquilibrium::at(&model, Axis::Lateral, 0.0).is_none());
        assert!(AxisBlock::at(&model, Axis::Lateral, 100.0).is_none());
    }

    /// §7: with a pair, the lateral axis has an equilibrium at rest; as F_b → P_y/2 the outer magnet
    /// unloads and both modes reduce to the single magnet.
    #[test]
    fn opposed_pair_reduces_to_single_magnet() {
        for mode in [Mode::QuasiStatic, Mode::Coil] {
            let mut model = CurvedModel::paper_table1(5_000.0, mode);
            model.aero.c_y = 0.5; // P_y > 0 from the side wind
            let single = AxisBlock::at(&model, Axis::Lateral, 50.0)
                .unwrap()
                .eigenvalues();
            let p_y = LoadQuadratic::of(&model, Axis::Lateral).load_n(50.0);
            model.lateral_magnets = LateralMagnets::OpposedPair {
                bias_force_n: 0.5 * p_y * (1.0 + 1e-12),
            };
            let pair = AxisBlock::at(&model, Axis::Lateral, 50.0)
                .unwrap()
                .eigenvalues();
            // The pair has one more (fast, −R/L₀-like) current state in coil mode.
            for s in single.as_slice() {
                let nearest = pair
                    .as_slice()
                    .iter()
                    .map(|p| (p - s).norm())
                    .fold(f64::INFINITY, f64::min);
                assert!(nearest < 1e-4 * s.norm().max(1.0), "{s} vs {pair:?}");
            }
            model.lateral_magnets = LateralMagnets::OpposedPair { bias_force_n: 1e4 };
            assert!(AxisEquilibrium::at(&model, Axis::Lateral, 0.0).is_some());
            let straight = CurvedModel {
                lateral_magnets: LateralMagnets::OpposedPair { bias_force_n: 1e4 },
                ..CurvedModel::paper_table1(5_000.0, mode)
            };
            assert!(AxisEquilibrium::at(&straight, Axis::Lateral, 0.0).is_some());
            assert!(existence_margin_n(&straight, Axis::Lateral, 0.0) > 0.0);
        }
    }

    /// §5.2 / §7: the static condition of the coil pair is k_ep,pair = 0, i.e. det(block) ∝ k_ep,pair.
    #[test]
    fn coil_pair_determinant_is_proportional_to_pair_stiffness() {
        let mut model = CurvedModel::paper_table1(5_000.0, Mode::Coil);
        model.lateral_magnets = LateralMagnets::OpposedPair { bias_force_n: 1e4 };
        let eq = AxisEquilibrium::at(&model, Axis::Lateral, 0.0).unwrap();
        let a = AxisBlock::new(&model, Axis::Lateral, &eq).to_dmatrix();
        let tau = model.magnet.time_constant_s();
        // det(−A) · τ² · m = k_ep,pair for the 4×4 block (two current states).
        let det = (-a).determinant();
        assert_relative_eq!(
            det * tau * tau * 2.1e4,
            eq.stiffness_n_m(),
            max_relative = 1e-9
        );
    }
}
