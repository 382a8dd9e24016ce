//! Scenario files (TOML) for the coupled vehicle–guideway model.
//!
//! Every key is documented in [`docs::KEYS`] (meaning, unit, default). Unknown keys are errors
//! (`deny_unknown_fields`); physical keys carry their unit in the name; `*_km_h` and `*_mm` are
//! converted to SI once, here (conventions.md §1.2). Errors are [`Error::BadFile`] naming the
//! file, the dotted key and the allowed range (exit code 2).

mod analysis;
pub mod curved_keys;
pub mod docs;
pub mod kind;
pub mod passage;
mod raw;
pub(crate) mod toml_error;

use std::path::{Path, PathBuf};

pub use analysis::{AnalysisConfig, Barrier, DEFAULT_LEVELS_SIGMA, Limit};

use crate::coupled::{PassageConfig, choose_time_step_s, time_step_dividing_s};
use crate::error::{Error, Result};
use crate::guideway::{Guideway, GuidewayParams};
use crate::vehicle::{
    MaglevCar, MaglevCarParams, MovingForces, SprungMass, SprungMassParams, Vehicle,
};

/// The vehicle of a scenario.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum VehicleConfig {
    /// The paper-002 maglev car.
    MaglevCar(Box<MaglevCarParams>),
    /// A constant force or a train of equal forces.
    MovingForce {
        /// Downward magnitude P [N].
        force_n: f64,
        /// Number of forces.
        count: usize,
        /// Spacing [m].
        spacing_m: f64,
    },
    /// A 1-DOF sprung mass.
    SprungMass(SprungMassParams),
    /// Forces of any magnitudes at any offsets (a `moving_force` with `offsets_m`).
    #[serde(rename = "moving_force")]
    MovingForceLayout {
        /// Offsets from the reference point, front first [m].
        offsets_m: Vec<f64>,
        /// Downward magnitudes P_i [N].
        forces_n: Vec<f64>,
    },
}

/// Integration and recording settings.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SimulationConfig {
    /// Speeds of the study [m/s].
    pub speeds_m_s: Vec<f64>,
    /// Requested time step [s], if any.
    pub time_step_s: Option<f64>,
    /// Fraction of Δt_crit used otherwise.
    pub time_step_safety_factor: f64,
    /// Recording interval [s].
    pub output_interval_s: f64,
    /// Free vibration after the passage [s].
    pub free_vibration_s: f64,
    /// Front point before x = 0 at t = 0 [m].
    pub start_clearance_m: f64,
    /// Coarse vehicle steps while it is alone on rigid ground ([`PassageConfig`]).
    pub rigid_ground_multirate: bool,
}

/// Irregularity request (synthesised by the excitation module, spectra.md).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct IrregularityConfig {
    /// Catalogue id.
    pub spectrum: String,
    /// Band [m].
    pub lambda_min_m: f64,
    /// Band [m].
    pub lambda_max_m: f64,
    /// Band may leave the catalogue's valid band.
    pub allow_extrapolation: bool,
    /// `random` or `deterministic`.
    pub amplitudes: String,
    /// What a placeholder spectrum stands in for.
    pub placeholder_for: Option<String>,
}

impl IrregularityConfig {
    /// Length of the profile's lead-in taper, 2λ_max [m] (spectra.md): the profile rises from 0
    /// over it ahead of the guideway.
    pub fn taper_length_m(&self) -> f64 {
        2.0 * self.lambda_max_m
    }

    /// Start of the analysis window at `speed_m_s` [s]: 2λ_max/v, when the rearmost point has left
    /// the lead-in taper (analysis.md §1.1).
    pub fn window_start_s(&self, speed_m_s: f64) -> f64 {
        self.taper_length_m() / speed_m_s
    }
}

/// White-noise body forces (model-vfife.md §3.8); intensities as q_w = 2πS0 [N²·s].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MassExcitationConfig {
    /// Band limit f_max [Hz].
    pub band_max_hz: f64,
    /// Carriage intensity q_w [N²·s], if any.
    pub carriage_q_w_n2_s: Option<f64>,
    /// Intensity on each bogie q_w [N²·s], if any.
    pub bogie_q_w_n2_s: Option<f64>,
}

