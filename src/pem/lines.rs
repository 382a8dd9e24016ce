//! Frequency lines of the pseudo-excitation method: adjacent synthesiser cells grouped into lines
//! (methods.md §2 "Lines").
//!
//! Cell k of the profile grid (spectra.md §5.2) carries σ_k² at Ω_k = kΔΩ. A line is a run of
//! adjacent cells carrying their summed variance at the variance-weighted mean wavenumber (the
//! cell's own Ω_k for a one-cell line, so that lines equal to cells reproduce the synthesiser's
//! harmonics exactly). At speed v a line at wavenumber n covers the frequencies f = v n.
//!
//! Spacing: a line starting at frequency f may be at most q·d(f) wide, with
//! d(f) = min(f, min_c (η_c + |f − f_c|)) over the critical frequencies f_c with half-widths η_c
//! (resonances of span, car and bogies: ζf; load-passing lines k·v/d: the inverse passage time).
//! Far from every f_c the lines are geometric (relative width q); at a resonance they are q·η_c
//! wide and widen linearly away from it. Halving q halves the spacing everywhere.

use crate::error::{Error, Result};

/// A frequency where the response varies fast with frequency, and how fast.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CriticalFrequency {
    /// Where [Hz].
    pub frequency_hz: f64,
    /// Half-width of the feature [Hz] (ζf for a mode).
    pub half_width_hz: f64,
}

/// One line: cells `first_cell..=last_cell` of the profile grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Line {
    /// First cell index k.
    pub first_cell: usize,
    /// Last cell index k (inclusive).
    pub last_cell: usize,
    /// Representative wavenumber Ω [rad/m].
    pub omega_rad_m: f64,
    /// Summed cell variance σ² [m²].
    pub variance_m2: f64,
    /// Width: number of cells × ΔΩ [rad/m].
    pub width_rad_m: f64,
}

impl Line {
    /// Wavenumber n = Ω/2π [cycle/m].
    pub fn n_cyc_m(&self) -> f64 {
        self.omega_rad_m / std::f64::consts::TAU
    }

    /// Frequency f = v n at speed `speed_m_s` [Hz].
    pub fn frequency_hz(&self, speed_m_s: f64) -> f64 {
        speed_m_s * self.n_cyc_m()
    }

    /// Width in frequency Δf = v ΔΩ/2π [Hz].
    pub fn width_hz(&self, speed_m_s: f64) -> f64 {
        speed_m_s * self.width_rad_m / std::f64::consts::TAU
    }

    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.last_cell + 1 - self.first_cell
    }
}

/// Groups the cells with σ_k² > 0 of `weights` (index k = cell, spacing `d_omega_rad_m`) into
/// lines at most q·d(f) wide (module docs) at speed `speed_m_s`; every line holds ≥ 1 cell.
pub fn group_lines(
    weights: &[f64],
    d_omega_rad_m: f64,
    speed_m_s: f64,
    critical: &[CriticalFrequency],
    q: f64,
) -> Vec<Line> {
    let df = speed_m_s * d_omega_rad_m / std::f64::consts::TAU;
    let allowed = |f: f64| {
        let d = critical
            .iter()
            .map(|c| c.half_width_hz + (f - c.frequency_hz).abs())
            .fold(f, f64::min);
        q * d
    };
    let mut lines = Vec::new();
    let mut k = 0;
    while k < weights.len() {
        if weights[k] <= 0.0 {
            k += 1;
            continue;
        }
        let first = k;
        let f_start = (first as f64 - 0.5) * df;
        let mut last = first;
        while last + 1 < weights.len()
            && weights[last + 1] > 0.0
            && (last + 1 - first + 1) as f64 * df <= allowed(f_start)
        {
            last += 1;
        }
        lines.push(line_of(weights, d_omega_rad_m, first, last));
        k = last + 1;
    }
    lines
}

/// The line of cells `first..=last`.
fn line_of(weights: &[f64], d_omega_rad_m: f64, first: usize, last: usize) -> Line {
    let cells = &weights[first..=last];
    let variance: f64 = cells.iter().sum();
    let omega = if first == last {
        first as f64 * d_omega_rad_m
    } else {
        let moment: f64 = cells
            .iter()
            .enumerate()
            .map(|(i, w)| w * (first + i) as f64)
            .sum();
        moment / variance * d_omega_rad_m
    };
    Line {
        first_cell: first,
        last_cell: last,
        omega_rad_m: omega,
        variance_m2: variance,
        width_rad_m: cells.len() as f64 * d_omega_rad_m,
    }
}

