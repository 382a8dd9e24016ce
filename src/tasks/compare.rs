//! The model side of `maglev frequency FILE --compare SCENARIO` (seed 002's Table 3; analysis.md
//! §13, §16): the first vertical frequency of the scenario's guideway three ways, as `modal` rows.
//!
//! - `model_bare`: first bending eigenvalue of the discretised bare span (model-vfife.md §2.3);
//! - `model_loaded`: frozen-car loaded first frequency, car centred on the middle span (§5; maglev
//!   car only);
//! - `model_free_vibration`: free-decay fit (analysis.md §13.5) of the middle span's mid-span
//!   displacement after a smooth passage at the scenario's lowest speed, from t_exit, when the
//!   rearmost point passes the span's far support. The span is then bare, so the fit's undamped
//!   f_n is the bare eigenvalue; its damped f_d = f_n √(1 − ζ²) is in the notes.

use crate::analysis::modal::{DecaySettings, ModalRow, Source, fit_free_decay};
use crate::coupled::{Smooth, frozen_car_modes, run_passage};
use crate::error::{Error, Result};
use crate::guideway::{BareModeKind, SpanModel};
use crate::scenario::Scenario;
use crate::tasks::modes::{
    FROZEN_BEAM_MODES, bare_damping_ratio, default_car_position_m, middle_span,
};
use crate::units::m_s_to_km_h;

/// Periods of the bare first mode the record must hold after t_exit, so that the decay fit sees
/// ζ's effect (amplitude e^{−2πζ·10} = 0.11 at ζ = 0.035) and a 1/T_fit ≤ f₁/10 resolution.
pub const FREE_DECAY_CYCLES: f64 = 10.0;

