//! Peak picking on a spectrum (analysis.md §13.2 steps 3–5): local maxima with the prominence of
//! `scipy.signal.find_peaks`, the lowest prominent one, sub-bin parabolic interpolation and the
//! half-power bandwidth used by the resolution check of §5.

use statrs::distribution::{ChiSquared, ContinuousCDF};

/// Smallest level used in place of a zero density when taking 10 log10.
const FLOOR: f64 = 1e-300;

/// L = 10 log10 S, with zeros floored so that L stays finite.
pub fn level_db(s: f64) -> f64 {
    10.0 * s.max(FLOOR).log10()
}

/// p_min = max(p_user, 10 log10(χ²_{ν;1−α/2} / χ²_{ν;α/2})), α = 1 − `confidence_level`
/// (analysis.md §13.2 step 3): the width of the PSD confidence band, so random wiggles are not
/// counted as modes.
pub fn prominence_threshold_db(p_user_db: f64, nu: f64, confidence_level: f64) -> f64 {
    let chi = ChiSquared::new(nu).expect("ν > 0");
    let alpha = 1.0 - confidence_level;
    let band = 10.0 * (chi.inverse_cdf(1.0 - alpha / 2.0) / chi.inverse_cdf(alpha / 2.0)).log10();
    p_user_db.max(band)
}

/// Local maxima of `l` as `scipy.signal.find_peaks` finds them: l[i−1] < l[i] and l[i] > the first
/// different value to the right; a flat top yields its middle index (rounded down). The end points
/// are never peaks.
#[allow(clippy::float_cmp)] // a flat top is exactly equal values, as in scipy
pub fn local_maxima(l: &[f64]) -> Vec<usize> {
    let mut peaks = Vec::new();
    let mut i = 1;
    while i + 1 < l.len() {
        if l[i - 1] < l[i] {
            let mut ahead = i + 1;
            while ahead + 1 < l.len() && l[ahead] == l[i] {
                ahead += 1;
            }
            if l[ahead] < l[i] {
                peaks.push((i + ahead - 1) / 2);
                i = ahead;
            }
        }
        i += 1;
    }
    peaks
}

/// Prominence of peak `p` of `l` (scipy `peak_prominences`, whole array as window): from the peak,
/// walk each way until a strictly higher value or the end; each base is the minimum passed over;
/// prominence = l[p] − max(left base, right base).
pub fn prominence(l: &[f64], p: usize) -> f64 {
    let mut left_min = l[p];
    for &v in l[..p].iter().rev() {
        if v > l[p] {
            break;
        }
        left_min = left_min.min(v);
    }
    let mut right_min = l[p];
    for &v in &l[p + 1..] {
        if v > l[p] {
            break;
        }
        right_min = right_min.min(v);
    }
    l[p] - left_min.max(right_min)
}

/// Sub-bin offset of a parabola through (−1, l₋), (0, l₀), (1, l₊) (analysis.md §13.2 step 5):
/// δ = ½ (l₋ − l₊)/(l₋ − 2l₀ + l₊), clamped to |δ| ≤ ½. Invariant to the scale of l, so
/// 10 log10 and ln give the same δ. Also returns the parabola's value at δ: l₀ − ¼ (l₋ − l₊) δ.
pub fn parabolic_offset(lm: f64, l0: f64, lp: f64) -> (f64, f64) {
    let curvature = lm - 2.0 * l0 + lp;
    let delta = if curvature < 0.0 {
        (0.5 * (lm - lp) / curvature).clamp(-0.5, 0.5)
    } else {
        0.0
    };
    (delta, l0 - 0.25 * (lm - lp) * delta)
}

/// The peak at local maximum `p` of L = 10 log10 S, with its parabolic sub-bin offset and value.
fn interpolated(l: &[f64], p: usize, prominence_db: f64, background_ratio: f64) -> Peak {
    let (delta, l_peak) = parabolic_offset(l[p - 1], l[p], l[p + 1]);
    Peak {
        bin: p,
        delta,
        prominence_db,
        peak_value: 10f64.powf(l_peak / 10.0),
        background_ratio,
    }
}