/// The spacing q whose [`group_lines`] gives at most `target` lines, as many as possible (every
/// cell its own line when `target` ≥ the cells); with the lines. Bisection on log q.
pub fn lines_for_count(
    weights: &[f64],
    d_omega_rad_m: f64,
    speed_m_s: f64,
    critical: &[CriticalFrequency],
    target: usize,
) -> Result<(f64, Vec<Line>)> {
    if target == 0 {
        return Err(Error::invalid("--lines", target, "must be ≥ 1"));
    }
    let group = |q: f64| group_lines(weights, d_omega_rad_m, speed_m_s, critical, q);
    // q = 0: every cell a line
    let finest = group(0.0);
    if finest.len() <= target {
        return Ok((0.0, finest));
    }
    let (mut lo, mut hi) = (1e-6f64, 1e3f64);
    if group(hi).len() > target {
        return Err(Error::invalid(
            "--lines",
            target,
            format!(
                "too few: the coarsest grouping has {} lines",
                group(hi).len()
            ),
        ));
    }
    for _ in 0..60 {
        let mid = (lo * hi).sqrt();
        if group(mid).len() > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok((hi, group(hi)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn weights(n: usize) -> Vec<f64> {
        let mut w: Vec<f64> = (0..n).map(|k| 1.0 / (1.0 + k as f64).powi(2)).collect();
        w[0] = 0.0;
        w[1] = 0.0;
        w[n - 1] = 0.0;
        w
    }

    /// Lines partition the cells with weight, keep the variance, and q = 0 gives the cells
    /// themselves at their own Ω_k (bit for bit).
    #[test]
    fn lines_partition_the_cells() {
        let w = weights(400);
        let dw = 0.02;
        let crit = [CriticalFrequency {
            frequency_hz: 3.0,
            half_width_hz: 0.1,
        }];
        for q in [0.0, 0.05, 0.2, 1.0] {
            let lines = group_lines(&w, dw, 20.0, &crit, q);
            assert_eq!(lines[0].first_cell, 2);
            assert_eq!(lines.last().unwrap().last_cell, 398);
            for p in lines.windows(2) {
                assert_eq!(p[0].last_cell + 1, p[1].first_cell);
            }
            let total: f64 = lines.iter().map(|l| l.variance_m2).sum();
            let want: f64 = w.iter().sum();
            assert!((total - want).abs() < 1e-14 * want);
            for l in &lines {
                let lo = (l.first_cell as f64 - 0.5) * dw;
                let hi = (l.last_cell as f64 + 0.5) * dw;
                assert!(l.omega_rad_m >= lo && l.omega_rad_m <= hi);
            }
        }
        let cells = group_lines(&w, dw, 20.0, &crit, 0.0);
        assert_eq!(cells.len(), 397);
        for l in &cells {
            assert_eq!(l.cells(), 1);
            assert_eq!(
                l.omega_rad_m.to_bits(),
                (l.first_cell as f64 * dw).to_bits()
            );
        }
    }

    /// Lines are narrower at a critical frequency than away from it, and halving q about doubles
    /// their number; `lines_for_count` meets its target from below.
    #[test]
    fn lines_refine_at_critical_frequencies() {
        let w = vec![1.0; 20_000];
        let (dw, v) = (1e-3, 20.0);
        let crit = [CriticalFrequency {
            frequency_hz: 20.0,
            half_width_hz: 0.2,
        }];
        let lines = group_lines(&w, dw, v, &crit, 0.2);
        let width_at = |f: f64| {
            lines
                .iter()
                .find(|l| {
                    let (a, b) = (
                        l.frequency_hz(v) - 0.5 * l.width_hz(v),
                        l.frequency_hz(v) + 0.5 * l.width_hz(v),
                    );
                    a <= f && f <= b
                })
                .unwrap()
                .width_hz(v)
        };
        assert!(width_at(20.0) < 0.06, "{}", width_at(20.0));
        assert!(width_at(40.0) > 2.0, "{}", width_at(40.0));
        let finer = group_lines(&w, dw, v, &crit, 0.1);
        let r = finer.len() as f64 / lines.len() as f64;
        assert!((1.7..2.3).contains(&r), "{r}");
        let (_, l) = lines_for_count(&w, dw, v, &crit, 150).unwrap();
        assert!(l.len() <= 150 && l.len() >= 140, "{}", l.len());
        assert!(lines_for_count(&w, dw, v, &crit, 0).is_err());
    }
}
