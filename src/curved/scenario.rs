//! TOML scenarios of the curved-track model. Boundary units (`*_km_h`, `*_mm`, `*_deg`) are
//! converted once here (conventions.md §1.2); unknown keys are rejected.
//!
//! Every key, its unit and default is documented in
//! [`crate::scenario::curved_keys::CURVED_KEYS`] (printed by `maglev scenario keys curved-track`).

use std::path::{Path, PathBuf};

use crate::scenario::kind::ScenarioKind;

use serde::{Deserialize, Serialize};

use super::critical::SpeedGrid;
use super::params::{
    AeroCoefficients, Axis, CurvedModel, Electromagnet, Gains, LateralMagnets, Mode, Track,
    VehicleParams,
};
use super::stochastic::{AxisNoise, Scheme};
use crate::error::{Error, Result};
use crate::scenario::{Barrier, DEFAULT_LEVELS_SIGMA, Limit};
use crate::units::{deg_to_rad, km_h_to_m_s, mm_to_m};

/// The parameters a scenario may sweep, as their scenario keys.
pub const SWEEP_PARAMETERS: &[&str] = &[
    "c_y",
    "c_z",
    "bank_deg",
    "slope_deg",
    "kp_v_m",
    "horizontal_radius_m",
    "vertical_radius_m",
];

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    name: String,
    mode: Mode,
    #[serde(default)]
    vehicle: RawVehicle,
    #[serde(default)]
    magnet: RawMagnet,
    control: RawControl,
    #[serde(default)]
    lateral: RawLateral,
    #[serde(default)]
    track: RawTrack,
    #[serde(default)]
    aero: RawAero,
    #[serde(default)]
    scan: RawScan,
    sweep: Option<RawSweep>,
    #[serde(default)]
    noise: RawNoise,
    #[serde(default)]
    simulation: RawSimulation,
    #[serde(default)]
    analysis: RawCurvedAnalysis,
}

/// The `[analysis]` section of a curved scenario (exceedance levels of `curve-response`).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCurvedAnalysis {
    levels_sigma: Option<Vec<f64>>,
    confidence_level: Option<f64>,
    limits: Option<Vec<Limit>>,
}

/// The exceedance channels of `curve-response`: the gap deviation of each axis.
pub fn gap_channel(axis: Axis) -> String {
    format!("{}.gap_dev_m", axis.name())
}

/// Levels of the exceedance table of `curve-response` (analysis.md §11), resolved.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CurvedAnalysis {
    /// σ-levels k: |x| > kσ of the stationary (zero-mean) gap deviation.
    pub levels_sigma: Vec<f64>,
    /// Confidence level of the Wilson, Clopper–Pearson and GEV intervals.
    pub confidence_level: f64,
    /// Gap limits (absolute levels, m) of the channels [`gap_channel`].
    pub limits: Vec<Limit>,
}

