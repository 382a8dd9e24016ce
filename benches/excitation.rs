//! Speed of the excitation foundation (single thread):
//! - synthesis of a 10⁷-point profile (weights precomputed, as across realisations);
//! - Welch PSD of 10⁷ samples for nperseg 256 … 65536 (analysis.md §15).
//!
//! Run: `cargo bench --bench excitation`. `benches/welch_vs_scipy.sh` times `maglev psd` against
//! scipy on the same file.

use std::collections::BTreeMap;

use criterion::{Criterion, criterion_group, criterion_main};
use maglev_stochastic::analysis::{Average, Detrend, WelchConfig, WelchPlan, Window};
use maglev_stochastic::excitation::{Amplitudes, ProfileGrid, ProfileSynthesizer};
use maglev_stochastic::rng::realization_rng;
use maglev_stochastic::spectra::{Catalogue, WavelengthBand};

fn profile(c: &mut Criterion) {
    let s = Catalogue::bundled()
        .unwrap()
        .entry("german_low_vertical")
        .unwrap()
        .instantiate(&BTreeMap::new())
        .unwrap();
    let band = WavelengthBand::new(1.0, 150.0).unwrap();
    let grid = ProfileGrid::new(1.25e6, 0.125, 0.0).unwrap(); // N = 10⁷
    assert_eq!(grid.n, 10_000_000);
    let mut syn = ProfileSynthesizer::new(&s, &band, grid, Amplitudes::Random, false).unwrap();
    let mut values = vec![0.0; grid.n];
    let mut slopes = vec![0.0; grid.n];
    let mut g = c.benchmark_group("profile_1e7");
    g.sample_size(10);
    g.bench_function("values", |b| {
        b.iter(|| syn.generate_into(&mut realization_rng(1, 0).unwrap(), &mut values, None));
    });
    g.bench_function("values_and_slopes", |b| {
        b.iter(|| {
            syn.generate_into(
                &mut realization_rng(1, 0).unwrap(),
                &mut values,
                Some(&mut slopes),
            )
        });
    });
    g.bench_function("setup_weights_and_plan", |b| {
        b.iter(|| ProfileSynthesizer::new(&s, &band, grid, Amplitudes::Random, false).unwrap());
    });
    g.finish();
}

fn welch(c: &mut Criterion) {
    let n = 10_000_000;
    let mut rng = realization_rng(2, 0).unwrap();
    let x: Vec<f64> = (0..n)
        .map(|_| rand::RngExt::random::<f64>(&mut rng) - 0.5)
        .collect();
    let mut g = c.benchmark_group("welch_1e7");
    g.sample_size(10);
    for m in [256, 1024, 4096, 16384, 65536] {
        let cfg = WelchConfig::new(
            n,
            m,
            0.5,
            None,
            Window::HannPeriodic,
            Detrend::Constant,
            Average::Mean,
        )
        .unwrap();
        let mut plan = WelchPlan::new(cfg);
        g.bench_function(format!("nperseg_{m}"), |b| {
            b.iter(|| plan.estimate(&x, 100.0).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, profile, welch);
criterion_main!(benches);
