//! Benchmarks of the curved-track model (issue 4): a full critical-speed scan 0–700 km/h at
//! 1 km/h with refinement, and 10⁴ Monte Carlo paths of 10 s at Δt = 1e-3 s on 1 and 2 threads.
//!
//! Run with `cargo bench --bench curved`. The scan uses criterion; the Monte Carlo run (about a
//! second per repetition) is timed directly, best of 3, and prints the 1→2 thread speed-up.

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use criterion::Criterion;
use maglev_stochastic::curved::critical::{SpeedGrid, critical_speeds};
use maglev_stochastic::curved::params::Axis;
use maglev_stochastic::curved::scenario::CurvedScenario;
use maglev_stochastic::curved::stochastic::{AxisSde, PathStepper, Scheme, final_states};
use maglev_stochastic::units::km_h_to_m_s;

fn scenario(name: &str) -> CurvedScenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name);
    CurvedScenario::load(&path).expect("shipped scenario")
}

fn scan(c: &mut Criterion) {
    let s = scenario("curved_lateral_bank_coil.toml");
    let grid = SpeedGrid::new(km_h_to_m_s(700.0), km_h_to_m_s(1.0)).unwrap();
    c.bench_function("curved scan 0-700 km/h, 1 km/h, both axes, coil", |b| {
        b.iter(|| {
            for axis in Axis::BOTH {
                black_box(critical_speeds(black_box(&s.model), axis, &grid));
            }
        })
    });
}

fn monte_carlo() {
    let s = scenario("curved_vertical_sag_quasi_static.toml");
    let sde = AxisSde::new(
        &s.model,
        Axis::Vertical,
        km_h_to_m_s(200.0),
        s.noise(Axis::Vertical),
    )
    .unwrap();
    let stepper = PathStepper::new(&sde, Scheme::EulerMaruyama, 1e-3).unwrap();
    let (paths, steps) = (10_000, 10_000);
    let mut best = [f64::INFINITY; 2];
    for (slot, threads) in [1usize, 2].into_iter().enumerate() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        for _ in 0..3 {
            let t = Instant::now();
            black_box(pool.install(|| final_states(&stepper, 1, paths, steps).unwrap()));
            best[slot] = best[slot].min(t.elapsed().as_secs_f64());
        }
    }
    println!(
        "curved Monte Carlo, {paths} paths x {steps} steps (10 s at 1e-3 s), Euler-Maruyama, 2 states: \
         1 thread {:.3} s, 2 threads {:.3} s, speed-up {:.2}",
        best[0],
        best[1],
        best[0] / best[1]
    );
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    scan(&mut c);
    c.final_summary();
    monte_carlo();
}
