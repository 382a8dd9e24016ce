//! Documentation of every key of a guideway scenario: meaning, unit, default ("required" if
//! none); the curved-track keys are in [`super::curved_keys`].
//! Printed by the CLI and used to complete error messages.

/// One documented key.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct KeyDoc {
    /// Dotted key, e.g. `guideway.ei_n_m2`.
    pub key: &'static str,
    /// Meaning and allowed range.
    pub meaning: &'static str,
    /// Unit ("1" for dimensionless, "-" for text).
    pub unit: &'static str,
    /// Default, or "required".
    pub default: &'static str,
}

/// A key's documentation (for the key tables).
pub(super) const fn k(
    key: &'static str,
    meaning: &'static str,
    unit: &'static str,
    default: &'static str,
) -> KeyDoc {
    KeyDoc {
        key,
        meaning,
        unit,
        default,
    }
}

/// All keys. Track coordinate x: origin at the left support of span 1, positive in travel.
pub const KEYS: &[KeyDoc] = &[
    k(
        "name",
        "scenario name (written to output metadata)",
        "-",
        "required",
    ),
    k("description", "free text", "-", "\"\""),
    k(
        "gravity_m_s2",
        "gravitational acceleration g, > 0",
        "m/s^2",
        "9.81",
    ),
    k(
        "guideway.spans",
        "number N_s of independent simply supported spans, 1..=1000",
        "1",
        "required",
    ),
    k(
        "guideway.span_length_m",
        "span length L, > 0",
        "m",
        "required",
    ),
    k(
        "guideway.ei_n_m2",
        "bending stiffness EI, > 0",
        "N*m^2",
        "required",
    ),
    k(
        "guideway.mass_per_length_kg_m",
        "mass per length m, > 0",
        "kg/m",
        "required",
    ),
    k("guideway.ea_n", "axial stiffness EA, > 0", "N", "required"),
    k(
        "guideway.damping_ratio",
        "damping ratio of bare mode 1, a0 = 2 xi omega1, in [0, 1)",
        "1",
        "required",
    ),
    k(
        "guideway.element_length_m",
        "VFIFE element length l_e; span_length_m / l_e an even integer",
        "m",
        "required",
    ),
    k(
        "guideway.rotary_inertia",
        "particle rotational inertia rule: \"lumped_rod\" | \"section\"",
        "-",
        "\"lumped_rod\"",
    ),
    k(
        "guideway.rotary_inertia_scale",
        "factor on the particle rotational inertia, > 0; raises Δt_crit (fewer steps) and may \
         move the first bending frequency f₁ by at most 0.1 % (model-vfife.md §2.9: at most 2.404 \
         for the bundled 24 m spans of 1 m elements); the shift is printed and stored as \
         inertia_scale_f1_shift",
        "1",
        "1.0",
    ),
    k(
        "vehicle.type",
        "\"maglev_car\" | \"moving_force\" | \"sprung_mass\"",
        "-",
        "required",
    ),
    k(
        "vehicle.carriage_mass_kg",
        "carriage mass m_c, > 0",
        "kg",
        "1.04e4",
    ),
    k(
        "vehicle.carriage_pitch_inertia_kg_m2",
        "carriage pitch inertia J_c, > 0",
        "kg*m^2",
        "3.85e5",
    ),
    k("vehicle.bogie_mass_kg", "bogie mass m_b, > 0", "kg", "2230"),
    k(
        "vehicle.bogie_pitch_inertia_kg_m2",
        "bogie pitch inertia J_b, > 0",
        "kg*m^2",
        "1150",
    ),
    k("vehicle.bogies", "number of bogies, 1..=100", "1", "5"),
    k(
        "vehicle.bogie_spacing_m",
        "bogie centre spacing, > 0",
        "m",
        "3.15",
    ),
    k(
        "vehicle.air_spring_offset_m",
        "air springs at +-a from the bogie centre, > 0",
        "m",
        "1.15",
    ),
    k(
        "vehicle.air_spring_stiffness_n_m",
        "air-spring stiffness k_c (each), > 0",
        "N/m",
        "1.6e5",
    ),
    k(
        "vehicle.air_spring_damping_n_s_m",
        "air-spring damping c_c (each), > 0",
        "N*s/m",
        "1.0e4",
    ),
    k(
        "vehicle.magnet_lever_arm_m",
        "magnet points at +-l_b, +-l_b/2 from the bogie centre, > 0",
        "m",
        "0.575",
    ),
    k(
        "vehicle.equilibrium_current_a",
        "equilibrium current I0, > 0",
        "A",
        "25.74",
    ),
    k(
        "vehicle.kp_a_m",
        "proportional gain K_p, > I0/h0",
        "A/m",
        "65000",
    ),
    k(
        "vehicle.kd_a_s_m",
        "derivative gain K_d, > 0",
        "A*s/m",
        "1500",
    ),
    k("vehicle.nominal_gap_mm", "nominal gap h0, > 0", "mm", "8.5"),
    k(
        "vehicle.ke_n_m2_a2",
        "magnet force constant K_e, > 0 (equilibrium gap within h0 +- 0.3 mm)",
        "N*m^2/A^2",
        "F_s h0^2 / I0^2",
    ),
    k(
        "vehicle.max_current_a",
        "optional upper current clamp, > equilibrium_current_a",
        "A",
        "none",
    ),
    k(
        "vehicle.force_n",
        "moving force: downward magnitude P, > 0 (with offsets_m: the same P at every offset)",
        "N",
        "required unless forces_n",
    ),
    k(
        "vehicle.offsets_m",
        "moving force layout: offsets s_i of the forces from the reference point, front first \
         (non-increasing, forward positive); replaces count and spacing_m",
        "m",
        "none (a train of count forces)",
    ),
    k(
        "vehicle.forces_n",
        "moving force layout: downward magnitudes P_i, one per offset, each > 0",
        "N",
        "force_n at every offset",
    ),
    k(
        "vehicle.count",
        "moving force: number of equal forces in the train, 1..=10000",
        "1",
        "1",
    ),
    k(
        "vehicle.spacing_m",
        "moving force: spacing d of the train, > 0 if count > 1",
        "m",
        "0",
    ),
    k("vehicle.mass_kg", "sprung mass: m_v, > 0", "kg", "required"),
    k(
        "vehicle.stiffness_n_m",
        "sprung mass: spring k_v, > 0",
        "N/m",
        "required",
    ),
    k(
        "vehicle.damping_n_s_m",
        "sprung mass: damper c_v, >= 0",
        "N*s/m",
        "0",
    ),
    k(
        "simulation.speeds_km_h",
        "speeds of the study (maglev run); each > 0",
        "km/h",
        "required",
    ),
    k(
        "simulation.time_step_s",
        "integrator step; must be below the stability limit",
        "s",
        "safety factor x limit",
    ),
    k(
        "simulation.time_step_safety_factor",
        "fraction of the stability limit used when time_step_s is absent, in (0, 1)",
        "1",
        "0.8",
    ),
    k(
        "simulation.output_interval_s",
        "recording interval (rounded to whole steps), >= 0; 0 = every step",
        "s",
        "0.001",
    ),
    k(
        "simulation.free_vibration_s",
        "free vibration after the last point leaves the guideway, >= 0",
        "s",
        "1.0",
    ),
    k(
        "simulation.start_clearance_m",
        "front point this far before x = 0 at t = 0, >= 0",
        "m",
        "0.05",
    ),
    k(
        "simulation.rigid_ground_multirate",
        "true: on the rigid ground ahead of the guideway (until 0.05 s before it) the car takes \
         steps of k·Δt up to half its own stability limit, the guideway keeps Δt; false: one Δt \
         throughout",
        "-",
        "true",
    ),
    k(
        "irregularity.spectrum",
        "catalogue id of the irregularity PSD (spectra.md)",
        "-",
        "required in [irregularity]",
    ),
    k(
        "irregularity.lambda_min_m",
        "shortest wavelength of the band, > 0",
        "m",
        "required in [irregularity]",
    ),
    k(
        "irregularity.lambda_max_m",
        "longest wavelength of the band, > lambda_min_m",
        "m",
        "required in [irregularity]",
    ),
    k(
        "irregularity.allow_extrapolation",
        "allow a band outside the catalogue's valid band",
        "-",
        "false",
    ),
    k(
        "irregularity.amplitudes",
        "\"random\" | \"deterministic\" harmonic amplitudes",
        "-",
        "\"random\"",
    ),
    k(
        "irregularity.placeholder_for",
        "what the spectrum stands in for (documented placeholder)",
        "-",
        "none",
    ),
    k(
        "mass_excitation.band_max_hz",
        "upper band limit f_max of the white-noise body forces, > 0",
        "Hz",
        "50",
    ),
    k(
        "mass_excitation.carriage",
        "carriage force level: { s0_two_sided = { value, unit = \"N^2/(rad/s)\" } } or { d_intensity = { value, unit = \"N^2*s\" } }",
        "-",
        "none",
    ),
    k(
        "mass_excitation.bogies",
        "level on each bogie, same form as carriage",
        "-",
        "none",
    ),
    k(
        "analysis.channels",
        "channels `maglev run` reduces (names as in `maglev simulate`'s time series)",
        "-",
        "middle span mid-span disp/accel, car disp/accel, magnet 1 gap deviation and force",
    ),
    k(
        "analysis.levels_sigma",
        "default exceedance levels: k·σ of the random part beyond the ensemble mean's extreme, on the channel's barrier side (above for upper, below for lower, beyond ± for abs), ascending, each in (0, 8]",
        "1",
        "[1.0, 1.5, ..., 5.0]",
    ),
    k(
        "analysis.design_p_exceed",
        "exceedance probability of the design value in summary.parquet, in (0, 1)",
        "1",
        "0.05",
    ),
    k(
        "analysis.confidence_level",
        "confidence level of every interval (PSD, Wilson, Clopper-Pearson, GEV), in (0, 1)",
        "1",
        "0.95",
    ),
    k(
        "analysis.psd_resolution_hz",
        "largest PSD bin spacing of maglev run (nperseg = ceil(fs/df), at most the analysis window), in (0, 10]",
        "Hz",
        "0.125",
    ),
    k(
        "analysis.barriers",
        "design barrier per channel, overriding the physical default: a table such as { span3_mid_disp_m = \"lower\" } with \"upper\", \"lower\" or \"abs\"",
        "-",
        "span deflections and absolute gaps lower; forces and currents upper; everything else abs",
    ),
    k(
        "analysis.limits",
        "engineering limits: [[analysis.limits]] tables with channel, barrier, threshold (added to the levels; their channels are reduced too)",
        "-",
        "none",
    ),
    k(
        "analysis.limits.channel",
        "channel the limit applies to",
        "-",
        "required in [[analysis.limits]]",
    ),
    k(
        "analysis.limits.barrier",
        "\"upper\" (x > b), \"lower\" (x < b) or \"abs\" (|x| > b)",
        "-",
        "required in [[analysis.limits]]",
    ),
    k(
        "analysis.limits.threshold",
        "level b in the channel's SI unit (the suffix of its name); > 0 for abs",
        "channel unit",
        "required in [[analysis.limits]]",
    ),
];

