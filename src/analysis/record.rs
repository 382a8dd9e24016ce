//! Record handling (analysis.md §1).

use crate::error::{Error, Result};

/// Sampling rate from a time (or station) column, which must be uniform:
/// with Δt̄ = (t_last − t_first)/(N − 1), every step satisfies |Δt_k − Δt̄| ≤ 0.01 Δt̄; fs = 1/Δt̄.
/// `column` names the column in error messages; the first bad index is reported.
pub fn uniform_rate(t: &[f64], column: &str) -> Result<f64> {
    if t.len() < 2 {
        return Err(Error::invalid(
            format!("column '{column}'"),
            t.len(),
            "needs at least 2 samples to give a sampling rate",
        ));
    }
    let mean_step = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    if !(mean_step.is_finite() && mean_step > 0.0) {
        return Err(Error::invalid(
            format!("column '{column}'"),
            mean_step,
            "must increase (mean step > 0)",
        ));
    }
    if let Some(k) = t.windows(2).position(|w| {
        let deviation = (w[1] - w[0] - mean_step).abs();
        deviation.is_nan() || deviation > 0.01 * mean_step
    }) {
        return Err(Error::invalid(
            format!("column '{column}'"),
            format!(
                "step {} from index {k} to {} (mean step {mean_step})",
                t[k + 1] - t[k],
                k + 1
            ),
            "samples must be uniformly spaced to within 1 % of the mean step",
        ));
    }
    Ok(1.0 / mean_step)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_and_non_uniform_columns() {
        let t: Vec<f64> = (0..100).map(|k| k as f64 * 0.01).collect();
        approx::assert_relative_eq!(
            uniform_rate(&t, "t_s").unwrap(),
            100.0,
            max_relative = 1e-12
        );
        let mut bad = t.clone();
        bad[40] += 0.003;
        let e = uniform_rate(&bad, "t_s").unwrap_err().to_string();
        assert!(e.contains("index 39") && e.contains("t_s"), "{e}");
        assert!(uniform_rate(&[1.0], "t_s").is_err());
    }
}
