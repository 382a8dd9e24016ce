//! White noise of a given intensity (conventions.md §4).
//!
//! A zero-mean white noise with two-sided level S0 per rad/s has R(τ) = 2πS0 δ(τ); its intensity
//! is q_w = 2πS0. Paper 003's mass-excitation terms write R = 2D δ(τ), so q_w = 2D. Held constant
//! over steps of Δt (zero-order hold), the discrete samples are N(0, σ_w²) with
//! σ_w² = q_w/Δt = 2πS0/Δt (§4.2); their one-sided density is W0 = 2q_w per Hz up to fs/2.

use rand::{Rng, RngExt};
use rand_distr::StandardNormal;

use crate::error::{Error, Result};

/// Intensity of a white noise, stored as q_w (U²·s) only (conventions.md §4.3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WhiteNoiseIntensity {
    q_w: f64,
}

impl WhiteNoiseIntensity {
    fn checked(q_w: f64, what: &str, value: f64) -> Result<Self> {
        if q_w.is_finite() && q_w >= 0.0 {
            Ok(Self { q_w })
        } else {
            Err(Error::invalid(
                what,
                value,
                "a white-noise level must be finite and ≥ 0",
            ))
        }
    }

    /// From the intensity q_w itself: R(τ) = q_w δ(τ).
    pub fn from_q_w(q_w: f64) -> Result<Self> {
        Self::checked(q_w, "q_w", q_w)
    }

    /// From the two-sided level S0 per rad/s: q_w = 2πS0.
    pub fn from_s0_two_sided(s0: f64) -> Result<Self> {
        Self::checked(2.0 * std::f64::consts::PI * s0, "s0_two_sided", s0)
    }

    /// From paper 003's D form, R(τ) = 2D δ(τ): q_w = 2D.
    pub fn from_d_intensity(d: f64) -> Result<Self> {
        Self::checked(2.0 * d, "d_intensity", d)
    }

    /// From the one-sided level W0 per Hz: q_w = W0/2.
    pub fn from_one_sided_per_hz(w0: f64) -> Result<Self> {
        Self::checked(0.5 * w0, "one-sided level per Hz", w0)
    }

    /// q_w, U²·s.
    pub fn q_w(&self) -> f64 {
        self.q_w
    }

    /// Two-sided level per rad/s, S0 = q_w/(2π).
    pub fn s0_two_sided(&self) -> f64 {
        self.q_w / (2.0 * std::f64::consts::PI)
    }

    /// One-sided level per Hz, W0 = 2 q_w.
    pub fn one_sided_per_hz(&self) -> f64 {
        2.0 * self.q_w
    }

    /// Standard deviation of zero-order-hold samples at step Δt: σ_w = √(q_w/Δt).
    pub fn zoh_std(&self, dt_s: f64) -> f64 {
        (self.q_w / dt_s).sqrt()
    }

    /// Fills `out` with zero-order-hold samples w_k ~ N(0, q_w/Δt), in ascending time.
    pub fn fill_zoh<R: Rng + ?Sized>(&self, dt_s: f64, rng: &mut R, out: &mut [f64]) -> Result<()> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(Error::invalid(
                "dt_s",
                dt_s,
                "the time step must be positive",
            ));
        }
        let s = self.zoh_std(dt_s);
        for w in out.iter_mut() {
            let z: f64 = rng.sample(StandardNormal);
            *w = s * z;
        }
        Ok(())
    }
}

/// A white-noise level as scenario input: exactly one of `s0_two_sided` or `d_intensity`,
/// each a unit-tagged value (conventions.md §4.3).
#[derive(Debug, Clone, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct WhiteNoiseLevel {
    /// Two-sided level per rad/s, e.g. `{ value = 1e3, unit = "N^2/(rad/s)" }`.
    pub s0_two_sided: Option<UnitValue>,
    /// Paper 003's D form, R = 2D δ(τ), e.g. `{ value = 0.01, unit = "N^2*s" }`.
    pub d_intensity: Option<UnitValue>,
}

/// A number with an explicit unit tag.
#[derive(Debug, Clone, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct UnitValue {
    /// The number.
    pub value: f64,
    /// Its unit string (conventions.md §1.4).
    pub unit: String,
}

