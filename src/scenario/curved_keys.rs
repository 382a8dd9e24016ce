//! Documentation of every key of a curved-track scenario (paper 003, model-curved.md): meaning,
//! unit as written in the file (converted to SI once, conventions.md §1.2), default. "Table 1" is
//! paper 003's Table 1. A `<axis>` segment stands for `lateral` or `vertical`.

use super::docs::{KeyDoc, k};

/// All keys of a curved-track scenario.
pub const CURVED_KEYS: &[KeyDoc] = &[
    k(
        "name",
        "scenario name (written to output metadata)",
        "-",
        "required",
    ),
    k(
        "mode",
        "model mode: \"quasi_static\" (current-controlled magnet, the paper's model) or \"coil\" \
         (voltage-controlled with coil inductance), model-curved.md §5.4",
        "-",
        "required",
    ),
    k(
        "vehicle.mass_kg",
        "vehicle mass m, > 0",
        "kg",
        "21000 (Table 1)",
    ),
    k(
        "vehicle.air_density_kg_m3",
        "air density ρ, ≥ 0",
        "kg/m^3",
        "1.225",
    ),
    k(
        "vehicle.aero_area_m2",
        "reference area A of the aerodynamic coefficients, ≥ 0",
        "m^2",
        "10 (Table 1)",
    ),
    k(
        "vehicle.wind_speed_m_s",
        "head wind U added to the running speed in the dynamic pressure (finite)",
        "m/s",
        "10.7 (Table 1)",
    ),
    k(
        "vehicle.gravity_m_s2",
        "gravitational acceleration g, > 0",
        "m/s^2",
        "9.81",
    ),
    k("magnet.turns", "coil turns N, > 0", "1", "320 (Table 1)"),
    k(
        "magnet.resistance_ohm",
        "coil resistance R, > 0",
        "ohm",
        "10 (Table 1)",
    ),
    k(
        "magnet.pole_area_m2",
        "pole face area A_m, > 0",
        "m^2",
        "2 (Table 1)",
    ),
    k(
        "magnet.nominal_gap_mm",
        "nominal air gap δ₀, > 0",
        "mm",
        "10 (Table 1)",
    ),
    k(
        "control.<axis>.kp_v_m",
        "proportional gain k_p of the axis' gap controller, in (0, 1e9]",
        "V/m",
        "required",
    ),
    k(
        "control.<axis>.kd_v_s_m",
        "derivative gain k_d of the axis' gap controller, in [0, 1e8]",
        "V*s/m",
        "500",
    ),
    k(
        "lateral.magnets",
        "lateral guidance: \"single\" magnet or \"opposed_pair\"",
        "-",
        "\"single\"",
    ),
    k(
        "lateral.bias_force_n",
        "bias force of each magnet of an opposed pair, > 0 (only with magnets = \"opposed_pair\")",
        "N",
        "required with opposed_pair",
    ),
    k(
        "track.horizontal_radius_m",
        "horizontal curve radius R_H, > 0",
        "m",
        "straight",
    ),
    k(
        "track.vertical_radius_m",
        "vertical curve radius R_V: > 0 crest, < 0 sag",
        "m",
        "straight",
    ),
    k(
        "track.bank_deg",
        "bank (cant) angle, outside rail high > 0",
        "deg",
        "0",
    ),
    k("track.slope_deg", "longitudinal slope angle", "deg", "0"),
    k(
        "aero.c_y",
        "lateral aerodynamic coefficient: > 0 outward (centrifugal), < 0 centripetal",
        "1",
        "0",
    ),
    k(
        "aero.c_z",
        "vertical aerodynamic coefficient: > 0 lift, < 0 downforce",
        "1",
        "0",
    ),
    k(
        "scan.v_max_km_h",
        "highest speed of the critical-speed scan, > 0",
        "km/h",
        "1500",
    ),
    k(
        "scan.dv_km_h",
        "speed step of the critical-speed scan, > 0",
        "km/h",
        "1",
    ),
    k(
        "sweep.parameter",
        "the parameter swept by `stability`: one of c_y, c_z, bank_deg, slope_deg, kp_v_m, \
         horizontal_radius_m, vertical_radius_m",
        "-",
        "no sweep",
    ),
    k(
        "sweep.values",
        "values of the swept parameter, in that key's unit",
        "key's unit",
        "required with [sweep]",
    ),
    k(
        "noise.<axis>.additive",
        "force noise k_δ ξ of the axis, exactly one of s0_two_sided or d_intensity \
         (q = 2π S0 = 2D, conventions.md §4.3)",
        "-",
        "none",
    ),
    k(
        "noise.<axis>.additive.s0_two_sided.value",
        "two-sided PSD S0 of the force noise, ≥ 0",
        "N^2/(rad/s)",
        "required with s0_two_sided",
    ),
    k(
        "noise.<axis>.additive.s0_two_sided.unit",
        "the unit of value, exactly \"N^2/(rad/s)\"",
        "-",
        "required with s0_two_sided",
    ),
    k(
        "noise.<axis>.additive.d_intensity.value",
        "intensity D of the force noise, ≥ 0",
        "N^2*s",
        "required with d_intensity",
    ),
    k(
        "noise.<axis>.additive.d_intensity.unit",
        "the unit of value, exactly \"N^2*s\"",
        "-",
        "required with d_intensity",
    ),
    k(
        "noise.<axis>.parametric",
        "stiffness noise k_mc ξ of the axis, exactly one of s0_two_sided or d_intensity",
        "-",
        "none",
    ),
    k(
        "noise.<axis>.parametric.s0_two_sided.value",
        "two-sided PSD S0 of the stiffness noise, ≥ 0",
        "(N/m)^2/(rad/s)",
        "required with s0_two_sided",
    ),
    k(
        "noise.<axis>.parametric.s0_two_sided.unit",
        "the unit of value, exactly \"(N/m)^2/(rad/s)\"",
        "-",
        "required with s0_two_sided",
    ),
    k(
        "noise.<axis>.parametric.d_intensity.value",
        "intensity D of the stiffness noise, ≥ 0",
        "(N/m)^2*s",
        "required with d_intensity",
    ),
    k(
        "noise.<axis>.parametric.d_intensity.unit",
        "the unit of value, exactly \"(N/m)^2*s\"",
        "-",
        "required with d_intensity",
    ),
    k(
        "noise.<axis>.parametric_absolute_gap",
        "stiffness noise multiplies the absolute gap instead of its deviation (model-curved.md §8.2)",
        "-",
        "false",
    ),
    k(
        "simulation.dt_s",
        "time step of the Monte Carlo paths, > 0",
        "s",
        "1e-3",
    ),
    k(
        "simulation.record_s",
        "recorded window after the burn-in of 10 slowest time constants, > 0",
        "s",
        "10",
    ),
    k(
        "simulation.paths",
        "Monte Carlo paths of `curve-response`, ≥ 1",
        "1",
        "1000",
    ),
    k("simulation.seed", "base seed (conventions.md §6)", "1", "0"),
    k(
        "simulation.scheme",
        "\"auto\" (Van Loan unless the axis has parametric noise), \"van_loan\" or \
         \"euler_maruyama\"",
        "-",
        "\"auto\"",
    ),
    k(
        "analysis.levels_sigma",
        "σ-levels k of the exceedance table (|x| > kσ of the stationary gap deviation), \
         strictly ascending in (0, 8]",
        "1",
        "[1.0, 1.5, …, 5.0]",
    ),
    k(
        "analysis.confidence_level",
        "confidence level of the Wilson, Clopper–Pearson and GEV intervals, in (0, 1)",
        "1",
        "0.95",
    ),
    k(
        "analysis.limits",
        "gap limits: [{ channel, barrier, threshold }, …]",
        "-",
        "the nominal gap δ₀, abs, on both axes' gap deviations",
    ),
    k(
        "analysis.limits.channel",
        "lateral.gap_dev_m or vertical.gap_dev_m",
        "-",
        "required in analysis.limits",
    ),
    k(
        "analysis.limits.barrier",
        "\"upper\", \"lower\" or \"abs\"",
        "-",
        "required in analysis.limits",
    ),
    k(
        "analysis.limits.threshold",
        "level b of the gap deviation; > 0 for abs",
        "m",
        "required in analysis.limits",
    ),
];
