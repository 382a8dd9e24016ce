//! Guideway parameters (model-vfife.md §2.2–2.3, §2.8) and their validation.

use crate::error::{Error, Result};

/// Particle rotational inertia rule (model-vfife.md §2.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RotaryInertia {
    /// Default: each half element contributes (m l_e/2)(l_e²/12) (rod about its centre), so an
    /// interior particle has J = m l_e³/12 and a span-end particle m l_e³/24.
    LumpedRod,
    /// Section rotary inertia J = M_p r², r² = I/A = EI/EA (Rayleigh-beam effect).
    Section,
}

/// Properties and discretisation of the multi-span guideway.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GuidewayParams {
    /// Number of independent simply supported spans N_s.
    pub spans: usize,
    /// Span length L [m].
    pub span_length_m: f64,
    /// Bending stiffness EI [N·m²].
    pub ei_n_m2: f64,
    /// Mass per length m [kg/m].
    pub mass_per_length_kg_m: f64,
    /// Axial stiffness EA [N].
    pub ea_n: f64,
    /// Damping ratio ξ of bare mode 1; a₀ = 2ξω₁ (mass-proportional only, §2.8).
    pub damping_ratio: f64,
    /// Element length l_e [m]; L/l_e must be an even integer.
    pub element_length_m: f64,
    /// Rotational inertia rule.
    pub rotary_inertia: RotaryInertia,
    /// Factor on the particle rotational inertia (raises Δt_crit, §2.9 saving (2)); default 1.
    /// It may move the first bending frequency f₁ by at most 0.1 %, which
    /// [`super::critical_time_step_s`] checks.
    pub rotary_inertia_scale: f64,
}

impl GuidewayParams {
    /// The paper-002 guideway (model-vfife.md §2.2) with element length `element_length_m`.
    pub fn paper002(element_length_m: f64) -> Self {
        Self {
            spans: 5,
            span_length_m: 24.0,
            ei_n_m2: 3.15e10,
            mass_per_length_kg_m: 4.6e3,
            ea_n: 6.348e10,
            damping_ratio: 0.035,
            element_length_m,
            rotary_inertia: RotaryInertia::LumpedRod,
            rotary_inertia_scale: 1.0,
        }
    }

    /// Elements per span N_e = L/l_e.
    pub fn elements_per_span(&self) -> usize {
        (self.span_length_m / self.element_length_m).round() as usize
    }

    /// Bare-span circular frequency ω_j = (jπ/L)²√(EI/m) [rad/s] (continuous beam).
    pub fn omega_bare_rad_s(&self, j: usize) -> f64 {
        let k = j as f64 * std::f64::consts::PI / self.span_length_m;
        k * k * (self.ei_n_m2 / self.mass_per_length_kg_m).sqrt()
    }

    /// Mass-proportional damping coefficient a₀ = 2ξω₁ [1/s] (§2.8).
    pub fn a0_per_s(&self) -> f64 {
        2.0 * self.damping_ratio * self.omega_bare_rad_s(1)
    }

    /// Checks every field; errors name the field (as `guideway.<field>`) and the allowed range.
    /// Upper bounds are far beyond any built guideway; they keep the matrices finite.
    pub fn validate(&self) -> Result<()> {
        let bounded = |name: &str, v: f64, unit: &str, max: f64| {
            crate::error::check_positive_at_most(format!("guideway.{name}"), v, max, unit)
        };
        if self.spans == 0 || self.spans > 1000 {
            return Err(Error::invalid(
                "guideway.spans",
                self.spans,
                "must be an integer in 1..=1000",
            ));
        }
        bounded("span_length_m", self.span_length_m, "m", 1e3)?;
        bounded("ei_n_m2", self.ei_n_m2, "N*m^2", 1e16)?;
        bounded(
            "mass_per_length_kg_m",
            self.mass_per_length_kg_m,
            "kg/m",
            1e6,
        )?;
        bounded("ea_n", self.ea_n, "N", 1e16)?;
        bounded("element_length_m", self.element_length_m, "m", 1e3)?;
        bounded("rotary_inertia_scale", self.rotary_inertia_scale, "", 1e3)?;
        if !(self.damping_ratio.is_finite() && (0.0..1.0).contains(&self.damping_ratio)) {
            return Err(Error::invalid(
                "guideway.damping_ratio",
                self.damping_ratio,
                "must be in [0, 1) (a fraction of critical damping)",
            ));
        }
        let ratio = self.span_length_m / self.element_length_m;
        let n = ratio.round();
        if (ratio - n).abs() > 1e-9 * ratio || n < 2.0 || n % 2.0 != 0.0 || n > 20_000.0 {
            return Err(Error::invalid(
                "guideway.element_length_m",
                self.element_length_m,
                format!(
                    "span_length_m / element_length_m = {} must be an even integer in 2..=20000 \
                     (a particle must sit at mid-span)",
                    crate::error::tidy_f64(ratio)
                ),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_values_of_a0_and_omega1() {
        let p = GuidewayParams::paper002(1.0);
        // Spec §2.8: ω₁ = 44.839 rad/s, a₀ = 3.1387 1/s (printed to 5 digits).
        assert!((p.omega_bare_rad_s(1) - 44.839).abs() < 5e-4);
        assert!((p.a0_per_s() - 3.1387).abs() < 5e-5);
        assert!(p.validate().is_ok());
    }

    #[test]
    fn odd_or_non_integer_element_counts_are_refused() {
        for le in [24.0 / 23.0, 0.7, 24.0, -1.0] {
            let e = GuidewayParams::paper002(le).validate().unwrap_err();
            assert_eq!(e.exit_code(), 2);
            assert!(e.to_string().contains("guideway.element_length_m"), "{e}");
        }
    }
}
