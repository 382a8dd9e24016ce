//! VFIFE guideway and coupled-passage timings (single thread; not a timed test).
//!
//! `cargo bench --bench vfife` prints:
//! - cost per element-step of the guideway update (5 loaded spans, 1 m elements);
//! - wall time of one smooth 5-span passage of the paper-002 car at 60 km/h, 1 m and 0.5 m elements.

use std::time::Instant;

use maglev_stochastic::coupled::{PassageConfig, Smooth, choose_time_step_s, run_passage};
use maglev_stochastic::guideway::{Guideway, GuidewayParams};
use maglev_stochastic::vehicle::{MaglevCar, MaglevCarParams};

/// CPU time of this thread [s] from /proc (utime + stime, clock ticks of 10 ms); on a shared
/// machine it excludes the time the thread waited for a core, which wall time does not.
fn thread_cpu_s() -> f64 {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").unwrap_or_default();
    let after = stat.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = after.split_whitespace().collect();
    let tick = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    (tick(11) + tick(12)) / 100.0
}

fn element_step_ns(le: f64, steps: usize) -> (f64, f64) {
    let p = GuidewayParams::paper002(le);
    let dt = choose_time_step_s(&p, None, 0.8).unwrap();
    let mut g = Guideway::new(p.clone(), dt).unwrap();
    // Wake every span with one small load, then time the pure update.
    for k in 0..p.spans {
        g.add_point_load((k as f64 + 0.5) * p.span_length_m, -1.0e4);
    }
    g.advance();
    let (t, c) = (Instant::now(), thread_cpu_s());
    for _ in 0..steps {
        g.advance();
    }
    let per = 1e9 / (steps * p.spans * p.elements_per_span()) as f64;
    (t.elapsed().as_secs_f64() * per, (thread_cpu_s() - c) * per)
}

fn passage_s(le: f64) -> (f64, f64, u64) {
    let p = GuidewayParams::paper002(le);
    let dt = choose_time_step_s(&p, None, 0.8).unwrap();
    let mut g = Guideway::new(p, dt).unwrap();
    let mut car = MaglevCar::new(MaglevCarParams::paper002()).unwrap();
    let cfg = PassageConfig::standard(60.0 / 3.6, 1e-3);
    let (t, c) = (Instant::now(), thread_cpu_s());
    let r = run_passage(&mut g, &mut car, &Smooth, &cfg).unwrap();
    (t.elapsed().as_secs_f64(), thread_cpu_s() - c, r.steps)
}

fn main() {
    for le in [1.0, 0.5] {
        let (wall, cpu) = element_step_ns(le, 200_000);
        println!(
            "guideway update, l_e = {le} m: {wall:.2} ns wall, {cpu:.2} ns CPU per element-step"
        );
    }
    for le in [1.0, 0.5] {
        let (wall, cpu, steps) = passage_s(le);
        println!(
            "5-span car passage at 60 km/h, l_e = {le} m: {wall:.3} s wall, {cpu:.2} s CPU, {steps} steps"
        );
    }
}
