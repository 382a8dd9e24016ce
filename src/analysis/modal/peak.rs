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
}

/// The lowest-frequency local maximum of L = 10 log10 `s` whose prominence is at least
/// `min_prominence_db` (analysis.md §13.2 steps 3–5), interpolated; `None` if there is none.
pub fn lowest_prominent_peak(s: &[f64], min_prominence_db: f64) -> Option<Peak> {
    let l: Vec<f64> = s.iter().map(|&v| level_db(v)).collect();
    local_maxima(&l).into_iter().find_map(|p| {
        let prom = prominence(&l, p);
        (prom >= min_prominence_db).then(|| {
            let (delta, l_peak) = parabolic_offset(l[p - 1], l[p], l[p + 1]);
            Peak {
                bin: p,
                delta,
                prominence_db: prom,
                peak_value: 10f64.powf(l_peak / 10.0),
            }
        })
    })
}

/// Half-width of the neighbourhood, relative to its frequency, over which a candidate peak must
/// be the largest value (±10 %): a wiggle on the flank of a mode a few per cent away is not a
/// mode of its own. Modes closer than that are beyond peak picking (FDD flags them by s2/s1);
/// SSI separates them.
pub const LOCAL_SPAN: f64 = 0.1;

/// The lowest-frequency local maximum of L = 10 log10 `s` that is a credible mode: its
/// prominence is ≥ `min_prominence_db`; it is the largest value of `s` within ±[`LOCAL_SPAN`] of
/// its frequency; and its height is at least `min_share` of the largest value of `s`. `offset`
/// is the absolute bin of `s[0]` (bin k has frequency ∝ k). A wiggle on the flank of a mode can
/// pass the prominence rule alone (a random dip beside it), but not the other two.
pub fn lowest_accepted_peak(
    s: &[f64],
    offset: usize,
    min_prominence_db: f64,
    min_share: f64,
) -> Option<Peak> {
    let l: Vec<f64> = s.iter().map(|&v| level_db(v)).collect();
    let largest = s.iter().copied().fold(0.0, f64::max);
    local_maxima(&l).into_iter().find_map(|p| {
        let k = (offset + p) as f64;
        let lo = ((k * (1.0 - LOCAL_SPAN)).ceil() as usize).saturating_sub(offset);
        let hi = ((k * (1.0 + LOCAL_SPAN)).floor() as usize)
            .saturating_sub(offset)
            .min(s.len() - 1);
        let dominant = s[lo.min(p)..=hi.max(p)].iter().all(|&v| v <= s[p]);
        let prom = prominence(&l, p);
        (prom >= min_prominence_db && dominant && s[p] >= min_share * largest).then(|| {
            let (delta, l_peak) = parabolic_offset(l[p - 1], l[p], l[p + 1]);
            Peak {
                bin: p,
                delta,
                prominence_db: prom,
                peak_value: 10f64.powf(l_peak / 10.0),
            }
        })
    })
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
        assert_eq!(lowest_accepted_peak(&s, 0, 3.0, 0.01).unwrap().bin, 40);
        // the small peak passes when the share floor is below it
        assert_eq!(lowest_accepted_peak(&s, 0, 3.0, 1e-4).unwrap().bin, 10);
        // the wiggle passes the prominence rule, not the dominance rule
        assert_eq!(lowest_prominent_peak(&clean, 3.0).unwrap().bin, 34);
        assert_eq!(lowest_accepted_peak(&clean, 0, 3.0, 1e-4).unwrap().bin, 40);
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
