//! Random response: the Itô SDE of model-curved.md §8, its stationary covariance, exact and
//! Euler–Maruyama discretisations, Monte Carlo over paths and analytic response PSDs.
//!
//! Per axis (the axes are independent, so the full-state covariance is block diagonal):
//!
//! ```text
//! m dẋ = −(k_ep x + k_ed ẋ) dt + k_δ dW_a − k_mc (x [+ δ₀]) dW_p,   E[dW_a²] = q_a dt, E[dW_p²] = q_p dt
//! dX   = A X dt + G X dW_p + b dW_a,   G = −(k_mc/m) e_ẋ e_xᵀ,  b = (k_δ/m) e_ẋ
//! ```
//!
//! Only the products w_a = k_δ² q_a \[N²·s\] and w_p = k_mc² q_p \[N²·s/m²\] matter (§8.1). The
//! bracketed δ₀ is the absolute-gap option of §8.2 (an additive part on the parametric noise).
//! Because G_k G_l = 0, Itô = Stratonovich and Euler–Maruyama has strong order 1 (§8.3).

use nalgebra::{Complex, DMatrix, DVector};
use rand::{Rng, RngExt};
use rand_distr::StandardNormal;
use rayon::prelude::*;

use super::params::{Axis, CurvedModel};
use super::state_matrix::{AxisBlock, balance};
use crate::error::{Error, Result};
use crate::numerics::linear_sde::{psd_factor, van_loan};
use crate::rng::realization_rng;

/// Largest per-axis state dimension (coil-mode opposed pair).
pub const MAX_STATES: usize = 4;

/// Noise intensities of one axis (§8.1), as the products that enter the SDE.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct AxisNoise {
    /// w_a = k_δ² q_a \[N²·s\], additive force noise (q_a = 2πS or 2D).
    pub additive_n2_s: f64,
    /// w_p = k_mc² q_p \[N²·s/m²\], parametric stiffness noise.
    pub parametric_n2_s_m2: f64,
    /// Absolute-gap reading of k_mc·y·ξ (§8.2 option): adds k_mc δ₀ ξ to the force.
    pub parametric_absolute_gap: bool,
}

/// The linear SDE of one axis at one speed.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisSde {
    /// The axis.
    pub axis: Axis,
    /// Drift matrix A (the axis block).
    pub a: DMatrix<f64>,
    /// Additive diffusion Q_c = B_n Q_a B_nᵀ [+ q_p k_mc² δ₀²/m² e_ẋe_ẋᵀ] per unit time.
    pub qc: DMatrix<f64>,
    /// s² q_p = w_p/m² \[1/s³\]: weight of G⊗G with G = e_ẋ e_xᵀ (the sign of G cancels).
    pub parametric_weight: f64,
    /// √w_a/m: standard deviation of the velocity increment per √s (additive).
    additive_sd: f64,
    /// √w_p/m: per unit gap deviation and √s (parametric).
    parametric_sd: f64,
    /// √w_p δ₀/m or 0: the absolute-gap additive part, driven by the parametric noise.
    absolute_sd: f64,
}

/// Index of the gap deviation x and the gap rate ẋ in every block.
const X: usize = 0;
const V: usize = 1;

