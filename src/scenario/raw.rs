//! The TOML shape of a scenario (documented in [`super::docs::KEYS`]) and its conversion to SI.

use std::path::Path;

use serde::Deserialize;

use super::{IrregularityConfig, MassExcitationConfig, Scenario, SimulationConfig, VehicleConfig};
use crate::error::{Error, Result};
use crate::excitation::white_noise::WhiteNoiseLevel;
use crate::guideway::{GuidewayParams, RotaryInertia};
use crate::units::{km_h_to_m_s, mm_to_m, unit};
use crate::vehicle::{MaglevCarParams, MagnetParams, SprungMassParams};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawScenario {
    name: String,
    #[serde(default)]
    description: String,
    gravity_m_s2: Option<f64>,
    guideway: RawGuideway,
    vehicle: RawVehicle,
    simulation: RawSimulation,
    irregularity: Option<RawIrregularity>,
    mass_excitation: Option<RawMassExcitation>,
    analysis: Option<super::analysis::RawAnalysis>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGuideway {
    spans: usize,
    span_length_m: f64,
    ei_n_m2: f64,
    mass_per_length_kg_m: f64,
    ea_n: f64,
    damping_ratio: f64,
    element_length_m: f64,
    rotary_inertia: Option<RotaryInertia>,
    rotary_inertia_scale: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
enum RawVehicle {
    MaglevCar(Box<RawCar>),
    MovingForce(RawForce),
    SprungMass(RawSprung),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCar {
    carriage_mass_kg: Option<f64>,
    carriage_pitch_inertia_kg_m2: Option<f64>,
    bogie_mass_kg: Option<f64>,
    bogie_pitch_inertia_kg_m2: Option<f64>,
    bogies: Option<usize>,
    bogie_spacing_m: Option<f64>,
    air_spring_offset_m: Option<f64>,
    air_spring_stiffness_n_m: Option<f64>,
    air_spring_damping_n_s_m: Option<f64>,
    magnet_lever_arm_m: Option<f64>,
    equilibrium_current_a: Option<f64>,
    kp_a_m: Option<f64>,
    kd_a_s_m: Option<f64>,
    nominal_gap_mm: Option<f64>,
    ke_n_m2_a2: Option<f64>,
    max_current_a: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawForce {
    force_n: Option<f64>,
    count: Option<usize>,
    spacing_m: Option<f64>,
    offsets_m: Option<Vec<f64>>,
    forces_n: Option<Vec<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSprung {
    mass_kg: f64,
    stiffness_n_m: f64,
    damping_n_s_m: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSimulation {
    speeds_km_h: Vec<f64>,
    time_step_s: Option<f64>,
    time_step_safety_factor: Option<f64>,
    output_interval_s: Option<f64>,
    free_vibration_s: Option<f64>,
    start_clearance_m: Option<f64>,
    rigid_ground_multirate: Option<bool>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawIrregularity {
    spectrum: String,
    lambda_min_m: f64,
    lambda_max_m: f64,
    allow_extrapolation: Option<bool>,
    amplitudes: Option<String>,
    placeholder_for: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMassExcitation {
    band_max_hz: Option<f64>,
    carriage: Option<WhiteNoiseLevel>,
    bogies: Option<WhiteNoiseLevel>,
}

/// `v` if 0 ≤ v ≤ `max` (a bound far beyond any real use, which keeps the step counts finite).
fn non_negative(key: &str, v: f64, max: f64, unit: &str) -> Result<f64> {
    if v.is_finite() && v >= 0.0 && v <= max {
        Ok(v)
    } else {
        Err(Error::invalid(
            key,
            v,
            format!("must be a number in [0, {max:e}] {unit}"),
        ))
    }
}

impl RawScenario {
    pub(super) fn into_scenario(self, path: &Path) -> Result<Scenario> {
        let g = self.gravity_m_s2.unwrap_or(9.81);
        if !(g.is_finite() && g > 0.0 && g <= 100.0) {
            return Err(Error::invalid(
                "gravity_m_s2",
                g,
                "must be in (0, 100] m/s^2",
            ));
        }
        let rg = self.guideway;
        let guideway = GuidewayParams {
            spans: rg.spans,
            span_length_m: rg.span_length_m,
            ei_n_m2: rg.ei_n_m2,
            mass_per_length_kg_m: rg.mass_per_length_kg_m,
            ea_n: rg.ea_n,
            damping_ratio: rg.damping_ratio,
            element_length_m: rg.element_length_m,
            rotary_inertia: rg.rotary_inertia.unwrap_or(RotaryInertia::LumpedRod),
            rotary_inertia_scale: rg.rotary_inertia_scale.unwrap_or(1.0),
        };
        let vehicle = match self.vehicle {
            RawVehicle::MaglevCar(c) => VehicleConfig::MaglevCar(Box::new(c.into_params(g))),
            RawVehicle::MovingForce(f) => f.into_config()?,
            RawVehicle::SprungMass(s) => VehicleConfig::SprungMass(SprungMassParams {
                mass_kg: s.mass_kg,
                stiffness_n_m: s.stiffness_n_m,
                damping_n_s_m: s.damping_n_s_m.unwrap_or(0.0),
                gravity_m_s2: g,
            }),
        };
        let rs = self.simulation;
        if rs.speeds_km_h.is_empty()
            || rs
                .speeds_km_h
                .iter()
                .any(|v| crate::limits::check_speed_km_h("simulation.speeds_km_h", *v).is_err())
        {
            return Err(Error::invalid(
                "simulation.speeds_km_h",
                format!(
                    "[{}]",
                    rs.speeds_km_h
                        .iter()
                        .map(|v| crate::error::tidy_f64(*v))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
                format!(
                    "must be a non-empty list of speeds > 0 and at most {} km/h",
                    crate::limits::MAX_SPEED_KM_H
                ),
            ));
        }
        let simulation = SimulationConfig {
            speeds_m_s: rs.speeds_km_h.iter().map(|v| km_h_to_m_s(*v)).collect(),
            time_step_s: rs.time_step_s,
            time_step_safety_factor: rs.time_step_safety_factor.unwrap_or(0.8),
            output_interval_s: non_negative(
                "simulation.output_interval_s",
                rs.output_interval_s.unwrap_or(1e-3),
                1.0,
                "s",
            )?,
            free_vibration_s: non_negative(
                "simulation.free_vibration_s",
                rs.free_vibration_s.unwrap_or(1.0),
                1e4,
                "s",
            )?,
            start_clearance_m: non_negative(
                "simulation.start_clearance_m",
                rs.start_clearance_m.unwrap_or(0.05),
                1e4,
                "m",
            )?,
            rigid_ground_multirate: rs.rigid_ground_multirate.unwrap_or(true),
        };
        let irregularity = self.irregularity.map(|r| r.into_config()).transpose()?;
        let mass_excitation = match self.mass_excitation {
            None => None,
            Some(m) => {
                let band = m.band_max_hz.unwrap_or(50.0);
                if !(band.is_finite() && band > 0.0) {
                    return Err(Error::invalid(
                        "mass_excitation.band_max_hz",
                        band,
                        "must be > 0 Hz",
                    ));
                }
                Some(MassExcitationConfig {
                    band_max_hz: band,
                    carriage_q_w_n2_s: m
                        .carriage
                        .map(|l| {
                            l.intensity("mass_excitation.carriage", unit::N)
                                .map(|i| i.q_w())
                        })
                        .transpose()?,
                    bogie_q_w_n2_s: m
                        .bogies
                        .map(|l| {
                            l.intensity("mass_excitation.bogies", unit::N)
                                .map(|i| i.q_w())
                        })
                        .transpose()?,
                })
            }
        };
        Ok(Scenario {
            path: path.to_path_buf(),
            name: self.name,
            description: self.description,
            gravity_m_s2: g,
            guideway,
            vehicle,
            simulation,
            irregularity,
            mass_excitation,
            analysis: self
                .analysis
                .map(|a| a.into_config())
                .transpose()?
                .unwrap_or_default(),
        })
    }
}

impl RawIrregularity {
    fn into_config(self) -> Result<IrregularityConfig> {
        if !(self.lambda_min_m.is_finite() && self.lambda_min_m > 0.0) {
            return Err(Error::invalid(
                "irregularity.lambda_min_m",
                self.lambda_min_m,
                "must be > 0 m",
            ));
        }
        if !(self.lambda_max_m.is_finite() && self.lambda_max_m > self.lambda_min_m) {
            return Err(Error::invalid(
                "irregularity.lambda_max_m",
                self.lambda_max_m,
                format!("must exceed lambda_min_m = {} m", self.lambda_min_m),
            ));
        }
        let amplitudes = self.amplitudes.unwrap_or_else(|| "random".to_string());
        if amplitudes != "random" && amplitudes != "deterministic" {
            return Err(Error::invalid(
                "irregularity.amplitudes",
                &amplitudes,
                "must be \"random\" or \"deterministic\"",
            ));
        }
        Ok(IrregularityConfig {
            spectrum: self.spectrum,
            lambda_min_m: self.lambda_min_m,
            lambda_max_m: self.lambda_max_m,
            allow_extrapolation: self.allow_extrapolation.unwrap_or(false),
            amplitudes,
            placeholder_for: self.placeholder_for,
        })
    }
}

impl RawForce {
    /// A train (`force_n`, `count`, `spacing_m`) or a layout (`offsets_m` with `forces_n` or
    /// one `force_n`); the two forms do not mix.
    fn into_config(self) -> Result<VehicleConfig> {
        let Some(offsets_m) = self.offsets_m else {
            if self.forces_n.is_some() {
                return Err(Error::invalid(
                    "vehicle.forces_n",
                    "given without offsets_m",
                    "list the offsets_m of the forces too (front first)",
                ));
            }
            let force_n = self.force_n.ok_or_else(|| {
                Error::invalid(
                    "vehicle.force_n",
                    "missing",
                    "a moving_force needs force_n (with count, spacing_m), or offsets_m with \
                     forces_n or force_n",
                )
            })?;
            return Ok(VehicleConfig::MovingForce {
                force_n,
                count: self.count.unwrap_or(1),
                spacing_m: self.spacing_m.unwrap_or(0.0),
            });
        };
        if let Some((key, _)) = [
            ("count", self.count.is_some()),
            ("spacing_m", self.spacing_m.is_some()),
        ]
        .into_iter()
        .find(|k| k.1)
        {
            return Err(Error::invalid(
                format!("vehicle.{key}"),
                "given with offsets_m",
                "offsets_m places every force itself: leave count and spacing_m out",
            ));
        }
        let forces_n = match (self.forces_n, self.force_n) {
            (Some(f), None) => f,
            (None, Some(f)) => vec![f; offsets_m.len()],
            (Some(_), Some(_)) => {
                return Err(Error::invalid(
                    "vehicle.force_n",
                    "given with forces_n",
                    "give either one force_n for all offsets or forces_n, not both",
                ));
            }
            (None, None) => {
                return Err(Error::invalid(
                    "vehicle.forces_n",
                    "missing",
                    "offsets_m needs forces_n (one per offset) or one force_n",
                ));
            }
        };
        Ok(VehicleConfig::MovingForceLayout {
            offsets_m,
            forces_n,
        })
    }
}

impl RawCar {
    fn into_params(self, g: f64) -> MaglevCarParams {
        let d = MaglevCarParams::paper002();
        let mut p = MaglevCarParams {
            carriage_mass_kg: self.carriage_mass_kg.unwrap_or(d.carriage_mass_kg),
            carriage_pitch_inertia_kg_m2: self
                .carriage_pitch_inertia_kg_m2
                .unwrap_or(d.carriage_pitch_inertia_kg_m2),
            bogie_mass_kg: self.bogie_mass_kg.unwrap_or(d.bogie_mass_kg),
            bogie_pitch_inertia_kg_m2: self
                .bogie_pitch_inertia_kg_m2
                .unwrap_or(d.bogie_pitch_inertia_kg_m2),
            bogies: self.bogies.unwrap_or(d.bogies),
            bogie_spacing_m: self.bogie_spacing_m.unwrap_or(d.bogie_spacing_m),
            air_spring_offset_m: self.air_spring_offset_m.unwrap_or(d.air_spring_offset_m),
            air_spring_stiffness_n_m: self
                .air_spring_stiffness_n_m
                .unwrap_or(d.air_spring_stiffness_n_m),
            air_spring_damping_n_s_m: self
                .air_spring_damping_n_s_m
                .unwrap_or(d.air_spring_damping_n_s_m),
            magnet_lever_arm_m: self.magnet_lever_arm_m.unwrap_or(d.magnet_lever_arm_m),
            magnet: d.magnet,
            gravity_m_s2: g,
        };
        let f_s = p.static_magnet_force_n();
        let i0 = self
            .equilibrium_current_a
            .unwrap_or(d.magnet.equilibrium_current_a);
        let h0 = self.nominal_gap_mm.map_or(d.magnet.nominal_gap_m, mm_to_m);
        p.magnet = MagnetParams {
            equilibrium_current_a: i0,
            kp_a_m: self.kp_a_m.unwrap_or(d.magnet.kp_a_m),
            kd_a_s_m: self.kd_a_s_m.unwrap_or(d.magnet.kd_a_s_m),
            nominal_gap_m: h0,
            ke_n_m2_a2: self.ke_n_m2_a2.unwrap_or(f_s * h0 * h0 / (i0 * i0)),
            max_current_a: self.max_current_a,
        };
        p
    }
}
