//! Irregularity profile synthesis by harmonic superposition (spectra.md §5.1–5.3).
//!
//! r(ξ) = Σ_{k=1}^{⌈N/2⌉−1} [a_k cos(Ω_k ξ) + b_k sin(Ω_k ξ)],  Ω_k = k·2π/L,  ξ = x − x_start,
//!
//! with the cell-integrated variance σ_k² = ∫_{cell k ∩ band} S(Ω) dΩ (8-point Gauss–Legendre,
//! cells split at breakpoints). Random amplitudes: a_k, b_k ~ N(0, σ_k²). Deterministic
//! amplitudes (random phase): a_k = √2σ_k cos φ_k, b_k = −√2σ_k sin φ_k, φ_k ~ U[0, 2π).
//!
//! The sum is evaluated by realfft's **unnormalised** complex-to-real transform of the half
//! spectrum X_k = (a_k − i b_k)/2 (X_0 = X_{N/2} = 0); the slope r′ by the transform of iΩ_k X_k.

use std::f64::consts::PI;
use std::sync::Arc;

use rand::Rng;
use rand::RngExt;
use rand_distr::StandardNormal;
use realfft::num_complex::Complex64;
use realfft::{ComplexToReal, RealFftPlanner};

use crate::error::{Error, Result};
use crate::numerics::quadrature::gauss_legendre_8;
use crate::numerics::simd::{Simd, multiversioned};
use crate::numerics::{Divisor, next_5_smooth, small_index};
use crate::spectra::{Spectrum, WavelengthBand};

/// How the harmonic amplitudes are drawn (spectra.md §5.1; metadata `srm_amplitudes`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Amplitudes {
    /// Complex Gaussian coefficients: an exact Gaussian process (default, for Monte Carlo).
    Random,
    /// Deterministic amplitudes with random phases (Shinozuka–Deodatis): exact variance per period.
    Deterministic,
}

impl Amplitudes {
    /// The metadata value (`random` | `deterministic`).
    pub fn as_str(self) -> &'static str {
        match self {
            Amplitudes::Random => "random",
            Amplitudes::Deterministic => "deterministic",
        }
    }
}

/// The sample grid of a profile: N samples at x_j = x_start + jΔx, period L = NΔx.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProfileGrid {
    /// Number of samples N (5-smooth).
    pub n: usize,
    /// Sample spacing Δx, m.
    pub dx_m: f64,
    /// Station of the first sample, m.
    pub x_start_m: f64,
}

impl ProfileGrid {
    /// The grid for a requested length: N = smallest 5-smooth integer with NΔx ≥ L_req.
    pub fn new(length_req_m: f64, dx_m: f64, x_start_m: f64) -> Result<Self> {
        if !(length_req_m.is_finite() && length_req_m > 0.0) {
            return Err(Error::invalid(
                "length_m",
                length_req_m,
                "the profile length must be a positive number of metres",
            ));
        }
        if !(dx_m.is_finite() && dx_m > 0.0) {
            return Err(Error::invalid(
                "dx_m",
                dx_m,
                "the sample spacing must be a positive number of metres",
            ));
        }
        if !x_start_m.is_finite() {
            return Err(Error::invalid("x_start_m", x_start_m, "must be finite"));
        }
        let samples = (length_req_m / dx_m * (1.0 - 1e-12)).ceil().max(4.0);
        if samples > 2e9 {
            return Err(Error::invalid(
                "length_m",
                length_req_m,
                format!(
                    "with dx_m = {} that is {} samples; at most 2·10⁹ per profile (use a larger \
                     dx_m or a shorter length)",
                    crate::error::tidy_f64(dx_m),
                    crate::error::tidy_f64(samples)
                ),
            ));
        }
        Ok(Self {
            n: next_5_smooth(samples as usize),
            dx_m,
            x_start_m,
        })
    }

    /// Period L = NΔx, m.
    pub fn length_m(&self) -> f64 {
        self.n as f64 * self.dx_m
    }

    /// Harmonic spacing ΔΩ = 2π/L, rad/m.
    pub fn d_omega_rad_m(&self) -> f64 {
        2.0 * PI / self.length_m()
    }

