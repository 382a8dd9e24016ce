//! The first-frequency suite (issue 24), shared by the CI subset `tests/frequency_suite.rs` and
//! the benchmark `benches/frequency_suite.rs` (included there by path): synthetic records with
//! known modes from [`maglev_stochastic::analysis::modal::synthetic`], each identified by
//! `maglev frequency`'s library entry point, and the tally per method and class.

use std::collections::BTreeMap;
use std::path::PathBuf;

use maglev_stochastic::analysis::modal::synthetic::{
    DecaySpec, RecordClass, RecordSpec, SyntheticRecord,
};
use maglev_stochastic::analysis::modal::{ModalRow, Source};
use maglev_stochastic::tasks::frequency::{FrequencyMethod, FrequencyRequest};
use maglev_stochastic::tasks::psd::Sampling;

/// Relative accuracy a first frequency is judged by.
pub const TOLERANCE: f64 = 0.01;

/// Largest Cramér–Rao relative sd at which 1 % is statistically reachable (2.5 sd).
pub const REACHABLE_BOUND: f64 = 0.004;

/// Smallest SNR near the first mode at which 1 % is counted as reachable.
pub const REACHABLE_SNR: f64 = 0.5;

/// What one method made of one record.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The record's class.
    pub class: &'static str,
    /// Its index in the class.
    pub index: u64,
    /// The method.
    pub method: &'static str,
    /// The true first frequency, Hz.
    pub truth_hz: f64,
    /// Cramér–Rao bound on the relative sd of f₁.
    pub bound: f64,
    /// SNR within f₁(1 ± 2ζ).
    pub snr: f64,
    /// The reported first mode, if any.
    pub estimate_hz: Option<f64>,
    /// Its interval.
    pub interval_hz: Option<(f64, f64)>,
    /// The error or "not identified" note.
    pub note: String,
}

impl Outcome {
    /// 1 % is statistically reachable on this record.
    pub fn reachable(&self) -> bool {
        self.bound <= REACHABLE_BOUND && self.snr >= REACHABLE_SNR
    }

    /// The accuracy this record is judged by: 1 % when reachable, else max(1 %, 2.5 × bound).
    pub fn tolerance(&self) -> f64 {
        if self.reachable() {
            TOLERANCE
        } else {
            TOLERANCE.max(2.5 * self.bound)
        }
    }

    /// The estimate lies within [`Outcome::tolerance`] of the truth.
    pub fn accurate(&self) -> bool {
        self.estimate_hz
            .is_some_and(|f| (f / self.truth_hz - 1.0).abs() <= self.tolerance())
    }

    /// The interval holds the truth.
    pub fn covered(&self) -> bool {
        self.interval_hz
            .is_some_and(|(lo, hi)| lo <= self.truth_hz && self.truth_hz <= hi)
    }

    /// Identified, outside 1 % and outside its interval: a confident wrong answer.
    pub fn confident_wrong(&self) -> bool {
        self.estimate_hz
            .is_some_and(|f| (f / self.truth_hz - 1.0).abs() > TOLERANCE && !self.covered())
    }

    /// One line for the per-record listing.
    pub fn line(&self) -> String {
        format!(
            "{:<12} {:>3} {:<5} f1 {:>9.4} Hz  bound {:>7.4} %  snr {:>8.2}  got {:>9}  ci {:>21}  {}{}",
            self.class,
            self.index,
            self.method,
            self.truth_hz,
            100.0 * self.bound,
            self.snr,
            self.estimate_hz.map_or("-".into(), |f| format!("{f:.4}")),
            self.interval_hz
                .map_or("-".into(), |(a, b)| format!("{a:.4}–{b:.4}")),
            if self.confident_wrong() {
                "WRONG "
            } else if self.estimate_hz.is_some() && !self.accurate() {
                "miss "
            } else {
                ""
            },
            self.note
        )
    }
}

/// The library request `maglev frequency` builds from its defaults, on a record in memory.
pub fn request(
    method: FrequencyMethod,
    n_channels: usize,
    fs_hz: f64,
    seed: u64,
) -> FrequencyRequest {
    let mut r = FrequencyRequest::new(
        PathBuf::from("synthetic"),
        (0..n_channels).map(|c| format!("ch{c}")).collect(),
        Sampling::RateHz(fs_hz),
        method,
    );
    r.seed = seed;
    r
}

/// The method's name in tables.
pub fn method_name(m: FrequencyMethod) -> &'static str {
    match m {
        FrequencyMethod::Auto => "auto",
        FrequencyMethod::Ssi => "ssi",
        FrequencyMethod::Peak => "peak",
        FrequencyMethod::Fdd => "fdd",
        FrequencyMethod::Decay => "decay",
    }
}

/// The measured first-mode row of a report.
pub fn first_mode(rows: &[ModalRow]) -> Option<&ModalRow> {
    rows.iter()
        .find(|r| r.source == Source::Measured && r.is_first_mode == Some(true))
}