impl RawCurvedAnalysis {
    fn resolve(self, path: &Path, nominal_gap_m: f64) -> Result<CurvedAnalysis> {
        let levels = self
            .levels_sigma
            .unwrap_or_else(|| DEFAULT_LEVELS_SIGMA.to_vec());
        if levels.is_empty()
            || levels
                .iter()
                .any(|k| !(k.is_finite() && *k > 0.0 && *k <= 8.0))
            || levels.windows(2).any(|w| w[0] >= w[1])
        {
            return Err(Error::bad_file(
                path,
                "analysis.levels_sigma",
                format!("{levels:?} is not allowed: strictly ascending multiples of σ in (0, 8]"),
            ));
        }
        let confidence_level = self.confidence_level.unwrap_or(0.95);
        if !(confidence_level > 0.0 && confidence_level < 1.0) {
            return Err(Error::bad_file(
                path,
                "analysis.confidence_level",
                format!("{confidence_level} is not allowed: must be in (0, 1)"),
            ));
        }
        let channels = Axis::BOTH.map(gap_channel);
        let limits = self.limits.unwrap_or_else(|| {
            channels
                .iter()
                .map(|c| Limit {
                    channel: c.clone(),
                    barrier: Barrier::Abs,
                    threshold: nominal_gap_m,
                })
                .collect()
        });
        for (i, l) in limits.iter().enumerate() {
            if !channels.contains(&l.channel) {
                return Err(Error::bad_file(
                    path,
                    format!("analysis.limits[{i}].channel"),
                    format!(
                        "'{}' is not allowed: one of {}",
                        l.channel,
                        channels.join(", ")
                    ),
                ));
            }
            if !l.threshold.is_finite() || (l.barrier == Barrier::Abs && l.threshold <= 0.0) {
                return Err(Error::bad_file(
                    path,
                    format!("analysis.limits[{i}].threshold"),
                    format!(
                        "{} is not allowed: a finite gap deviation in m; > 0 for barrier = \"abs\"",
                        l.threshold
                    ),
                ));
            }
        }
        Ok(CurvedAnalysis {
            levels_sigma: levels,
            confidence_level,
            limits,
        })
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct RawVehicle {
    mass_kg: f64,
    air_density_kg_m3: f64,
    aero_area_m2: f64,
    wind_speed_m_s: f64,
    gravity_m_s2: f64,
}

impl Default for RawVehicle {
    fn default() -> Self {
        let v = VehicleParams::paper_table1();
        RawVehicle {
            mass_kg: v.mass_kg,
            air_density_kg_m3: v.air_density_kg_m3,
            aero_area_m2: v.aero_area_m2,
            wind_speed_m_s: v.wind_speed_m_s,
            gravity_m_s2: v.gravity_m_s2,
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct RawMagnet {
    turns: f64,
    resistance_ohm: f64,
    pole_area_m2: f64,
    nominal_gap_mm: Option<f64>,
}

impl Default for RawMagnet {
    fn default() -> Self {
        let m = Electromagnet::paper_table1();
        RawMagnet {
            turns: m.turns,
            resistance_ohm: m.resistance_ohm,
            pole_area_m2: m.pole_area_m2,
            nominal_gap_mm: None,
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawControl {
    lateral: RawGains,
    vertical: RawGains,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGains {
    kp_v_m: f64,
    #[serde(default = "default_kd")]
    kd_v_s_m: f64,
}

fn default_kd() -> f64 {
    500.0
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLateral {
    #[serde(default)]
    magnets: LateralKind,
    bias_force_n: Option<f64>,
}

#[derive(Debug, Default, Deserialize, PartialEq)]
#[serde(rename_all = "snake_case")]
enum LateralKind {
    #[default]
    Single,
    OpposedPair,
}

#[derive(Debug, Default, Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
struct RawTrack {
    horizontal_radius_m: Option<f64>,
    vertical_radius_m: Option<f64>,
    #[serde(default)]
    bank_deg: f64,
    #[serde(default)]
    slope_deg: f64,
}

#[derive(Debug, Default, Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
struct RawAero {
    #[serde(default)]
    c_y: f64,
    #[serde(default)]
    c_z: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct RawScan {
    v_max_km_h: f64,
    dv_km_h: f64,
}

impl Default for RawScan {
    fn default() -> Self {
        RawScan {
            v_max_km_h: 1500.0,
            dv_km_h: 1.0,
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSweep {
    parameter: String,
    values: Vec<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawNoise {
    lateral: Option<RawAxisNoise>,
    vertical: Option<RawAxisNoise>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAxisNoise {
    additive: Option<RawLevel>,
    parametric: Option<RawLevel>,
    #[serde(default)]
    parametric_absolute_gap: bool,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLevel {
    s0_two_sided: Option<TaggedValue>,
    d_intensity: Option<TaggedValue>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TaggedValue {
    value: f64,
    unit: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct RawSimulation {
    dt_s: f64,
    record_s: f64,
    paths: u64,
    seed: u64,
    scheme: SchemeChoice,
}

impl Default for RawSimulation {
    fn default() -> Self {
        RawSimulation {
            dt_s: 1e-3,
            record_s: 10.0,
            paths: 1000,
            seed: 0,
            scheme: SchemeChoice::Auto,
        }
    }
}

/// Time-stepping choice of a scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SchemeChoice {
    /// Van Loan when the axis has no parametric noise, else Euler–Maruyama.
    Auto,
    /// Always Van Loan (an error with parametric noise).
    VanLoan,
    /// Always Euler–Maruyama.
    EulerMaruyama,
}

impl SchemeChoice {
    /// The scheme for an axis with (or without) parametric noise.
    pub fn resolve(self, parametric: bool) -> Scheme {
        match self {
            SchemeChoice::Auto if parametric => Scheme::EulerMaruyama,
            SchemeChoice::Auto | SchemeChoice::VanLoan => Scheme::VanLoan,
            SchemeChoice::EulerMaruyama => Scheme::EulerMaruyama,
        }
    }
}

/// A parameter sweep: one scenario key over a list of values (in that key's unit).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sweep {
    /// The scenario key, one of [`SWEEP_PARAMETERS`].
    pub parameter: String,
    /// The values, as written in the scenario.
    pub values: Vec<f64>,
}

/// Monte Carlo settings (SI).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SimulationSettings {
    /// Time step \[s\].
    pub dt_s: f64,
    /// Recorded window after the burn-in \[s\].
    pub record_s: f64,
    /// Number of paths (not hashed).
    #[serde(skip)]
    pub paths: u64,
    /// Base seed (not hashed).
    #[serde(skip)]
    pub seed: u64,
    /// Scheme choice.
    pub scheme: SchemeChoice,
}

/// A fully resolved scenario (SI); its canonical JSON is the scenario hash input.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CurvedScenario {
    /// Scenario name.
    pub name: String,
    /// The model at the base values (before any sweep).
    pub model: CurvedModel,
    /// The speed grid of the critical-speed scan.
    pub grid: SpeedGrid,
    /// Optional sweep.
    pub sweep: Option<Sweep>,
    /// Noise of the lateral and vertical axes.
    pub noise_lateral: AxisNoise,
    /// Noise of the vertical axis.
    pub noise_vertical: AxisNoise,
    /// Monte Carlo settings.
    pub simulation: SimulationSettings,
    /// Exceedance levels of `curve-response`.
    pub analysis: CurvedAnalysis,
    /// Source file (not hashed).
    #[serde(skip)]
    pub path: PathBuf,
}

fn curvature(path: &Path, key: &str, radius: Option<f64>, allow_negative: bool) -> Result<f64> {
    match radius {
        None => Ok(0.0),
        Some(r) if r.is_finite() && (r > 0.0 || (allow_negative && r < 0.0)) => Ok(1.0 / r),
        Some(r) => Err(Error::bad_file(
            path,
            key,
            format!(
                "radius {r} m is not allowed: give a finite radius {} or omit the key for straight track",
                if allow_negative {
                    "!= 0 (> 0 crest, < 0 sag)"
                } else {
                    "> 0"
                }
            ),
        )),
    }
}

/// Sets swept parameter `parameter` (a scenario key) to `value` in `model`.
pub fn apply_sweep_value(
    path: &Path,
    model: &mut CurvedModel,
    parameter: &str,
    value: f64,
) -> Result<()> {
    let key = format!("sweep.values ({parameter})");
    match parameter {
        "c_y" => model.aero.c_y = value,
        "c_z" => model.aero.c_z = value,
        "bank_deg" => model.track.bank_rad = deg_to_rad(value),
        "slope_deg" => model.track.slope_rad = deg_to_rad(value),
        "kp_v_m" => {
            model.lateral_gains.kp_v_m = value;
            model.vertical_gains.kp_v_m = value;
        }
        "horizontal_radius_m" => {
            model.track.horizontal_curvature_1_m = curvature(path, &key, Some(value), false)?
        }
        "vertical_radius_m" => {
            model.track.vertical_curvature_1_m = curvature(path, &key, Some(value), true)?
        }
        other => {
            return Err(Error::bad_file(
                path,
                "sweep.parameter",
                format!(
                    "unknown sweep parameter '{other}'; allowed: {}",
                    SWEEP_PARAMETERS.join(", ")
                ),
            ));
        }
    }
    model
        .validate()
        .map_err(|e| Error::bad_file(path, key, e.to_string()))
}

/// q = 2πS0 or 2D of one noise, checking the unit tag (conventions.md §4.3).
fn intensity(path: &Path, key: &str, level: &Option<RawLevel>, unit: &str) -> Result<f64> {
    let Some(level) = level else { return Ok(0.0) };
    let (value, given, expected, factor) = match (&level.s0_two_sided, &level.d_intensity) {
        (Some(v), None) => (
            v.value,
            &v.unit,
            format!("{unit}^2/(rad/s)"),
            2.0 * std::f64::consts::PI,
        ),
        (None, Some(v)) => (v.value, &v.unit, format!("{unit}^2*s"), 2.0),
        _ => {
            return Err(Error::bad_file(
                path,
                key,
                "give exactly one of s0_two_sided or d_intensity",
            ));
        }
    };
    if *given != expected {
        return Err(Error::bad_file(
            path,
            format!("{key}.unit"),
            format!("unit '{given}' is not allowed here; expected '{expected}'"),
        ));
    }
    if !(value.is_finite() && value >= 0.0) {
        return Err(Error::bad_file(
            path,
            format!("{key}.value"),
            format!("{value} is not allowed: a noise level must be finite and >= 0"),
        ));
    }
    Ok(factor * value)
}

fn axis_noise(path: &Path, axis: Axis, raw: &Option<RawAxisNoise>) -> Result<AxisNoise> {
    let Some(raw) = raw else {
        return Ok(AxisNoise::default());
    };
    let base = format!("noise.{}", axis.name());
    Ok(AxisNoise {
        additive_n2_s: intensity(path, &format!("{base}.additive"), &raw.additive, "N")?,
        parametric_n2_s_m2: intensity(
            path,
            &format!("{base}.parametric"),
            &raw.parametric,
            "(N/m)",
        )?,
        parametric_absolute_gap: raw.parametric_absolute_gap,
    })
}

impl CurvedScenario {
    /// Reads and resolves a scenario file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::parse(path, &text)
    }

    /// Resolves scenario text (`path` is used in messages).
    pub fn parse(path: &Path, text: &str) -> Result<Self> {
        let raw: RawScenario = ScenarioKind::CurvedTrack.parse_toml(path, text)?;
        let lateral_magnets = match (raw.lateral.magnets, raw.lateral.bias_force_n) {
            (LateralKind::Single, None) => LateralMagnets::Single,
            (LateralKind::OpposedPair, Some(bias_force_n)) => {
                LateralMagnets::OpposedPair { bias_force_n }
            }
            (LateralKind::Single, Some(_)) => {
                return Err(Error::bad_file(
                    path,
                    "lateral.bias_force_n",
                    "only allowed with magnets = \"opposed_pair\"",
                ));
            }
            (LateralKind::OpposedPair, None) => {
                return Err(Error::bad_file(
                    path,
                    "lateral.bias_force_n",
                    "required with magnets = \"opposed_pair\" (a bias force > 0 in N)",
                ));
            }
        };
        let model = CurvedModel {
            magnet: Electromagnet {
                turns: raw.magnet.turns,
                resistance_ohm: raw.magnet.resistance_ohm,
                pole_area_m2: raw.magnet.pole_area_m2,
                nominal_gap_m: raw
                    .magnet
                    .nominal_gap_mm
                    .map_or(Electromagnet::paper_table1().nominal_gap_m, mm_to_m),
            },
            vehicle: VehicleParams {
                mass_kg: raw.vehicle.mass_kg,
                air_density_kg_m3: raw.vehicle.air_density_kg_m3,
                aero_area_m2: raw.vehicle.aero_area_m2,
                wind_speed_m_s: raw.vehicle.wind_speed_m_s,
                gravity_m_s2: raw.vehicle.gravity_m_s2,
            },
            track: Track {
                horizontal_curvature_1_m: curvature(
                    path,
                    "track.horizontal_radius_m",
                    raw.track.horizontal_radius_m,
                    false,
                )?,
                vertical_curvature_1_m: curvature(
                    path,
                    "track.vertical_radius_m",
                    raw.track.vertical_radius_m,
                    true,
                )?,
                bank_rad: deg_to_rad(raw.track.bank_deg),
                slope_rad: deg_to_rad(raw.track.slope_deg),
            },
            aero: AeroCoefficients {
                c_y: raw.aero.c_y,
                c_z: raw.aero.c_z,
            },
            lateral_gains: Gains {
                kp_v_m: raw.control.lateral.kp_v_m,
                kd_v_s_m: raw.control.lateral.kd_v_s_m,
            },
            vertical_gains: Gains {
                kp_v_m: raw.control.vertical.kp_v_m,
                kd_v_s_m: raw.control.vertical.kd_v_s_m,
            },
            lateral_magnets,
            mode: raw.mode,
        };
        model.validate().map_err(|e| match e {
            Error::InvalidInput {
                what,
                value,
                allowed,
            } => Error::bad_file(
                path,
                scenario_key(&what),
                format!("{value} (SI value) is not allowed: {allowed}"),
            ),
            other => other,
        })?;
        let grid = SpeedGrid::new(
            km_h_to_m_s(raw.scan.v_max_km_h),
            km_h_to_m_s(raw.scan.dv_km_h),
        )
        .map_err(|e| Error::bad_file(path, "scan", e.to_string()))?;
        let sweep = match raw.sweep {
            None => None,
            Some(s) => {
                if s.values.is_empty() {
                    return Err(Error::bad_file(
                        path,
                        "sweep.values",
                        "give at least one value",
                    ));
                }
                for &v in &s.values {
                    apply_sweep_value(path, &mut model.clone(), &s.parameter, v)?;
                }
                Some(Sweep {
                    parameter: s.parameter,
                    values: s.values,
                })
            }
        };
        let sim = raw.simulation;
        if !(sim.dt_s.is_finite() && sim.dt_s > 0.0) {
            return Err(Error::bad_file(
                path,
                "simulation.dt_s",
                format!("{} is not allowed: must be > 0", sim.dt_s),
            ));
        }
        if !(sim.record_s.is_finite() && sim.record_s >= sim.dt_s) {
            return Err(Error::bad_file(
                path,
                "simulation.record_s",
                format!("{} is not allowed: must be >= dt_s", sim.record_s),
            ));
        }
        if sim.paths < 2 {
            return Err(Error::bad_file(
                path,
                "simulation.paths",
                format!(
                    "= {}: at least 2 paths (a standard error needs two)",
                    sim.paths
                ),
            ));
        }
        let analysis = raw.analysis.resolve(path, model.magnet.nominal_gap_m)?;
        Ok(CurvedScenario {
            name: raw.name,
            model,
            grid,
            sweep,
            noise_lateral: axis_noise(path, Axis::Lateral, &raw.noise.lateral)?,
            noise_vertical: axis_noise(path, Axis::Vertical, &raw.noise.vertical)?,
            simulation: SimulationSettings {
                dt_s: sim.dt_s,
                record_s: sim.record_s,
                paths: sim.paths,
                seed: sim.seed,
                scheme: sim.scheme,
            },
            analysis,
            path: path.to_path_buf(),
        })
    }

    /// Noise of `axis`.
    pub fn noise(&self, axis: Axis) -> AxisNoise {
        match axis {
            Axis::Lateral => self.noise_lateral,
            Axis::Vertical => self.noise_vertical,
        }
    }

    /// The models of the run: one per sweep value (with the value), or the base model.
    pub fn models(&self) -> Result<Vec<(Option<f64>, CurvedModel)>> {
        match &self.sweep {
            None => Ok(vec![(None, self.model)]),
            Some(s) => s
                .values
                .iter()
                .map(|&v| {
                    let mut m = self.model;
                    apply_sweep_value(&self.path, &mut m, &s.parameter, v)?;
                    Ok((Some(v), m))
                })
                .collect(),
        }
    }
}

/// Scenario key of a [`CurvedModel::validate`] field name (SI field → boundary key).
fn scenario_key(field: &str) -> String {
    match field {
        "magnet.nominal_gap_m" => "magnet.nominal_gap_mm".into(),
        "track.bank_rad" => "track.bank_deg".into(),
        "track.slope_rad" => "track.slope_deg".into(),
        "track.horizontal_curvature_1_m" => "track.horizontal_radius_m".into(),
        "track.vertical_curvature_1_m" => "track.vertical_radius_m".into(),
        other => other.into(),
    }
}

/// A bundled curved scenario by file name (tests).
#[cfg(test)]
pub(crate) fn bundled(name: &str) -> CurvedScenario {
    CurvedScenario::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios")
            .join(name),
    )
    .unwrap()
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = r#"
name = "t"
mode = "quasi_static"
[control.lateral]
kp_v_m = 5000.0
[control.vertical]
kp_v_m = 18000.0
[scan]
v_max_km_h = 700.0
dv_km_h = 1.0
"#;

    fn parse(extra: &str) -> Result<CurvedScenario> {
        CurvedScenario::parse(Path::new("s.toml"), &format!("{BASE}{extra}"))
    }

    /// The user error: exit code 2, message naming the file and `key`.
    fn assert_user_error(extra: &str, key: &str) -> String {
        let err = parse(extra).unwrap_err();
        let msg = err.to_string();
        assert_eq!(err.exit_code(), 2, "{msg}");
        assert!(msg.contains("s.toml") && msg.contains(key), "{msg}");
        msg
    }

    #[test]
    fn defaults_are_paper_table1_and_units_convert_once() {
        let s = parse("[track]\nbank_deg = 5.0\nvertical_radius_m = -4000.0\n[magnet]\nnominal_gap_mm = 8.0\n")
            .unwrap();
        assert_eq!(s.model.vehicle, VehicleParams::paper_table1());
        assert!((s.model.track.bank_rad - 5f64.to_radians()).abs() < 1e-15);
        assert!((s.model.track.vertical_curvature_1_m + 1.0 / 4000.0).abs() < 1e-18);
        assert!((s.model.magnet.nominal_gap_m - 0.008).abs() < 1e-15);
        assert!((s.grid.dv_m_s() - 1.0 / 3.6).abs() < 1e-15);
        assert!((s.model.vertical_gains.kd_v_s_m - 500.0).abs() < 1e-12);
    }

    #[test]
    fn zero_mass_is_rejected() {
        assert_user_error("[vehicle]\nmass_kg = 0.0\n", "vehicle.mass_kg");
    }

    #[test]
    fn negative_gap_is_rejected() {
        assert_user_error(
            "[magnet]\nnominal_gap_mm = -10.0\n",
            "magnet.nominal_gap_mm",
        );
    }

    #[test]
    fn unknown_sweep_parameter_lists_the_allowed_ones() {
        let msg = assert_user_error(
            "[sweep]\nparameter = \"wind\"\nvalues = [1.0]\n",
            "sweep.parameter",
        );
        assert!(msg.contains("bank_deg") && msg.contains("c_z"), "{msg}");
    }

    #[test]
    fn speed_grid_that_cannot_bracket_is_rejected() {
        let text = BASE.replace("dv_km_h = 1.0", "dv_km_h = 800.0");
        let err = CurvedScenario::parse(Path::new("s.toml"), &text).unwrap_err();
        assert_eq!(err.exit_code(), 2);
        assert!(err.to_string().contains("scan.dv_km_h"), "{err}");
    }

    #[test]
    fn unknown_keys_and_bad_noise_are_rejected() {
        assert_user_error("[track]\nbank = 5.0\n", "unknown field");
        // a key of the wrong type is named with what it holds, from the key table
        let msg = assert_user_error("[track]\nbank_deg = \"steep\"\n", "track.bank_deg");
        assert!(
            msg.contains("expected: bank (cant) angle") && msg.contains("[deg]"),
            "{msg}"
        );
        assert_user_error(
            "[track]\nvertical_radius_m = 0.0\n",
            "track.vertical_radius_m",
        );
        assert_user_error(
            "[lateral]\nmagnets = \"opposed_pair\"\n",
            "lateral.bias_force_n",
        );
        assert_user_error(
            "[noise.vertical]\nadditive = { s0_two_sided = { value = 1.0, unit = \"N^2/Hz\" } }\n",
            "noise.vertical.additive.unit",
        );
        assert_user_error(
            "[noise.vertical]\nadditive = { s0_two_sided = { value = 1.0, unit = \"N^2/(rad/s)\" }, d_intensity = { value = 1.0, unit = \"N^2*s\" } }\n",
            "noise.vertical.additive",
        );
        assert_user_error(
            "[sweep]\nparameter = \"bank_deg\"\nvalues = [95.0]\n",
            "sweep.values",
        );
    }

    #[test]
    fn analysis_defaults_and_bad_limits() {
        let s = parse("").unwrap();
        assert_eq!(s.analysis.levels_sigma, DEFAULT_LEVELS_SIGMA.to_vec());
        assert_eq!(s.analysis.limits.len(), 2);
        assert!(s.analysis.limits.iter().all(|l| l.barrier == Barrier::Abs
            && (l.threshold - s.model.magnet.nominal_gap_m).abs() < 1e-15));
        let s = parse("[analysis]\nlimits = [{ channel = \"vertical.gap_dev_m\", barrier = \"lower\", threshold = -0.004 }]\n")
            .unwrap();
        assert_eq!(s.analysis.limits[0].barrier, Barrier::Lower);
        assert_user_error(
            "[analysis]\nlimits = [{ channel = \"vertical.gap\", barrier = \"abs\", threshold = 0.004 }]\n",
            "analysis.limits[0].channel",
        );
        assert_user_error(
            "[analysis]\nlimits = [{ channel = \"lateral.gap_dev_m\", barrier = \"abs\", threshold = -0.004 }]\n",
            "analysis.limits[0].threshold",
        );
        assert_user_error(
            "[analysis]\nlevels_sigma = [2.0, 1.0]\n",
            "analysis.levels_sigma",
        );
        assert_user_error(
            "[analysis]\nconfidence_level = 1.0\n",
            "analysis.confidence_level",
        );
    }

    /// q = 2πS0 and q = 2D (conventions.md §4.1).
    #[test]
    fn noise_levels_convert_to_intensities() {
        let s = parse(
            "[noise.vertical]\nadditive = { s0_two_sided = { value = 3.0, unit = \"N^2/(rad/s)\" } }\nparametric = { d_intensity = { value = 5.0, unit = \"(N/m)^2*s\" } }\n",
        )
        .unwrap();
        let n = s.noise(Axis::Vertical);
        assert!((n.additive_n2_s - 6.0 * std::f64::consts::PI).abs() < 1e-12);
        assert!((n.parametric_n2_s_m2 - 10.0).abs() < 1e-12);
        assert_eq!(s.noise(Axis::Lateral), AxisNoise::default());
    }

    #[test]
    fn sweep_applies_each_value() {
        let s = parse("[sweep]\nparameter = \"kp_v_m\"\nvalues = [17000.0, 19000.0]\n").unwrap();
        let models = s.models().unwrap();
        assert_eq!(models.len(), 2);
        assert_eq!(models[1].0, Some(19000.0));
        assert!((models[1].1.vertical_gains.kp_v_m - 19000.0).abs() < 1e-9);
        assert!((models[1].1.lateral_gains.kp_v_m - 19000.0).abs() < 1e-9);
    }

    /// Every shipped curved scenario parses.
    #[test]
    fn shipped_scenarios_parse() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
        let mut n = 0;
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            if name.starts_with("curved_") && name.ends_with(".toml") {
                CurvedScenario::load(&path).unwrap_or_else(|e| panic!("{e}"));
                n += 1;
            }
        }
        assert!(n >= 6);
    }
}
