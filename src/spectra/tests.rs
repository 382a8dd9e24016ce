//! Exact comparisons below are intended (exact zeros, bit-identical reruns).
#![allow(clippy::float_cmp)]

use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::path::Path;

use approx::assert_relative_eq;

use super::*;

fn cat() -> Catalogue {
    Catalogue::bundled().expect("bundled catalogue parses")
}

fn spectrum(id: &str) -> Spectrum {
    cat()
        .entry(id)
        .unwrap()
        .instantiate(&BTreeMap::new())
        .unwrap()
}

/// Reference point values at λ = 10 m (spectra.md §3.9, test G7): S(Ω) per rad/m and S(n) per cycle/m.
#[test]
fn reference_point_values_g7() {
    let omega = 2.0 * PI / 10.0;
    let cases: &[(&str, Option<f64>, Option<f64>)] = &[
        ("german_low_vertical", Some(6.45466e-7), Some(4.05559e-6)),
        ("german_low_alignment", Some(3.39222e-7), Some(2.13140e-6)),
        ("german_low_cross_level", Some(7.72232e-7), Some(4.85208e-6)),
        ("german_low_gauge", Some(5.73141e-8), Some(3.60115e-7)),
        ("german_high_vertical", Some(1.72893e-6), Some(1.08632e-5)),
        ("fra_class6_vertical", Some(1.35807e-6), Some(8.53298e-6)),
        ("fra_class1_vertical", Some(4.85018e-5), Some(3.04746e-4)),
        ("fra_class1_cross_level", Some(1.00734e-4), None),
        (
            "fryba_fra_class6_vertical",
            Some(1.03897e-7),
            Some(6.52804e-7),
        ),
        (
            "fryba_fra_class1_vertical",
            Some(1.64645e-6),
            Some(1.03449e-5),
        ),
        ("tbt3352_vertical", None, Some(4.57735e-7)),
        ("tbt3352_alignment", None, Some(3.79004e-7)),
        ("china_trunk_left_vertical", None, Some(9.75828e-6)),
        ("iso8608_a", Some(2.54648e-6), Some(1.60000e-5)),
        ("iso8608_h", Some(4.17215e-2), Some(2.62144e-1)),
    ];
    for &(id, s_om, s_n) in cases {
        let s = spectrum(id);
        if let Some(v) = s_om {
            assert_relative_eq!(s.s_omega(omega), v, max_relative = 1e-5);
        }
        if let Some(v) = s_n {
            assert_relative_eq!(s.s_n(0.1), v, max_relative = 1e-5);
        }
    }
    let sw = cat()
        .entry("snyder_wormley")
        .unwrap()
        .instantiate(&BTreeMap::from([("a".to_string(), 1e-6)]))
        .unwrap();
    assert_relative_eq!(sw.s_omega(omega), 2.53303e-6, max_relative = 1e-5);
    assert_relative_eq!(sw.s_n(0.1), 1.59155e-5, max_relative = 1e-5);
}

/// Conversions both ways: S(n) = 2π S(2πn), S(Ω) = S(n = Ω/2π)/(2π); time domain at speed v.
#[test]
fn conversions_both_ways() {
    let s = spectrum("german_low_vertical");
    for &n in &[0.01, 0.1, 0.7] {
        assert_relative_eq!(
            s.s_n(n),
            2.0 * PI * s.s_omega(2.0 * PI * n),
            max_relative = 1e-14
        );
        let om = 2.0 * PI * n;
        assert_relative_eq!(
            s.s_omega(om),
            s.s_n(om / (2.0 * PI)) / (2.0 * PI),
            max_relative = 1e-14
        );
    }
    // conventions.md §3.4 worked check: v = 100 m/s, f = 10 Hz.
    assert_relative_eq!(s.w_f(10.0, 100.0), 4.05559e-8, max_relative = 1e-5);
    assert_relative_eq!(
        s.g_omega(2.0 * PI * 10.0, 100.0),
        6.45466e-9,
        max_relative = 1e-5
    );
    // time → space: the same variance whatever the representation
    let band = WavelengthBand::new(1.0, 80.0).unwrap();
    let v = 27.0;
    let var_n = adaptive_gauss_kronrod(|n| s.s_n(n), 1.0 / 80.0, 1.0, 1e-12);
    let var_f = adaptive_gauss_kronrod(|f| s.w_f(f, v), v / 80.0, v, 1e-12);
    let var_w = adaptive_gauss_kronrod(
        |w| s.g_omega(w, v),
        2.0 * PI * v / 80.0,
        2.0 * PI * v,
        1e-12,
    );
    let var = s.band_variance(&band);
    assert_relative_eq!(var_n, var, max_relative = 1e-10);
    assert_relative_eq!(var_f, var, max_relative = 1e-10);
    assert_relative_eq!(var_w, var, max_relative = 1e-10);
}

