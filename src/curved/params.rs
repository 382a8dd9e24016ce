//! Parameters of the curved-track model (model-curved.md §1–2, §7).
//!
//! All fields are SI. The scenario loader ([`super::scenario`]) converts the boundary units once;
//! nothing here knows about km/h, mm or degrees.

use crate::error::{Error, Result};

/// Vacuum permeability μ₀ = 4π·10⁻⁷ N/A² (model-curved.md §1).
pub const MU0_N_A2: f64 = 4.0e-7 * std::f64::consts::PI;

/// The two independent gap axes (model-curved.md §1, §4.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Axis {
    /// Guidance gap δ_y; a positive load pushes outward (e_y).
    Lateral,
    /// Levitation gap δ_z; a positive load pushes into the track (e_n).
    Vertical,
}

impl Axis {
    /// Both axes, lateral first (the order of every table).
    pub const BOTH: [Axis; 2] = [Axis::Lateral, Axis::Vertical];

    /// Name used in tables: `lateral` | `vertical`.
    pub fn name(self) -> &'static str {
        match self {
            Axis::Lateral => "lateral",
            Axis::Vertical => "vertical",
        }
    }
}

/// Model mode (model-curved.md §5.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Current-controlled magnet, coil inductance neglected: the paper's model, corrected (§4).
    QuasiStatic,
    /// Voltage-controlled magnet with coil inductance L₀ (§5, extension).
    Coil,
}

impl Mode {
    /// Name used in tables: `quasi_static` | `coil`.
    pub fn name(self) -> &'static str {
        match self {
            Mode::QuasiStatic => "quasi_static",
            Mode::Coil => "coil",
        }
    }
}

/// Electromagnet data (model-curved.md §2, paper Table 1).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Electromagnet {
    /// Number of turns N.
    pub turns: f64,
    /// Coil resistance R \[Ω\].
    pub resistance_ohm: f64,
    /// Pole area A_m \[m²\].
    pub pole_area_m2: f64,
    /// Nominal gap δ₀ = y₀ = z₀ \[m\].
    pub nominal_gap_m: f64,
}

impl Electromagnet {
    /// Paper Table 1: N = 320, R = 10 Ω, A_m = 2 m², δ₀ = 0.01 m.
    pub fn paper_table1() -> Self {
        Electromagnet {
            turns: 320.0,
            resistance_ohm: 10.0,
            pole_area_m2: 2.0,
            nominal_gap_m: 0.01,
        }
    }

    /// Force constant k_m = μ₀N²A_m/4 \[N·m²/A²\], so that F = k_m i²/δ² (§4.1).
    pub fn force_constant_n_m2_a2(&self) -> f64 {
        MU0_N_A2 * self.turns * self.turns * self.pole_area_m2 / 4.0
    }

    /// Coil inductance at the nominal gap L₀ = μ₀N²A_m/(2δ₀) \[H\] (§2).
    pub fn inductance_h(&self) -> f64 {
        MU0_N_A2 * self.turns * self.turns * self.pole_area_m2 / (2.0 * self.nominal_gap_m)
    }

    /// Coil time constant τ = L₀/R \[s\] (§2).
    pub fn time_constant_s(&self) -> f64 {
        self.inductance_h() / self.resistance_ohm
    }
}

/// PD gains of one axis' voltage law u = R i₀ + k_p(δ − δ₀) + k_d δ̇ (§4.3).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Gains {
    /// Proportional gain k_p \[V/m\].
    pub kp_v_m: f64,
    /// Derivative gain k_d \[V·s/m\].
    pub kd_v_s_m: f64,
}

/// Vehicle and air data (§2).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct VehicleParams {
    /// Vehicle mass m (both axes) \[kg\].
    pub mass_kg: f64,
    /// Air density ρ \[kg/m³\].
    pub air_density_kg_m3: f64,
    /// Aerodynamic reference area A_v \[m²\].
    pub aero_area_m2: f64,
    /// Head-wind speed U, added to V in the dynamic pressure \[m/s\].
    pub wind_speed_m_s: f64,
    /// Gravity g \[m/s²\] (conventions.md §1.1: 9.81).
    pub gravity_m_s2: f64,
}

