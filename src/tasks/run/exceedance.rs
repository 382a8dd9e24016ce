//! `exceedance.parquet`: per speed, channel and level, the Monte Carlo exceedance probability
//! with its intervals beside the counted and Rice crossing rates and the Poisson, Vanmarcke and
//! GEV estimates (analysis.md §7, §9–11).

use std::path::Path;

use rayon::prelude::*;

use super::context::{ChannelStats, PER_ROW, RunContext};
use super::reduce::{ChannelReduction, SpeedResult};
use crate::analysis::ensemble::WindowStats;
use crate::analysis::extremes::{ExtremeFit, MIN_FIT_SAMPLES};
use crate::analysis::first_passage::vanmarcke_single;
use crate::analysis::intervals::{clopper_pearson, wilson};
use crate::analysis::moments::SpectralMoments;
use crate::error::Result;
use crate::output::TableWriter;
use crate::output::parquet::{ColumnData, ColumnSpec};
use crate::scenario::{AnalysisConfig, Barrier};
use crate::tasks::passage_levels::{Level, nonstationary_estimates, sigma_levels};
use crate::units::{speed_label_km_h, unit};

/// The window statistic a barrier is about: max (upper), −min (lower), |x|max (abs), so that
/// "exceeds" is always "statistic > level" with level b, −b, b.
fn statistic(barrier: Barrier, w: &WindowStats) -> f64 {
    match barrier {
        Barrier::Upper => w.max,
        Barrier::Lower => -w.min,
        Barrier::Abs => w.absmax(),
    }
}

fn oriented_level(barrier: Barrier, b: f64) -> f64 {
    if barrier == Barrier::Lower { -b } else { b }
}

/// Counted crossing rate [Hz] of a level: up-crossings of b (upper), down-crossings of b
/// (lower), both out of [−b, b] (abs); the σ-levels interpolate the pilot grid, the limits are
/// counted exactly. `None` if a σ-level falls outside the grid.
fn counted_rate_hz(c: &ChannelReduction, level: &Level, duration_s: f64) -> Option<f64> {
    let counter = if level.level_sigma.is_some() {
        &c.grid
    } else {
        &c.limits
    };
    let b = level.threshold;
    let count = match level.barrier {
        Barrier::Upper => counter.interpolated(b, true)?,
        Barrier::Lower => counter.interpolated(b, false)?,
        Barrier::Abs => counter.interpolated(b, true)? + counter.interpolated(-b, false)?,
    };
    let records = counter.records();
    (records > 0).then(|| count / (records as f64 * duration_s))
}

/// Rice rate and first-passage estimates of a level for a stationary Gaussian response of mean
/// μ and the given moments (analysis.md §7, §9): `(ν_rice, p_poisson, p_vanmarcke)`. For abs the
/// two barriers b and −b are taken as independent (exact for Poisson). A channel without a random
/// part (σ = 0, e.g. the guideway under moving forces, which do not feel the irregularity) is the
/// deterministic limit: no crossings, and the level is exceeded exactly when the mean reaches it.
fn gaussian_estimates(
    level: &Level,
    mu: f64,
    m: &SpectralMoments,
    duration_s: f64,
) -> (f64, f64, f64) {
    let (nu0, sigma, de) = (m.nu0_plus_hz(), m.sigma(), m.delta_e());
    if !(sigma > 0.0 && nu0.is_finite()) {
        let b = level.threshold;
        let reached = match level.barrier {
            Barrier::Upper => mu >= b,
            Barrier::Lower => mu <= b,
            Barrier::Abs => mu.abs() >= b,
        };
        let p = if reached { 1.0 } else { 0.0 };
        return (0.0, p, p);
    }
    let rice = |r: f64| nu0 * (-r * r / 2.0).exp();
    // a level at or below the mean is exceeded almost surely
    let vanmarcke = |r: f64| {
        if r > 0.0 {
            vanmarcke_single(nu0, duration_s, r, de)
        } else {
            1.0
        }
    };
    let b = level.threshold;
    let rs: Vec<f64> = match level.barrier {
        Barrier::Upper => vec![(b - mu) / sigma],
        Barrier::Lower => vec![(mu - b) / sigma],
        Barrier::Abs => vec![(b - mu) / sigma, (b + mu) / sigma],
    };
    let nu: f64 = rs.iter().map(|&r| rice(r)).sum();
    let survive: f64 = rs.iter().map(|&r| 1.0 - vanmarcke(r)).product();
    (nu, -(-nu * duration_s).exp_m1(), 1.0 - survive)
}

/// Vanmarcke's δ_e of the stationary moments; 1 (broadband: Vanmarcke = Poisson) where it is
/// undefined because the channel has no random part.
fn delta_e_or_broadband(m: &SpectralMoments) -> f64 {
    Some(m.delta_e()).filter(|d| d.is_finite()).unwrap_or(1.0)
}

