//! Monte Carlo throughput of `maglev run` on the bundled scenario (not a timed test).
//!
//! `cargo bench --bench run` runs N passages per speed (3 speeds; N from `MAGLEV_BENCH_N`,
//! default 16) on 1 and on 2 threads and prints passages per second and the speed-up. Outputs go
//! to a temporary folder. Peak memory is measured outside, e.g.
//! `/usr/bin/time -v target/release/maglev run --realizations 10 --out /tmp/r --force`.

use std::time::Instant;

use maglev_stochastic::spectra::Catalogue;
use maglev_stochastic::tasks::NoProgress;
use maglev_stochastic::tasks::run::RunRequest;

fn passages_per_s(threads: usize, n: u64) -> f64 {
    let dir = tempfile::tempdir().expect("temporary folder");
    let request = RunRequest {
        scenario: None,
        realizations: n,
        first_realization: 0,
        seed: 1,
        out_dir: dir.path().join("run"),
        force: true,
    };
    let catalogue = Catalogue::bundled().expect("bundled catalogue");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    let t = Instant::now();
    let report = pool
        .install(|| request.run(&catalogue, &NoProgress))
        .expect("run");
    let passages: usize = report.speeds.iter().map(|s| s.status.len()).sum();
    passages as f64 / t.elapsed().as_secs_f64()
}

fn main() {
    let n: u64 = std::env::var("MAGLEV_BENCH_N")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(16);
    let one = passages_per_s(1, n);
    let two = passages_per_s(2, n);
    println!(
        "maglev run, bundled scenario, {n} passages x 3 speeds: {one:.2} passages/s on 1 thread, \
         {two:.2} on 2 threads, speed-up {:.2}; 1000 x 3 passages would take {:.0} s on 2 threads",
        two / one,
        3000.0 / two
    );
}