impl AxisSde {
    /// Builds the SDE of `axis` at `speed_m_s`. Errors if the axis has no equilibrium there or a
    /// noise intensity is negative or not finite.
    pub fn new(model: &CurvedModel, axis: Axis, speed_m_s: f64, noise: AxisNoise) -> Result<Self> {
        for (name, value) in [
            ("additive_n2_s", noise.additive_n2_s),
            ("parametric_n2_s_m2", noise.parametric_n2_s_m2),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(Error::invalid(
                    format!("noise.{}.{name}", axis.name()),
                    value,
                    "noise intensities must be finite and >= 0",
                ));
            }
        }
        let block = AxisBlock::at(model, axis, speed_m_s).ok_or_else(|| {
            Error::invalid(
                "--speed-km-h",
                crate::units::m_s_to_km_h(speed_m_s),
                format!(
                    "the {} axis has no equilibrium at this speed (its load is <= 0); choose a \
                     speed inside the existence range reported by `maglev stability`",
                    axis.name()
                ),
            )
        })?;
        let a = block.to_dmatrix();
        let n = a.nrows();
        let m = model.vehicle.mass_kg;
        let additive_sd = noise.additive_n2_s.sqrt() / m;
        let parametric_sd = noise.parametric_n2_s_m2.sqrt() / m;
        let absolute_sd = if noise.parametric_absolute_gap {
            parametric_sd * model.magnet.nominal_gap_m
        } else {
            0.0
        };
        let mut qc = DMatrix::zeros(n, n);
        qc[(V, V)] = additive_sd * additive_sd + absolute_sd * absolute_sd;
        Ok(AxisSde {
            axis,
            a,
            qc,
            parametric_weight: parametric_sd * parametric_sd,
            additive_sd,
            parametric_sd,
            absolute_sd,
        })
    }

    /// Number of states.
    pub fn dim(&self) -> usize {
        self.a.nrows()
    }

    /// Σ_k q_k G_k⊗G_k (n²×n²): the single entry (V,X)⊗(V,X) with weight s²q_p.
    fn parametric_kron(&self) -> DMatrix<f64> {
        let n = self.dim();
        let mut out = DMatrix::zeros(n * n, n * n);
        // Column-major vec: vec index of (r, c) is c·n + r; (G P Gᵀ)(V, V) = P(X, X).
        out[(V * n + V, X * n + X)] = self.parametric_weight;
        out
    }

    /// Stationary covariance from the generalised Lyapunov equation (§8.6)
    /// A P + P Aᵀ + s²q_p G P Gᵀ + Q_c = 0, solved as
    /// (I⊗A + A⊗I + s²q_p G⊗G) vec P = −vec Q_c. Mean-square stable iff that operator is Hurwitz.
    pub fn stationary_covariance(&self) -> Result<Stationary> {
        let n = self.dim();
        let eye = DMatrix::<f64>::identity(n, n);
        let op = eye.kronecker(&self.a) + self.a.kronecker(&eye) + self.parametric_kron();
        let rhs = -DVector::from_column_slice(self.qc.as_slice());
        Stationary::solve(op, rhs, n, |l| spectral_abscissa(l) < 0.0)
    }

    /// Exact discretisation for additive noise (§8.4, Van Loan 1978): Φ = e^{AΔt} and
    /// Q_d = ∫₀^Δt e^{As} Q_c e^{Aᵀs} ds, from `numerics::linear_sde::van_loan` at a substep h.
    ///
    /// The −A block grows like e^{|λ|h}, so for large |λ|Δt the product Φ E₁₂ cancels
    /// catastrophically. The step is therefore split, h = Δt/2^j with ‖A‖₁h ≤ 1, and doubled
    /// exactly: Q_d(2h) = Φ(h) Q_d(h) Φ(h)ᵀ + Q_d(h), Φ(2h) = Φ(h)².
    pub fn van_loan(&self, dt_s: f64) -> (DMatrix<f64>, DMatrix<f64>) {
        let n = self.dim();
        let norm1 = (0..n)
            .map(|j| self.a.column(j).iter().map(|v| v.abs()).sum::<f64>())
            .fold(0.0, f64::max);
        let doublings = (norm1 * dt_s).log2().ceil().max(0.0) as i32;
        let h = dt_s / 2f64.powi(doublings);
        let (mut phi, mut qd) = van_loan(&self.a, &self.qc, h);
        for _ in 0..doublings {
            qd = &phi * &qd * phi.transpose() + &qd;
            phi = &phi * &phi;
        }
        (phi, 0.5 * (&qd + qd.transpose()))
    }

    /// Stationary covariance of the Euler–Maruyama chain (§8.5):
    /// P = F P Fᵀ + Δt s²q_p G P Gᵀ + Δt Q_c, F = I + AΔt; MS stable iff
    /// ρ(F⊗F + Δt s²q_p G⊗G) < 1.
    pub fn euler_maruyama_covariance(&self, dt_s: f64) -> Result<Stationary> {
        let n = self.dim();
        let f = DMatrix::<f64>::identity(n, n) + &self.a * dt_s;
        let transfer = f.kronecker(&f) + self.parametric_kron() * dt_s;
        let op = transfer.clone() - DMatrix::<f64>::identity(n * n, n * n);
        let rhs = -DVector::from_column_slice(self.qc.as_slice()) * dt_s;
        Stationary::solve(op, rhs, n, |_| spectral_radius(&transfer) < 1.0)
    }

    /// Analytic one-sided PSD per Hz of every state, W_ii(f) = 2 [H Q Hᴴ]_ii with
    /// H = (2πif I − A)⁻¹ and Q = Q_c + s²q_p G P Gᵀ (the parametric term is white with that
    /// intensity in the stationary state, uncorrelated with the past); W = 4πS and S = H Q Hᴴ/2π
    /// (conventions.md §3.2, §4.1). Row k of the result is frequency k; columns are states.
    pub fn analytic_psd(&self, p: &DMatrix<f64>, frequencies_hz: &[f64]) -> Result<DMatrix<f64>> {
        let n = self.dim();
        let mut q = self.qc.clone();
        q[(V, V)] += self.parametric_weight * p[(X, X)];
        let q = q.map(|v| Complex::new(v, 0.0));
        let a = self.a.map(|v| Complex::new(v, 0.0));
        let mut out = DMatrix::zeros(frequencies_hz.len(), n);
        for (k, &f) in frequencies_hz.iter().enumerate() {
            let iw = Complex::new(0.0, 2.0 * std::f64::consts::PI * f);
            let resolvent = DMatrix::<Complex<f64>>::identity(n, n) * iw - &a;
            let h = resolvent
                .try_inverse()
                .ok_or_else(|| Error::Numerical(format!("iωI − A is singular at f = {f} Hz")))?;
            let s = &h * &q * h.adjoint();
            for i in 0..n {
                out[(k, i)] = 2.0 * s[(i, i)].re;
            }
        }
        Ok(out)
    }
}

