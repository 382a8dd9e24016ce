//! Level crossings and peaks of sampled records (analysis.md §7–8).
//!
//! - Rice: ν⁺(b) = ν0⁺ exp(−(b − μ)²/(2σ²)) for a stationary Gaussian process.
//! - Counted rate: samples with x_k < b ≤ x_{k+1}, divided by the window duration.
//! - One maximum per zero up-crossing cycle (Rayleigh: P(A > a) = e^{−a²/2σ²}), and all local
//!   maxima x_{k−1} < x_k ≥ x_{k+1} (Cartwright & Longuet-Higgins).

use statrs::distribution::{ContinuousCDF, Normal};

/// Rice's up-crossing rate of level `b`, Hz.
pub fn rice_upcrossing_rate_hz(nu0_plus_hz: f64, mean: f64, sigma: f64, b: f64) -> f64 {
    nu0_plus_hz * (-(b - mean).powi(2) / (2.0 * sigma * sigma)).exp()
}

/// Number of up-crossings of `b`: samples with x_k < b ≤ x_{k+1}.
pub fn count_upcrossings(x: &[f64], b: f64) -> usize {
    x.windows(2).filter(|w| w[0] < b && b <= w[1]).count()
}

/// Counted up- and down-crossings of a fixed, sorted set of levels, summed over records.
///
/// Up-crossing of b: x_k < b ≤ x_{k+1}; down-crossing: x_{k+1} ≤ b < x_k (the up-crossing of −b
/// by −x). Each step adds one to a contiguous run of levels, so a record costs O(n log L) with
/// difference arrays. Counts are integers: sums over records merge exactly in any order.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelCrossings {
    levels: Vec<f64>,
    up: Vec<u64>,
    down: Vec<u64>,
    records: u64,
}

impl LevelCrossings {
    /// Counters for `levels`, which must be finite and strictly ascending.
    pub fn new(levels: Vec<f64>) -> crate::error::Result<Self> {
        if levels.iter().any(|b| !b.is_finite()) || levels.windows(2).any(|w| w[0] >= w[1]) {
            return Err(crate::error::Error::invalid(
                "crossing levels",
                format!("{levels:?}"),
                "finite and strictly ascending",
            ));
        }
        let n = levels.len();
        Ok(Self {
            levels,
            up: vec![0; n],
            down: vec![0; n],
            records: 0,
        })
    }

    /// Uniform levels b_j = centre + j·step for j = −half..=half.
    pub fn uniform(centre: f64, step: f64, half: usize) -> crate::error::Result<Self> {
        let h = half as f64;
        Self::new(
            (0..=2 * half)
                .map(|j| centre + (j as f64 - h) * step)
                .collect(),
        )
    }

    /// Counters for the same levels with zero counts (to count one record in parallel, then
    /// [`merge`](Self::merge)).
    pub fn cleared(&self) -> Self {
        let n = self.levels.len();
        Self {
            levels: self.levels.clone(),
            up: vec![0; n],
            down: vec![0; n],
            records: 0,
        }
    }

    /// Counts the crossings of one record.
    pub fn add_record(&mut self, x: &[f64]) {
        let n = self.levels.len();
        let mut d_up = vec![0i64; n + 1];
        let mut d_down = vec![0i64; n + 1];
        // index of the first level ≥ v, and of the first level > v
        let first_ge = |v: f64| self.levels.partition_point(|&b| b < v);
        let first_gt = |v: f64| self.levels.partition_point(|&b| b <= v);
        for w in x.windows(2) {
            let (a, c) = (w[0], w[1]);
            if a < c {
                // levels with a < b ≤ c
                d_up[first_gt(a)] += 1;
                d_up[first_gt(c)] -= 1;
            } else if c < a {
                // levels with c ≤ b < a
                d_down[first_ge(c)] += 1;
                d_down[first_ge(a)] -= 1;
            }
        }
        let (mut u, mut d) = (0i64, 0i64);
        for j in 0..n {
            u += d_up[j];
            d += d_down[j];
            self.up[j] += u as u64;
            self.down[j] += d as u64;
        }
        self.records += 1;
    }