impl VehicleParams {
    /// Paper Table 1 and §3: m = 2.1e4 kg, ρ = 1.225 kg/m³, A_v = 10 m², U = 10.7 m/s, g = 9.81.
    pub fn paper_table1() -> Self {
        VehicleParams {
            mass_kg: 2.1e4,
            air_density_kg_m3: 1.225,
            aero_area_m2: 10.0,
            wind_speed_m_s: 10.7,
            gravity_m_s2: 9.81,
        }
    }
}

/// Track geometry as curvatures, so that straight track is exact (§1).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct Track {
    /// Horizontal curvature 1/R_H \[1/m\] (≥ 0; 0 = straight).
    pub horizontal_curvature_1_m: f64,
    /// Vertical curvature 1/R_V \[1/m\]: > 0 crest, < 0 sag, 0 straight.
    pub vertical_curvature_1_m: f64,
    /// Bank (cross slope) α \[rad\], positive with the outside high.
    pub bank_rad: f64,
    /// Longitudinal slope (grade) β \[rad\].
    pub slope_rad: f64,
}

/// Steady aerodynamic coefficients in the spec's signs (§1).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct AeroCoefficients {
    /// Side-force coefficient c_y: > 0 outward (centrifugal), < 0 centripetal.
    pub c_y: f64,
    /// Lift coefficient c_z: > 0 lift, < 0 downforce.
    pub c_z: f64,
}

/// How the lateral axis is carried (§7).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LateralMagnets {
    /// One guidance magnet pulling inward: the paper's model (no equilibrium for P_y ≤ 0).
    Single,
    /// Two opposed guidance magnets with bias force F_b \[N\] each (extension, §7).
    OpposedPair {
        /// Bias force F_b > 0 \[N\].
        bias_force_n: f64,
    },
}

/// The complete deterministic model (§2–§7).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CurvedModel {
    /// Electromagnet data (same for every magnet).
    pub magnet: Electromagnet,
    /// Vehicle and air data.
    pub vehicle: VehicleParams,
    /// Track geometry.
    pub track: Track,
    /// Aerodynamic coefficients.
    pub aero: AeroCoefficients,
    /// Lateral PD gains.
    pub lateral_gains: Gains,
    /// Vertical PD gains.
    pub vertical_gains: Gains,
    /// Single lateral magnet or opposed pair.
    pub lateral_magnets: LateralMagnets,
    /// Quasi-static or coil mode.
    pub mode: Mode,
}

/// Largest accepted proportional gain k_p [V/m].
pub const MAX_KP_V_M: f64 = 1e9;
/// Largest accepted derivative gain k_d [V·s/m].
pub const MAX_KD_V_S_M: f64 = 1e8;

impl CurvedModel {
    /// Paper Table 1 on straight, level track without aerodynamic load, both axes at
    /// (k_p, k_d) = (`kp_v_m`, 500 V·s/m), single lateral magnet.
    pub fn paper_table1(kp_v_m: f64, mode: Mode) -> Self {
        let gains = Gains {
            kp_v_m,
            kd_v_s_m: 500.0,
        };
        CurvedModel {
            magnet: Electromagnet::paper_table1(),
            vehicle: VehicleParams::paper_table1(),
            track: Track::default(),
            aero: AeroCoefficients::default(),
            lateral_gains: gains,
            vertical_gains: gains,
            lateral_magnets: LateralMagnets::Single,
            mode,
        }
    }

    /// Gains of `axis`.
    pub fn gains(&self, axis: Axis) -> Gains {
        match axis {
            Axis::Lateral => self.lateral_gains,
            Axis::Vertical => self.vertical_gains,
        }
    }

