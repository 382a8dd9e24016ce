//! `comfort.parquet`: ride comfort at the carriage floor points (analysis.md §12, §16), per
//! passage and as the ensemble mean with a Student-t interval.

use std::path::Path;

use super::context::RunContext;
use super::reduce::{ChannelReduction, SPERLING_BAND_HZ, SpeedResult, comfort_point};
use crate::error::Result;
use crate::output::TableWriter;
use crate::output::parquet::{ColumnData, ColumnSpec};
use crate::units::{speed_label_km_h, unit};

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
type WithInterval = (f64, Option<f64>, Option<f64>);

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

/// Ride comfort at the carriage floor points (analysis.md §12, §16 `comfort`): one row per
/// passage, then the ensemble mean with its Student-t interval (realization = −1).
pub(super) fn write_comfort(
    path: &Path,
    results: &[SpeedResult],
    ctx: &RunContext,
    force: bool,
) -> Result<()> {
    let confidence = ctx.analysis.confidence_level;
    let mut md = ctx.metadata("comfort");
    md.set_f64("confidence_level", Some(confidence))
        .set(
            "comfort_method",
            "per passage from the Welch PSD of the total response (no mean subtraction); \
             ensemble mean with a Student-t interval",
        )
        .set(
            "comfort_points",
            "centre: carriage CG; front/rear: floor over the outermost air springs, z + s*theta",
        );
    let cols = [
        ColumnSpec::f64("speed_km_h", unit::KM_PER_H),
        ColumnSpec::f64("speed_m_s", unit::M_PER_S),
        ColumnSpec::utf8("point"),
        ColumnSpec::utf8("channel"),
        ColumnSpec::utf8("direction"),
        ColumnSpec::i64("realization").nullable(),
        ColumnSpec::i64("n_realizations"),
        ColumnSpec::f64("sperling_wz", unit::ONE),
        ColumnSpec::f64_nullable("sperling_wz_ci_low", unit::ONE),
        ColumnSpec::f64_nullable("sperling_wz_ci_high", unit::ONE),
        ColumnSpec::f64("sperling_f1_hz", unit::HZ),
        ColumnSpec::f64("sperling_f2_hz", unit::HZ),
        ColumnSpec::utf8("iso_weighting"),
        ColumnSpec::f64("iso_aw_m_s2", unit::M_PER_S2),
        ColumnSpec::f64_nullable("iso_aw_ci_low", unit::M_PER_S2),
        ColumnSpec::f64_nullable("iso_aw_ci_high", unit::M_PER_S2),
    ];
    let (f1, f2) = SPERLING_BAND_HZ;
    let mut w = TableWriter::create(path, &cols, &md, force)?;
    for s in results {
        for c in &s.channels {
            let (Some(point), Some(ens)) = (comfort_point(&c.name), comfort_summary(c, confidence))
            else {
                continue;
            };
            let mut rows: Vec<(Option<i64>, ComfortSummary)> = c
                .comfort
                .iter()
                .map(|(i, ci)| {
                    (
                        Some(*i as i64),
                        [(ci.sperling_wz, None, None), (ci.iso_aw_m_s2, None, None)],
                    )
                })
                .collect();
            // the ensemble row belongs to no realisation
            rows.push((None, ens));
            let n = rows.len();
            let col = |k: usize, f: fn(&WithInterval) -> Option<f64>| {
                ColumnData::F64Opt(rows.iter().map(|r| f(&r.1[k])).collect())
            };
            w.write(vec![
                ColumnData::F64(vec![speed_label_km_h(s.speed_m_s); n]),
                ColumnData::F64(vec![s.speed_m_s; n]),
                ColumnData::Utf8(vec![point.to_string(); n]),
                ColumnData::Utf8(vec![c.name.clone(); n]),
                ColumnData::Utf8(vec!["vertical".into(); n]),
                ColumnData::I64Opt(rows.iter().map(|r| r.0).collect()),
                ColumnData::I64(vec![c.comfort.len() as i64; n]),
                ColumnData::F64(rows.iter().map(|r| r.1[0].0).collect()),
                col(0, |v| v.1),
                col(0, |v| v.2),
                ColumnData::F64(vec![f1; n]),
                ColumnData::F64(vec![f2; n]),
                ColumnData::Utf8(vec!["Wk".into(); n]),
                ColumnData::F64(rows.iter().map(|r| r.1[1].0).collect()),
                col(1, |v| v.1),
                col(1, |v| v.2),
            ])?;
        }
    }
    w.finish()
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