    /// Adds the counts of `other` (same levels).
    pub fn merge(&mut self, other: &LevelCrossings) -> crate::error::Result<()> {
        if other.levels != self.levels {
            return Err(crate::error::Error::invalid(
                "merged crossing counts",
                "different levels",
                "runs merge only with the same crossing levels",
            ));
        }
        self.up.iter_mut().zip(&other.up).for_each(|(a, b)| *a += b);
        self.down
            .iter_mut()
            .zip(&other.down)
            .for_each(|(a, b)| *a += b);
        self.records += other.records;
        Ok(())
    }

    /// Rebuilds counters from stored counts (the inverse of the accessors).
    pub fn from_counts(
        levels: Vec<f64>,
        up: Vec<u64>,
        down: Vec<u64>,
        records: u64,
    ) -> crate::error::Result<Self> {
        let mut s = Self::new(levels)?;
        if up.len() != s.levels.len() || down.len() != s.levels.len() {
            return Err(crate::error::Error::Numerical(
                "crossing counts do not match their levels".into(),
            ));
        }
        s.up = up;
        s.down = down;
        s.records = records;
        Ok(s)
    }

    /// The levels.
    pub fn levels(&self) -> &[f64] {
        &self.levels
    }

    /// Up-crossing counts per level.
    pub fn up(&self) -> &[u64] {
        &self.up
    }

    /// Down-crossing counts per level.
    pub fn down(&self) -> &[u64] {
        &self.down
    }

    /// Records counted.
    pub fn records(&self) -> u64 {
        self.records
    }

    /// Up- (`upward`) or down-crossing count at an arbitrary level `b` inside the levels,
    /// interpolated between the two neighbouring levels: linearly in ln N when both counts are
    /// positive (exact for the Gaussian ln ν⁺ up to h²/(8σ²) for level spacing h), else linearly;
    /// `None` outside [first level, last level].
    pub fn interpolated(&self, b: f64, upward: bool) -> Option<f64> {
        let counts = if upward { &self.up } else { &self.down };
        let (first, last) = (*self.levels.first()?, *self.levels.last()?);
        if !(first..=last).contains(&b) {
            return None;
        }
        if self.levels.len() == 1 {
            return Some(counts[0] as f64);
        }
        let j = self
            .levels
            .partition_point(|&l| l <= b)
            .clamp(1, self.levels.len() - 1)
            - 1;
        let (b0, b1) = (self.levels[j], self.levels[j + 1]);
        let (c0, c1) = (counts[j] as f64, counts[j + 1] as f64);
        let w = (b - b0) / (b1 - b0);
        Some(if c0 > 0.0 && c1 > 0.0 {
            (c0.ln() + w * (c1.ln() - c0.ln())).exp()
        } else {
            c0 + w * (c1 - c0)
        })
    }
}

/// Largest sample, measured from `mean`, between successive up-crossings of `mean` (one maximum
/// per cycle; the partial cycles before the first and after the last crossing are dropped).
pub fn cycle_maxima(x: &[f64], mean: f64) -> Vec<f64> {
    let mut out = Vec::new();
    let mut current: Option<f64> = None;
    for w in x.windows(2) {
        if let Some(m) = current.as_mut() {
            *m = m.max(w[0] - mean);
        }
        if w[0] < mean && mean <= w[1] {
            if let Some(m) = current {
                out.push(m);
            }
            current = Some(f64::NEG_INFINITY);
        }
    }
    out
}

/// All local maxima x_{k−1} < x_k ≥ x_{k+1}, measured from `mean`.
pub fn local_maxima(x: &[f64], mean: f64) -> Vec<f64> {
    x.windows(3)
        .filter(|w| w[0] < w[1] && w[1] >= w[2])
        .map(|w| w[1] - mean)
        .collect()
}

/// Rayleigh exceedance P(A > a) = exp(−a²/(2σ²)).
pub fn rayleigh_exceedance(a: f64, sigma: f64) -> f64 {
    (-(a * a) / (2.0 * sigma * sigma)).exp()
}

