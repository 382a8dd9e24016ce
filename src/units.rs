//! Unit strings and the conversions allowed at the boundary (conventions.md §1).
//!
//! Physics code never converts km/h, mm or degrees; scenario loaders and CLI parsers call these
//! functions once. Unit strings are held here as constants, not built at call sites.

/// Unit strings (conventions.md §1.4), used in Parquet field metadata.
pub mod unit {
    /// metre
    pub const M: &str = "m";
    /// second
    pub const S: &str = "s";
    /// hertz
    pub const HZ: &str = "Hz";
    /// cycle per metre (spatial frequency)
    pub const CYCLE_PER_M: &str = "cycle/m";
    /// radian per metre (spatial circular frequency)
    pub const RAD_PER_M: &str = "rad/m";
    /// radian per second
    pub const RAD_PER_S: &str = "rad/s";
    /// radian
    pub const RAD: &str = "rad";
    /// radian per second squared
    pub const RAD_PER_S2: &str = "rad/s^2";
    /// metre per second
    pub const M_PER_S: &str = "m/s";
    /// metre per second squared
    pub const M_PER_S2: &str = "m/s^2";
    /// newton
    pub const N: &str = "N";
    /// ampere
    pub const A: &str = "A";
    /// dimensionless
    pub const ONE: &str = "1";
    /// kilometre per hour, only for label columns that repeat a boundary value (conventions.md §1.2)
    pub const KM_PER_H: &str = "km/h";
}

/// km/h → m/s.
pub fn km_h_to_m_s(speed_km_h: f64) -> f64 {
    speed_km_h / 3.6
}

/// m/s → km/h (for labels and printed tables only).
pub fn m_s_to_km_h(speed_m_s: f64) -> f64 {
    speed_m_s * 3.6
}

/// The km/h label of a speed given in km/h and converted to m/s: m/s → km/h rounded to 9
/// decimals, which recovers the value the user wrote (60, not 60.00000000000001) for any input
/// with at most 9 decimals, since the round trip errs by an ulp only.
pub fn speed_label_km_h(speed_m_s: f64) -> f64 {
    let v = m_s_to_km_h(speed_m_s);
    let scaled = (v * 1e9).round();
    if scaled.is_finite() && scaled.abs() < 2f64.powi(53) {
        scaled / 1e9
    } else {
        v
    }
}

/// mm → m.
pub fn mm_to_m(value_mm: f64) -> f64 {
    value_mm * 1e-3
}

/// degrees → radians.
pub fn deg_to_rad(value_deg: f64) -> f64 {
    value_deg.to_radians()
}

/// Unit of a density of a quantity in `quantity_unit` per `frequency_unit`: `U^2/F`
/// with parentheses where the grammar needs them, e.g. `(m/s^2)^2/Hz`, `m^2/(cycle/m)`.
pub fn psd_unit(quantity_unit: &str, frequency_unit: &str) -> String {
    let q = if quantity_unit.contains(['/', '*']) {
        format!("({quantity_unit})")
    } else {
        quantity_unit.to_string()
    };
    let f = if frequency_unit.contains(['/', '*']) {
        format!("({frequency_unit})")
    } else {
        frequency_unit.to_string()
    };
    format!("{q}^2/{f}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn psd_units_follow_the_grammar() {
        assert_eq!(psd_unit("m", "Hz"), "m^2/Hz");
        assert_eq!(psd_unit("m/s^2", "Hz"), "(m/s^2)^2/Hz");
        assert_eq!(psd_unit("m", "cycle/m"), "m^2/(cycle/m)");
        assert_eq!(psd_unit("rad", "rad/m"), "rad^2/(rad/m)");
    }

    #[test]
    fn boundary_conversions_round_trip() {
        approx::assert_relative_eq!(m_s_to_km_h(km_h_to_m_s(100.0)), 100.0, max_relative = 1e-15);
        approx::assert_relative_eq!(km_h_to_m_s(360.0), 100.0, max_relative = 1e-15);
        approx::assert_relative_eq!(mm_to_m(8.0), 0.008, max_relative = 1e-15);
        approx::assert_relative_eq!(
            deg_to_rad(180.0),
            std::f64::consts::PI,
            max_relative = 1e-15
        );
    }

    proptest::proptest! {
        /// Any speed written with up to 3 decimals below 10 000 km/h comes back bit for bit.
        #[test]
        fn speed_labels_are_the_written_values(millis in 1u64..10_000_000) {
            let written = millis as f64 / 1000.0;
            let label = speed_label_km_h(km_h_to_m_s(written));
            proptest::prop_assert_eq!(label.to_bits(), written.to_bits());
        }
    }

    #[test]
    fn speed_label_of_60_km_h_is_60() {
        assert_eq!(
            speed_label_km_h(km_h_to_m_s(60.0)).to_bits(),
            60f64.to_bits()
        );
        // the raw round trip is an ulp off, which is why labels are rounded
        assert_ne!(m_s_to_km_h(km_h_to_m_s(60.0)).to_bits(), 60f64.to_bits());
    }
}
