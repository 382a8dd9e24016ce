//! The first frequency across a population of records with known modes (issue 24): a fixed-seed
//! subset of the benchmark suite (`benches/frequency_suite.rs`), every class, with the targets
//! stated as counts. Each record is drawn from its own realisation stream, so the subset is the
//! same records on every machine and thread count.
//!
//! Targets per class, for `--method auto` (SSI-cov cross-checked by FDD): no record where 1 % is
//! statistically reachable (Cramér–Rao relative sd ≤ 0.4 %, SNR ≥ 0.5 near f₁) misses 1 %, no
//! confident wrong answer (outside 1 % and outside the reported interval) on those records and
//! at most [`MAX_WRONG_BURIED`] on the others, and the 95 % intervals hold the truth on all but
//! [`MAX_UNCOVERED`] of the identified records. Build 1818858
//! failed the baseline, acceleration, one-channel and short classes (a spurious low mode, or a
//! band set by it that excluded the true mode); FDD alone failed drift, harmonics and close
//! modes (a noise wiggle or a machinery line taken for the first mode).

#[path = "common/frequency_suite.rs"]
#[allow(dead_code)] // the benchmark uses the rest
mod suite;

use maglev_stochastic::analysis::modal::synthetic::RecordClass;
use maglev_stochastic::tasks::frequency::FrequencyMethod;
use rayon::prelude::*;

/// Seed of the subset's family of records (the benchmark's default).
const SEED: u64 = 2026;

/// Records per class.
const PER_CLASS: u64 = 5;

/// Intervals allowed to miss the truth among a class's identified records: with 95 % coverage,
/// P(2 or more misses of 5) = 2.3 %.
const MAX_UNCOVERED: usize = 1;

/// Confident wrong answers allowed per class on records whose first mode is buried (SNR < 0.5
/// near it: an acceleration record weights it down by ω⁴), where the lowest mode SSI and FDD can
/// see is the second.
const MAX_WRONG_BURIED: usize = 1;

fn outcomes(class: RecordClass, method: FrequencyMethod, n: u64) -> Vec<suite::Outcome> {
    (0..n)
        .into_par_iter()
        .map(|i| {
            let stream = class as u64 * 1_000_000 + i;
            let (spec, record) = class.draw(SEED, stream).unwrap();
            suite::evaluate(class, stream, &spec, record, method, 199)
        })
        .collect()
}

/// Runs the first `n` records of the class with `method` and checks the targets above; every
/// record's line is printed on failure.
fn check_first(class: RecordClass, method: FrequencyMethod, n: u64) {
    let out = outcomes(class, method, n);
    let listing: String = out.iter().map(|o| o.line() + "\n").collect();
    let t = suite::tally(&out)[&(suite::method_name(method), "all")].clone();
    assert_eq!(
        t.reachable_accurate,
        t.reachable,
        "{}: reachable records outside 1 %:\n{listing}",
        class.name()
    );
    let wrong_reachable = out
        .iter()
        .filter(|o| o.reachable() && o.confident_wrong())
        .count();
    assert_eq!(
        wrong_reachable,
        0,
        "{}: confident wrong answers where 1 % is reachable:\n{listing}",
        class.name()
    );
    assert!(
        t.confident_wrong <= MAX_WRONG_BURIED,
        "{}: confident wrong answers:\n{listing}",
        class.name()
    );
    assert!(
        t.with_interval - t.covered <= MAX_UNCOVERED,
        "{}: {} of {} intervals miss the truth:\n{listing}",
        class.name(),
        t.with_interval - t.covered,
        t.with_interval
    );
}

fn check(class: RecordClass, method: FrequencyMethod) {
    check_first(class, method, PER_CLASS);
}

#[test]
fn auto_on_the_baseline_class() {
    check(RecordClass::Baseline, FrequencyMethod::Auto);
}

#[test]
fn auto_on_accelerations() {
    check(RecordClass::Acceleration, FrequencyMethod::Auto);
}

/// Six records: build 1818858 reported 1.2455 Hz for the 0.5252 Hz first mode of the sixth (a
/// strong drift hid it from SSI, while FDD saw it 15.7 dB above its background).
#[test]
fn auto_on_drifting_records() {
    check_first(RecordClass::Drift, FrequencyMethod::Auto, 6);
}

#[test]
fn auto_on_records_with_machinery_harmonics() {
    check(RecordClass::Harmonics, FrequencyMethod::Auto);
}

#[test]
fn auto_on_close_modes() {
    check(RecordClass::CloseModes, FrequencyMethod::Auto);
}

#[test]
fn auto_on_one_channel() {
    check(RecordClass::OneChannel, FrequencyMethod::Auto);
}

#[test]
fn auto_on_short_records() {
    check(RecordClass::Short, FrequencyMethod::Auto);
}

/// Free decays fitted by `--method decay` (f 1–50 Hz, ζ 0.5–5 %, noise 0.5–5 %): every fit within
/// 1 %, and the 95 % t interval holds the truth on at least 17 of 20 (P(more than 3 misses | 95 %
/// coverage) = 1.6 %; 94 of 100 over the benchmark's decays).
#[test]
fn decay_fits_hold_their_interval() {
    let out: Vec<suite::Outcome> = (0..20u64)
        .into_par_iter()
        .map(|i| suite::evaluate_decay(SEED, 9_000_000 + i))
        .collect();
    let listing: String = out.iter().map(|o| o.line() + "\n").collect();
    let t = suite::tally(&out)[&("decay", "all")].clone();
    assert_eq!(t.reachable_accurate, t.n, "fits outside 1 %:\n{listing}");
    assert!(t.with_interval - t.covered <= 3, "{listing}");
}

/// FDD alone on drifting records and on records with machinery harmonics: every answer within
/// 5 % of f₁ (resolution may cost 1 %, but neither a noise peak of the drift nor a sinusoid is
/// taken for the first mode). Build 1818858 reported 3.34 Hz for 7.50 Hz, 2.59 Hz for 12.5 Hz, and
/// a harmonic line on every one of the harmonics records (0.79 Hz for 1.48 Hz, …).
#[test]
fn fdd_takes_neither_drift_nor_a_harmonic_for_the_first_mode() {
    for class in [RecordClass::Drift, RecordClass::Harmonics] {
        let out = outcomes(class, FrequencyMethod::Fdd, PER_CLASS);
        let listing: String = out.iter().map(|o| o.line() + "\n").collect();
        assert!(
            out.iter().all(|o| o
                .estimate_hz
                .is_some_and(|f| (f / o.truth_hz - 1.0).abs() <= 0.05)),
            "{}:\n{listing}",
            class.name()
        );
    }
}
