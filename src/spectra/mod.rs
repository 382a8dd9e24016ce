//! Irregularity spectra: the catalogue of `spectra/` and their evaluation (spectra.md).
//!
//! Every spectrum is exposed through one canonical function, [`Spectrum::s_omega`]: the
//! one-sided density per rad/m in SI (m²/(rad/m), or rad²/(rad/m) for a cross-level angle).
//! Per-cycle/m and time-domain forms derive from it (conventions.md §3.3–3.4):
//!
//! - S(n) = 2π · S(Ω = 2πn)
//! - at speed v: W(f) = S(n = f/v)/v per Hz and G(ω) = S(Ω = ω/v)/v per rad/s.

pub mod catalogue;
pub mod form;

use std::f64::consts::PI;

pub use catalogue::{Catalogue, CatalogueEntry, Status};
pub use form::{Form, Variable};

use crate::error::{Error, Result};
use crate::numerics::quadrature::adaptive_gauss_kronrod;

/// A wavelength band [λ_min, λ_max]; outside it a band-limited spectrum is zero (rule 1.3).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct WavelengthBand {
    /// Shortest wavelength, m.
    pub lambda_min_m: f64,
    /// Longest wavelength, m.
    pub lambda_max_m: f64,
}

impl WavelengthBand {
    /// A checked band: 0 < λ_min < λ_max < ∞.
    pub fn new(lambda_min_m: f64, lambda_max_m: f64) -> Result<Self> {
        if !(lambda_min_m.is_finite() && lambda_min_m > 0.0) {
            return Err(Error::invalid(
                "lambda_min_m",
                lambda_min_m,
                "must be a positive wavelength in m",
            ));
        }
        if !(lambda_max_m.is_finite() && lambda_max_m > lambda_min_m) {
            return Err(Error::invalid(
                "lambda_max_m",
                lambda_max_m,
                format!("must be finite and larger than lambda_min_m = {lambda_min_m}"),
            ));
        }
        Ok(Self {
            lambda_min_m,
            lambda_max_m,
        })
    }

    /// Lower band edge Ω_lo = 2π/λ_max, rad/m.
    pub fn omega_lo_rad_m(&self) -> f64 {
        2.0 * PI / self.lambda_max_m
    }

    /// Upper band edge Ω_hi = 2π/λ_min, rad/m.
    pub fn omega_hi_rad_m(&self) -> f64 {
        2.0 * PI / self.lambda_min_m
    }

    /// Lower band edge n_lo = 1/λ_max, cycle/m.
    pub fn n_lo_cyc_m(&self) -> f64 {
        1.0 / self.lambda_max_m
    }

    /// Upper band edge n_hi = 1/λ_min, cycle/m.
    pub fn n_hi_cyc_m(&self) -> f64 {
        1.0 / self.lambda_min_m
    }
}

/// An evaluable catalogue spectrum (all parameters known).
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum {
    /// The catalogue entry it came from.
    pub entry: CatalogueEntry,
    /// The closed form with printed-unit parameters.
    pub form: Form,
    /// Factor from the printed value to SI per printed variable (length² prefix: cm² → 1e-4 …).
    value_scale: f64,
}

impl Spectrum {
    /// Catalogue id.
    pub fn id(&self) -> &str {
        &self.entry.id
    }

    /// One-sided density per rad/m, SI: the canonical form (spectra.md §1 rule 1).
    ///
    /// Evaluates the printed formula in its printed variable (n = Ω/2π for a cycle/m formula) and
    /// converts only the result: × length-unit factor, ÷ 2π for a per-cycle/m density.
    pub fn s_omega(&self, omega_rad_m: f64) -> f64 {
        match self.entry.variable {
            Variable::RadPerM => self.value_scale * self.form.eval_printed(omega_rad_m),
            Variable::CyclePerM => {
                self.value_scale * self.form.eval_printed(omega_rad_m / (2.0 * PI)) / (2.0 * PI)
            }
        }
    }

    /// One-sided density per cycle/m, SI: S(n) = 2π S(Ω = 2πn).
    pub fn s_n(&self, n_cyc_m: f64) -> f64 {
        2.0 * PI * self.s_omega(2.0 * PI * n_cyc_m)
    }