/// Whether a failed passage (magnet contact, divergence) exceeds every level of `channel`: for
/// the gap channels a contact is the exceedance itself; for the others the record after the end
/// is unknown (censored), so counting it gives an upper bound.
pub(super) fn failure_exceeds(channel: &str) -> bool {
    channel.contains("gap")
}

pub(super) fn write_exceedance(
    path: &Path,
    results: &[SpeedResult],
    stats: &[Vec<Option<ChannelStats>>],
    ctx: &RunContext,
    force: bool,
) -> Result<()> {
    let a = &ctx.analysis;
    let confidence = a.confidence_level;
    let mut md = ctx.metadata("exceedance");
    md.set_f64("confidence_level", Some(confidence))
        .set("barrier", PER_ROW)
        .set("moment_method", "trapezoid")
        .set(
            "upcrossing_count_method",
            "sigma levels: counted on the grid mu0 + j*sigma0/20 (|j| <= 200) anchored on the \
             pilot realisations, interpolated log-linearly (null outside it); limits: counted \
             exactly; complete passages only",
        )
        .set(
            "lowpass",
            "acceleration channels: every statistic of the record after a zero-phase order-4 \
             Butterworth low-pass (analysis.md 1.1), cut-offs in analysis_json lowpass_hz",
        )
        .set(
            "sigma_levels",
            "k*sigma(t*) beyond the barrier-side extreme mu(t*) of the ensemble mean, sigma(t*) the \
             ensemble standard deviation of the random part at that instant",
        )
        .set(
            "failed_passage_handling",
            "p_mc counts a passage that ended early (contact, divergence) as exceeding every level: \
             the estimate for gap channels (a contact is the exceedance), an upper bound for the \
             others (failed_as_exceedance = false), whose estimate among completed passages is \
             p_mc_completed",
        )
        .set(
            "stationary_estimates",
            "upcrossing_rate_rice_stationary_hz, p_poisson_stationary, p_vanmarcke_stationary \
             assume a stationary Gaussian response with the window's time-mean and the random \
             part's spectral moments; for a passage (transient) they can be far off: trust \
             p_mc, then the *_nonstationary estimates",
        )
        .set(
            "nonstationary_estimates",
            "p_poisson_nonstationary, p_vanmarcke_nonstationary (analysis.md 9.5): Gaussian \
             crossing rates of the level from the ensemble mu(t), sigma(t), sigma_xdot(t) of the \
             window (exact Rice rate with the moving mean and sigma), integrated over the \
             window; Vanmarcke's bandwidth factor from the random part's stationary q; never \
             below max_t P(x(t) beyond the level)",
        );
    let cols = [
        ColumnSpec::f64("speed_km_h", unit::KM_PER_H),
        ColumnSpec::f64("speed_m_s", unit::M_PER_S),
        ColumnSpec::utf8("channel"),
        ColumnSpec::utf8("quantity_unit"),
        ColumnSpec::utf8("barrier"),
        ColumnSpec::utf8("level_source"),
        ColumnSpec::f64("threshold", PER_ROW).unit_in("quantity_unit"),
        ColumnSpec::f64_nullable("level_sigma", unit::ONE),
        ColumnSpec::f64("duration_s", unit::S),
        ColumnSpec::i64("n_runs"),
        ColumnSpec::i64("n_failed"),
        ColumnSpec::i64("k_exceed"),
        ColumnSpec::f64("p_mc", unit::ONE),
        ColumnSpec::f64("wilson_low", unit::ONE),
        ColumnSpec::f64("wilson_high", unit::ONE),
        ColumnSpec::f64("cp_low", unit::ONE),
        ColumnSpec::f64("cp_high", unit::ONE),
        ColumnSpec::bool("failed_as_exceedance"),
        ColumnSpec::i64("n_completed"),
        ColumnSpec::i64("k_exceed_completed"),
        ColumnSpec::f64_nullable("p_mc_completed", unit::ONE),
        ColumnSpec::f64_nullable("wilson_low_completed", unit::ONE),
        ColumnSpec::f64_nullable("wilson_high_completed", unit::ONE),
        ColumnSpec::f64_nullable("upcrossing_rate_counted_hz", unit::HZ),
        ColumnSpec::f64("upcrossing_rate_rice_stationary_hz", unit::HZ),
        ColumnSpec::f64("p_poisson_stationary", unit::ONE),
        ColumnSpec::f64("p_vanmarcke_stationary", unit::ONE),
        ColumnSpec::f64_nullable("p_poisson_nonstationary", unit::ONE),
        ColumnSpec::f64_nullable("p_vanmarcke_nonstationary", unit::ONE),
        ColumnSpec::f64_nullable("p_gev", unit::ONE),
        ColumnSpec::f64_nullable("p_gev_low", unit::ONE),
        ColumnSpec::f64_nullable("p_gev_high", unit::ONE),
        ColumnSpec::utf8("gev_note").nullable(),
        ColumnSpec::f64("mean", PER_ROW).unit_in("quantity_unit"),
        ColumnSpec::f64("sigma", PER_ROW).unit_in("quantity_unit"),
        ColumnSpec::f64_nullable("nu0_plus_hz", unit::HZ),
        ColumnSpec::f64_nullable("q_vanmarcke", unit::ONE),
        ColumnSpec::f64("moment_f_low_hz", unit::HZ),
        ColumnSpec::f64("moment_f_high_hz", unit::HZ),
    ];
    // one job per speed and channel (the GEV fits and profile-likelihood intervals dominate);
    // rows are written in speed, channel, level order whatever the thread count
    let jobs: Vec<(&SpeedResult, &ChannelReduction, &ChannelStats)> = results
        .iter()
        .zip(stats)
        .flat_map(|(s, st)| {
            s.channels
                .iter()
                .zip(st)
                .filter_map(move |(c, cs)| cs.as_ref().map(|cs| (s, c, cs)))
        })
        .collect();
    let tables: Vec<Vec<Vec<ColumnData>>> = jobs
        .par_iter()
        .map(|&(s, c, cs)| channel_rows(s, c, cs, a))
        .collect();
    let mut w = TableWriter::create(path, &cols, &md, force)?;
    for r in tables.into_iter().flatten() {
        w.write(r)?;
    }
    w.finish()
}

