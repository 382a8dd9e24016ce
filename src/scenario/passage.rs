//! A passage set up from a scenario ([`PreparedPassage`]): the guideway, the vehicle, the passage
//! configuration and the random inputs of one realisation — its irregularity profile
//! (spectra.md §5.6) and its mass excitation (model-vfife.md §3.8), drawn in the order of
//! conventions.md §6. `maglev simulate`, `run`, `sweep`, `rare` and `pem` all start from it, so a
//! simulated passage reproduces realisation i of a run exactly.

use std::collections::BTreeMap;

use crate::coupled::{
    GuidewayIrregularity, PassageConfig, PassageResult, Smooth, run_passage, run_passage_recording,
};
use crate::error::{Error, Result};
use crate::excitation::{Amplitudes, NormalDraws, Profile, ProfileGrid, ProfileSynthesizer};
use crate::guideway::Guideway;
use crate::rng::realization_rng;
use crate::scenario::{IrregularityConfig, MassExcitationConfig, Scenario};
use crate::spectra::{Catalogue, WavelengthBand};
use crate::vehicle::mass_excitation::{
    band_limited_white_noise_from_normals, white_noise_normals_needed,
};
use crate::vehicle::{MaglevCar, SampledBodyForces, Vehicle};

/// The irregularity profile for a passage covering [x_min, x_max]: one realisation of the
/// scenario's spectrum, Δx = λ_min/8 (spectra.md §5.6), lead-in taper 2λ_max starting at x_min.
/// Random amplitudes take their standard normals from `draws`; random phases need its stream.
/// Returns the profile, spectrum id and status, Δx and the harmonic variances σ_k².
fn synthesize_profile(
    scenario: &Scenario,
    catalogue: &Catalogue,
    draws: &mut NormalDraws,
    x_min_m: f64,
    x_max_m: f64,
) -> Result<(Profile, String, String, f64, Vec<f64>)> {
    let (mut synth, id, status, dx) = profile_synthesizer(scenario, catalogue, x_min_m, x_max_m)?;
    let cfg = scenario
        .irregularity
        .as_ref()
        .expect("profile_synthesizer checked the [irregularity] section");
    let mut profile = match cfg.amplitudes.as_str() {
        "deterministic" => match draws.stream() {
            Some(rng) => synth.generate(rng),
            None => {
                return Err(Error::bad_file(
                    &scenario.path,
                    "irregularity.amplitudes",
                    "= \"deterministic\": random phases are not a function of standard \
                     normals; use amplitudes = \"random\" (the default)",
                ));
            }
        },
        _ => synth.generate_from_normals(&draws.take(synth.normals_needed())?)?,
    };
    profile.apply_lead_in_taper(cfg.taper_length_m())?;
    let weights = synth.weights().to_vec();
    Ok((profile, id, status, dx, weights))
}

/// The synthesiser of [`synthesize_profile`] (grid from x_min over x_max − x_min + 2Δx, Δx =
/// λ_min/8) with the spectrum's id and status and Δx; the pseudo-excitation method takes its
/// grid and cell weights.
pub(crate) fn profile_synthesizer(
    scenario: &Scenario,
    catalogue: &Catalogue,
    x_min_m: f64,
    x_max_m: f64,
) -> Result<(ProfileSynthesizer, String, String, f64)> {
    let cfg = scenario.irregularity.as_ref().ok_or_else(|| {
        Error::bad_file(
            &scenario.path,
            "irregularity",
            "--irregularity-seed needs an [irregularity] section (or pass --smooth)",
        )
    })?;
    let spectrum = catalogue.resolve(&cfg.spectrum, &BTreeMap::new())?;
    let band = WavelengthBand::new(cfg.lambda_min_m, cfg.lambda_max_m)?;
    let dx = cfg.lambda_min_m / 8.0;
    let grid = ProfileGrid::new(x_max_m - x_min_m + 2.0 * dx, dx, x_min_m)?;
    let amplitudes = if cfg.amplitudes == "deterministic" {
        Amplitudes::Deterministic
    } else {
        Amplitudes::Random
    };
    let synth =
        ProfileSynthesizer::new(&spectrum, &band, grid, amplitudes, cfg.allow_extrapolation)?;
    Ok((
        synth,
        spectrum.id().to_string(),
        spectrum.entry.status.as_str().to_string(),
        dx,
    ))
}

/// The scenario's car with band-limited white-noise body forces (model-vfife.md §3.8), drawn
/// after the irregularity coefficients in the order carriage, bogie 1…n (conventions.md §6).
fn mass_excited_car(
    scenario: &Scenario,
    me: &MassExcitationConfig,
    draws: Option<&mut NormalDraws>,
    duration_s: f64,
) -> Result<Box<dyn Vehicle>> {
    let Some(car) = scenario.maglev_car() else {
        return Err(Error::bad_file(
            &scenario.path,
            "mass_excitation",
            "mass excitation acts on the maglev_car only",
        ));
    };
    let Some(draws) = draws else {
        return Err(Error::bad_file(
            &scenario.path,
            "mass_excitation",
            "random body forces need a seed: pass --irregularity-seed S (it seeds both excitations)",
        ));
    };
    let mut series = Vec::with_capacity(1 + car.bogies);
    let mut grid_dt = 1.0 / (4.0 * me.band_max_hz);
    // A body without a level gets q_w = 0 (zero series); its draws still happen, so the
    // stream position of every later body does not depend on which levels are given.
    for q_w in std::iter::once(me.carriage_q_w_n2_s)
        .chain(std::iter::repeat_n(me.bogie_q_w_n2_s, car.bogies))
    {
        let u = draws.take(white_noise_normals_needed(me.band_max_hz, duration_s)?)?;
        let (dt, x) = band_limited_white_noise_from_normals(
            q_w.unwrap_or(0.0),
            me.band_max_hz,
            duration_s,
            &u,
        )?;
        grid_dt = dt;
        series.push(x);
    }
    let forces = SampledBodyForces::new(grid_dt, series)?;
    Ok(Box::new(
        MaglevCar::new(car.clone())?.with_body_forces(Box::new(forces)),
    ))
}