impl KeyDoc {
    /// Whether this entry documents the dotted `key` (a `<axis>` segment stands for `lateral` or
    /// `vertical`).
    pub fn documents(&self, key: &str) -> bool {
        let (mut doc, mut given) = (self.key.split('.'), key.split('.'));
        loop {
            match (doc.next(), given.next()) {
                (None, None) => return true,
                (Some("<axis>"), Some("lateral" | "vertical")) => {}
                (Some(d), Some(g)) if d == g => {}
                _ => return false,
            }
        }
    }
}

/// "meaning [unit], default …" for a dotted key of the table `keys`.
pub fn describe_in(keys: &[KeyDoc], key: &str) -> Option<String> {
    keys.iter()
        .find(|d| d.documents(key))
        .map(|d| format!("{} [{}], default {}", d.meaning, d.unit, d.default))
}

/// "meaning [unit], default …" for a dotted key of a guideway scenario.
pub fn describe(key: &str) -> Option<String> {
    describe_in(KEYS, key)
}

/// The key table as aligned text: key, unit, default, meaning (`maglev scenario keys`).
pub fn render(keys: &[KeyDoc]) -> String {
    let width = keys
        .iter()
        .map(|d| d.key.chars().count())
        .max()
        .unwrap_or(0);
    let mut out = String::new();
    for d in keys {
        out.push_str(&format!(
            "{:width$}  [{}] default {}\n{:width$}  {}\n",
            d.key, d.unit, d.default, "", d.meaning
        ));
    }
    out
}