/// A peak of a spectrum S sampled at bins 0 … n−1 of spacing `bin_hz` (the index is into the
/// slice that was searched).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    /// Bin of the local maximum.
    pub bin: usize,
    /// Sub-bin offset δ, |δ| ≤ ½.
    pub delta: f64,
    /// Prominence of L = 10 log10 S, dB.
    pub prominence_db: f64,
    /// Interpolated peak value of S (from the parabola in L).
    pub peak_value: f64,
    /// S at the peak bin over its local background ([`local_background`]); NaN where not
    /// computed ([`lowest_prominent_peak`]).
    pub background_ratio: f64,
}

/// The lowest-frequency local maximum of L = 10 log10 `s` whose prominence is at least
/// `min_prominence_db` (analysis.md §13.2 steps 3–5), interpolated; `None` if there is none.
pub fn lowest_prominent_peak(s: &[f64], min_prominence_db: f64) -> Option<Peak> {
    let l: Vec<f64> = s.iter().map(|&v| level_db(v)).collect();
    local_maxima(&l).into_iter().find_map(|p| {
        let prom = prominence(&l, p);
        (prom >= min_prominence_db).then(|| interpolated(&l, p, prom, f64::NAN))
    })
}

/// Half-width of the neighbourhood, relative to its frequency, over which a candidate peak must
/// be the largest value (±10 %): a wiggle on the flank of a mode a few per cent away is not a
/// mode of its own. Modes closer than that are beyond peak picking (FDD flags them by s2/s1);
/// SSI separates them.
pub const LOCAL_SPAN: f64 = 0.1;

/// Relative half-width of the window whose median is a peak's local background (±30 %): wide
/// enough that a mode of ζ ≤ 5 % (half-power half-width ≤ 5 %), or two close modes, fill less
/// than half of it, narrow enough that the median follows a sloping spectrum (the median of a
/// monotone stretch is its middle value).
pub const BACKGROUND_SPAN: f64 = 0.3;

/// Fewest bins of a background window (below that the window is widened to the slice).
const MIN_BACKGROUND_BINS: usize = 9;

/// The smallest ratio of a peak to its local background that a spectrum without modes exceeds
/// with probability at most α = 1 − `confidence_level` anywhere among `n_bins` bins: with each
/// bin ~ S·χ²_ν/ν and the background its median, c = q_{χ²_ν}(1 − α/n_bins)/median(χ²_ν)
/// (Bonferroni over the bins searched). A noise wiggle has to beat every bin of the band to pass,
/// so the margin grows with the band and shrinks with the averaging (ν).
pub fn background_threshold(nu: f64, n_bins: usize, confidence_level: f64) -> f64 {
    let chi = ChiSquared::new(nu).expect("ν > 0");
    let alpha = (1.0 - confidence_level) / n_bins.max(1) as f64;
    chi.inverse_cdf(1.0 - alpha) / chi.inverse_cdf(0.5)
}

/// Median of `s` over the bins within ±[`BACKGROUND_SPAN`] of bin `p` (absolute bin
/// `offset + p`, frequency ∝ bin), clipped to the slice.
pub fn local_background(s: &[f64], offset: usize, p: usize) -> f64 {
    let k = (offset + p) as f64;
    let mut lo = ((k / (1.0 + BACKGROUND_SPAN)).ceil() as usize).saturating_sub(offset);
    let mut hi = ((k * (1.0 + BACKGROUND_SPAN)).floor() as usize)
        .saturating_sub(offset)
        .min(s.len() - 1);
    while hi - lo + 1 < MIN_BACKGROUND_BINS.min(s.len()) {
        lo = lo.saturating_sub(1);
        hi = (hi + 1).min(s.len() - 1);
    }
    let mut w = s[lo..=hi].to_vec();
    let mid = w.len() / 2;
    *w.select_nth_unstable_by(mid, f64::total_cmp).1
}

