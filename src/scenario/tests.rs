use super::*;

fn shipped(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name)
}

const SHIPPED: [&str; 3] = [
    "lowspeed-tongji-5span.toml",
    "validation-moving-force-1span.toml",
    "validation-sprung-mass-1span.toml",
];

/// The default analysis set comes from the roles the guideway and the vehicle give their
/// channels: the middle span's mid-span channels and the car's headline channels, then its
/// comfort points; a sprung mass has only the span's.
#[test]
fn default_channels_and_comfort_points_come_from_channel_roles() {
    use crate::vehicle::default_analysis_channels;
    let car = Scenario::load(&shipped("lowspeed-tongji-5span.toml")).unwrap();
    let specs = car.channels().unwrap();
    assert_eq!(
        default_analysis_channels(&specs),
        [
            "span3_mid_disp_m",
            "span3_mid_accel_m_s2",
            "car_disp_m",
            "car_accel_m_s2",
            "magnet1_gap_dev_m",
            "magnet1_force_n",
            "car_front_accel_m_s2",
            "car_rear_accel_m_s2",
        ]
    );
    let points: Vec<(&str, &str)> = specs
        .iter()
        .filter_map(|c| Some((c.name.as_str(), c.role.comfort_point?)))
        .collect();
    assert_eq!(
        points,
        [
            ("car_accel_m_s2", "centre"),
            ("car_front_accel_m_s2", "front"),
            ("car_rear_accel_m_s2", "rear")
        ]
    );
    let sprung = Scenario::load(&shipped("validation-sprung-mass-1span.toml")).unwrap();
    assert_eq!(
        default_analysis_channels(&sprung.channels().unwrap()),
        ["span1_mid_disp_m", "span1_mid_accel_m_s2"]
    );
}

