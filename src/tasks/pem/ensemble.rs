//! The Monte Carlo counterpart of σ(t): the ensemble mean and variance per time sample of N
//! passages of `maglev run` (same realisations, same set-up), the check of the pseudo-excitation
//! method and the band of its plot.

use std::ops::Range;

use crate::error::{Error, Result};
use crate::pem::central_rate;
use crate::scenario::Scenario;
use crate::scenario::passage::PreparedPassage;
use crate::spectra::Catalogue;
use crate::vehicle::{ChannelSpec, EventKind};

/// Ensemble statistics per time sample.
#[derive(Debug, Clone, PartialEq)]
pub struct EnsembleSigma {
    /// Sample times [s].
    pub t_s: Vec<f64>,
    /// Channels.
    pub channels: Vec<ChannelSpec>,
    /// Passages.
    pub n: u64,
    /// Ensemble mean per channel and sample.
    pub mean: Vec<Vec<f64>>,
    /// Unbiased ensemble variance (n − 1) per channel and sample.
    pub variance: Vec<Vec<f64>>,
    /// Unbiased ensemble variance of the central-difference rate.
    pub rate_variance: Vec<Vec<f64>>,
    /// Fraction of magnet-steps with a clamped current, over all passages.
    pub clamped_fraction: f64,
}

/// Welford sums in realisation order (bit-identical for any thread count).
struct Accumulator {
    n: u64,
    mean: Vec<Vec<f64>>,
    m2: Vec<Vec<f64>>,
    rate_mean: Vec<Vec<f64>>,
    rate_m2: Vec<Vec<f64>>,
    clamped: u64,
    magnet_steps: u64,
}

/// Mean and variance per sample over passages of realisations `indices` of `seed` at
/// `speed_m_s`, for `channels`; a passage that ends in contact or divergence is an error.
pub fn monte_carlo_sigma(
    scenario: &Scenario,
    catalogue: &Catalogue,
    speed_m_s: f64,
    seed: u64,
    indices: Range<u64>,
    channels: &[String],
) -> Result<EnsembleSigma> {
    if indices.end < indices.start + 2 {
        return Err(Error::invalid(
            "--monte-carlo",
            indices.end.saturating_sub(indices.start),
            "an ensemble variance needs at least 2 passages",
        ));
    }
    let mut acc: Option<Accumulator> = None;
    let mut spec: Option<(Vec<f64>, Vec<ChannelSpec>)> = None;
    let work = |_: &mut (), i: u64| {
        PreparedPassage::new(scenario, catalogue, speed_m_s, Some((seed, i)))?.run()
    };
    let consume = |_: u64, r: crate::coupled::PassageResult| -> Result<()> {
        let idx: Vec<usize> = channels
            .iter()
            .map(|c| {
                r.channels
                    .iter()
                    .position(|s| &s.name == c)
                    .ok_or_else(|| Error::invalid("channel", c, "not a channel of this passage"))
            })
            .collect::<Result<_>>()?;
        let n_t = r.t_s.len();
        let dt = if n_t > 1 { r.t_s[1] - r.t_s[0] } else { 1.0 };
        let a = acc.get_or_insert_with(|| {
            spec = Some((
                r.t_s.clone(),
                idx.iter().map(|&i| r.channels[i].clone()).collect(),
            ));
            let z = vec![vec![0.0; n_t]; idx.len()];
            Accumulator {
                n: 0,
                mean: z.clone(),
                m2: z.clone(),
                rate_mean: z.clone(),
                rate_m2: z,
                clamped: 0,
                magnet_steps: 0,
            }
        });
        if a.mean[0].len() != n_t {
            return Err(Error::Numerical("passages of different lengths".into()));
        }
        a.n += 1;
        let nf = a.n as f64;
        for (c, &i) in idx.iter().enumerate() {
            let rate = central_rate(&r.data[i], dt);
            #[allow(clippy::needless_range_loop)]
            for t in 0..n_t {
                let x = r.data[i][t];
                let d = x - a.mean[c][t];
                a.mean[c][t] += d / nf;
                a.m2[c][t] += d * (x - a.mean[c][t]);
                let x = rate[t];
                let d = x - a.rate_mean[c][t];
                a.rate_mean[c][t] += d / nf;
                a.rate_m2[c][t] += d * (x - a.rate_mean[c][t]);
            }
        }
        let magnets = r
            .channels
            .iter()
            .filter(|c| c.name.ends_with("_current_a"))
            .count() as u64;
        a.magnet_steps += magnets * r.vehicle_steps;
        a.clamped += r
            .events
            .iter()
            .filter(|e| {
                matches!(
                    e.kind,
                    EventKind::CurrentClampedAtZero | EventKind::CurrentClampedAtMax
                )
            })
            .map(|e| e.count)
            .sum::<u64>();
        Ok(())
    };
    crate::ordered::for_each_in_order(indices, || (), work, consume)?;
    let a = acc.expect("at least two passages");
    let (t_s, channels) = spec.expect("set with the accumulator");
    let scale = 1.0 / (a.n - 1) as f64;
    let var = |m2: Vec<Vec<f64>>| -> Vec<Vec<f64>> {
        m2.into_iter()
            .map(|c| c.into_iter().map(|v| v * scale).collect())
            .collect()
    };
    Ok(EnsembleSigma {
        t_s,
        channels,
        n: a.n,
        mean: a.mean,
        variance: var(a.m2),
        rate_variance: var(a.rate_m2),
        clamped_fraction: if a.magnet_steps > 0 {
            a.clamped as f64 / a.magnet_steps as f64
        } else {
            0.0
        },
    })
}