/// What makes a local maximum a credible mode (see [`accepted_peaks`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeakTest {
    /// Smallest prominence, dB.
    pub min_prominence_db: f64,
    /// Smallest height relative to the largest value of the spectrum.
    pub min_share: f64,
    /// Smallest ratio of the peak to its local background ([`background_threshold`]).
    pub min_background_ratio: f64,
}

/// The local maxima of L = 10 log10 `s` that are credible modes, by ascending frequency: the
/// prominence is ≥ `min_prominence_db`; the peak is the largest value of `s` within
/// ±[`LOCAL_SPAN`] of its frequency; its height is at least `min_share` of the largest value of
/// `s`; and it stands above its local background (the median within ±[`BACKGROUND_SPAN`]) by at
/// least `min_background_ratio`, a margin that the largest noise wiggle of the band reaches only
/// with probability α. `offset` is the absolute bin of `s[0]` (bin k has frequency ∝ k). A
/// wiggle on the flank of a mode can pass the prominence rule alone (a random dip beside it), but
/// not dominance; the tallest wiggle of a flat noise floor passes prominence and dominance (its
/// bases are the floor's deepest dips), but not the background margin.
pub fn accepted_peaks(s: &[f64], offset: usize, test: &PeakTest) -> Vec<Peak> {
    let l: Vec<f64> = s.iter().map(|&v| level_db(v)).collect();
    let largest = s.iter().copied().fold(0.0, f64::max);
    local_maxima(&l)
        .into_iter()
        .filter_map(|p| {
            let k = (offset + p) as f64;
            let lo = ((k * (1.0 - LOCAL_SPAN)).ceil() as usize).saturating_sub(offset);
            let hi = ((k * (1.0 + LOCAL_SPAN)).floor() as usize)
                .saturating_sub(offset)
                .min(s.len() - 1);
            let dominant = s[lo.min(p)..=hi.max(p)].iter().all(|&v| v <= s[p]);
            let prom = prominence(&l, p);
            if !(prom >= test.min_prominence_db && dominant && s[p] >= test.min_share * largest) {
                return None;
            }
            let background_ratio = s[p] / local_background(s, offset, p);
            (background_ratio >= test.min_background_ratio)
                .then(|| interpolated(&l, p, prom, background_ratio))
        })
        .collect()
}

/// The largest value of L = 10 log10 `s` among bins `lo..=hi` (1 ≤ lo, hi ≤ n−2), interpolated
/// with its neighbours: bin + δ. Used by the bootstrap, which tracks one mode near the full-record
/// estimate (analysis.md §13.4).
pub fn interpolated_max(s: &[f64], lo: usize, hi: usize) -> f64 {
    let k = (lo..=hi)
        .max_by(|&a, &b| s[a].total_cmp(&s[b]))
        .expect("non-empty range");
    let (delta, _) = parabolic_offset(level_db(s[k - 1]), level_db(s[k]), level_db(s[k + 1]));
    k as f64 + delta
}

/// Half-power bandwidth B̂_r around peak bin `p` with interpolated peak value `peak_value`: the
/// distance between the points, linearly interpolated between bins, where S first falls to
/// `peak_value`/2 on each side (analysis.md §5). Random wiggles on the flanks are passed over;
/// `None` when S rises above the peak value (a stronger neighbouring mode) or the end of `s` is
/// reached before falling to half on either side.
pub fn half_power_bandwidth(s: &[f64], p: usize, peak_value: f64, bin_hz: f64) -> Option<f64> {
    let half = 0.5 * peak_value;
    let crossing = |step: isize| -> Option<f64> {
        let mut i = p;
        loop {
            let next = i.checked_add_signed(step).filter(|&n| n < s.len())?;
            if s[next] <= half {
                // linear interpolation between i (above half) and next (at or below)
                let frac = (s[i] - half) / (s[i] - s[next]);
                return Some(i as f64 + step as f64 * frac);
            }
            if s[next] > peak_value {
                return None;
            }
            i = next;
        }
    };
    Some((crossing(1)? - crossing(-1)?) * bin_hz)
}