    /// One-sided time-domain density per Hz seen at speed v: W(f) = S(n = f/v)/v.
    pub fn w_f(&self, frequency_hz: f64, speed_m_s: f64) -> f64 {
        self.s_n(frequency_hz / speed_m_s) / speed_m_s
    }

    /// One-sided time-domain density per rad/s seen at speed v: G(ω) = S(Ω = ω/v)/v.
    pub fn g_omega(&self, omega_rad_s: f64, speed_m_s: f64) -> f64 {
        self.s_omega(omega_rad_s / speed_m_s) / speed_m_s
    }

    /// Points in rad/m where S is not smooth (segment breaks of piecewise forms).
    pub fn breakpoints_rad_m(&self) -> Vec<f64> {
        let to_rad = match self.entry.variable {
            Variable::RadPerM => 1.0,
            Variable::CyclePerM => 2.0 * PI,
        };
        self.form
            .breakpoints_printed()
            .iter()
            .map(|b| b * to_rad)
            .collect()
    }

    /// ∫_a^b S(Ω) dΩ in SI, by adaptive Gauss–Kronrod in ln Ω, split at the breakpoints.
    pub fn integral_rad_m(&self, omega_a: f64, omega_b: f64) -> f64 {
        let mut edges = vec![omega_a];
        edges.extend(
            self.breakpoints_rad_m()
                .into_iter()
                .filter(|&b| b > omega_a && b < omega_b),
        );
        edges.push(omega_b);
        edges
            .windows(2)
            .map(|w| {
                adaptive_gauss_kronrod(
                    |u| {
                        let om = u.exp();
                        self.s_omega(om) * om
                    },
                    w[0].ln(),
                    w[1].ln(),
                    1e-13,
                )
            })
            .sum()
    }

    /// Band variance σ² = ∫_band S(Ω) dΩ (m², or rad² for an angle).
    pub fn band_variance(&self, band: &WavelengthBand) -> f64 {
        self.integral_rad_m(band.omega_lo_rad_m(), band.omega_hi_rad_m())
    }

    /// Checks a requested band against the entry's valid band (spectra.md §1 rules 3–4).
    ///
    /// The band must lie inside [lambda_min_m, lambda_max_m] of the entry, or with
    /// `allow_extrapolation` inside [lambda_min_m, extrapolation_lambda_max_m] where that is set
    /// (else any band). S must be finite and positive on 2 000 log-spaced points over the band.
    pub fn check_band(&self, band: &WavelengthBand, allow_extrapolation: bool) -> Result<()> {
        let e = &self.entry;
        let (lo, hi) = if allow_extrapolation {
            (0.0, e.extrapolation_lambda_max_m.unwrap_or(f64::INFINITY))
        } else {
            (e.lambda_min_m, e.lambda_max_m)
        };
        // Relative slack of 1e-12 so that a band typed as the catalogue's own edges is accepted.
        if band.lambda_min_m < lo * (1.0 - 1e-12) || band.lambda_max_m > hi * (1.0 + 1e-12) {
            let allowed = if allow_extrapolation {
                format!(
                    "with allow_extrapolation the band of '{}' may reach lambda_max_m = {hi} m",
                    e.id
                )
            } else {
                format!(
                    "the valid band of '{}' is {} m to {} m (set allow_extrapolation to go outside it)",
                    e.id, e.lambda_min_m, e.lambda_max_m
                )
            };
            return Err(Error::invalid(
                "wavelength band",
                format!("{} m to {} m", band.lambda_min_m, band.lambda_max_m),
                allowed,
            ));
        }
        let (a, b) = (band.omega_lo_rad_m().ln(), band.omega_hi_rad_m().ln());
        for i in 0..2000 {
            let om = (a + (b - a) * i as f64 / 1999.0).exp();
            let s = self.s_omega(om);
            if !(s.is_finite() && s > 0.0) {
                return Err(Error::invalid(
                    format!("spectrum '{}'", e.id),
                    format!("S = {s} at wavelength {} m", 2.0 * PI / om),
                    "the spectrum must be finite and positive over the requested band; shorten lambda_max_m",
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests;
