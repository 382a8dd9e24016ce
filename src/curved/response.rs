//! The random response of a curved-track scenario at one speed (model-curved.md §8; the O19
//! design of analysis.md §14): the stationary covariance of each axis from the generalised
//! Lyapunov equation, beside a Monte Carlo estimate over independent paths (EM or Van Loan), the
//! Welch PSD of the gap deviation and gap rate beside the analytic one, and the window extremes and
//! level crossings of the gap deviation for its exceedance estimates.

use rayon::prelude::*;

use super::exceedance::{GapLevel, GapTally, StationaryGap};
use super::params::{Axis, CurvedModel};
use super::scenario::CurvedScenario;
use super::stochastic::{
    AxisSde, CovarianceEstimate, MAX_STATES, PathStepper, Scheme, Stationary, burn_in_s,
};
use crate::analysis::{WelchConfig, WelchPlan};
use crate::error::{Error, Result};

/// Channels whose PSD is estimated: gap deviation and gap rate of each axis.
pub const PSD_STATES: [usize; 2] = [0, 1];

/// Paths per reduction block: blocks run in parallel, paths inside a block in order, and blocks
/// are summed in block order, so results do not depend on the thread count.
const BLOCK_PATHS: u64 = 32;

/// Covariance of one axis: Lyapunov, EM chain (if EM) and Monte Carlo.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisCovariance {
    /// Axis.
    pub axis: Axis,
    /// Scheme used for the paths.
    pub scheme: Scheme,
    /// Continuous stationary covariance (generalised Lyapunov).
    pub lyapunov: DMatrixF,
    /// EM-chain covariance (the correct target for EM paths), if EM.
    pub em_chain: Option<DMatrixF>,
    /// Monte Carlo estimate from the final states.
    pub monte_carlo: CovarianceEstimate,
    /// Welch frequencies \[Hz\].
    pub frequency_hz: Vec<f64>,
    /// Welch PSD W(f) of the gap deviation and the gap rate, averaged over paths.
    pub psd_welch: Vec<Vec<f64>>,
    /// Analytic W(f) = 2[H Q Hᴴ]_ii at the same frequencies.
    pub psd_analytic: Vec<Vec<f64>>,
    /// Exact stationary moments of the gap deviation.
    pub gap: StationaryGap,
    /// Exceedance levels of the gap deviation.
    pub levels: Vec<GapLevel>,
    /// Per-path window extremes and level crossings of the gap deviation.
    pub tally: GapTally,
}

type DMatrixF = nalgebra::DMatrix<f64>;

/// Result of `maglev curve-response`.
#[derive(Debug, Clone, PartialEq)]
pub struct ResponseResult {
    /// Speed \[m/s\].
    pub speed_m_s: f64,
    /// Paths.
    pub n_paths: u64,
    /// Seed.
    pub seed: u64,
    /// The Welch configuration of every path's record (the same for every axis).
    pub welch: WelchConfig,
    /// Welch segments per path.
    pub n_segments: usize,
    /// Samples per recorded path.
    pub n_record: usize,
    /// Axes with a result.
    pub axes: Vec<AxisCovariance>,
    /// Axes without (no equilibrium, not mean-square stable, no noise), with the reason.
    pub skipped: Vec<(Axis, String)>,
}

struct Block {
    finals: Vec<[f64; MAX_STATES]>,
    psd_sums: Vec<Vec<f64>>,
    tally: GapTally,
}

fn run_block(
    stepper: &PathStepper,
    (cfg, fs): (WelchConfig, f64),
    levels: &[GapLevel],
    (seed, first, last): (u64, u64, u64),
    (burn, record): (usize, usize),
) -> Result<Block> {
    let mut plan = WelchPlan::new(cfg);
    let mut records = vec![vec![0.0; record]; PSD_STATES.len()];
    let mut psd_sums = vec![vec![0.0; cfg.n_bins()]; PSD_STATES.len()];
    let mut finals = Vec::with_capacity((last - first) as usize);
    let mut tally = GapTally::new(levels.len());
    for p in first..last {
        let fin = stepper.run_path(seed, p, burn + record, |k, x| {
            if k > burn {
                for (c, &s) in PSD_STATES.iter().enumerate() {
                    records[c][k - burn - 1] = x[s];
                }
            }
        })?;
        finals.push(fin);
        tally.add(levels, &records[0]);
        for (rec, sum) in records.iter().zip(psd_sums.iter_mut()) {
            plan.accumulate(rec, fs, sum)?;
        }
    }
    Ok(Block {
        finals,
        psd_sums,
        tally,
    })
}