impl WhiteNoiseLevel {
    /// The intensity, checking that exactly one form is given and that its unit is
    /// `{signal_unit}^2/(rad/s)` (S0) or `{signal_unit}^2*s` (D). `key` names the table in messages.
    pub fn intensity(&self, key: &str, signal_unit: &str) -> Result<WhiteNoiseIntensity> {
        let u = if signal_unit.contains(['/', '*']) {
            format!("({signal_unit})")
        } else {
            signal_unit.to_string()
        };
        match (&self.s0_two_sided, &self.d_intensity) {
            (Some(s0), None) => {
                let want = format!("{u}^2/(rad/s)");
                if s0.unit != want {
                    return Err(Error::invalid(
                        format!("{key}.s0_two_sided.unit"),
                        &s0.unit,
                        format!("expected '{want}'"),
                    ));
                }
                WhiteNoiseIntensity::from_s0_two_sided(s0.value)
            }
            (None, Some(d)) => {
                let want = format!("{u}^2*s");
                if d.unit != want {
                    return Err(Error::invalid(
                        format!("{key}.d_intensity.unit"),
                        &d.unit,
                        format!("expected '{want}'"),
                    ));
                }
                WhiteNoiseIntensity::from_d_intensity(d.value)
            }
            _ => Err(Error::invalid(
                key,
                "both or neither of s0_two_sided and d_intensity",
                "give exactly one of them",
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn intensity_conversions() {
        let s0 = 3.0;
        let w = WhiteNoiseIntensity::from_s0_two_sided(s0).unwrap();
        assert_relative_eq!(
            w.q_w(),
            2.0 * std::f64::consts::PI * s0,
            max_relative = 1e-15
        );
        assert_relative_eq!(
            w.one_sided_per_hz(),
            4.0 * std::f64::consts::PI * s0,
            max_relative = 1e-15
        );
        let d = WhiteNoiseIntensity::from_d_intensity(s0 * std::f64::consts::PI).unwrap();
        assert_relative_eq!(d.s0_two_sided(), s0, max_relative = 1e-15);
        assert!(WhiteNoiseIntensity::from_q_w(-1.0).is_err());
    }

    /// Unit-variance-per-sample check: the sample variance of ZOH noise is q_w/Δt within 4 s.e.
    #[test]
    fn zoh_sample_variance() {
        let w = WhiteNoiseIntensity::from_q_w(0.5).unwrap();
        let dt = 1e-3;
        let mut rng = crate::rng::realization_rng(11, 0).unwrap();
        let mut x = vec![0.0; 200_000];
        w.fill_zoh(dt, &mut rng, &mut x).unwrap();
        let var = x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64;
        let target = 0.5 / dt;
        let se = target * (2.0 / x.len() as f64).sqrt();
        assert!((var - target).abs() < 4.0 * se, "{var} vs {target} ± {se}");
    }

    #[test]
    fn scenario_level_needs_exactly_one_form_with_its_unit() {
        let lvl = |s0: Option<(&str, f64)>, d: Option<(&str, f64)>| WhiteNoiseLevel {
            s0_two_sided: s0.map(|(u, v)| UnitValue {
                value: v,
                unit: u.into(),
            }),
            d_intensity: d.map(|(u, v)| UnitValue {
                value: v,
                unit: u.into(),
            }),
        };
        assert!(
            lvl(Some(("N^2/(rad/s)", 1.0)), None)
                .intensity("noise", "N")
                .is_ok()
        );
        assert!(
            lvl(None, Some(("(m/s^2)^2*s", 1.0)))
                .intensity("noise", "m/s^2")
                .is_ok()
        );
        let e = lvl(Some(("N^2/Hz", 1.0)), None)
            .intensity("noise", "N")
            .unwrap_err()
            .to_string();
        assert!(e.contains("N^2/(rad/s)"), "{e}");
        assert!(
            lvl(Some(("N^2/(rad/s)", 1.0)), Some(("N^2*s", 1.0)))
                .intensity("noise", "N")
                .is_err()
        );
        assert!(lvl(None, None).intensity("noise", "N").is_err());
    }
}
