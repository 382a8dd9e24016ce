//! The closed forms of the catalogue (spectra.md §2.2), evaluated in the units their source prints.
//!
//! Each form knows the unit its parameters must carry, the independent variable of its printed
//! formula and the unit of the printed value. [`Form::eval_printed`] evaluates the printed formula
//! as printed; the conversion to SI per rad/m happens once, in [`super::Spectrum::s_omega`]
//! (rule 1.2: never convert parameters one by one).

use std::collections::BTreeMap;

/// The variable of a printed formula.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Variable {
    /// Ω in rad/m
    #[serde(rename = "rad/m")]
    RadPerM,
    /// n in cycle/m
    #[serde(rename = "cycle/m")]
    CyclePerM,
}

impl Variable {
    /// The unit string as written in the data files.
    pub fn unit(self) -> &'static str {
        match self {
            Variable::RadPerM => "rad/m",
            Variable::CyclePerM => "cycle/m",
        }
    }
}

/// A closed-form spectrum with its parameters in printed units.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "form", rename_all = "snake_case")]
pub enum Form {
    /// S(Ω) = A Ω_c² / ((Ω² + Ω_r²)(Ω² + Ω_c²)), m²/(rad/m).
    GermanProfile {
        /// A, m²·rad/m
        a: f64,
        /// Ω_c, rad/m
        omega_c: f64,
        /// Ω_r, rad/m
        omega_r: f64,
    },
    /// S(Ω) = (A/b²) Ω_c² Ω² / ((Ω² + Ω_r²)(Ω² + Ω_c²)(Ω² + Ω_s²)), rad²/(rad/m).
    GermanCrosslevel {
        /// A, m²·rad/m
        a: f64,
        /// half distance between the running lines, m
        b: f64,
        /// Ω_c, rad/m
        omega_c: f64,
        /// Ω_r, rad/m
        omega_r: f64,
        /// Ω_s, rad/m
        omega_s: f64,
    },
    /// S(Ω) = A Ω_c² Ω² / ((Ω² + Ω_r²)(Ω² + Ω_c²)(Ω² + Ω_s²)), m²/(rad/m).
    GermanGauge {
        /// A, m²·rad/m
        a: f64,
        /// Ω_c, rad/m
        omega_c: f64,
        /// Ω_r, rad/m
        omega_r: f64,
        /// Ω_s, rad/m
        omega_s: f64,
    },
    /// S(Ω) = k A Ω_c² / (Ω² (Ω² + Ω_c²)), cm²/(rad/m).
    FraProfile {
        /// k, 1
        k: f64,
        /// A, cm²·rad/m
        a: f64,
        /// Ω_c, rad/m
        omega_c: f64,
    },
    /// S(Ω) = 4 k A_v Ω_c² / ((Ω² + Ω_c²)(Ω² + Ω_s²)), cm²/(rad/m).
    FraCrosslevel {
        /// k, 1
        k: f64,
        /// A_v, cm²·rad/m
        a: f64,
        /// Ω_c, rad/m
        omega_c: f64,
        /// Ω_s, rad/m
        omega_s: f64,
    },
    /// S(n) = A Ω2² (n² + Ω1²) / (n⁴ (n² + Ω2²)), m²/(cycle/m); Ω1, Ω2 are in cycle/m.
    FrybaFra {
        /// A, m
        a: f64,
        /// Ω1, cycle/m
        n1: f64,
        /// Ω2, cycle/m
        n2: f64,
    },
    /// S(n) = A_i / n^{k_i} on [n_{i−1}, n_i) (n_0 = 0, last segment open), mm²/(cycle/m).
    PowerLawPiecewise {
        /// breakpoints n_1 < … < n_{m−1}, cycle/m
        breaks: Vec<f64>,
        /// A_i, the value at n = 1 cycle/m, mm²/(cycle/m)
        a: Vec<f64>,
        /// exponents k_i
        k: Vec<f64>,
    },
    /// S(n) = A (n² + B n + C) / (n⁴ + D n³ + E n² + F n + G), mm²/(cycle/m).
    Rational7 {
        /// coefficients A … G
        coefficients: [f64; 7],
    },
    /// G(n) = G0 (n/n0)^(−w), m²/(cycle/m).
    Iso8608 {
        /// G0, m²/(cycle/m)
        g0: f64,
        /// n0, cycle/m
        n0: f64,
        /// w
        w: f64,
    },
    /// S(Ω) = A / Ω², m²/(rad/m); A is supplied by the scenario.
    InverseSquare {
        /// A, m²·rad/m
        a: f64,
    },
}

