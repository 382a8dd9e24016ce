//! From a scenario to the linear system, the lines and the smooth passage of `maglev pem`.

use crate::coupled::{PassageResult, Smooth, run_passage};
use crate::error::{Error, Result};
use crate::pem::critical::{car_critical, guideway_critical, sprung_mass_critical};
use crate::pem::{CriticalFrequency, Line, PemSystem, lines_for_count};
use crate::scenario::passage::profile_synthesizer;
use crate::scenario::{Scenario, VehicleConfig};
use crate::spectra::Catalogue;
use crate::vehicle::{MaglevCar, SprungMass};

/// The linear system of a scenario at one speed, with the synthesiser's cell weights.
pub struct PemSetup {
    /// The system every line runs.
    pub system: PemSystem,
    /// σ_k² of the synthesiser's cells (index k).
    pub weights: Vec<f64>,
    /// ΔΩ of the grid [rad/m].
    pub d_omega_rad_m: f64,
    /// Where the lines are refined.
    pub critical: Vec<CriticalFrequency>,
    /// Spectrum id.
    pub spectrum_id: String,
    /// Whether the vehicle was linearised (the maglev car) or is linear already.
    pub linearised: bool,
}

impl PemSetup {
    /// The set-up of `scenario` at `speed_m_s` (the passage of `maglev simulate
    /// --irregularity-seed`: same guideway, time step, lead-in, profile grid and taper).
    pub fn new(scenario: &Scenario, catalogue: &Catalogue, speed_m_s: f64) -> Result<Self> {
        let Some(irr) = &scenario.irregularity else {
            return Err(Error::bad_file(
                &scenario.path,
                "irregularity",
                "maglev pem needs an [irregularity] section (the random input)",
            ));
        };
        if scenario.mass_excitation.is_some() {
            return Err(Error::bad_file(
                &scenario.path,
                "mass_excitation",
                "maglev pem takes the irregularity as its only random input; remove \
                 [mass_excitation] (white-noise body forces are not pseudo-excited)",
            ));
        }
        let guideway = scenario.build_guideway()?;
        let gp = scenario.guideway.clone();
        let f_max_hz = speed_m_s / irr.lambda_min_m;
        let passage_hz = speed_m_s / (gp.spans as f64 * gp.span_length_m);
        let mut critical = guideway_critical(&gp, speed_m_s, f_max_hz);
        let (vehicle, linearised): (crate::pem::VehicleFactory, bool) = match &scenario.vehicle {
            VehicleConfig::MaglevCar(p) => {
                let p = (**p).clone();
                critical.extend(car_critical(&gp, &p, speed_m_s, f_max_hz)?);
                (
                    Box::new(move || Ok(Box::new(MaglevCar::linearised(p.clone())?))),
                    true,
                )
            }
            VehicleConfig::SprungMass(p) => {
                let p = *p;
                critical.push(sprung_mass_critical(&p, passage_hz));
                (Box::new(move || Ok(Box::new(SprungMass::new(p)?))), false)
            }
            VehicleConfig::MovingForce { .. } | VehicleConfig::MovingForceLayout { .. } => {
                return Err(Error::bad_file(
                    &scenario.path,
                    "vehicle.type",
                    "moving forces do not read the irregularity; maglev pem needs a maglev_car or \
                     a sprung_mass",
                ));
            }
        };
        let mut cfg = scenario.passage_config(speed_m_s);
        let taper_length_m = irr.taper_length_m();
        cfg.lead_in_m = taper_length_m;
        let offsets = scenario.build_vehicle()?.point_offsets_m().to_vec();
        let tl = cfg.timeline(&offsets, guideway.length_m());
        let (synth, spectrum_id, _, _) =
            profile_synthesizer(scenario, catalogue, tl.x_min_m, tl.x_max_m)?;
        Ok(Self {
            system: PemSystem {
                guideway,
                vehicle,
                cfg,
                grid: *synth.grid(),
                taper_length_m,
            },
            weights: synth.weights().to_vec(),
            d_omega_rad_m: synth.grid().d_omega_rad_m(),
            critical,
            spectrum_id,
            linearised,
        })
    }

    /// At most `target` lines (all cells when `target` ≥ their number), with their spacing q.
    pub fn lines(&self, target: usize) -> Result<(f64, Vec<Line>)> {
        lines_for_count(
            &self.weights,
            self.d_omega_rad_m,
            self.system.cfg.speed_m_s,
            &self.critical,
            target,
        )
    }

    /// Cells with weight (the lines of an exact PEM).
    pub fn cells(&self) -> usize {
        self.weights.iter().filter(|w| **w > 0.0).count()
    }

    /// The smooth passage of the scenario's own (nonlinear) vehicle on the same grid: the mean
    /// μ(t) of the response.
    pub fn smooth_passage(&self, scenario: &Scenario) -> Result<PassageResult> {
        let mut g = self.system.guideway.clone();
        let mut v = scenario.build_vehicle()?;
        run_passage(&mut g, v.as_mut(), &Smooth, &self.system.cfg)
    }
}
