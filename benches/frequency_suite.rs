//! The first-frequency suite (issue 24): synthetic records with known modes in every class of
//! [`RecordClass`], identified by each method of `maglev frequency` with its defaults, tallied per
//! method and class (share within 1 % of the records where 1 % is statistically reachable, within
//! max(1 %, 2.5 × the Cramér–Rao bound) of the others, interval coverage, not identified,
//! confident wrong answers). A benchmark, not a test; the CI subset is `tests/frequency_suite.rs`.
//!
//!   cargo bench --bench frequency_suite                  # 30 records per class, 210 in all
//!   SUITE_PER_CLASS=5 SUITE_METHODS=auto,fdd SUITE_LIST=1 cargo bench --bench frequency_suite
//!
//! `SUITE_SEED` (default 2026) picks the family of records; `SUITE_BOOTSTRAP` the resamples
//! (default 999); `SUITE_DECAYS` the free decays fitted by `--method decay` (default 100);
//! `SUITE_CLASSES` a comma-separated subset of the classes; `SUITE_LIST=1` prints every
//! record's line.

#[path = "../tests/common/frequency_suite.rs"]
mod suite;

use maglev_stochastic::analysis::modal::synthetic::RecordClass;
use maglev_stochastic::tasks::frequency::FrequencyMethod;
use rayon::prelude::*;

fn env<T: std::str::FromStr>(key: &str, default: T) -> T {
    std::env::var(key)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn main() {
    let per_class: u64 = env("SUITE_PER_CLASS", 30);
    let seed: u64 = env("SUITE_SEED", 2026);
    let n_bootstrap: usize = env("SUITE_BOOTSTRAP", 999);
    let list = std::env::var("SUITE_LIST").is_ok_and(|v| v == "1");
    let methods: Vec<FrequencyMethod> = std::env::var("SUITE_METHODS")
        .unwrap_or_else(|_| "auto,ssi,fdd,peak".into())
        .split(',')
        .map(|m| match m {
            "auto" => FrequencyMethod::Auto,
            "ssi" => FrequencyMethod::Ssi,
            "fdd" => FrequencyMethod::Fdd,
            "peak" => FrequencyMethod::Peak,
            other => panic!("SUITE_METHODS: unknown method {other} (auto, ssi, fdd, peak)"),
        })
        .collect();
    let classes: Vec<RecordClass> = match std::env::var("SUITE_CLASSES") {
        Ok(v) => RecordClass::ALL
            .into_iter()
            .filter(|c| v.split(',').any(|n| n == c.name()))
            .collect(),
        Err(_) => RecordClass::ALL.to_vec(),
    };
    let jobs: Vec<(RecordClass, u64, FrequencyMethod)> = classes
        .iter()
        .flat_map(|&c| (0..per_class).map(move |i| (c, i)))
        .flat_map(|(c, i)| methods.iter().map(move |&m| (c, i, m)))
        // FDD needs two channels: not applicable to one-channel records
        .filter(|&(c, _, m)| !(m == FrequencyMethod::Fdd && c == RecordClass::OneChannel))
        .collect();
    let t0 = std::time::Instant::now();
    let outcomes: Vec<suite::Outcome> = jobs
        .par_iter()
        .map(|&(class, i, method)| {
            // the class index keeps the record families of the classes apart
            let stream = class as u64 * 1_000_000 + i;
            let (spec, record) = class.draw(seed, stream).expect("stream below 2^63");
            let mut o = suite::evaluate(class, stream, &spec, record, method, n_bootstrap);
            o.index = i;
            o
        })
        .collect();
    let n_decays: u64 = env("SUITE_DECAYS", 100);
    let decays: Vec<suite::Outcome> = (0..n_decays)
        .into_par_iter()
        .map(|i| suite::evaluate_decay(seed, 9_000_000 + i))
        .collect();
    let mut outcomes = outcomes;
    outcomes.extend(decays);
    if list {
        for o in &outcomes {
            println!("{}", o.line());
        }
    }
    println!(
        "first-frequency suite: seed {seed}, {} records per class, {} identifications in {:.1} s",
        per_class,
        outcomes.len(),
        t0.elapsed().as_secs_f64()
    );
    print!("{}", suite::render(&outcomes));
}