/// A stationary covariance and its mean-square stability verdict.
#[derive(Debug, Clone, PartialEq)]
pub struct Stationary {
    /// True iff the second-moment dynamics are stable (§8.5–8.6).
    pub mean_square_stable: bool,
    /// The stationary covariance P; `None` when not mean-square stable.
    pub covariance: Option<DMatrix<f64>>,
}

impl Stationary {
    fn solve(
        op: DMatrix<f64>,
        rhs: DVector<f64>,
        n: usize,
        stable: impl FnOnce(&DMatrix<f64>) -> bool,
    ) -> Result<Self> {
        if !stable(&op) {
            return Ok(Stationary {
                mean_square_stable: false,
                covariance: None,
            });
        }
        let vec_p = op
            .lu()
            .solve(&rhs)
            .ok_or_else(|| Error::Numerical("singular Lyapunov operator".into()))?;
        let p = DMatrix::from_column_slice(n, n, vec_p.as_slice());
        Ok(Stationary {
            mean_square_stable: true,
            covariance: Some(0.5 * (&p + p.transpose())),
        })
    }
}

/// max Re λ of a (balanced) square matrix.
fn spectral_abscissa(m: &DMatrix<f64>) -> f64 {
    let mut b = m.clone();
    balance(&mut b);
    b.complex_eigenvalues()
        .iter()
        .map(|l| l.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// max |λ| of a (balanced) square matrix.
fn spectral_radius(m: &DMatrix<f64>) -> f64 {
    let mut b = m.clone();
    balance(&mut b);
    b.complex_eigenvalues()
        .iter()
        .map(|l| l.norm())
        .fold(0.0, f64::max)
}

/// Per-axis closed form, quasi-static mode (§8.6): with k = k_ep/m, c = k_ed/m, a²q_a and s²q_p,
/// E\[x²\] = a²q_a/(2ck − s²q_p), E\[xẋ\] = 0, E\[ẋ²\] = k E\[x²\]; `None` unless k > 0, c > 0 and
/// s²q_p < 2ck (mean-square stability).
pub fn closed_form_covariance(k: f64, c: f64, a2_qa: f64, s2_qp: f64) -> Option<[[f64; 2]; 2]> {
    let denom = 2.0 * c * k - s2_qp;
    (k > 0.0 && c > 0.0 && denom > 0.0).then(|| {
        let xx = a2_qa / denom;
        [[xx, 0.0], [0.0, k * xx]]
    })
}

/// Time-stepping scheme of the Monte Carlo (`white_noise_discretisation` metadata).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scheme {
    /// Exact Van Loan discretisation (additive noise only), `van_loan`.
    VanLoan,
    /// Euler–Maruyama (strong order 1 here, §8.3), `euler_maruyama`.
    EulerMaruyama,
}

impl Scheme {
    /// Metadata name.
    pub fn name(self) -> &'static str {
        match self {
            Scheme::VanLoan => "van_loan",
            Scheme::EulerMaruyama => "euler_maruyama",
        }
    }
}

/// One time step of one axis with fixed-size buffers (the time loop allocates nothing).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathStepper {
    n: usize,
    /// Φ (Van Loan) or F = I + AΔt (EM), row-major.
    transition: [[f64; MAX_STATES]; MAX_STATES],
    /// Van Loan: lower factor L with L Lᵀ = Q_d; EM: unused.
    noise_factor: [[f64; MAX_STATES]; MAX_STATES],
    scheme: Scheme,
    /// EM: √Δt·√w_a/m, √Δt·√w_p/m, √Δt·√w_p δ₀/m.
    em_sd: [f64; 3],
}

