//! The critical frequencies at which the lines are refined ([`super::lines`]): bare-span modes,
//! the vehicle's modes and the load-passing lines k·v/d, each with the half-width over which the
//! response changes with frequency.

use super::lines::CriticalFrequency;
use crate::coupled::frozen_car_modes;
use crate::error::Result;
use crate::guideway::GuidewayParams;
use crate::vehicle::{MaglevCarParams, SprungMassParams};

/// Bare-span modes j = 1…`modes` below `f_max_hz` (mass-proportional damping: every mode has
/// the half-width ζ_j f_j = a₀/4π, model-vfife.md §2.8), and the load-passing lines k·v/L of the
/// spans, k = 1…3, as wide as the inverse passage time v/(N_s L).
pub fn guideway_critical(
    gp: &GuidewayParams,
    speed_m_s: f64,
    f_max_hz: f64,
) -> Vec<CriticalFrequency> {
    let passage = speed_m_s / (gp.spans as f64 * gp.span_length_m);
    let modal = (gp.a0_per_s() / (4.0 * std::f64::consts::PI)).max(passage);
    let mut c: Vec<CriticalFrequency> = (1..=6)
        .map(|j| CriticalFrequency {
            frequency_hz: gp.omega_bare_rad_s(j) / std::f64::consts::TAU,
            half_width_hz: modal,
        })
        .collect();
    c.extend(load_passing(speed_m_s, gp.span_length_m, passage));
    c.retain(|c| c.frequency_hz <= f_max_hz);
    c
}

/// k·v/d for k = 1…3, half-width `half_width_hz`.
fn load_passing(
    speed_m_s: f64,
    d_m: f64,
    half_width_hz: f64,
) -> impl Iterator<Item = CriticalFrequency> {
    (1..=3).map(move |k| CriticalFrequency {
        frequency_hz: k as f64 * speed_m_s / d_m,
        half_width_hz,
    })
}

/// The car's oscillatory modes frozen at the middle of the middle span (model-vfife.md §5, the
/// beam modes of that span included; half-width ζf, at least the inverse passage time) and the
/// load-passing lines of the bogie pitch.
pub fn car_critical(
    gp: &GuidewayParams,
    car: &MaglevCarParams,
    speed_m_s: f64,
    f_max_hz: f64,
) -> Result<Vec<CriticalFrequency>> {
    let passage = speed_m_s / (gp.spans as f64 * gp.span_length_m);
    let centre = (gp.spans.div_ceil(2) as f64 - 0.5) * gp.span_length_m;
    let modes = frozen_car_modes(gp, car, centre, 8)?;
    let mut c: Vec<CriticalFrequency> = modes
        .modes
        .iter()
        .map(|m| CriticalFrequency {
            frequency_hz: m.frequency_hz,
            half_width_hz: (m.damping_ratio * m.frequency_hz).max(passage),
        })
        .collect();
    c.extend(load_passing(speed_m_s, car.bogie_spacing_m, passage));
    c.retain(|c| c.frequency_hz <= f_max_hz);
    Ok(c)
}

/// The sprung mass's mode √(k/m)/2π with half-width ζf (at least `min_half_width_hz`).
pub fn sprung_mass_critical(p: &SprungMassParams, min_half_width_hz: f64) -> CriticalFrequency {
    let omega = (p.stiffness_n_m / p.mass_kg).sqrt();
    let zeta = p.damping_n_s_m / (2.0 * (p.stiffness_n_m * p.mass_kg).sqrt());
    let f = omega / std::f64::consts::TAU;
    CriticalFrequency {
        frequency_hz: f,
        half_width_hz: (zeta * f).max(min_half_width_hz),
    }
}