    /// Largest Δx for which a band with shortest wavelength λ_min stays off the Nyquist cell:
    /// Δx ≤ λ_min/(2 + λ_min/L) (spectra.md §5.2).
    pub fn max_dx_for(&self, lambda_min_m: f64) -> f64 {
        lambda_min_m / (2.0 + lambda_min_m / self.length_m())
    }

    /// Checks the band against aliasing (Ω_hi ≤ π/Δx − ΔΩ/2) and the DC cell (Ω_lo ≥ ΔΩ/2).
    pub fn check_band(&self, band: &WavelengthBand) -> Result<()> {
        let dw = self.d_omega_rad_m();
        if band.omega_hi_rad_m() > PI / self.dx_m - 0.5 * dw {
            return Err(Error::invalid(
                "dx_m",
                self.dx_m,
                format!(
                    "too coarse for lambda_min_m = {} m: the largest allowed dx_m is {} m (Δx ≤ λ_min/(2 + λ_min/L)); \
                     λ_min/8 = {} m is recommended for interpolation",
                    band.lambda_min_m,
                    self.max_dx_for(band.lambda_min_m),
                    band.lambda_min_m / 8.0
                ),
            ));
        }
        if band.omega_lo_rad_m() < 0.5 * dw {
            return Err(Error::invalid(
                "length_m",
                self.length_m(),
                format!(
                    "too short for lambda_max_m = {} m: the profile must be at least λ_max/2 = {} m long (8 λ_max recommended)",
                    band.lambda_max_m,
                    band.lambda_max_m / 2.0
                ),
            ));
        }
        Ok(())
    }
}

/// Cell-integrated harmonic variances σ_k², k = 0 … ⌊N/2⌋ (σ_0² = σ_{N/2}² = 0), spectra.md §5.2.
pub fn cell_weights(spectrum: &Spectrum, band: &WavelengthBand, grid: &ProfileGrid) -> Vec<f64> {
    let dw = grid.d_omega_rad_m();
    let (lo, hi) = (band.omega_lo_rad_m(), band.omega_hi_rad_m());
    let breaks = spectrum.breakpoints_rad_m();
    let mut w = vec![0.0; grid.n / 2 + 1];
    let k_first = ((lo / dw - 0.5).floor().max(1.0)) as usize;
    let k_last = ((hi / dw + 0.5).ceil() as usize).min(grid.n.div_ceil(2) - 1);
    let mut edges = Vec::with_capacity(breaks.len() + 2);
    for (k, wk) in w.iter_mut().enumerate().take(k_last + 1).skip(k_first) {
        let a = ((k as f64 - 0.5) * dw).max(lo);
        let b = ((k as f64 + 0.5) * dw).min(hi);
        if b <= a {
            continue;
        }
        edges.clear();
        edges.push(a);
        edges.extend(breaks.iter().copied().filter(|&x| x > a && x < b));
        edges.push(b);
        *wk = edges
            .windows(2)
            .map(|e| gauss_legendre_8(|om| spectrum.s_omega(om), e[0], e[1]))
            .sum();
    }
    w
}

/// The half-spectrum coefficient X_k = (a_k − i b_k)/2 of harmonic k with variance σ_k² from
/// two standard normals: a_k = σ_k u_a, b_k = σ_k u_b (random amplitudes).
#[inline]
fn random_amplitude(s2: f64, u_a: f64, u_b: f64) -> Complex64 {
    let s = s2.sqrt();
    Complex64::new(0.5 * (s * u_a), -0.5 * (s * u_b))
}

/// Synthesises profiles of one spectrum, band and grid; reuses its FFT plan and buffers.
/// Cloning shares the plan and copies the buffers (one clone per worker thread).
#[derive(Clone)]
pub struct ProfileSynthesizer {
    grid: ProfileGrid,
    amplitudes: Amplitudes,
    sigma2: Vec<f64>,
    coef: Vec<Complex64>,
    spectrum_buf: Vec<Complex64>,
    scratch: Vec<Complex64>,
    c2r: Arc<dyn ComplexToReal<f64>>,
}