impl PathStepper {
    /// Precomputes the step of `sde` with `scheme` and step `dt_s`. Van Loan requires q_p = 0.
    pub fn new(sde: &AxisSde, scheme: Scheme, dt_s: f64) -> Result<Self> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(Error::invalid(
                "dt_s",
                dt_s,
                "the time step must be finite and > 0",
            ));
        }
        let n = sde.dim();
        let mut transition = [[0.0; MAX_STATES]; MAX_STATES];
        let mut noise_factor = [[0.0; MAX_STATES]; MAX_STATES];
        match scheme {
            Scheme::VanLoan => {
                if sde.parametric_weight > 0.0 {
                    return Err(Error::invalid(
                        "scheme",
                        "van_loan",
                        "exact discretisation needs additive noise only (parametric intensity 0); \
                         use euler_maruyama",
                    ));
                }
                let (phi, qd) = sde.van_loan(dt_s);
                let l = psd_factor(&qd);
                for i in 0..n {
                    for j in 0..n {
                        transition[i][j] = phi[(i, j)];
                        noise_factor[i][j] = l[(i, j)];
                    }
                }
            }
            Scheme::EulerMaruyama => {
                for (i, row) in transition.iter_mut().enumerate().take(n) {
                    for (j, t) in row.iter_mut().enumerate().take(n) {
                        *t = f64::from(i == j) + sde.a[(i, j)] * dt_s;
                    }
                }
            }
        }
        let sq = dt_s.sqrt();
        Ok(PathStepper {
            n,
            transition,
            noise_factor,
            scheme,
            em_sd: [
                sde.additive_sd * sq,
                sde.parametric_sd * sq,
                sde.absolute_sd * sq,
            ],
        })
    }

    /// Number of states.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Advances `x` by one step. Draw order (conventions.md §6): Van Loan one N(0,1) per state in
    /// ascending index; EM the additive channel, then the parametric one.
    pub fn step<R: Rng + ?Sized>(&self, x: &mut [f64; MAX_STATES], rng: &mut R) {
        let n = self.n;
        let mut next = [0.0; MAX_STATES];
        for (i, out) in next.iter_mut().enumerate().take(n) {
            *out = (0..n).map(|j| self.transition[i][j] * x[j]).sum();
        }
        match self.scheme {
            Scheme::VanLoan => {
                let mut z = [0.0; MAX_STATES];
                for zi in z.iter_mut().take(n) {
                    *zi = rng.sample(StandardNormal);
                }
                for (i, out) in next.iter_mut().enumerate().take(n) {
                    *out += (0..=i).map(|j| self.noise_factor[i][j] * z[j]).sum::<f64>();
                }
            }
            Scheme::EulerMaruyama => {
                let n_a: f64 = rng.sample(StandardNormal);
                let n_p: f64 = rng.sample(StandardNormal);
                next[V] += self.em_sd[0] * n_a - (self.em_sd[1] * x[X] + self.em_sd[2]) * n_p;
            }
        }
        *x = next;
    }

    /// Runs path `path` of family `seed` from rest for `n_steps` steps, calling `observe(k, x)`
    /// after every step k = 1…n_steps; returns the final state.
    pub fn run_path(
        &self,
        seed: u64,
        path: u64,
        n_steps: usize,
        mut observe: impl FnMut(usize, &[f64]),
    ) -> Result<[f64; MAX_STATES]> {
        let mut rng = realization_rng(seed, path)?;
        let mut x = [0.0; MAX_STATES];
        for k in 1..=n_steps {
            self.step(&mut x, &mut rng);
            observe(k, &x[..self.n]);
        }
        if x.iter().all(|v| v.is_finite()) {
            Ok(x)
        } else {
            Err(Error::Numerical(format!(
                "path {path} diverged (non-finite state); reduce dt_s or check mean-square stability"
            )))
        }
    }
}

/// Final states of `n_paths` paths (from rest, `n_steps` steps each), in path order. Paths run in
/// parallel on the current rayon pool; path i uses `realization_rng(seed, i)`, so the result is
/// bit-identical for any thread count.
pub fn final_states(
    stepper: &PathStepper,
    seed: u64,
    n_paths: u64,
    n_steps: usize,
) -> Result<Vec<[f64; MAX_STATES]>> {
    (0..n_paths)
        .into_par_iter()
        .map(|p| stepper.run_path(seed, p, n_steps, |_, _| {}))
        .collect()
}

/// Monte Carlo estimate of a covariance from one sample per path (analysis.md §14, O19 step 3).
#[derive(Debug, Clone, PartialEq)]
pub struct CovarianceEstimate {
    /// mean_r x_i x_j (the mean is known to be 0).
    pub mean: DMatrix<f64>,
    /// sd_r(x_i x_j)/√R from the sample fourth moment.
    pub std_error: DMatrix<f64>,
    /// R.
    pub n_paths: usize,
}