/// Identifies `record` with `method` (bootstrap `n_bootstrap`) and judges it.
pub fn evaluate(
    class: RecordClass,
    index: u64,
    spec: &RecordSpec,
    record: SyntheticRecord,
    method: FrequencyMethod,
    n_bootstrap: usize,
) -> Outcome {
    let mut req = request(method, spec.n_channels, record.fs_hz, index);
    req.n_bootstrap = n_bootstrap;
    let truth_hz = record.f1_hz;
    let mut out = Outcome {
        class: class.name(),
        index,
        method: method_name(method),
        truth_hz,
        bound: spec.frequency_bound(),
        snr: spec.snr_near_first_mode(),
        estimate_hz: None,
        interval_hz: None,
        note: String::new(),
    };
    match req.identify(record.channels, record.fs_hz) {
        Ok(report) => match first_mode(&report.rows) {
            Some(r) => {
                out.estimate_hz = Some(r.frequency_hz);
                out.interval_hz = r.ci_lower_hz.zip(r.ci_upper_hz);
            }
            None => {
                out.note = report
                    .rows
                    .iter()
                    .find(|r| !r.identified)
                    .map_or("no first mode".into(), |r| r.notes.clone())
            }
        },
        Err(e) => out.note = format!("error: {e}"),
    }
    out
}

/// `--method decay` on the free decay `index` of the family `seed` ([`DecaySpec::draw`]): judged
/// by 1 % and by its interval; the stationary Cramér–Rao bound does not apply (bound 0, counted
/// as reachable).
pub fn evaluate_decay(seed: u64, index: u64) -> Outcome {
    let (spec, record) = DecaySpec::draw(seed, index).expect("stream below 2^63");
    let req = request(FrequencyMethod::Decay, 1, spec.fs_hz, index);
    let mut out = Outcome {
        class: "free_decay",
        index,
        method: "decay",
        truth_hz: record.f1_hz,
        bound: 0.0,
        snr: f64::INFINITY,
        estimate_hz: None,
        interval_hz: None,
        note: String::new(),
    };
    match req.identify(record.channels, record.fs_hz) {
        Ok(report) => match first_mode(&report.rows).or(report.rows.first()) {
            Some(r) if r.identified => {
                out.estimate_hz = Some(r.frequency_hz);
                out.interval_hz = r.ci_lower_hz.zip(r.ci_upper_hz);
            }
            _ => out.note = "not identified".into(),
        },
        Err(e) => out.note = format!("error: {e}"),
    }
    out
}

/// Counts of one method on one class.
#[derive(Debug, Clone, Default)]
pub struct Tally {
    /// Records.
    pub n: usize,
    /// Reachable records.
    pub reachable: usize,
    /// Reachable records within 1 %.
    pub reachable_accurate: usize,
    /// Unreachable records.
    pub unreachable: usize,
    /// Unreachable records within max(1 %, 2.5 × bound).
    pub unreachable_accurate: usize,
    /// Identified records.
    pub identified: usize,
    /// Identified records with an interval.
    pub with_interval: usize,
    /// Of those, intervals holding the truth.
    pub covered: usize,
    /// Confident wrong answers.
    pub confident_wrong: usize,
}

impl Tally {
    /// Adds one outcome.
    pub fn add(&mut self, o: &Outcome) {
        self.n += 1;
        if o.reachable() {
            self.reachable += 1;
            self.reachable_accurate += usize::from(o.accurate());
        } else {
            self.unreachable += 1;
            self.unreachable_accurate += usize::from(o.accurate());
        }
        if o.estimate_hz.is_some() {
            self.identified += 1;
            if o.interval_hz.is_some() {
                self.with_interval += 1;
                self.covered += usize::from(o.covered());
            }
        }
        self.confident_wrong += usize::from(o.confident_wrong());
    }
}

/// Tallies by (method, class), with an "all" class per method.
pub fn tally(outcomes: &[Outcome]) -> BTreeMap<(&'static str, &'static str), Tally> {
    let mut t: BTreeMap<(&'static str, &'static str), Tally> = BTreeMap::new();
    for o in outcomes {
        t.entry((o.method, o.class)).or_default().add(o);
        t.entry((o.method, "all")).or_default().add(o);
    }
    t
}

/// The table of [`tally`] as text: per method and class the share within 1 % of the reachable
/// records, within max(1 %, 2.5 bound) of the others, the coverage of the identified records'
/// intervals, the share not identified and the share of confident wrong answers.
pub fn render(outcomes: &[Outcome]) -> String {
    let pct = |a: usize, b: usize| {
        if b == 0 {
            "-".to_string()
        } else {
            format!("{a}/{b} ({:.0} %)", 100.0 * a as f64 / b as f64)
        }
    };
    let mut s = format!(
        "{:<6} {:<13} {:>5} {:>18} {:>18} {:>18} {:>16} {:>16}\n",
        "method",
        "class",
        "n",
        "reachable ≤1 %",
        "other ≤2.5 bound",
        "ci coverage",
        "not identified",
        "confident wrong"
    );
    for ((m, c), t) in tally(outcomes) {
        s.push_str(&format!(
            "{:<6} {:<13} {:>5} {:>18} {:>18} {:>18} {:>16} {:>16}\n",
            m,
            c,
            t.n,
            pct(t.reachable_accurate, t.reachable),
            pct(t.unreachable_accurate, t.unreachable),
            pct(t.covered, t.with_interval),
            pct(t.n - t.identified, t.n),
            pct(t.confident_wrong, t.n)
        ));
    }
    s
}