/// Lyapunov and Monte Carlo covariances and response PSDs of both axes at `speed_m_s`
/// (model-curved.md §8; O19 design of analysis.md §14).
pub fn curve_response(
    scenario: &CurvedScenario,
    speed_m_s: f64,
    n_paths: u64,
    seed: u64,
) -> Result<ResponseResult> {
    let max_m_s = crate::units::km_h_to_m_s(crate::limits::MAX_SPEED_KM_H);
    if !(speed_m_s.is_finite() && speed_m_s >= 0.0 && speed_m_s <= max_m_s) {
        return Err(Error::invalid(
            "speed_m_s",
            speed_m_s,
            format!("must be ≥ 0 and at most {max_m_s} m/s"),
        ));
    }
    if n_paths < 2 {
        return Err(Error::invalid("n_paths", n_paths, "at least 2 paths"));
    }
    let model: &CurvedModel = &scenario.model;
    let dt = scenario.simulation.dt_s;
    let fs = 1.0 / dt;
    // The record and its Welch settings depend on the scenario only, not on which axes respond.
    let record = (scenario.simulation.record_s / dt).round() as usize;
    let cfg = WelchConfig::default_for(record)?;
    let mut axes = Vec::new();
    let mut skipped = Vec::new();
    for axis in Axis::BOTH {
        let noise = scenario.noise(axis);
        let offset_noise = noise.parametric_absolute_gap && noise.parametric_n2_s_m2 > 0.0;
        if noise.additive_n2_s <= 0.0 && !offset_noise {
            skipped.push((
                axis,
                "no additive noise: the stationary response is zero".into(),
            ));
            continue;
        }
        let sde = match AxisSde::new(model, axis, speed_m_s, noise) {
            Ok(s) => s,
            Err(e) => {
                skipped.push((axis, e.to_string()));
                continue;
            }
        };
        let Stationary {
            covariance: Some(lyapunov),
            ..
        } = sde.stationary_covariance()?
        else {
            skipped.push((
                axis,
                "not mean-square stable at this speed (generalised Lyapunov operator not Hurwitz)"
                    .into(),
            ));
            continue;
        };
        let scheme = scenario
            .simulation
            .scheme
            .resolve(sde.parametric_weight > 0.0);
        let em_chain = match scheme {
            Scheme::VanLoan => None,
            Scheme::EulerMaruyama => Some(sde.euler_maruyama_covariance(dt)?.covariance.ok_or_else(|| {
                Error::invalid(
                    "simulation.dt_s",
                    dt,
                    "the Euler-Maruyama chain is not mean-square stable at this step; reduce dt_s",
                )
            })?),
        };
        let stepper = PathStepper::new(&sde, scheme, dt)?;
        let burn = (burn_in_s(&sde) / dt).ceil() as usize;
        let gap = StationaryGap::new(&sde, &lyapunov)?;
        let levels = GapLevel::for_axis(axis, gap.sigma, &scenario.analysis);
        let n_blocks = n_paths.div_ceil(BLOCK_PATHS);
        let blocks: Vec<Block> = (0..n_blocks)
            .into_par_iter()
            .map(|b| {
                let first = b * BLOCK_PATHS;
                let last = (first + BLOCK_PATHS).min(n_paths);
                run_block(
                    &stepper,
                    (cfg, fs),
                    &levels,
                    (seed, first, last),
                    (burn, record),
                )
            })
            .collect::<Result<_>>()?;
        let mut finals = Vec::with_capacity(n_paths as usize);
        let mut psd_welch = vec![vec![0.0; cfg.n_bins()]; PSD_STATES.len()];
        let mut tally = GapTally::new(levels.len());
        for b in blocks {
            finals.extend(b.finals);
            tally.append(b.tally);
            for (acc, s) in psd_welch.iter_mut().zip(&b.psd_sums) {
                acc.iter_mut().zip(s).for_each(|(a, v)| *a += v);
            }
        }
        let norm = (cfg.n_segments(record) as f64) * n_paths as f64;
        psd_welch
            .iter_mut()
            .for_each(|c| c.iter_mut().for_each(|v| *v /= norm));
        let frequency_hz: Vec<f64> = (0..cfg.n_bins())
            .map(|k| k as f64 * fs / cfg.nfft as f64)
            .collect();
        let analytic = sde.analytic_psd(&lyapunov, &frequency_hz)?;
        let psd_analytic = PSD_STATES
            .iter()
            .map(|&s| analytic.column(s).iter().copied().collect())
            .collect();
        axes.push(AxisCovariance {
            axis,
            scheme,
            lyapunov,
            em_chain,
            monte_carlo: CovarianceEstimate::from_samples(&finals, sde.dim()),
            frequency_hz,
            psd_welch,
            psd_analytic,
            gap,
            levels,
            tally,
        });
    }
    Ok(ResponseResult {
        speed_m_s,
        n_paths,
        seed,
        welch: cfg,
        n_segments: cfg.n_segments(record),
        n_record: record,
        axes,
        skipped,
    })
}