/// What a form expects of its data-file entry.
pub struct FormSignature {
    /// Printed variable.
    pub variable: Variable,
    /// Unit of the printed value.
    pub psd_unit: &'static str,
    /// Unit of the underlying quantity.
    pub quantity_unit: &'static str,
    /// (parameter name, expected unit tag, list-valued?)
    pub params: &'static [(&'static str, &'static str, bool)],
}

const AREA_RAD_M: &str = "m^2*rad/m";

/// Whether parameter `name` of form `form` must be positive: every amplitude, frequency, break
/// and length is; only the rational7 coefficients and the exponents of `power_law_piecewise`
/// and ISO 8608 (`w`) may take any finite value.
pub fn param_must_be_positive(form: &str, name: &str) -> bool {
    !matches!(
        (form, name),
        ("rational7", _) | ("power_law_piecewise", "k") | ("iso8608", "w")
    )
}

/// The signature of the form named `name`, or `None` if no such form exists.
pub fn signature(name: &str) -> Option<FormSignature> {
    use Variable::*;
    let s = |variable, psd_unit, quantity_unit, params| FormSignature {
        variable,
        psd_unit,
        quantity_unit,
        params,
    };
    Some(match name {
        "german_profile" => s(
            RadPerM,
            "m^2/(rad/m)",
            "m",
            &[
                ("a", AREA_RAD_M, false),
                ("omega_c", "rad/m", false),
                ("omega_r", "rad/m", false),
            ],
        ),
        "german_crosslevel" => s(
            RadPerM,
            "rad^2/(rad/m)",
            "rad",
            &[
                ("a", AREA_RAD_M, false),
                ("b", "m", false),
                ("omega_c", "rad/m", false),
                ("omega_r", "rad/m", false),
                ("omega_s", "rad/m", false),
            ],
        ),
        "german_gauge" => s(
            RadPerM,
            "m^2/(rad/m)",
            "m",
            &[
                ("a", AREA_RAD_M, false),
                ("omega_c", "rad/m", false),
                ("omega_r", "rad/m", false),
                ("omega_s", "rad/m", false),
            ],
        ),
        "fra_profile" => s(
            RadPerM,
            "cm^2/(rad/m)",
            "m",
            &[
                ("k", "1", false),
                ("a", "cm^2*rad/m", false),
                ("omega_c", "rad/m", false),
            ],
        ),
        "fra_crosslevel" => s(
            RadPerM,
            "cm^2/(rad/m)",
            "m",
            &[
                ("k", "1", false),
                ("a", "cm^2*rad/m", false),
                ("omega_c", "rad/m", false),
                ("omega_s", "rad/m", false),
            ],
        ),
        "fryba_fra" => s(
            CyclePerM,
            "m^2/(cycle/m)",
            "m",
            &[
                ("a", "m", false),
                ("n1", "cycle/m", false),
                ("n2", "cycle/m", false),
            ],
        ),
        "power_law_piecewise" => s(
            CyclePerM,
            "mm^2/(cycle/m)",
            "m",
            &[
                ("breaks", "cycle/m", true),
                ("a", "mm^2/(cycle/m)", true),
                ("k", "1", true),
            ],
        ),
        "rational7" => s(
            CyclePerM,
            "mm^2/(cycle/m)",
            "m",
            &[
                ("a", "1", false),
                ("b", "1", false),
                ("c", "1", false),
                ("d", "1", false),
                ("e", "1", false),
                ("f", "1", false),
                ("g", "1", false),
            ],
        ),
        "iso8608" => s(
            CyclePerM,
            "m^2/(cycle/m)",
            "m",
            &[
                ("g0", "m^2/(cycle/m)", false),
                ("n0", "cycle/m", false),
                ("w", "1", false),
            ],
        ),
        "inverse_square" => s(RadPerM, "m^2/(rad/m)", "m", &[("a", AREA_RAD_M, false)]),
        _ => return None,
    })
}

/// Names of all forms, for error messages.
pub const FORM_NAMES: &[&str] = &[
    "german_profile",
    "german_crosslevel",
    "german_gauge",
    "fra_profile",
    "fra_crosslevel",
    "fryba_fra",
    "power_law_piecewise",
    "rational7",
    "iso8608",
    "inverse_square",
];

/// Parameter values by name, already checked against the signature (scalars as 1-element lists).
pub type ParamValues = BTreeMap<String, Vec<f64>>;

