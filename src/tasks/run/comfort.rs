//! The rows of `comfort.parquet` (written by `tables`): ride comfort at the carriage floor
//! points (analysis.md §12, §16), per passage and as the ensemble mean with a Student-t interval.

use super::reduce::{ChannelReduction, SpeedResult};

/// Mean of per-passage values with its Student-t interval at `confidence` (`None` bounds for
/// fewer than two values): (mean, low, high).
fn mean_interval(v: &[f64], confidence: f64) -> WithInterval {
    use statrs::distribution::{ContinuousCDF, StudentsT};
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return (mean, None, None);
    }
    let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let t = StudentsT::new(0.0, 1.0, n - 1.0)
        .expect("n ≥ 2")
        .inverse_cdf(0.5 + confidence / 2.0);
    let h = t * sd / n.sqrt();
    (mean, Some(mean - h), Some(mean + h))
}

/// A value with an optional interval: (value, low, high).
pub type WithInterval = (f64, Option<f64>, Option<f64>);

/// Ensemble comfort of a comfort-point channel: (W_z, a_w) means with intervals.
type ComfortSummary = [WithInterval; 2];

pub(super) fn comfort_summary(c: &ChannelReduction, confidence: f64) -> Option<ComfortSummary> {
    if c.comfort.is_empty() {
        return None;
    }
    let wz: Vec<f64> = c.comfort.iter().map(|p| p.1.sperling_wz).collect();
    let aw: Vec<f64> = c.comfort.iter().map(|p| p.1.iso_aw_m_s2).collect();
    Some([
        mean_interval(&wz, confidence),
        mean_interval(&aw, confidence),
    ])
}

/// One row of `comfort.parquet` (analysis.md §12, §16 `comfort`): a passage's indices at a
/// comfort point, or the ensemble mean with its Student-t interval (`realization` = `None`).
#[derive(Debug, Clone, PartialEq)]
pub struct ComfortRow {
    /// Speed, m/s.
    pub speed_m_s: f64,
    /// Comfort point (centre, front, rear).
    pub point: String,
    /// Its acceleration channel.
    pub channel: String,
    /// The passage, or `None` for the ensemble row.
    pub realization: Option<i64>,
    /// Passages in the ensemble.
    pub n_realizations: u64,
    /// Sperling W_z (with its interval on the ensemble row).
    pub sperling_wz: WithInterval,
    /// ISO 2631-1 a_w [m/s²] (with its interval on the ensemble row).
    pub iso_aw_m_s2: WithInterval,
}

/// Ride comfort at the carriage floor points: per speed and comfort point one row per passage,
/// then the ensemble row.
pub(super) fn comfort_rows(results: &[SpeedResult], confidence: f64) -> Vec<ComfortRow> {
    let mut rows = Vec::new();
    for s in results {
        for c in &s.channels {
            let (Some(point), Some([wz, aw])) =
                (c.comfort_point.clone(), comfort_summary(c, confidence))
            else {
                continue;
            };
            let row = |realization, sperling_wz, iso_aw_m_s2| ComfortRow {
                speed_m_s: s.speed_m_s,
                point: point.clone(),
                channel: c.name.clone(),
                realization,
                n_realizations: c.comfort.len() as u64,
                sperling_wz,
                iso_aw_m_s2,
            };
            for (i, ci) in &c.comfort {
                rows.push(row(
                    Some(*i as i64),
                    (ci.sperling_wz, None, None),
                    (ci.iso_aw_m_s2, None, None),
                ));
            }
            rows.push(row(None, wz, aw));
        }
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Student-t interval: n = 4 values 1..4, t₀.₉₇₅(3) = 3.182446, half-width t·s/√n = 2.054260.
    #[test]
    fn mean_interval_is_student_t() {
        let (m, lo, hi) = mean_interval(&[1.0, 2.0, 3.0, 4.0], 0.95);
        let h = 3.182446 * (5.0f64 / 3.0).sqrt() / 2.0;
        assert!((m - 2.5).abs() < 1e-15);
        assert!((lo.unwrap() - (2.5 - h)).abs() < 1e-6 && (hi.unwrap() - (2.5 + h)).abs() < 1e-6);
        assert_eq!(mean_interval(&[1.0], 0.95), (1.0, None, None));
    }
}