/// Independent reference: composite Simpson in ln Ω with 2·10⁵ panels per breakpoint segment
/// (error ~ h⁴, far below 1e-9 for these smooth segments).
fn simpson_log(s: &Spectrum, a: f64, b: f64) -> f64 {
    let mut edges = vec![a];
    edges.extend(
        s.breakpoints_rad_m()
            .into_iter()
            .filter(|&x| x > a && x < b),
    );
    edges.push(b);
    let mut total = 0.0;
    for w in edges.windows(2) {
        let (u0, u1) = (w[0].ln(), w[1].ln());
        let n = 200_000;
        let h = (u1 - u0) / n as f64;
        let g = |u: f64| s.s_omega(u.exp()) * u.exp();
        // End points nudged inside the segment: at a breakpoint S jumps (TB/T, ≤ 0.4 %).
        let mut acc = g(u0 + 1e-12) + g(u1 - 1e-12);
        for i in 1..n {
            acc += g(u0 + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        total += acc * h / 3.0;
    }
    total
}

/// Band variance of every entry over its valid band (and 1–80 m, 3–150 m for German ones)
/// against the independent high-resolution integration.
#[test]
fn band_variance_matches_independent_integration() {
    let params = BTreeMap::from([("a".to_string(), 1e-6)]);
    for e in cat().entries() {
        let p = if e.scenario_params.is_empty() {
            BTreeMap::new()
        } else {
            params.clone()
        };
        let s = e.instantiate(&p).unwrap();
        let mut bands = vec![WavelengthBand::new(e.lambda_min_m, e.lambda_max_m).unwrap()];
        if e.family == "german_high_speed" {
            bands.push(WavelengthBand::new(1.0, 80.0).unwrap());
            bands.push(WavelengthBand::new(3.0, 150.0).unwrap());
        }
        for b in bands {
            s.check_band(&b, false)
                .unwrap_or_else(|err| panic!("{}: {err}", e.id));
            let lib = s.band_variance(&b);
            let reference = simpson_log(&s, b.omega_lo_rad_m(), b.omega_hi_rad_m());
            assert_relative_eq!(lib, reference, max_relative = 1e-9);
            assert!(lib > 0.0);
        }
    }
}

/// Closed-form full-band variance of the German profile form, σ² = πAΩ_c/(2Ω_r(Ω_r + Ω_c)),
/// approached as the band widens (spectra.md §5.5).
#[test]
fn german_full_band_variance_closed_form() {
    let s = spectrum("german_low_vertical");
    let (a, oc, or) = (4.032e-7, 0.8246, 0.0206);
    let full = PI * a * oc / (2.0 * or * (or + oc));
    let wide = s.integral_rad_m(1e-9, 1e9);
    assert_relative_eq!(wide, full, max_relative = 1e-7);
}

#[test]
fn catalogue_has_the_required_ids_and_counts() {
    let c = cat();
    for id in [
        "german_low_vertical",
        "german_high_vertical",
        "german_low_alignment",
        "fra_class6_vertical",
        "fra_class1_vertical",
        "iso8608_a",
        "iso8608_c",
        "tbt3352_vertical",
        "snyder_wormley",
    ] {
        c.entry(id).unwrap();
    }
    let count = |fam: &str| c.entries().iter().filter(|e| e.family == fam).count();
    assert_eq!(count("german_high_speed"), 8);
    assert_eq!(count("fra_omega"), 24);
    assert_eq!(count("fra_fryba"), 6);
    assert_eq!(count("tbt_3352_2014"), 4);
    assert_eq!(count("china_trunk_7param"), 4);
    assert_eq!(count("iso_8608"), 8);
    assert_eq!(count("snyder_wormley"), 1);
}

/// G8: trunk-line entries reject λ_max > 50 m; requests outside the valid band fail unless
/// extrapolation is allowed; the pole of the trunk-line form is caught by the positivity check.
#[test]
fn band_and_positivity_checks_g8() {
    let trunk = spectrum("china_trunk_right_vertical");
    assert!(
        trunk
            .check_band(&WavelengthBand::new(2.0, 50.0).unwrap(), false)
            .is_ok()
    );
    let err = trunk
        .check_band(&WavelengthBand::new(2.0, 80.0).unwrap(), false)
        .unwrap_err()
        .to_string();
    assert!(err.contains("valid band"), "{err}");
    let err = trunk
        .check_band(&WavelengthBand::new(2.0, 80.0).unwrap(), true)
        .unwrap_err()
        .to_string();
    assert!(err.contains("positive"), "{err}");
    let tbt = spectrum("tbt3352_vertical");
    assert!(
        tbt.check_band(&WavelengthBand::new(2.0, 200.0).unwrap(), true)
            .is_ok()
    );
    assert!(
        tbt.check_band(&WavelengthBand::new(2.0, 250.0).unwrap(), true)
            .is_err()
    );
    assert!(
        tbt.check_band(&WavelengthBand::new(2.0, 200.0).unwrap(), false)
            .is_err()
    );
}

#[test]
fn unknown_spectrum_lists_available_ids() {
    let err = cat().entry("german_medium_vertical").unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("german_medium_vertical") && msg.contains("german_low_vertical"),
        "{msg}"
    );
    assert_eq!(err.exit_code(), 2);
}

fn parse_err(text: &str) -> String {
    catalogue::parse_file(text, Path::new("my.toml"))
        .unwrap_err()
        .to_string()
}

const GOOD: &str = r#"
schema_version = 1
family = "test"
[[spectrum]]
id = "x"
form = "german_profile"
component = "vertical"
level = "l"
variable = "rad/m"
sided = "one"
psd_unit = "m^2/(rad/m)"
quantity_unit = "m"
lambda_min_m = 1.0
lambda_max_m = 100.0
status = "literature value, verify against the standard"
status_note = ""
reference = ""
[spectrum.params]
a = { value = 4e-7, unit = "m^2*rad/m" }
omega_c = { value = 0.8, unit = "rad/m" }
omega_r = { value = 0.02, unit = "rad/m" }
"#;

#[test]
fn malformed_files_name_file_key_and_expectation() {
    assert_eq!(
        catalogue::parse_file(GOOD, Path::new("my.toml"))
            .unwrap()
            .len(),
        1
    );
    let m = parse_err(&GOOD.replace("\"m^2*rad/m\"", "\"m^2\""));
    assert!(
        m.contains("my.toml") && m.contains("params.a.unit") && m.contains("expected 'm^2*rad/m'"),
        "{m}"
    );
    let m = parse_err(&GOOD.replace("omega_r = { value = 0.02, unit = \"rad/m\" }\n", ""));
    assert!(m.contains("params.omega_r") && m.contains("missing"), "{m}");
    let m = parse_err(&GOOD.replace("form = \"german_profile\"", "form = \"german\""));
    assert!(
        m.contains("unknown form 'german'") && m.contains("german_profile"),
        "{m}"
    );
    let m = parse_err(&GOOD.replace("sided = \"one\"", "sided = \"one\"\ncolour = \"red\""));
    assert!(m.contains("my.toml") && m.contains("colour"), "{m}");
    let m = parse_err(&GOOD.replace("variable = \"rad/m\"", "variable = \"cycle/m\""));
    assert!(m.contains("variable") && m.contains("rad/m"), "{m}");
    let m = parse_err(&GOOD.replace("status = \"literature", "status = \"trust me, literature"));
    assert!(m.contains("status"), "{m}");
    let m = parse_err(&GOOD.replace("lambda_max_m = 100.0", "lambda_max_m = 0.5"));
    assert!(m.contains("lambda_min_m"), "{m}");
    let m = parse_err("schema_version = 1\nfamily = 3\n");
    assert!(m.contains("my.toml"), "{m}");
}
