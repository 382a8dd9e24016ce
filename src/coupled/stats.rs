//! Per-channel summary statistics of a passage (`summary.parquet`, analysis.md §16).

/// max, min, mean and RMS of one channel over the recorded samples.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelSummary {
    /// Channel name.
    pub channel: String,
    /// Unit of the channel (and of every statistic).
    pub quantity_unit: &'static str,
    /// Maximum.
    pub max: f64,
    /// Minimum.
    pub min: f64,
    /// Arithmetic mean.
    pub mean: f64,
    /// Root mean square √(Σx²/n).
    pub rms: f64,
}

impl ChannelSummary {
    /// Statistics of `values` (must be non-empty and finite; the runner guarantees both).
    pub fn of(channel: &str, quantity_unit: &'static str, values: &[f64]) -> Self {
        let n = values.len().max(1) as f64;
        let (mut max, mut min, mut sum, mut sum2) = (f64::MIN, f64::MAX, 0.0, 0.0);
        for &v in values {
            max = max.max(v);
            min = min.min(v);
            sum += v;
            sum2 += v * v;
        }
        Self {
            channel: channel.to_string(),
            quantity_unit,
            max,
            min,
            mean: sum / n,
            rms: (sum2 / n).sqrt(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_of_a_known_series() {
        let s = ChannelSummary::of("x_m", "m", &[1.0, -3.0, 2.0]);
        assert!((s.max - 2.0).abs() < 1e-15 && (s.min + 3.0).abs() < 1e-15);
        assert!(s.mean.abs() < 1e-15);
        assert!((s.rms - (14.0f64 / 3.0).sqrt()).abs() < 1e-15);
    }
}