impl ProfileSynthesizer {
    /// Checks the band against the spectrum's valid band and the grid, and computes the weights.
    pub fn new(
        spectrum: &Spectrum,
        band: &WavelengthBand,
        grid: ProfileGrid,
        amplitudes: Amplitudes,
        allow_extrapolation: bool,
    ) -> Result<Self> {
        spectrum.check_band(band, allow_extrapolation)?;
        grid.check_band(band)?;
        let sigma2 = cell_weights(spectrum, band, &grid);
        let c2r = RealFftPlanner::<f64>::new().plan_fft_inverse(grid.n);
        let half = grid.n / 2 + 1;
        Ok(Self {
            grid,
            amplitudes,
            sigma2,
            coef: vec![Complex64::new(0.0, 0.0); half],
            spectrum_buf: vec![Complex64::new(0.0, 0.0); half],
            scratch: c2r.make_scratch_vec(),
            c2r,
        })
    }

    /// The grid.
    pub fn grid(&self) -> &ProfileGrid {
        &self.grid
    }

    /// σ_k² for k = 0 … ⌊N/2⌋.
    pub fn weights(&self) -> &[f64] {
        &self.sigma2
    }

    /// Target variance Σσ_k² (= ∫_band S dΩ to quadrature accuracy).
    pub fn variance(&self) -> f64 {
        self.sigma2.iter().sum()
    }

    /// Draws the coefficients (ascending k; a_k before b_k, or φ_k; only σ_k² > 0 draws —
    /// conventions.md §6) and writes r_j into `values` and, if given, r′_j into `slopes`.
    pub fn generate_into<R: Rng + ?Sized>(
        &mut self,
        rng: &mut R,
        values: &mut [f64],
        slopes: Option<&mut [f64]>,
    ) {
        assert_eq!(
            values.len(),
            self.grid.n,
            "values buffer must hold N samples"
        );
        for (c, &s2) in self.coef.iter_mut().zip(&self.sigma2) {
            *c = if s2 > 0.0 {
                match self.amplitudes {
                    Amplitudes::Random => {
                        let a: f64 = rng.sample(StandardNormal);
                        let b: f64 = rng.sample(StandardNormal);
                        random_amplitude(s2, a, b)
                    }
                    Amplitudes::Deterministic => {
                        let amp = (2.0 * s2).sqrt();
                        let phi = 2.0 * PI * rng.random::<f64>();
                        Complex64::new(0.5 * (amp * phi.cos()), -0.5 * (-amp * phi.sin()))
                    }
                }
            } else {
                Complex64::new(0.0, 0.0)
            };
        }
        self.transform(values, slopes);
    }

    /// Standard normals one random-amplitude profile consumes: two (a_k, b_k) per harmonic with
    /// σ_k² > 0.
    pub fn normals_needed(&self) -> usize {
        2 * self.sigma2.iter().filter(|&&s2| s2 > 0.0).count()
    }

    /// The random-amplitude profile of given standard normals (methods.md §3): the m-th harmonic
    /// with σ_k² > 0 gets a_k = σ_k u_{2m}, b_k = σ_k u_{2m+1} — the computation of
    /// [`generate_into`](Self::generate_into) with the normals drawn from its stream in draw order.
    /// Errors unless the synthesiser uses random amplitudes and `normals` has
    /// [`normals_needed`](Self::normals_needed) values.
    pub fn generate_from_normals(&mut self, normals: &[f64]) -> Result<Profile> {
        if self.amplitudes != Amplitudes::Random {
            return Err(Error::invalid(
                "amplitudes",
                self.amplitudes.as_str(),
                "a profile of given standard normals needs random amplitudes",
            ));
        }
        if normals.len() != self.normals_needed() {
            return Err(Error::invalid(
                "profile normals",
                normals.len(),
                format!("need exactly {} standard normals", self.normals_needed()),
            ));
        }
        let mut u = normals.chunks_exact(2);
        for (c, &s2) in self.coef.iter_mut().zip(&self.sigma2) {
            *c = if s2 > 0.0 {
                let ab = u
                    .next()
                    .expect("one pair per harmonic with σ_k² > 0 (counted above)");
                random_amplitude(s2, ab[0], ab[1])
            } else {
                Complex64::new(0.0, 0.0)
            };
        }
        let mut values = vec![0.0; self.grid.n];
        let mut slopes = vec![0.0; self.grid.n];
        self.transform(&mut values, Some(&mut slopes));
        Ok(Profile::new(self.grid, values, slopes))
    }

