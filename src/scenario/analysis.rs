//! The `[analysis]` section: what `maglev run` reduces and against which levels
//! (analysis.md §6–§11, §16). Every key is documented in [`super::docs::KEYS`].

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Barrier of an exceedance level (analysis.md §11).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Barrier {
    /// x > b (window maximum above b; up-crossings of b).
    Upper,
    /// x < b (window minimum below b; down-crossings of b).
    Lower,
    /// |x| > b (window absolute maximum above b; up-crossings of b and down-crossings of −b).
    Abs,
}

impl Barrier {
    /// Name in files.
    pub fn as_str(self) -> &'static str {
        match self {
            Barrier::Upper => "upper",
            Barrier::Lower => "lower",
            Barrier::Abs => "abs",
        }
    }

    /// Parses a name written by [`as_str`](Self::as_str).
    pub fn parse(s: &str) -> Option<Self> {
        [Barrier::Upper, Barrier::Lower, Barrier::Abs]
            .into_iter()
            .find(|b| b.as_str() == s)
    }
}

/// The design barrier of a channel by its physics (conventions.md §2: z up, gap = rail − magnet):
/// deflections (`*_disp_m` of a span) are downward, so `lower`; the absolute gap closes, so
/// `lower`; forces and currents load the guideway and the magnet, so `upper`; accelerations,
/// gap deviations, rotations and vehicle displacements oscillate about equilibrium, so `abs`.
/// Overridden per channel by `[analysis.barriers]`.
pub fn physical_barrier(channel: &str) -> Barrier {
    let span_deflection = channel.starts_with("span") && channel.ends_with("_disp_m");
    if span_deflection || channel.ends_with("_gap_m") {
        Barrier::Lower
    } else if channel.ends_with("_force_n") || channel.ends_with("_current_a") {
        Barrier::Upper
    } else {
        Barrier::Abs
    }
}

/// An engineering limit: a threshold of one channel, in the channel's SI unit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Limit {
    /// Channel name, as in `maglev simulate`'s time series.
    pub channel: String,
    /// Barrier type.
    pub barrier: Barrier,
    /// Threshold b in the channel's unit (the suffix of its name); > 0 for `abs`.
    pub threshold: f64,
}

/// Resolved analysis settings (defaults filled in).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AnalysisConfig {
    /// Channels to reduce; `None` = the default set (see `maglev run`).
    pub channels: Option<Vec<String>>,
    /// Default levels k (in σ of the random part, above the ensemble mean).
    pub levels_sigma: Vec<f64>,
    /// Exceedance probability of the design value.
    pub design_p_exceed: f64,
    /// Confidence level of every interval.
    pub confidence_level: f64,
    /// Scenario limits (absolute levels).
    pub limits: Vec<Limit>,
    /// Largest bin spacing of the run's PSDs [Hz] (nperseg = ⌈fs/Δf⌉, at most the window).
    pub psd_resolution_hz: f64,
    /// Design barriers chosen in the scenario, overriding [`physical_barrier`].
    #[serde(default)]
    pub barriers: std::collections::BTreeMap<String, Barrier>,
    /// Zero-phase low-pass cut-off [Hz] of each analysed acceleration channel (analysis.md §1.1),
    /// resolved by `maglev run` from the guideway: deck accelerations max(30 Hz, 1.5 f₁, f₃),
    /// vehicle accelerations 30 Hz.
    #[serde(default)]
    pub lowpass_hz: std::collections::BTreeMap<String, f64>,
    /// The comfort point (`centre`, `front`, `rear`) of each analysed channel that is one,
    /// resolved by `maglev run` from the roles the vehicle gives its channels (analysis.md §12.1).
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub comfort_points: std::collections::BTreeMap<String, String>,
}

/// Default PSD bin spacing of `maglev run` [Hz]: fine enough to separate the car's body modes
/// (about 1.5 and 2 Hz) and the bare and loaded span frequencies (7.13 and 6.68 Hz, 0.45 Hz
/// apart: three bins, beyond the Hann main lobe's half width of two bins).
pub const DEFAULT_PSD_RESOLUTION_HZ: f64 = 0.125;

/// Default σ-levels k = 1.0, 1.5, …, 5.0 (analysis.md §11).
pub const DEFAULT_LEVELS_SIGMA: [f64; 9] = [1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0];