/// One passage set up from a scenario: the models, the passage configuration and the random
/// inputs of realisation `realization` of `seed` — its irregularity profile, then its mass
/// excitation, drawn in that order from `realization_rng(seed, realization)` (conventions.md §6).
/// Without a seed the guideway is smooth. `maglev simulate` and `maglev run` share it, so a
/// simulated passage reproduces realisation i of a run exactly.
pub struct PreparedPassage {
    guideway: Guideway,
    vehicle: Box<dyn Vehicle>,
    cfg: PassageConfig,
    /// The irregularity profile, if random.
    pub profile: Option<Profile>,
    /// Its sample spacing, m.
    pub profile_dx_m: Option<f64>,
    /// Its harmonic variances σ_k², m² (k = 0 … ⌊N/2⌋ of its grid), if random.
    pub harmonic_variances_m2: Option<Vec<f64>>,
    /// Its lead-in taper, m.
    pub taper_length_m: Option<f64>,
    /// Metadata describing the random inputs.
    pub metadata: Vec<(&'static str, String)>,
}

impl PreparedPassage {
    /// Sets up the passage at `speed_m_s`; `random` = (seed, realisation) or `None` for smooth.
    pub fn new(
        scenario: &Scenario,
        catalogue: &Catalogue,
        speed_m_s: f64,
        random: Option<(u64, u64)>,
    ) -> Result<Self> {
        let mut draws = match random {
            Some((seed, realization)) => Some(NormalDraws::Stream(Box::new(realization_rng(
                seed,
                realization,
            )?))),
            None => None,
        };
        Self::with_draws(scenario, catalogue, speed_m_s, draws.as_mut())
    }

    /// Sets up the passage at `speed_m_s` with its random inputs from `draws` (profile
    /// coefficients, then the body forces: conventions.md §6), or smooth without; the passage
    /// of realisation i is the one of the normals its stream gives (methods.md §3).
    pub fn with_draws(
        scenario: &Scenario,
        catalogue: &Catalogue,
        speed_m_s: f64,
        mut draws: Option<&mut NormalDraws>,
    ) -> Result<Self> {
        let guideway = scenario.build_guideway()?;
        let mut vehicle = scenario.build_vehicle()?;
        let mut cfg = scenario.passage_config(speed_m_s);
        let taper = scenario
            .irregularity
            .as_ref()
            .filter(|_| draws.is_some())
            .map(IrregularityConfig::taper_length_m);
        cfg.lead_in_m = taper.unwrap_or(0.0);
        let tl = cfg.timeline(vehicle.point_offsets_m(), guideway.length_m());
        let mut md_extra: Vec<(&'static str, String)> = Vec::new();
        let (profile, dx, weights) = match draws.as_deref_mut() {
            None => (None, None, None),
            Some(draws) => {
                let (p, id, status, dx, weights) =
                    synthesize_profile(scenario, catalogue, draws, tl.x_min_m, tl.x_max_m)?;
                md_extra.push(("spectrum_id", id));
                md_extra.push(("spectrum_status", status));
                (Some(p), Some(dx), Some(weights))
            }
        };
        if let Some(me) = &scenario.mass_excitation {
            vehicle = mass_excited_car(scenario, me, draws, tl.t_end_s + guideway.dt_s())?;
            md_extra.push((
                "mass_excitation_band_max_hz",
                format!("{:?}", me.band_max_hz),
            ));
            md_extra.push((
                "white_noise_convention",
                "R(tau)=2*pi*S0*delta(tau), S0 two-sided per rad/s".to_string(),
            ));
            md_extra.push((
                "white_noise_q_w_carriage",
                format!("{:?}", me.carriage_q_w_n2_s.unwrap_or(0.0)),
            ));
            md_extra.push((
                "white_noise_q_w_bogies",
                format!("{:?}", me.bogie_q_w_n2_s.unwrap_or(0.0)),
            ));
        }
        Ok(Self {
            guideway,
            vehicle,
            cfg,
            profile,
            profile_dx_m: dx,
            harmonic_variances_m2: weights,
            taper_length_m: taper,
            metadata: md_extra,
        })
    }

    /// Runs the passage.
    pub fn run(&mut self) -> Result<PassageResult> {
        let irr: &dyn GuidewayIrregularity = match &self.profile {
            Some(p) => p,
            None => &Smooth,
        };
        run_passage(&mut self.guideway, self.vehicle.as_mut(), irr, &self.cfg)
    }

    /// Runs the passage recording only `channels` ([`run_passage_recording`]: the same bits).
    pub fn run_recording(&mut self, channels: &[String]) -> Result<PassageResult> {
        let irr: &dyn GuidewayIrregularity = match &self.profile {
            Some(p) => p,
            None => &Smooth,
        };
        run_passage_recording(
            &mut self.guideway,
            self.vehicle.as_mut(),
            irr,
            &self.cfg,
            channels,
        )
    }
}