/// A loaded, validated scenario (SI inside).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Scenario {
    /// File it came from (not part of the resolved set-up).
    #[serde(skip)]
    pub path: PathBuf,
    /// Name.
    pub name: String,
    /// Description.
    pub description: String,
    /// Gravity [m/s²].
    pub gravity_m_s2: f64,
    /// Guideway.
    pub guideway: GuidewayParams,
    /// Vehicle.
    pub vehicle: VehicleConfig,
    /// Simulation settings.
    pub simulation: SimulationConfig,
    /// Irregularity, if the scenario has one.
    pub irregularity: Option<IrregularityConfig>,
    /// Mass excitation, if any.
    pub mass_excitation: Option<MassExcitationConfig>,
    /// What `maglev run` reduces (`[analysis]`, defaults if absent).
    pub analysis: AnalysisConfig,
}

/// Re-labels an [`Error::InvalidInput`] from validation as a [`Error::BadFile`] of `path`, the
/// time-step keys placed in their `[simulation]` section.
pub(crate) fn in_file(path: &Path, e: Error) -> Error {
    match e {
        Error::InvalidInput {
            what,
            value,
            allowed,
        } if what == "time_step_s" || what == "time_step_safety_factor" => Error::InvalidInput {
            what: format!("simulation.{what}"),
            value,
            allowed,
        }
        .in_file(path),
        other => other.in_file(path),
    }
}

impl Scenario {
    /// Reads and validates a scenario file.
    pub fn load(path: &Path) -> Result<Self> {
        let src = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::parse(path, &src)
    }

    /// Parses and validates scenario text `src` read from `path` (errors name `path`).
    pub fn parse(path: &Path, src: &str) -> Result<Self> {
        let raw: raw::RawScenario = kind::ScenarioKind::Guideway.parse_toml(path, src)?;
        let s = raw.into_scenario(path).map_err(|e| in_file(path, e))?;
        s.guideway.validate().map_err(|e| in_file(path, e))?;
        s.build_vehicle().map_err(|e| in_file(path, e))?;
        s.time_step_s()?;
        Ok(s)
    }

    /// Δt: the requested one (checked against the stability limit), or the largest step below
    /// safety factor × limit that divides `output_interval_s` exactly (so samples are recorded at
    /// exactly the interval asked for; see [`time_step_dividing_s`]).
    pub fn time_step_s(&self) -> Result<f64> {
        let dt = choose_time_step_s(
            &self.guideway,
            self.simulation.time_step_s,
            self.simulation.time_step_safety_factor,
        )
        .map_err(|e| in_file(&self.path, e))?;
        Ok(match self.simulation.time_step_s {
            Some(_) => dt,
            None => time_step_dividing_s(dt, self.simulation.output_interval_s),
        })
    }

    /// The guideway at rest with the scenario's time step.
    pub fn build_guideway(&self) -> Result<Guideway> {
        Guideway::new(self.guideway.clone(), self.time_step_s()?)
            .map_err(|e| in_file(&self.path, e))
    }

    /// The vehicle in its initial state.
    pub fn build_vehicle(&self) -> Result<Box<dyn Vehicle>> {
        Ok(match &self.vehicle {
            VehicleConfig::MaglevCar(p) => Box::new(MaglevCar::new((**p).clone())?),
            VehicleConfig::MovingForce {
                force_n,
                count,
                spacing_m,
            } => Box::new(MovingForces::new(*force_n, *count, *spacing_m)?),
            VehicleConfig::SprungMass(p) => Box::new(SprungMass::new(*p)?),
            VehicleConfig::MovingForceLayout {
                offsets_m,
                forces_n,
            } => Box::new(MovingForces::with_layout(
                offsets_m.clone(),
                forces_n.clone(),
            )?),
        })
    }

    /// Passage settings at `speed_m_s`.
    pub fn passage_config(&self, speed_m_s: f64) -> PassageConfig {
        PassageConfig {
            speed_m_s,
            start_clearance_m: self.simulation.start_clearance_m,
            lead_in_m: 0.0,
            free_vibration_s: self.simulation.free_vibration_s,
            output_interval_s: self.simulation.output_interval_s,
            rigid_ground_multirate: self.simulation.rigid_ground_multirate,
        }
    }

    /// The maglev-car parameters, if the vehicle is the car.
    pub fn maglev_car(&self) -> Option<&MaglevCarParams> {
        match &self.vehicle {
            VehicleConfig::MaglevCar(p) => Some(p),
            _ => None,
        }
    }

    /// Names and units of the channels a passage of this scenario records, guideway first.
    pub fn channels(&self) -> Result<Vec<crate::vehicle::ChannelSpec>> {
        let mut c = crate::coupled::GuidewayRecorder::new(self.guideway.spans).channels();
        c.extend(self.build_vehicle()?.channels());
        Ok(c)
    }
}

#[cfg(test)]
mod tests;