    /// r_j (and r′_j) of the current coefficients by the inverse real FFT (spectra.md §5.3).
    fn transform(&mut self, values: &mut [f64], slopes: Option<&mut [f64]>) {
        self.spectrum_buf.copy_from_slice(&self.coef);
        self.c2r
            .process_with_scratch(&mut self.spectrum_buf, values, &mut self.scratch)
            .expect("DC and Nyquist coefficients are exactly zero");
        if let Some(slopes) = slopes {
            assert_eq!(
                slopes.len(),
                self.grid.n,
                "slopes buffer must hold N samples"
            );
            let dw = self.grid.d_omega_rad_m();
            for (k, (out, c)) in self.spectrum_buf.iter_mut().zip(&self.coef).enumerate() {
                *out = Complex64::new(0.0, k as f64 * dw) * c;
            }
            self.c2r
                .process_with_scratch(&mut self.spectrum_buf, slopes, &mut self.scratch)
                .expect("DC and Nyquist coefficients are exactly zero");
        }
    }

    /// Draws one profile with values and slopes.
    pub fn generate<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Profile {
        let mut values = vec![0.0; self.grid.n];
        let mut slopes = vec![0.0; self.grid.n];
        self.generate_into(rng, &mut values, Some(&mut slopes));
        Profile::new(self.grid, values, slopes)
    }
}

/// A sampled profile r_j = r(x_start + jΔx) with its slopes r′_j; periodic with period L.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    grid: ProfileGrid,
    values: Vec<f64>,
    slopes: Vec<f64>,
    /// Division by Δx (a multiplication for Δx = λ_min/8 of a power-of-two λ_min).
    dx: Divisor,
    /// The cubic Hermite interpolant on cell j (from x_j to x_{j+1}, periodic) in monomial form,
    /// [`hermite_cells`]: one load of four coefficients and a Horner evaluation per point.
    cells: Vec<[f64; 4]>,
    /// The index N − 1 of the last cell, as f64.
    last_cell: f64,
}

/// r = ((a₃t + a₂)t + a₁)t + a₀ of a cell at t.
#[inline(always)]
fn cubic([a0, a1, a2, a3]: [f64; 4], t: f64) -> f64 {
    ((a3 * t + a2) * t + a1) * t + a0
}

multiversioned! {
    /// [`Profile::values_at`] for a [`Simd`] level (every station inside the domain).
    fn values_all(p: &Profile, x_m: &[f64], r_m: &mut [f64]) {
        for (&x, r) in x_m.iter().zip(r_m) {
            let (cell, t) = p.cell_in_domain(x);
            *r = cubic(cell, t);
        }
    }
}

multiversioned! {
    /// [`Profile::values_and_slopes_at`] for a [`Simd`] level (every station inside the domain).
    fn values_and_slopes_all(p: &Profile, x_m: &[f64], r_m: &mut [f64], r_slope: &mut [f64]) {
        for ((&x, r), dr) in x_m.iter().zip(r_m).zip(r_slope) {
            let (cell, t) = p.cell_in_domain(x);
            (*r, *dr) = (cubic(cell, t), p.cubic_slope(cell, t));
        }
    }
}