/// The GEV fit of a barrier statistic, or why there is none.
fn gev_fit(sample: &[f64]) -> std::result::Result<ExtremeFit, String> {
    if sample.len() < MIN_FIT_SAMPLES {
        return Err(format!(
            "no GEV fit: {} complete passages, at least {MIN_FIT_SAMPLES} needed",
            sample.len()
        ));
    }
    ExtremeFit::fit(sample).map_err(|e| format!("no GEV fit: {e}"))
}

/// The exceedance rows of channel `c` at speed `s`: the σ-levels on the channel's design
/// barrier, then the channel's limits; one GEV/Gumbel fit per barrier.
fn channel_rows(
    s: &SpeedResult,
    c: &ChannelReduction,
    cs: &ChannelStats,
    a: &AnalysisConfig,
) -> Vec<Vec<ColumnData>> {
    let confidence = a.confidence_level;
    let failed = s.n_failed() as u64;
    let failure_counts = failure_exceeds(&c.name);
    let (mu, sigma) = (cs.mean, cs.moments.sigma());
    let passages = c.ensemble.passages();
    let duration = passages[0].1.duration_s;
    let n_completed = passages.len() as u64;
    let n_runs = n_completed + failed;
    let mut levels = sigma_levels(
        a.barrier(&c.name),
        &a.levels_sigma,
        &cs.mean_series,
        &cs.sigma_series,
        cs.moments.sigma(),
    );
    levels.extend(
        a.limits
            .iter()
            .filter(|l| l.channel == c.name)
            .map(|l| Level {
                barrier: l.barrier,
                threshold: l.threshold,
                level_sigma: None,
            }),
    );
    let mut fits: Vec<(Barrier, std::result::Result<ExtremeFit, String>)> = Vec::new();
    let mut rows: Vec<Vec<ColumnData>> = Vec::new();
    for level in &levels {
        let sample: Vec<f64> = passages
            .iter()
            .map(|p| statistic(level.barrier, &p.1))
            .collect();
        let b = oriented_level(level.barrier, level.threshold);
        let k_completed = sample.iter().filter(|&&x| x > b).count() as u64;
        let k = k_completed + failed;
        let (wl, wh) = wilson(k, n_runs, confidence);
        let (cl, ch) = clopper_pearson(k, n_runs, confidence);
        let completed = (n_completed > 0).then(|| {
            let (l, h) = wilson(k_completed, n_completed, confidence);
            (k_completed as f64 / n_completed as f64, l, h)
        });
        let (rice, p_poisson, p_vanmarcke) = gaussian_estimates(level, mu, &cs.moments, duration);
        let nonstationary = cs
            .nonstationary
            .as_ref()
            .map(|g| nonstationary_estimates(level, g, delta_e_or_broadband(&cs.moments)));
        if !fits.iter().any(|f| f.0 == level.barrier) {
            fits.push((level.barrier, gev_fit(&sample)));
        }
        let fit = &fits
            .iter()
            .find(|f| f.0 == level.barrier)
            .expect("fitted above")
            .1;
        let gev = fit
            .as_ref()
            .ok()
            .map(|f| f.exceedance_interval(b, confidence));
        let gev_note = fit.as_ref().err().cloned();
        rows.push(vec![
            ColumnData::F64(vec![speed_label_km_h(s.speed_m_s)]),
            ColumnData::F64(vec![s.speed_m_s]),
            ColumnData::Utf8(vec![c.name.clone()]),
            ColumnData::Utf8(vec![c.unit.clone()]),
            ColumnData::Utf8(vec![level.barrier.as_str().into()]),
            ColumnData::Utf8(vec![
                if level.level_sigma.is_some() {
                    "sigma_grid"
                } else {
                    "limit"
                }
                .into(),
            ]),
            ColumnData::F64(vec![level.threshold]),
            ColumnData::F64Opt(vec![level.level_sigma]),
            ColumnData::F64(vec![duration]),
            ColumnData::I64(vec![n_runs as i64]),
            ColumnData::I64(vec![failed as i64]),
            ColumnData::I64(vec![k as i64]),
            ColumnData::F64(vec![k as f64 / n_runs as f64]),
            ColumnData::F64(vec![wl]),
            ColumnData::F64(vec![wh]),
            ColumnData::F64(vec![cl]),
            ColumnData::F64(vec![ch]),
            ColumnData::Bool(vec![failure_counts]),
            ColumnData::I64(vec![n_completed as i64]),
            ColumnData::I64(vec![k_completed as i64]),
            ColumnData::F64Opt(vec![completed.map(|c| c.0)]),
            ColumnData::F64Opt(vec![completed.map(|c| c.1)]),
            ColumnData::F64Opt(vec![completed.map(|c| c.2)]),
            ColumnData::F64Opt(vec![counted_rate_hz(c, level, duration)]),
            ColumnData::F64(vec![rice]),
            ColumnData::F64(vec![p_poisson]),
            ColumnData::F64(vec![p_vanmarcke]),
            ColumnData::F64Opt(vec![nonstationary.map(|p| p.0)]),
            ColumnData::F64Opt(vec![nonstationary.map(|p| p.1)]),
            ColumnData::F64Opt(vec![gev.map(|g| g.0)]),
            ColumnData::F64Opt(vec![gev.map(|g| g.1)]),
            ColumnData::F64Opt(vec![gev.map(|g| g.2)]),
            ColumnData::Utf8Opt(vec![gev_note]),
            ColumnData::F64(vec![mu]),
            ColumnData::F64(vec![sigma]),
            // undefined (null) for a channel without a random part
            ColumnData::F64Opt(vec![
                Some(cs.moments.nu0_plus_hz()).filter(|v| v.is_finite()),
            ]),
            ColumnData::F64Opt(vec![
                Some(cs.moments.q_vanmarcke()).filter(|v| v.is_finite()),
            ]),
            ColumnData::F64(vec![cs.moments.f_low_hz]),
            ColumnData::F64(vec![cs.moments.f_high_hz]),
        ]);
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rice/Poisson for the three barriers against the closed forms, zero-mean unit σ, ν0 = 1 Hz.
    #[test]
    fn gaussian_estimates_per_barrier() {
        // flat one-sided PSD on [0.5, 1.5] Hz with m0 = 1: ν0 = √(m2/m0)
        let m = SpectralMoments::from_density(|_| 1.0, 0.5, 1.5);
        let nu0 = m.nu0_plus_hz();
        let t = 10.0;
        let at = |barrier, b| Level {
            barrier,
            threshold: b,
            level_sigma: None,
        };
        let (up, pu, _) = gaussian_estimates(&at(Barrier::Upper, 2.0), 0.0, &m, t);
        let (lo, pl, _) = gaussian_estimates(&at(Barrier::Lower, -2.0), 0.0, &m, t);
        let (ab, pa, va) = gaussian_estimates(&at(Barrier::Abs, 2.0), 0.0, &m, t);
        let rice = nu0 * (-2.0f64).exp();
        assert!((up - rice).abs() < 1e-15 && (lo - rice).abs() < 1e-15);
        assert!((ab - 2.0 * rice).abs() < 1e-15);
        assert!((pu - (1.0 - (-rice * t).exp())).abs() < 1e-15 && (pl - pu).abs() < 1e-15);
        assert!((pa - (1.0 - (-2.0 * rice * t).exp())).abs() < 1e-15);
        assert!(va < pa, "clumping lowers the Vanmarcke estimate");
        // with a mean, abs is asymmetric: the nearer barrier dominates
        let (ab_shift, _, _) = gaussian_estimates(&at(Barrier::Abs, 2.0), 1.0, &m, t);
        assert!((ab_shift - nu0 * ((-0.5f64).exp() + (-4.5f64).exp())).abs() < 1e-15);
    }
}