/// Cartwright–Longuet-Higgins exceedance of all maxima at standardised level h, bandwidth ε:
/// P(η > h) = Φ(−h/ε) + √(1−ε²) e^{−h²/2} Φ(h√(1−ε²)/ε).
pub fn clh_exceedance(h: f64, epsilon: f64) -> f64 {
    let phi = Normal::standard();
    let s = (1.0 - epsilon * epsilon).sqrt();
    phi.cdf(-h / epsilon) + s * (-h * h / 2.0).exp() * phi.cdf(h * s / epsilon)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counting_on_a_sinusoid() {
        let fs = 1000.0;
        let x: Vec<f64> = (0..10_000)
            .map(|k| (2.0 * std::f64::consts::PI * 3.0 * k as f64 / fs + 0.1).sin())
            .collect();
        assert_eq!(count_upcrossings(&x, 0.0), 30);
        assert_eq!(count_upcrossings(&x, 1.1), 0);
        let peaks = cycle_maxima(&x, 0.0);
        assert_eq!(peaks.len(), 29);
        assert!(peaks.iter().all(|p| (p - 1.0).abs() < 1e-4));
        assert_eq!(local_maxima(&x, 0.0).len(), 30);
    }

    /// O12: CLH at ε = 0.577: 0.9084, 0.4981, 0.1105, 0.0091 at h = 0…3; ε → 0 tends to Rayleigh.
    /// The difference-array counter equals direct counting at every level, on a record with
    /// samples exactly on levels (ties) and flat steps; merged counters add.
    #[test]
    fn level_counter_equals_direct_counting() {
        let x: Vec<f64> = (0..2000)
            .map(|k| ((k as f64 * 0.37).sin() * 3.0 + (k as f64 * 0.011).cos()).round() * 0.5)
            .collect();
        let mut c = LevelCrossings::uniform(0.0, 0.25, 16).unwrap();
        c.add_record(&x);
        let neg: Vec<f64> = x.iter().map(|v| -v).collect();
        for (j, &b) in c.levels().iter().enumerate() {
            assert_eq!(c.up()[j] as usize, count_upcrossings(&x, b), "up at {b}");
            assert_eq!(
                c.down()[j] as usize,
                count_upcrossings(&neg, -b),
                "down at {b}"
            );
        }
        assert!(c.up().iter().any(|&n| n > 10));
        let mut twice = c.clone();
        twice.merge(&c).unwrap();
        assert_eq!(twice.up()[16], 2 * c.up()[16]);
        assert_eq!(twice.records(), 2);
        assert!(
            twice
                .merge(&LevelCrossings::uniform(0.0, 0.5, 16).unwrap())
                .is_err()
        );
        assert!(LevelCrossings::new(vec![1.0, 1.0]).is_err());
    }

    /// Interpolation is exact on the levels and log-linear between them.
    #[test]
    fn interpolated_counts() {
        let c = LevelCrossings::from_counts(vec![0.0, 1.0, 2.0], vec![100, 25, 0], vec![0; 3], 1)
            .unwrap();
        assert_eq!(c.interpolated(1.0, true), Some(25.0));
        assert!((c.interpolated(0.5, true).unwrap() - 50.0).abs() < 1e-9);
        assert!((c.interpolated(1.5, true).unwrap() - 12.5).abs() < 1e-12);
        assert_eq!(c.interpolated(2.5, true), None);
        assert_eq!(c.interpolated(-0.1, true), None);
    }

    #[test]
    fn clh_oracle() {
        for (h, p) in [(0.0, 0.9084), (1.0, 0.4981), (2.0, 0.1105), (3.0, 0.0091)] {
            assert!(
                (clh_exceedance(h, 0.577) - p).abs() < 5e-4,
                "h={h}: {}",
                clh_exceedance(h, 0.577)
            );
        }
        assert!((clh_exceedance(2.0, 1e-6) - rayleigh_exceedance(2.0, 1.0)).abs() < 1e-9);
        assert!((rayleigh_exceedance(1.0, 1.0) - 0.6065).abs() < 1e-4);
    }
}