impl CovarianceEstimate {
    /// Estimate from per-path states (the first `n` entries of each), reduced in path order.
    pub fn from_samples(samples: &[[f64; MAX_STATES]], n: usize) -> Self {
        let r = samples.len() as f64;
        let mut mean = DMatrix::<f64>::zeros(n, n);
        let mut sq = DMatrix::<f64>::zeros(n, n);
        for s in samples {
            for i in 0..n {
                for j in 0..n {
                    let v = s[i] * s[j];
                    mean[(i, j)] += v;
                    sq[(i, j)] += v * v;
                }
            }
        }
        mean /= r;
        let std_error = DMatrix::from_fn(n, n, |i, j| {
            let var: f64 = (sq[(i, j)] / r - mean[(i, j)] * mean[(i, j)]) * r / (r - 1.0);
            (var.max(0.0) / r).sqrt()
        });
        CovarianceEstimate {
            mean,
            std_error,
            n_paths: samples.len(),
        }
    }

    /// z = (estimate − target)/std_error, entrywise.
    pub fn z_scores(&self, target: &DMatrix<f64>) -> DMatrix<f64> {
        (&self.mean - target).component_div(&self.std_error)
    }
}

/// Burn-in of 10 slowest time constants, 10/min|Re λ| \[s\] (O19 step 2).
pub fn burn_in_s(sde: &AxisSde) -> f64 {
    let slowest = sde
        .a
        .complex_eigenvalues()
        .iter()
        .map(|l| l.re.abs())
        .fold(f64::INFINITY, f64::min);
    10.0 / slowest
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curved::params::{LateralMagnets, Mode};
    use crate::curved::state_matrix::AxisEquilibrium;
    use approx::assert_relative_eq;

    const W_A: f64 = 1.0e6; // N²·s

    /// Vertical axis, straight track, V = 0 (P = mg), k_p = 20 000: poles −4.6 and −50.2 s⁻¹.
    fn model(mode: Mode) -> CurvedModel {
        CurvedModel::paper_table1(20_000.0, mode)
    }

    /// k_ep/m and k_ed/m of that axis.
    fn k_c(model: &CurvedModel) -> (f64, f64) {
        let eq = AxisEquilibrium::at(model, Axis::Vertical, 0.0).unwrap();
        (eq.stiffness_n_m() / 2.1e4, eq.damping_n_s_m() / 2.1e4)
    }

    /// The MS-stability limit w_p* = 2 k_ep k_ed, i.e. s²q_p = 2ck (§8.6).
    fn wp_limit(model: &CurvedModel) -> f64 {
        let (k, c) = k_c(model);
        2.0 * k * c * 2.1e4 * 2.1e4
    }

    fn sde(model: &CurvedModel, wp: f64) -> AxisSde {
        let noise = AxisNoise {
            additive_n2_s: W_A,
            parametric_n2_s_m2: wp,
            parametric_absolute_gap: false,
        };
        AxisSde::new(model, Axis::Vertical, 0.0, noise).unwrap()
    }

    fn lyapunov_residual(s: &AxisSde, p: &DMatrix<f64>) -> f64 {
        let mut r = &s.a * p + p * s.a.transpose() + &s.qc;
        r[(V, V)] += s.parametric_weight * p[(X, X)];
        r.norm() / (s.a.norm() * p.norm())
    }

    /// O19 item 6 / §8.6: generalised Lyapunov = per-axis closed form to 1e-10 (additive and
    /// parametric).
    #[test]
    fn lyapunov_matches_closed_form() {
        let m = model(Mode::QuasiStatic);
        let (k, c) = k_c(&m);
        for wp in [0.0, 0.3 * wp_limit(&m), 0.9 * wp_limit(&m)] {
            let s = sde(&m, wp);
            let p = s.stationary_covariance().unwrap().covariance.unwrap();
            let want =
                closed_form_covariance(k, c, W_A / 2.1e4 / 2.1e4, wp / 2.1e4 / 2.1e4).unwrap();
            assert_relative_eq!(p[(0, 0)], want[0][0], max_relative = 1e-10);
            assert_relative_eq!(p[(1, 1)], want[1][1], max_relative = 1e-10);
            assert!(p[(0, 1)].abs() <= 1e-10 * (p[(0, 0)] * p[(1, 1)]).sqrt());
        }
    }

    /// §8.2 option: the absolute-gap reading adds k_mc δ₀ ξ, i.e. s²q_p δ₀² to the additive
    /// intensity of the closed form.
    #[test]
    fn absolute_gap_option_adds_the_offset_noise() {
        let m = model(Mode::QuasiStatic);
        let (k, c) = k_c(&m);
        let wp = 0.4 * wp_limit(&m);
        let noise = AxisNoise {
            additive_n2_s: W_A,
            parametric_n2_s_m2: wp,
            parametric_absolute_gap: true,
        };
        let s = AxisSde::new(&m, Axis::Vertical, 0.0, noise).unwrap();
        let p = s.stationary_covariance().unwrap().covariance.unwrap();
        let m2 = 2.1e4 * 2.1e4;
        let want = closed_form_covariance(k, c, (W_A + wp * 1e-4) / m2, wp / m2).unwrap();
        assert_relative_eq!(p[(0, 0)], want[0][0], max_relative = 1e-10);
    }

    /// Analytic PSD of the quasi-static axis equals the SDOF closed form
    /// W_x(f) = 2 q / ((k − ω²)² + c²ω²) with q = a²q_a + s²q_p E\[x²\] (conventions.md §3.1, §4.1).
    #[test]
    fn analytic_psd_matches_sdof_closed_form() {
        let m = model(Mode::QuasiStatic);
        let (k, c) = k_c(&m);
        let s = sde(&m, 0.5 * wp_limit(&m));
        let p = s.stationary_covariance().unwrap().covariance.unwrap();
        let q = W_A / 2.1e4 / 2.1e4 + s.parametric_weight * p[(0, 0)];
        let f = [0.0, 0.3, 1.0, 7.5, 40.0];
        let w = s.analytic_psd(&p, &f).unwrap();
        for (i, &fi) in f.iter().enumerate() {
            let om = 2.0 * std::f64::consts::PI * fi;
            let want = 2.0 * q / ((k - om * om).powi(2) + (c * om).powi(2));
            assert_relative_eq!(w[(i, 0)], want, max_relative = 1e-12);
            assert_relative_eq!(
                w[(i, 1)],
                want * om * om,
                max_relative = 1e-12,
                epsilon = 1e-300
            );
        }
    }

    /// Coil mode and the coil pair have no closed form: the solution must satisfy the equation.
    #[test]
    fn lyapunov_solves_coil_blocks() {
        let mut m = model(Mode::Coil);
        m.vertical_gains.kp_v_m = 18_000.0; // stable at rest in coil mode (§10)
        // The coil window is narrow (poles −0.21, −0.28 ± 6.5i): a small parametric part only.
        let s = sde(&m, 1e-4 * wp_limit(&m));
        let p = s.stationary_covariance().unwrap().covariance.unwrap();
        assert!(lyapunov_residual(&s, &p) < 1e-12);
        let mut pair = model(Mode::Coil);
        pair.lateral_gains.kp_v_m = 5_000.0;
        // Each magnet at F_b = 15 kN: inside its coil window K_H(5000) = 13.7 kN < F < K = 16.1 kN.
        pair.lateral_magnets = LateralMagnets::OpposedPair {
            bias_force_n: 15_000.0,
        };
        let noise = AxisNoise {
            additive_n2_s: W_A,
            parametric_n2_s_m2: 1e6,
            parametric_absolute_gap: true,
        };
        let s = AxisSde::new(&pair, Axis::Lateral, 0.0, noise).unwrap();
        let stat = s.stationary_covariance().unwrap();
        assert!(stat.mean_square_stable);
        assert!(lyapunov_residual(&s, stat.covariance.as_ref().unwrap()) < 1e-12);
        // Coil k_p = 20 000 is Hopf-unstable at rest: not mean-square stable, no covariance.
        assert!(
            !sde(&model(Mode::Coil), 0.0)
                .stationary_covariance()
                .unwrap()
                .mean_square_stable
        );
    }

    /// §8.6: the verdict flips exactly at s²q_p = 2ck.
    #[test]
    fn mean_square_verdict_flips_at_closed_form_limit() {
        let m = model(Mode::QuasiStatic);
        let limit = wp_limit(&m);
        for (factor, stable) in [(1.0 - 1e-8, true), (1.0 + 1e-8, false)] {
            let v = sde(&m, limit * factor).stationary_covariance().unwrap();
            assert_eq!(v.mean_square_stable, stable, "factor {factor}");
            assert_eq!(v.covariance.is_some(), stable);
        }
    }

    /// §8.4: the Van Loan pair reproduces the continuous stationary covariance exactly,
    /// P = Φ P Φᵀ + Q_d, for any Δt (O3).
    #[test]
    fn van_loan_is_exact() {
        let s = sde(&model(Mode::QuasiStatic), 0.0);
        let p = s.stationary_covariance().unwrap().covariance.unwrap();
        for dt in [1e-3, 0.05, 0.5, 5.0] {
            let (phi, qd) = s.van_loan(dt);
            let back = &phi * &p * phi.transpose() + &qd;
            assert!((back - &p).norm() <= 1e-12 * p.norm(), "dt = {dt}");
            assert!((phi - (&s.a * dt).exp()).norm() <= 1e-12);
        }
        // The factor reproduces Q_d.
        let (_, qd) = s.van_loan(0.01);
        let l = psd_factor(&qd);
        assert!((&l * l.transpose() - &qd).norm() <= 1e-14 * qd.norm());
    }

    /// §8.5: the EM-chain covariance tends to the continuous one with bias O(Δt): halving Δt halves
    /// the bias (ratio 2 + O(|λ|Δt), |λ|Δt ≤ 0.02 here).
    #[test]
    fn euler_maruyama_bias_is_first_order() {
        let m = model(Mode::QuasiStatic);
        let s = sde(&m, 0.5 * wp_limit(&m));
        let p = s.stationary_covariance().unwrap().covariance.unwrap();
        let bias = |dt: f64| {
            let pem = s.euler_maruyama_covariance(dt).unwrap().covariance.unwrap();
            (pem[(0, 0)] - p[(0, 0)]) / p[(0, 0)]
        };
        let (b4, b2, b1) = (bias(4e-4), bias(2e-4), bias(1e-4));
        assert!(b1 > 0.0 && b1 < b2 && b2 < b4);
        assert!(
            (b4 / b2 - 2.0).abs() < 0.05 && (b2 / b1 - 2.0).abs() < 0.03,
            "{b4} {b2} {b1}"
        );
        // EM chain loses MS stability for a too-large step (|1 + λΔt| > 1 for λ ≈ −50).
        assert!(
            !s.euler_maruyama_covariance(0.05)
                .unwrap()
                .mean_square_stable
        );
    }

    fn z_max(
        stepper: &PathStepper,
        target: &DMatrix<f64>,
        s: &AxisSde,
        dt: f64,
        paths: u64,
    ) -> f64 {
        let steps = (burn_in_s(s) / dt).ceil() as usize;
        let samples = final_states(stepper, 20261212, paths, steps).unwrap();
        let est = CovarianceEstimate::from_samples(&samples, s.dim());
        let z = est.z_scores(target);
        eprintln!(
            "O19 z: xx {:.3}, vv {:.3}, xv {:.3}",
            z[(0, 0)],
            z[(1, 1)],
            z[(0, 1)]
        );
        // Diagonal and the (only) off-diagonal entry.
        z[(0, 0)].abs().max(z[(1, 1)].abs()).max(z[(0, 1)].abs())
    }

    /// O19: Monte Carlo with exact discretisation against the Lyapunov covariance, |z| < 4.
    #[test]
    fn monte_carlo_van_loan_matches_lyapunov() {
        let s = sde(&model(Mode::QuasiStatic), 0.0);
        let p = s.stationary_covariance().unwrap().covariance.unwrap();
        let dt = 0.01;
        let stepper = PathStepper::new(&s, Scheme::VanLoan, dt).unwrap();
        let z = z_max(&stepper, &p, &s, dt, 4000);
        assert!(z < 4.0, "z = {z}");
    }

    /// O19: Euler–Maruyama paths (parametric noise) against the EM-chain covariance, |z| < 4.
    #[test]
    fn monte_carlo_euler_maruyama_matches_em_chain() {
        let m = model(Mode::QuasiStatic);
        let s = sde(&m, 0.5 * wp_limit(&m));
        let dt = 1e-3;
        let p_em = s.euler_maruyama_covariance(dt).unwrap().covariance.unwrap();
        let stepper = PathStepper::new(&s, Scheme::EulerMaruyama, dt).unwrap();
        let z = z_max(&stepper, &p_em, &s, dt, 4000);
        assert!(z < 4.0, "z = {z}");
        assert!(PathStepper::new(&s, Scheme::VanLoan, dt).is_err());
    }

    /// Monte Carlo PSD with the analysis module's Welch (Hann, no detrend) against its exact
    /// expectation for the sampled Van Loan process,
    /// E\[P_k\] = (2/(fs Σw²)) Σ_{n,m} w_n w_m R(n − m) cos(2πk(n − m)/M), R(j) = (Φ^|j| P)_xx.
    /// Paths are independent, so z = (mean − E)/(sd/√R) per bin; |z| < 4 on each of 6 bins.
    #[test]
    fn monte_carlo_welch_psd_matches_its_exact_expectation() {
        use crate::analysis::{Average, Detrend, WelchConfig, WelchPlan, Window};
        let s = sde(&model(Mode::QuasiStatic), 0.0);
        let p = s.stationary_covariance().unwrap().covariance.unwrap();
        let (dt, m, record, paths) = (0.01, 256, 2560, 400u64);
        let fs = 1.0 / dt;
        let cfg = WelchConfig::new(
            record,
            m,
            0.5,
            None,
            Window::HannPeriodic,
            Detrend::None,
            Average::Mean,
        )
        .unwrap();
        let (phi, _) = s.van_loan(dt);
        let mut r = vec![0.0; m];
        let mut phi_j_p = p.clone();
        for rj in r.iter_mut() {
            *rj = phi_j_p[(0, 0)];
            phi_j_p = &phi * phi_j_p;
        }
        let w = Window::HannPeriodic.coefficients(m);
        let sum_w2: f64 = w.iter().map(|v| v * v).sum();
        let bins = [1usize, 3, 8, 20, 60, 127];
        let expected: Vec<f64> = bins
            .iter()
            .map(|&k| {
                let mut acc = 0.0;
                for a in 0..m {
                    for b in 0..m {
                        let lag = a as f64 - b as f64;
                        let arg = 2.0 * std::f64::consts::PI * k as f64 * lag / m as f64;
                        acc += w[a] * w[b] * r[a.abs_diff(b)] * arg.cos();
                    }
                }
                2.0 * acc / (fs * sum_w2)
            })
            .collect();
        let stepper = PathStepper::new(&s, Scheme::VanLoan, dt).unwrap();
        let burn = (burn_in_s(&s) / dt).ceil() as usize;
        let mut plan = WelchPlan::new(cfg);
        let mut buf = vec![0.0; record];
        let (mut sum, mut sum2) = (vec![0.0; bins.len()], vec![0.0; bins.len()]);
        for path in 0..paths {
            stepper
                .run_path(11, path, burn + record, |k, x| {
                    if k > burn {
                        buf[k - burn - 1] = x[0];
                    }
                })
                .unwrap();
            let est = plan.estimate(&buf, fs).unwrap();
            for (i, &k) in bins.iter().enumerate() {
                sum[i] += est.psd[k];
                sum2[i] += est.psd[k] * est.psd[k];
            }
        }
        let n = paths as f64;
        for i in 0..bins.len() {
            let mean = sum[i] / n;
            let sd = ((sum2[i] / n - mean * mean) * n / (n - 1.0)).sqrt();
            let z = (mean - expected[i]) / (sd / n.sqrt());
            eprintln!(
                "Welch bin {}: E = {:.4e}, MC = {:.4e}, z = {z:.2}",
                bins[i], expected[i], mean
            );
            assert!(z.abs() < 4.0, "bin {}: z = {z}", bins[i]);
        }
    }

    /// conventions.md §6: bit-identical results for 1 and 2 threads.
    #[test]
    fn monte_carlo_is_thread_count_invariant() {
        let m = model(Mode::QuasiStatic);
        let s = sde(&m, 0.5 * wp_limit(&m));
        let stepper = PathStepper::new(&s, Scheme::EulerMaruyama, 1e-3).unwrap();
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| final_states(&stepper, 7, 64, 500).unwrap())
        };
        let (one, two) = (run(1), run(2));
        assert!(
            one.iter()
                .zip(&two)
                .all(|(a, b)| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()))
        );
    }

    /// W(f) integrates to the variance: ∫₀^∞ W_ii df = P_ii (conventions.md §3.2). Trapezoid on a
    /// log grid over 1e-7–1e7 Hz (Δln f = 8e-4: quadrature error ~1e-7). Omitted tails: below,
    /// W_x(0)·1e-7 Hz / P_xx = 4c·1e-7/k ≈ 1e-7; above, the velocity tail 2q/(4π²·1e7 Hz) ≈ 6e-7
    /// relative. Tolerance 1e-5.
    #[test]
    fn analytic_psd_integrates_to_covariance() {
        let m = model(Mode::QuasiStatic);
        let s = sde(&m, 0.5 * wp_limit(&m));
        let p = s.stationary_covariance().unwrap().covariance.unwrap();
        let f: Vec<f64> = (0..=40_000)
            .map(|k| 10f64.powf(-7.0 + 14.0 * k as f64 / 40_000.0))
            .collect();
        let w = s.analytic_psd(&p, &f).unwrap();
        for i in 0..2 {
            let integral: f64 = (1..f.len())
                .map(|k| 0.5 * (w[(k, i)] + w[(k - 1, i)]) * (f[k] - f[k - 1]))
                .sum();
            assert_relative_eq!(integral, p[(i, i)], max_relative = 1e-5);
        }
    }

    #[test]
    fn no_equilibrium_and_bad_noise_are_user_errors() {
        let m = model(Mode::QuasiStatic);
        let err = AxisSde::new(&m, Axis::Lateral, 10.0, AxisNoise::default()).unwrap_err();
        assert_eq!(err.exit_code(), 2);
        let bad = AxisNoise {
            additive_n2_s: -1.0,
            ..AxisNoise::default()
        };
        assert!(AxisSde::new(&m, Axis::Vertical, 0.0, bad).is_err());
    }
}