/// Cell j of samples (r_j, r′_j) at spacing Δx = `h`: with t = (x − x_j)/Δx, m_j = Δx r′_j and
/// j + 1 taken modulo N, the Hermite cubic (spectra.md §5.6) is r = a₀ + a₁t + a₂t² + a₃t³ with
/// a₀ = r_j, a₁ = m_j, a₂ = 3(r_{j+1} − r_j) − 2m_j − m_{j+1}, a₃ = 2(r_j − r_{j+1}) + m_j + m_{j+1}.
fn hermite_cells(values: &[f64], slopes: &[f64], h: f64) -> Vec<[f64; 4]> {
    let n = values.len();
    (0..n)
        .map(|j| {
            let k = (j + 1) % n;
            let (p0, p1, m0, m1) = (values[j], values[k], h * slopes[j], h * slopes[k]);
            [
                p0,
                m0,
                3.0 * (p1 - p0) - 2.0 * m0 - m1,
                2.0 * (p0 - p1) + m0 + m1,
            ]
        })
        .collect()
}

impl Profile {
    fn new(grid: ProfileGrid, values: Vec<f64>, slopes: Vec<f64>) -> Self {
        Self {
            dx: Divisor::new(grid.dx_m),
            cells: hermite_cells(&values, &slopes, grid.dx_m),
            last_cell: (grid.n - 1) as f64,
            grid,
            values,
            slopes,
        }
    }

    /// A profile from samples and slopes on `grid` (lengths must equal N).
    pub fn from_samples(grid: ProfileGrid, values: Vec<f64>, slopes: Vec<f64>) -> Result<Self> {
        if values.len() != grid.n || slopes.len() != grid.n {
            return Err(Error::invalid(
                "profile samples",
                values.len(),
                format!("need exactly N = {} values and slopes", grid.n),
            ));
        }
        Ok(Self::new(grid, values, slopes))
    }

    /// A zero (smooth) profile covering [x_start, x_start + length).
    pub fn smooth(x_start_m: f64, length_m: f64) -> Result<Self> {
        let grid = ProfileGrid::new(length_m, length_m / 4.0, x_start_m)?;
        Ok(Self::new(grid, vec![0.0; grid.n], vec![0.0; grid.n]))
    }

    /// The grid.
    pub fn grid(&self) -> &ProfileGrid {
        &self.grid
    }

    /// Sampled values r_j, m.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Sampled slopes r′_j.
    pub fn slopes(&self) -> &[f64] {
        &self.slopes
    }

    /// Domain [x_start, x_start + L) on which the profile may be evaluated, m.
    pub fn domain_m(&self) -> (f64, f64) {
        (
            self.grid.x_start_m,
            self.grid.x_start_m + self.grid.length_m(),
        )
    }

    /// r(x) and r′(x) by cubic Hermite interpolation of (r_j, r′_j) (spectra.md §5.6).
    ///
    /// Outside [x_start, x_start + L) this is an error: the sample is periodic, and wrapping
    /// around would repeat the guideway (spectra.md §5.2, test G12). Always inlined: a passage
    /// evaluates it for every point and step, and a call returns the pair through memory.
    #[inline(always)]
    pub fn value_and_slope(&self, x_m: f64) -> Result<(f64, f64)> {
        let (cell, t) = self.cell_at(x_m)?;
        Ok((cubic(cell, t), self.cubic_slope(cell, t)))
    }

    /// r(x) alone: the value of [`value_and_slope`](Self::value_and_slope), bit for bit.
    #[inline(always)]
    pub fn value(&self, x_m: f64) -> Result<f64> {
        let (cell, t) = self.cell_at(x_m)?;
        Ok(cubic(cell, t))
    }

    /// r at every station of `x_m` into `r_m` (equal lengths): [`value`](Self::value) point by
    /// point, bit for bit, in one pass compiled for the widest vector level; the first station
    /// off the profile is the error (and `r_m` is then left as it was).
    pub fn values_at(&self, x_m: &[f64], r_m: &mut [f64]) -> Result<()> {
        self.values_at_with(Simd::detect(), x_m, r_m)
    }

    /// [`values_at`](Self::values_at) with vector level `simd` (one this CPU offers).
    pub(crate) fn values_at_with(&self, simd: Simd, x_m: &[f64], r_m: &mut [f64]) -> Result<()> {
        self.check_stations(x_m)?;
        values_all(simd, self, x_m, r_m);
        Ok(())
    }