#[cfg(test)]
#[allow(clippy::float_cmp)] // exact values are intended (integers, clamped values)
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn maxima_and_prominence_follow_scipy() {
        // scipy.signal.find_peaks([0,2,1,3,3,3,0,5,4,4,6,1]) -> peaks [1, 4, 7, 10];
        // peak_prominences -> [1, 3, 1, 5]
        let l = [0., 2., 1., 3., 3., 3., 0., 5., 4., 4., 6., 1.];
        let p = local_maxima(&l);
        assert_eq!(p, vec![1, 4, 7, 10]);
        let prom: Vec<f64> = p.iter().map(|&i| prominence(&l, i)).collect();
        assert_eq!(prom, vec![1.0, 3.0, 1.0, 5.0]);
    }

    #[test]
    fn parabola_recovers_vertex_of_a_quadratic() {
        // l(x) = 7 − 2(x − 0.3)² sampled at −1, 0, 1
        let l = |x: f64| 7.0 - 2.0 * (x - 0.3) * (x - 0.3);
        let (d, v) = parabolic_offset(l(-1.0), l(0.0), l(1.0));
        assert_relative_eq!(d, 0.3, epsilon = 1e-14);
        assert_relative_eq!(v, 7.0, epsilon = 1e-14);
        // not a maximum: no offset
        assert_eq!(parabolic_offset(1.0, 0.0, 1.0).0, 0.0);
    }

    #[test]
    fn threshold_is_the_chi2_band_width_or_the_user_floor() {
        // ν = 26.626 (K = 14 Hann segments at 50 %): scipy.stats.chi2 gives 4.752890 dB
        let p = prominence_threshold_db(3.0, 26.62641509433962, 0.95);
        assert_relative_eq!(p, 4.752889632274153, epsilon = 1e-6);
        assert_eq!(prominence_threshold_db(3.0, 1e4, 0.95), 3.0);
    }

    #[test]
    fn lowest_prominent_not_largest() {
        // a small prominent peak at bin 3, a big one at bin 8, a wiggle at bin 12
        let s = [
            1., 1., 2., 9., 2., 1., 10., 50., 100., 50., 5., 5.1, 5.2, 5.0, 1.,
        ];
        let pk = lowest_prominent_peak(&s, 3.0).unwrap();
        assert_eq!(pk.bin, 3);
        assert!(lowest_prominent_peak(&s, 20.0).unwrap().bin == 8);
        assert!(lowest_prominent_peak(&s, 40.0).is_none());
    }

    #[test]
    fn a_wiggle_on_a_flank_or_a_tiny_peak_is_not_a_mode() {
        // a mode at bin 40 on a flat background; a wiggle on its flank (bin 34 raised 3×, bin 35
        // lowered 2×: prominence 6.3 dB); a small isolated peak at bin 10 (0.8 % of the mode)
        let mut s: Vec<f64> = (0..80)
            .map(|k| 1.0 + 1000.0 / (1.0 + ((k as f64 - 40.0) / 1.5).powi(2)))
            .collect();
        s[34] *= 3.0;
        s[35] *= 0.5;
        let clean = s.clone();
        s[10] = 8.0;
        assert_eq!(lowest_prominent_peak(&s, 3.0).unwrap().bin, 10);
        let test = |min_share| PeakTest {
            min_prominence_db: 3.0,
            min_share,
            min_background_ratio: 1.0,
        };
        let first = |s: &[f64], share| accepted_peaks(s, 0, &test(share))[0].bin;
        assert_eq!(first(&s, 0.01), 40);
        // the small peak passes when the share floor is below it
        assert_eq!(first(&s, 1e-4), 10);
        // the wiggle passes the prominence rule, not the dominance rule
        assert_eq!(lowest_prominent_peak(&clean, 3.0).unwrap().bin, 34);
        assert_eq!(first(&clean, 1e-4), 40);
    }

    /// A Welch-like spectrum: a flat floor of χ²_ν/ν bins and, optionally, a mode (a Lorentzian 10×
    /// the floor, half-width 4 bins) at bin 3000 of 4000.
    fn floor_and_mode(seed: u64, nu: usize, mode: bool) -> Vec<f64> {
        use rand::RngExt;
        use rand_distr::StandardNormal;
        let mut rng = crate::rng::analysis_rng(seed, 0).unwrap();
        (0..4000)
            .map(|k| {
                let chi: f64 = (0..nu)
                    .map(|_| rng.sample::<f64, _>(StandardNormal).powi(2))
                    .sum();
                let level = if mode {
                    1.0 + 10.0 / (1.0 + ((k as f64 - 3000.0) / 4.0).powi(2))
                } else {
                    1.0
                };
                level * chi / nu as f64
            })
            .collect()
    }

    /// The trap of issue 24: on a flat noise floor the tallest wiggle passes the prominence,
    /// dominance and share rules (its bases are the floor's deepest dips), so the "lowest
    /// prominent peak" is noise far below the mode. The background margin rejects every wiggle
    /// of the floor in all but a few per cent of spectra (α = 5 % family-wise) and keeps the mode.
    #[test]
    fn the_tallest_wiggle_of_a_noise_floor_is_not_a_mode() {
        let nu = 30;
        let band_db = prominence_threshold_db(3.0, nu as f64, 0.95);
        let no_margin = PeakTest {
            min_prominence_db: band_db,
            min_share: 1e-3,
            min_background_ratio: 0.0,
        };
        let test = PeakTest {
            min_background_ratio: background_threshold(nu as f64, 4000, 0.95),
            ..no_margin
        };
        let (mut trapped, mut false_modes) = (0, 0);
        for seed in 0..40 {
            let s = floor_and_mode(seed, nu, true);
            trapped += usize::from(accepted_peaks(&s, 100, &no_margin)[0].bin < 2900);
            let found = accepted_peaks(&s, 100, &test);
            assert!(
                found.iter().any(|p| p.bin.abs_diff(3000) <= 2),
                "seed {seed}: the mode is lost: {found:?}"
            );
            false_modes += usize::from(found[0].bin < 2900);
            // and a floor without the mode yields nothing in most spectra
            false_modes += usize::from(
                !accepted_peaks(&floor_and_mode(seed + 100, nu, false), 100, &test).is_empty(),
            );
        }
        assert!(trapped >= 30, "the trap did not occur: {trapped} of 40");
        // 80 spectra at α = 5 %: at most 4 expected, P(more than 9) < 0.3 %
        assert!(
            false_modes <= 9,
            "{false_modes} of 80 spectra gave a mode from noise"
        );
    }

    #[test]
    fn half_power_of_a_triangle() {
        let s = [0.0, 0.0, 2.0, 4.0, 2.0, 0.0, 0.0];
        assert_relative_eq!(
            half_power_bandwidth(&s, 3, 4.0, 0.5).unwrap(),
            1.0,
            epsilon = 1e-14
        );
        // a wiggle on the flank is passed over
        let s = [0.0, 1.0, 3.0, 2.5, 2.8, 4.0, 2.0, 0.0];
        assert_relative_eq!(
            half_power_bandwidth(&s, 5, 4.0, 1.0).unwrap(),
            6.0 - 1.5,
            epsilon = 1e-14
        );
        // a stronger neighbour before half power
        let s = [5.0, 3.0, 4.0, 3.0, 1.0];
        assert!(half_power_bandwidth(&s, 2, 4.0, 1.0).is_none());
    }
}