impl Form {
    /// Builds the form `name` from checked parameter values. The caller guarantees every
    /// parameter of [`signature`] is present with the right arity; list lengths are checked here.
    pub fn build(name: &str, p: &ParamValues) -> Result<Form, String> {
        let s = |k: &str| p[k][0];
        Ok(match name {
            "german_profile" => Form::GermanProfile {
                a: s("a"),
                omega_c: s("omega_c"),
                omega_r: s("omega_r"),
            },
            "german_crosslevel" => Form::GermanCrosslevel {
                a: s("a"),
                b: s("b"),
                omega_c: s("omega_c"),
                omega_r: s("omega_r"),
                omega_s: s("omega_s"),
            },
            "german_gauge" => Form::GermanGauge {
                a: s("a"),
                omega_c: s("omega_c"),
                omega_r: s("omega_r"),
                omega_s: s("omega_s"),
            },
            "fra_profile" => Form::FraProfile {
                k: s("k"),
                a: s("a"),
                omega_c: s("omega_c"),
            },
            "fra_crosslevel" => Form::FraCrosslevel {
                k: s("k"),
                a: s("a"),
                omega_c: s("omega_c"),
                omega_s: s("omega_s"),
            },
            "fryba_fra" => Form::FrybaFra {
                a: s("a"),
                n1: s("n1"),
                n2: s("n2"),
            },
            "power_law_piecewise" => {
                let (breaks, a, k) = (p["breaks"].clone(), p["a"].clone(), p["k"].clone());
                if a.len() != breaks.len() + 1 || k.len() != a.len() {
                    return Err(format!(
                        "power_law_piecewise needs m values of a and k and m − 1 breaks; got {} a, {} k, {} breaks",
                        a.len(),
                        k.len(),
                        breaks.len()
                    ));
                }
                if breaks.windows(2).any(|w| w[0] >= w[1])
                    || breaks.first().is_some_and(|&b| b <= 0.0)
                {
                    return Err("breaks must be positive and strictly ascending".into());
                }
                Form::PowerLawPiecewise { breaks, a, k }
            }
            "rational7" => Form::Rational7 {
                coefficients: [s("a"), s("b"), s("c"), s("d"), s("e"), s("f"), s("g")],
            },
            "iso8608" => Form::Iso8608 {
                g0: s("g0"),
                n0: s("n0"),
                w: s("w"),
            },
            "inverse_square" => Form::InverseSquare { a: s("a") },
            other => return Err(format!("unknown form '{other}'")),
        })
    }

    /// The printed formula at `x` in the printed variable, value in the printed unit.
    pub fn eval_printed(&self, x: f64) -> f64 {
        let x2 = x * x;
        match *self {
            Form::GermanProfile {
                a,
                omega_c,
                omega_r,
            } => a * omega_c * omega_c / ((x2 + omega_r * omega_r) * (x2 + omega_c * omega_c)),
            Form::GermanCrosslevel {
                a,
                b,
                omega_c,
                omega_r,
                omega_s,
            } => {
                (a / (b * b)) * omega_c * omega_c * x2
                    / ((x2 + omega_r * omega_r)
                        * (x2 + omega_c * omega_c)
                        * (x2 + omega_s * omega_s))
            }
            Form::GermanGauge {
                a,
                omega_c,
                omega_r,
                omega_s,
            } => {
                a * omega_c * omega_c * x2
                    / ((x2 + omega_r * omega_r)
                        * (x2 + omega_c * omega_c)
                        * (x2 + omega_s * omega_s))
            }
            Form::FraProfile { k, a, omega_c } => {
                k * a * omega_c * omega_c / (x2 * (x2 + omega_c * omega_c))
            }
            Form::FraCrosslevel {
                k,
                a,
                omega_c,
                omega_s,
            } => {
                4.0 * k * a * omega_c * omega_c
                    / ((x2 + omega_c * omega_c) * (x2 + omega_s * omega_s))
            }
            Form::FrybaFra { a, n1, n2 } => {
                a * n2 * n2 * (x2 + n1 * n1) / (x2 * x2 * (x2 + n2 * n2))
            }
            Form::PowerLawPiecewise {
                ref breaks,
                ref a,
                ref k,
            } => {
                let seg = breaks.partition_point(|&b| b <= x);
                a[seg] / x.powf(k[seg])
            }
            Form::Rational7 {
                coefficients: [a, b, c, d, e, f, g],
            } => a * (x2 + b * x + c) / (x2 * x2 + d * x2 * x + e * x2 + f * x + g),
            Form::Iso8608 { g0, n0, w } => g0 * (x / n0).powf(-w),
            Form::InverseSquare { a } => a / x2,
        }
    }

    /// Points in the printed variable where the formula is not smooth (segment breaks).
    pub fn breakpoints_printed(&self) -> &[f64] {
        match self {
            Form::PowerLawPiecewise { breaks, .. } => breaks,
            _ => &[],
        }
    }
}