/// The model rows and what they were computed with (for the file metadata).
#[derive(Debug, Clone, PartialEq)]
pub struct ModelComparison {
    /// `model_bare`, `model_loaded` (maglev car only), `model_free_vibration`.
    pub rows: Vec<ModalRow>,
    /// Metadata entries (`compare_*`).
    pub metadata: Vec<(&'static str, String)>,
}

/// The model rows of `scenario`, the free decay fitted with `decay`.
pub fn model_rows(scenario: &Scenario, decay: &DecaySettings) -> Result<ModelComparison> {
    let span = middle_span(&scenario.guideway);
    let bare = bare_row(scenario, span)?;
    let f_bare = bare.frequency_hz;
    let mut rows = vec![bare];
    match loaded_row(scenario)? {
        Some(loaded) => rows.push(loaded),
        None => rows[0].notes.push_str(
            "; no model_loaded row: the frozen system is defined for the maglev car only",
        ),
    }
    let (free, speed_m_s, tail_s) = free_vibration_row(scenario, span, f_bare, decay)?;
    rows.push(free);
    let metadata = vec![
        ("compare_scenario", scenario.path.display().to_string()),
        ("compare_scenario_name", scenario.name.clone()),
        ("compare_span", span.to_string()),
        ("compare_speed_m_s", format!("{speed_m_s:?}")),
        ("compare_free_vibration_s", format!("{tail_s:?}")),
    ];
    Ok(ModelComparison { rows, metadata })
}

/// First bending eigenvalue of the discretised bare span.
fn bare_row(scenario: &Scenario, span: usize) -> Result<ModalRow> {
    let gp = &scenario.guideway;
    let f = SpanModel::new(gp)
        .map_err(|e| e.in_file(&scenario.path))?
        .bare_modes()?
        .into_iter()
        .find(|m| m.kind == BareModeKind::Bending)
        .ok_or_else(|| Error::Numerical("the bare span has no bending mode".into()))?
        .frequency_hz;
    let mut row = ModalRow::model(Source::ModelBare, f, &scenario.name)?;
    row.damping_ratio = Some(bare_damping_ratio(gp, f));
    row.channels = format!("span{span}");
    row.notes = format!(
        "discretised span, l_e = {} m; closed form (pi/2L^2) sqrt(EI/m) = {:.6} Hz",
        gp.element_length_m,
        gp.omega_bare_rad_s(1) / (2.0 * std::f64::consts::PI)
    );
    Ok(row)
}

/// Frozen-car loaded first frequency at the default position, if the vehicle is the maglev car.
fn loaded_row(scenario: &Scenario) -> Result<Option<ModalRow>> {
    let Some(car) = scenario.maglev_car() else {
        return Ok(None);
    };
    let gp = &scenario.guideway;
    let position = default_car_position_m(gp);
    let frozen = frozen_car_modes(gp, car, position, FROZEN_BEAM_MODES)?;
    let mode = frozen
        .loaded_first()
        .ok_or_else(|| Error::Numerical("the frozen system has no oscillatory mode".into()))?;
    let mut row = ModalRow::model(Source::ModelLoaded, mode.frequency_hz, &scenario.name)?;
    row.damping_ratio = Some(mode.damping_ratio);
    row.channels = format!("span{} + car at {position} m", frozen.span);
    row.notes = format!(
        "car frozen, {FROZEN_BEAM_MODES} sine modes of the continuous span (model-vfife.md §5)"
    );
    Ok(Some(row))
}

/// The free-vibration tail so that the record after t_exit of span k holds
/// [`FREE_DECAY_CYCLES`] periods of f₁: t_end − t_exit = (N_s − k)L/v + T_free ≥ n/f₁ (the scenario's
/// T_free if longer).
fn free_vibration_tail_s(scenario: &Scenario, span: usize, speed_m_s: f64, f1_hz: f64) -> f64 {
    let gp = &scenario.guideway;
    let after_exit_s = (gp.spans - span) as f64 * gp.span_length_m / speed_m_s;
    scenario
        .simulation
        .free_vibration_s
        .max(FREE_DECAY_CYCLES / f1_hz - after_exit_s)
}

/// Smooth passage at the lowest speed, then the decay fit of `span{k}_mid_disp_m` from t_exit =
/// (kL − x₀ − s_rear)/v (analysis.md §13.5, t_settle = 0). Returns the row, v and the tail.
fn free_vibration_row(
    scenario: &Scenario,
    span: usize,
    f_bare_hz: f64,
    decay: &DecaySettings,
) -> Result<(ModalRow, f64, f64)> {
    let speed = scenario
        .simulation
        .speeds_m_s
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let mut cfg = scenario.passage_config(speed);
    cfg.free_vibration_s = free_vibration_tail_s(scenario, span, speed, f_bare_hz);
    let mut guideway = scenario.build_guideway()?;
    let mut vehicle = scenario.build_vehicle()?;
    let rear = vehicle
        .point_offsets_m()
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let result = run_passage(&mut guideway, vehicle.as_mut(), &Smooth, &cfg)?;
    let t_exit =
        (span as f64 * scenario.guideway.span_length_m - result.start_position_m - rear) / speed;
    let channel = format!("span{span}_mid_disp_m");
    let y = result
        .channel(&channel)
        .ok_or_else(|| Error::Numerical(format!("the passage recorded no {channel}")))?;
    let t = &result.t_s;
    let i0 = t.partition_point(|&ti| ti < t_exit);
    let Some(&[t0, t1]) = t.get(i0..i0 + 2) else {
        return Err(Error::bad_file(
            &scenario.path,
            "simulation.output_interval_s",
            format!(
                "= {} s records too few samples for a decay fit of the free vibration; it must be \
                 well below 1/(2 f1) = {:.4} s",
                cfg.output_interval_s,
                0.5 / f_bare_hz
            ),
        ));
    };
    let fit = fit_free_decay(&y[i0..], 1.0 / (t1 - t0), decay)?;
    let mut row = ModalRow::from_decay(&fit, &scenario.name, &channel, t[i0]);
    row.source = Source::ModelFreeVibration;
    row.notes = format!(
        "smooth passage at {:.1} km/h, span {span} free from t_exit = {t_exit:.4} s; {}",
        m_s_to_km_h(speed),
        row.notes
    );
    Ok((row, speed, cfg.free_vibration_s))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scenario(name: &str) -> Scenario {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios")
            .join(name);
        Scenario::load(&p).unwrap()
    }

    /// t_end − t_exit = (N_s − k)L/v + T_free ≥ 10/f₁: on the last span the tail itself becomes
    /// 10/f₁ (> the scenario's 1 s at 7 Hz); on the middle of three spans the 1.44 s crossing of
    /// span 3 at 60 km/h plus the scenario's 1 s already suffice.
    #[test]
    fn free_vibration_tail_holds_ten_periods_after_exit() {
        let v = 60.0 / 3.6;
        let close = |got: f64, want: f64| assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        let one = scenario("validation-sprung-mass-1span.toml");
        close(free_vibration_tail_s(&one, 1, v, 7.0), 10.0 / 7.0);
        let three = scenario("tongji-3span-coarse.toml");
        close(free_vibration_tail_s(&three, 2, v, 7.0), 1.0);
        close(free_vibration_tail_s(&three, 3, v, 7.0), 10.0 / 7.0);
        // at 1 Hz the middle span needs 10 s after exit: 10 − 1.44 s of tail
        close(free_vibration_tail_s(&three, 2, v, 1.0), 10.0 - 24.0 / v);
    }
}