    /// Checks every parameter's range; the message names the field and what is allowed.
    pub fn validate(&self) -> Result<()> {
        let positive = [
            ("magnet.turns", self.magnet.turns),
            ("magnet.resistance_ohm", self.magnet.resistance_ohm),
            ("magnet.pole_area_m2", self.magnet.pole_area_m2),
            ("magnet.nominal_gap_m", self.magnet.nominal_gap_m),
            ("vehicle.mass_kg", self.vehicle.mass_kg),
            ("vehicle.gravity_m_s2", self.vehicle.gravity_m_s2),
            ("control.lateral.kp_v_m", self.lateral_gains.kp_v_m),
            ("control.vertical.kp_v_m", self.vertical_gains.kp_v_m),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(Error::invalid(name, value, "must be finite and > 0"));
            }
        }
        // Gains far beyond any controller (the paper's are k_p = 5e3–2e4 V/m, k_d = 500 V·s/m)
        // only produce state matrices whose eigenvalues lose every digit.
        let gains = [
            (
                "control.lateral.kp_v_m",
                self.lateral_gains.kp_v_m,
                MAX_KP_V_M,
            ),
            (
                "control.vertical.kp_v_m",
                self.vertical_gains.kp_v_m,
                MAX_KP_V_M,
            ),
            (
                "control.lateral.kd_v_s_m",
                self.lateral_gains.kd_v_s_m,
                MAX_KD_V_S_M,
            ),
            (
                "control.vertical.kd_v_s_m",
                self.vertical_gains.kd_v_s_m,
                MAX_KD_V_S_M,
            ),
        ];
        for (name, value, max) in gains {
            if value > max {
                return Err(Error::invalid(
                    name,
                    value,
                    format!(
                        "must be at most {max:e} (the paper's gains are 5e3–2e4 V/m, 500 V·s/m)"
                    ),
                ));
            }
        }
        let non_negative = [
            ("vehicle.air_density_kg_m3", self.vehicle.air_density_kg_m3),
            ("vehicle.aero_area_m2", self.vehicle.aero_area_m2),
            ("control.lateral.kd_v_s_m", self.lateral_gains.kd_v_s_m),
            ("control.vertical.kd_v_s_m", self.vertical_gains.kd_v_s_m),
            (
                "track.horizontal_curvature_1_m",
                self.track.horizontal_curvature_1_m,
            ),
        ];
        for (name, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(Error::invalid(name, value, "must be finite and >= 0"));
            }
        }
        let half_pi = std::f64::consts::FRAC_PI_2;
        let finite = [
            ("vehicle.wind_speed_m_s", self.vehicle.wind_speed_m_s),
            (
                "track.vertical_curvature_1_m",
                self.track.vertical_curvature_1_m,
            ),
            ("aero.c_y", self.aero.c_y),
            ("aero.c_z", self.aero.c_z),
        ];
        for (name, value) in finite {
            if !value.is_finite() {
                return Err(Error::invalid(name, value, "must be finite"));
            }
        }
        for (name, value) in [
            ("track.bank_rad", self.track.bank_rad),
            ("track.slope_rad", self.track.slope_rad),
        ] {
            if !(value.is_finite() && value.abs() < half_pi) {
                return Err(Error::invalid(
                    name,
                    value,
                    "must be finite with |angle| < 90 degrees",
                ));
            }
        }
        if let LateralMagnets::OpposedPair { bias_force_n } = self.lateral_magnets
            && !(bias_force_n.is_finite() && bias_force_n > 0.0)
        {
            return Err(Error::invalid(
                "lateral.bias_force_n",
                bias_force_n,
                "the opposed pair needs a finite bias force > 0",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// model-curved.md §10: k_m, L₀, τ (printed to 10 digits; recomputed closed form to 1e-15).
    #[test]
    fn derived_constants_match_section_10() {
        let m = Electromagnet::paper_table1();
        let k_m = MU0_N_A2 * 320.0_f64.powi(2) * 2.0 / 4.0;
        assert_relative_eq!(m.force_constant_n_m2_a2(), k_m, max_relative = 1e-15);
        assert_relative_eq!(
            m.force_constant_n_m2_a2(),
            0.06433981755,
            max_relative = 1e-10
        );
        assert_relative_eq!(m.inductance_h(), 12.86796351, max_relative = 1e-9);
        assert_relative_eq!(m.time_constant_s(), 1.286796351, max_relative = 1e-9);
        assert_relative_eq!(500.0 / m.time_constant_s(), 388.56, max_relative = 1e-4);
    }

    #[test]
    fn zero_mass_and_bad_angles_are_rejected() {
        let mut model = CurvedModel::paper_table1(20_000.0, Mode::QuasiStatic);
        model.validate().unwrap();
        model.vehicle.mass_kg = 0.0;
        let err = model.validate().unwrap_err();
        assert_eq!(err.exit_code(), 2);
        assert!(err.to_string().contains("vehicle.mass_kg"), "{err}");
        let mut model = CurvedModel::paper_table1(20_000.0, Mode::QuasiStatic);
        model.track.bank_rad = 2.0;
        assert!(model.validate().is_err());
        let mut model = CurvedModel::paper_table1(20_000.0, Mode::QuasiStatic);
        model.lateral_magnets = LateralMagnets::OpposedPair { bias_force_n: -1.0 };
        assert!(model.validate().is_err());
    }
}