impl Default for AnalysisConfig {
    fn default() -> Self {
        Self {
            channels: None,
            levels_sigma: DEFAULT_LEVELS_SIGMA.to_vec(),
            design_p_exceed: 0.05,
            confidence_level: 0.95,
            limits: Vec::new(),
            psd_resolution_hz: DEFAULT_PSD_RESOLUTION_HZ,
            barriers: Default::default(),
            lowpass_hz: Default::default(),
            comfort_points: Default::default(),
        }
    }
}

/// The TOML shape of `[analysis]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawAnalysis {
    channels: Option<Vec<String>>,
    levels_sigma: Option<Vec<f64>>,
    design_p_exceed: Option<f64>,
    confidence_level: Option<f64>,
    #[serde(default)]
    limits: Vec<Limit>,
    psd_resolution_hz: Option<f64>,
    #[serde(default)]
    barriers: std::collections::BTreeMap<String, Barrier>,
}

fn open_unit(key: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 && v < 1.0 {
        Ok(v)
    } else {
        Err(Error::invalid(key, v, "must be in (0, 1)"))
    }
}

impl RawAnalysis {
    pub(super) fn into_config(self) -> Result<AnalysisConfig> {
        let d = AnalysisConfig::default();
        if let Some(c) = &self.channels {
            if c.is_empty() {
                return Err(Error::invalid(
                    "analysis.channels",
                    "[]",
                    "list at least one channel, or leave the key out for the default set",
                ));
            }
            if let Some(dup) = c.iter().enumerate().find(|(i, n)| c[..*i].contains(n)) {
                return Err(Error::invalid(
                    "analysis.channels",
                    dup.1,
                    "each channel at most once",
                ));
            }
        }
        let levels = self.levels_sigma.unwrap_or(d.levels_sigma);
        if levels
            .iter()
            .any(|k| !(k.is_finite() && *k > 0.0 && *k <= 8.0))
            || levels.windows(2).any(|w| w[0] >= w[1])
        {
            return Err(Error::invalid(
                "analysis.levels_sigma",
                format!("{levels:?}"),
                "strictly ascending multiples of σ in (0, 8]",
            ));
        }
        for (i, l) in self.limits.iter().enumerate() {
            if !l.threshold.is_finite() || (l.barrier == Barrier::Abs && l.threshold <= 0.0) {
                return Err(Error::invalid(
                    format!("analysis.limits[{i}].threshold"),
                    l.threshold,
                    "a finite level in the channel's unit; > 0 for barrier = \"abs\"",
                ));
            }
        }
        Ok(AnalysisConfig {
            channels: self.channels,
            levels_sigma: levels,
            design_p_exceed: open_unit(
                "analysis.design_p_exceed",
                self.design_p_exceed.unwrap_or(d.design_p_exceed),
            )?,
            confidence_level: open_unit(
                "analysis.confidence_level",
                self.confidence_level.unwrap_or(d.confidence_level),
            )?,
            limits: self.limits,
            psd_resolution_hz: match self.psd_resolution_hz.unwrap_or(d.psd_resolution_hz) {
                v if v.is_finite() && v > 0.0 && v <= 10.0 => v,
                v => {
                    return Err(Error::invalid(
                        "analysis.psd_resolution_hz",
                        v,
                        "a bin spacing in (0, 10] Hz",
                    ));
                }
            },
            barriers: self.barriers,
            lowpass_hz: Default::default(),
            comfort_points: Default::default(),
        })
    }
}

impl AnalysisConfig {
    /// The design barrier of `channel`: the scenario's choice, else its [`physical_barrier`].
    pub fn barrier(&self, channel: &str) -> Barrier {
        self.barriers
            .get(channel)
            .copied()
            .unwrap_or_else(|| physical_barrier(channel))
    }

    /// Checks that every named channel is one of `available`; the error names the key.
    pub fn check_channels(&self, available: &[String]) -> Result<()> {
        let named = self
            .channels
            .iter()
            .flatten()
            .map(|c| ("analysis.channels".to_string(), c))
            .chain(
                self.limits
                    .iter()
                    .enumerate()
                    .map(|(i, l)| (format!("analysis.limits[{i}].channel"), &l.channel)),
            )
            .chain(
                self.barriers
                    .keys()
                    .map(|c| (format!("analysis.barriers.{c}"), c)),
            );
        for (key, c) in named {
            if !available.contains(c) {
                return Err(Error::invalid(
                    key,
                    c,
                    format!(
                        "not a channel of this scenario; its channels are {}",
                        available.join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }
}