#[test]
fn shipped_scenarios_load() {
    for name in SHIPPED {
        let s = Scenario::load(&shipped(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(s.time_step_s().unwrap() > 0.0);
    }
    let s = Scenario::load(&shipped("lowspeed-tongji-5span.toml")).unwrap();
    assert_eq!(s.maglev_car(), Some(&MaglevCarParams::paper002()));
    assert_eq!(s.guideway, GuidewayParams::paper002(1.0));
    assert!((s.simulation.speeds_m_s[0] - 60.0 / 3.6).abs() < 1e-12);
    assert_eq!(s.irregularity.unwrap().spectrum, "german_low_vertical");
}

fn base() -> String {
    std::fs::read_to_string(shipped("lowspeed-tongji-5span.toml")).unwrap()
}

/// Parses `src` as file `bad.toml`; returns the error, which must be a user error (exit 2)
/// whose message names the file and `key`.
fn bad(src: &str, key: &str) -> String {
    let e = Scenario::parse(Path::new("bad.toml"), src).unwrap_err();
    assert_eq!(e.exit_code(), 2, "{e}");
    let msg = e.to_string();
    match &e {
        Error::BadFile { key: k, .. } => assert_eq!(k, key, "{msg}"),
        other => panic!("expected BadFile, got {other:?}"),
    }
    assert!(msg.starts_with("bad.toml: "), "{msg}");
    msg
}

#[test]
fn missing_key_is_named_with_its_range() {
    let msg = bad(
        &base().replace("ei_n_m2 = 3.15e10\n", ""),
        "guideway.ei_n_m2",
    );
    assert!(
        msg.contains("missing field") && msg.contains("> 0 [N*m^2]"),
        "{msg}"
    );
}

/// A switch given as text names the key, the value and that a boolean (with its meaning) is wanted.
#[test]
fn non_boolean_multirate_switch_is_refused() {
    let msg = bad(
        &base().replace(
            "start_clearance_m = 0.05",
            "start_clearance_m = 0.05\nrigid_ground_multirate = \"yes\"",
        ),
        "simulation.rigid_ground_multirate",
    );
    assert!(
        msg.contains("\"yes\"") && msg.contains("expected a boolean") && msg.contains("one Δt"),
        "{msg}"
    );
}

#[test]
fn negative_stiffness_is_refused_with_range() {
    let msg = bad(
        &base().replace("ei_n_m2 = 3.15e10", "ei_n_m2 = -3.15e10"),
        "guideway.ei_n_m2",
    );
    assert!(
        msg.contains("-31500000000") && msg.contains("(0, 1e16] N*m^2"),
        "{msg}"
    );
    let msg = bad(
        &base().replace(
            "air_spring_stiffness_n_m = 1.6e5",
            "air_spring_stiffness_n_m = -1.0",
        ),
        "vehicle.air_spring_stiffness_n_m",
    );
    assert!(msg.contains("-1") && msg.contains("(0, 1e10] N/m"), "{msg}");
}

#[test]
fn unknown_vehicle_type_lists_the_allowed_ones() {
    let msg = bad(
        &base().replace("type = \"maglev_car\"", "type = \"hovercraft\""),
        "vehicle.type",
    );
    assert!(
        msg.contains("hovercraft") && msg.contains("maglev_car") && msg.contains("sprung_mass"),
        "{msg}"
    );
}

#[test]
fn unknown_key_is_an_error() {
    let msg = bad(
        &base().replace("spans = 5\n", "spans = 5\nspan_count = 5\n"),
        "guideway.span_count",
    );
    assert!(msg.contains("unknown field"), "{msg}");
    // A quantity without its unit suffix is an unknown key too.
    bad(
        &base().replace("nominal_gap_mm = 8.5", "nominal_gap = 8.5"),
        "vehicle.nominal_gap",
    );
}

#[test]
fn time_step_above_the_limit_gives_the_limit() {
    let limit = crate::guideway::critical_time_step_s(&GuidewayParams::paper002(1.0)).unwrap();
    let src = base().replace(
        "time_step_safety_factor = 0.8",
        &format!("time_step_s = {}", 1.02 * limit),
    );
    let msg = bad(&src, "simulation.time_step_s");
    assert!(
        msg.contains(&format!("{limit:.4e}")) && msg.contains("stability limit"),
        "{msg}"
    );
    // Just below the limit is accepted.
    let ok = base().replace(
        "time_step_safety_factor = 0.8",
        &format!("time_step_s = {}", 0.98 * limit),
    );
    assert!(Scenario::parse(Path::new("ok.toml"), &ok).is_ok());
}

#[test]
fn wrong_value_type_names_the_key() {
    bad(
        &base().replace("spans = 5", "spans = \"five\""),
        "guideway.spans",
    );
}

#[test]
fn odd_element_count_is_refused() {
    let msg = bad(
        &base().replace("element_length_m = 1.0", "element_length_m = 0.7"),
        "guideway.element_length_m",
    );
    assert!(msg.contains("even integer"), "{msg}");
}

#[test]
fn validation_scenarios_build_their_vehicles() {
    let s = Scenario::load(&shipped("validation-sprung-mass-1span.toml")).unwrap();
    assert_eq!(s.build_vehicle().unwrap().point_offsets_m().len(), 1);
    let s = Scenario::load(&shipped("validation-moving-force-1span.toml")).unwrap();
    assert!(matches!(
        s.vehicle,
        VehicleConfig::MovingForce { count: 1, .. }
    ));
}

#[test]
fn mass_excitation_levels_convert_to_q_w() {
    let src = base()
        + "\n[mass_excitation]\nband_max_hz = 40.0\n\
           carriage = { s0_two_sided = { value = 2.0, unit = \"N^2/(rad/s)\" } }\n\
           bogies = { d_intensity = { value = 3.0, unit = \"N^2*s\" } }\n";
    let s = Scenario::parse(Path::new("m.toml"), &src).unwrap();
    let m = s.mass_excitation.unwrap();
    // q_w = 2πS0 and q_w = 2D (conventions.md §4.1).
    assert!((m.carriage_q_w_n2_s.unwrap() - 4.0 * std::f64::consts::PI).abs() < 1e-12);
    assert!((m.bogie_q_w_n2_s.unwrap() - 6.0).abs() < 1e-12);
    assert!((m.band_max_hz - 40.0).abs() < 1e-12);
    let bad_unit = src.replace("N^2/(rad/s)", "N^2/Hz");
    bad(&bad_unit, "mass_excitation.carriage.s0_two_sided.unit");
}

/// A moving-force layout: offsets with per-force magnitudes or one force_n; a train and its
/// layout build the same vehicle; bad layouts name their key (exit 2).
#[test]
fn moving_force_layouts_parse_and_bad_ones_are_refused() {
    let one = std::fs::read_to_string(shipped("validation-moving-force-1span.toml")).unwrap();
    let with = |vehicle: &str| {
        one.replace(
            "type = \"moving_force\"\nforce_n = 211405.5\ncount = 1",
            &format!("type = \"moving_force\"\n{vehicle}"),
        )
    };
    let parse = |src: &str| Scenario::parse(Path::new("l.toml"), src).unwrap();
    let s = parse(&with(
        "offsets_m = [1.0, 0.0, -2.5]\nforces_n = [1e4, 2e4, 3e4]",
    ));
    assert_eq!(
        s.vehicle,
        VehicleConfig::MovingForceLayout {
            offsets_m: vec![1.0, 0.0, -2.5],
            forces_n: vec![1e4, 2e4, 3e4]
        }
    );
    let train = parse(&with("force_n = 5e3\ncount = 3\nspacing_m = 2.0"));
    let layout = parse(&with("force_n = 5e3\noffsets_m = [0.0, -2.0, -4.0]"));
    assert_eq!(
        train.build_vehicle().unwrap().point_offsets_m(),
        layout.build_vehicle().unwrap().point_offsets_m()
    );
    for (vehicle, key) in [
        ("offsets_m = [0.0, 1.0]\nforce_n = 1e4", "vehicle.offsets_m"),
        (
            "offsets_m = [0.0, -1.0]\nforces_n = [1e4]",
            "vehicle.forces_n",
        ),
        (
            "offsets_m = [0.0, -1.0]\nforces_n = [1e4, -1.0]",
            "vehicle.forces_n",
        ),
        ("offsets_m = [0.0, nan]\nforce_n = 1e4", "vehicle.offsets_m"),
        (
            "offsets_m = [0.0, -1.0]\nforces_n = [1e4, inf]",
            "vehicle.forces_n",
        ),
        (
            "offsets_m = [0.0]\nforce_n = 1e4\nforces_n = [1e4]",
            "vehicle.force_n",
        ),
        (
            "offsets_m = [0.0]\nforce_n = 1e4\ncount = 2",
            "vehicle.count",
        ),
        ("offsets_m = [0.0]", "vehicle.forces_n"),
        ("forces_n = [1e4]", "vehicle.forces_n"),
        ("count = 2", "vehicle.force_n"),
    ] {
        bad(&with(vehicle), key);
    }
}