    /// r and r′ at every station of `x_m` into `r_m` and `r_slope`:
    /// [`value_and_slope`](Self::value_and_slope) point by point, bit for bit, as
    /// [`values_at`](Self::values_at) does it.
    pub fn values_and_slopes_at(
        &self,
        x_m: &[f64],
        r_m: &mut [f64],
        r_slope: &mut [f64],
    ) -> Result<()> {
        self.values_and_slopes_at_with(Simd::detect(), x_m, r_m, r_slope)
    }

    /// [`values_and_slopes_at`](Self::values_and_slopes_at) with vector level `simd`.
    pub(crate) fn values_and_slopes_at_with(
        &self,
        simd: Simd,
        x_m: &[f64],
        r_m: &mut [f64],
        r_slope: &mut [f64],
    ) -> Result<()> {
        self.check_stations(x_m)?;
        values_and_slopes_all(simd, self, x_m, r_m, r_slope);
        Ok(())
    }

    /// The error of the first station of `x_m` outside the domain, if any.
    #[inline(always)]
    fn check_stations(&self, x_m: &[f64]) -> Result<()> {
        let (x0, x1) = self.domain_m();
        match x_m.iter().find(|&&x| !(x >= x0 && x < x1)) {
            Some(&x) => Err(self.off_profile(x)),
            None => Ok(()),
        }
    }

    /// The cell containing `x_m` and t = (x − x_j)/Δx ∈ [0, 1); an error outside the domain.
    #[inline(always)]
    fn cell_at(&self, x_m: f64) -> Result<([f64; 4], f64)> {
        self.check_stations(std::slice::from_ref(&x_m))?;
        Ok(self.cell_in_domain(x_m))
    }

    /// [`cell_at`](Self::cell_at) for a station inside the domain.
    #[inline(always)]
    fn cell_in_domain(&self, x_m: f64) -> ([f64; 4], f64) {
        let u = (x_m - self.grid.x_start_m) / self.dx;
        // u ≥ 0 here, so trunc is ⌊u⌋ (one instruction from SSE4.1 on, and it vectorises);
        // `abs` makes the −0 of u = −0 the +0 of an integer index
        let j = u.trunc().min(self.last_cell).abs();
        (self.cells[small_index(j)], u - j)
    }

    /// r′ = (dr/dt)/Δx of a cell at t.
    #[inline(always)]
    fn cubic_slope(&self, [_, a1, a2, a3]: [f64; 4], t: f64) -> f64 {
        ((3.0 * a3 * t + 2.0 * a2) * t + a1) / self.dx
    }

    /// The error for a station outside the domain (kept out of line: the hot path stays small).
    #[cold]
    #[inline(never)]
    fn off_profile(&self, x_m: f64) -> Error {
        let (x0, x1) = self.domain_m();
        Error::invalid(
            "profile station x_m",
            x_m,
            format!(
                "the irregularity profile covers [{x0}, {x1}) m; lengthen the profile (no wrap-around)"
            ),
        )
    }

    /// Multiplies the first `taper_length_m` by a raised-cosine ramp from 0 to 1 (spectra.md §5.6),
    /// so that a vehicle starts on a smooth surface; slopes follow the product rule.
    pub fn apply_lead_in_taper(&mut self, taper_length_m: f64) -> Result<()> {
        if !(taper_length_m.is_finite()
            && taper_length_m >= 0.0
            && taper_length_m < self.grid.length_m())
        {
            return Err(Error::invalid(
                "taper_length_m",
                taper_length_m,
                "must be ≥ 0 and shorter than the profile",
            ));
        }
        if taper_length_m == 0.0 {
            return Ok(());
        }
        for j in 0..self.grid.n {
            let xi = j as f64 * self.grid.dx_m;
            if xi >= taper_length_m {
                break;
            }
            let c = PI * xi / taper_length_m;
            let ramp = 0.5 * (1.0 - c.cos());
            let dramp = 0.5 * PI / taper_length_m * c.sin();
            self.slopes[j] = ramp * self.slopes[j] + dramp * self.values[j];
            self.values[j] *= ramp;
        }
        self.cells = hermite_cells(&self.values, &self.slopes, self.grid.dx_m);
        Ok(())
    }
}

#[cfg(test)]
mod tests;
