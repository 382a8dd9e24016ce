//! VFIFE guideway and coupled-passage timings (single thread; not a timed test).
//!
//! `cargo bench --bench vfife` prints:
//! - cost per element-step of the guideway update (5 loaded spans, 1 m elements);
//! - wall time of one smooth 5-span passage of the paper-002 car at 60 km/h, 1 m and 0.5 m elements;
//! - wall time of one random passage of the bundled scenario at 60 km/h over realisation 0 of
//!   seed 1 (set up as `maglev simulate --irregularity-seed 1` does), with a digest of every
//!   recorded sample (FNV-1a over the bits) to check that a speed-up leaves results bit-identical.

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use maglev_stochastic::coupled::{
    PassageConfig, PassageResult, Smooth, choose_time_step_s, run_passage,
};
use maglev_stochastic::excitation::{Amplitudes, ProfileGrid, ProfileSynthesizer};
use maglev_stochastic::guideway::{Guideway, GuidewayParams};
use maglev_stochastic::rng::realization_rng;
use maglev_stochastic::scenario::Scenario;
use maglev_stochastic::spectra::{Catalogue, WavelengthBand};
use maglev_stochastic::vehicle::{MaglevCar, MaglevCarParams};

/// CPU time of this thread [s] from /proc/thread-self/schedstat (time on a CPU, ns); on a shared
/// machine it excludes the time the thread waited for a core, which wall time does not.
fn thread_cpu_s() -> f64 {
    let stat = std::fs::read_to_string("/proc/thread-self/schedstat").unwrap_or_default();
    let ns = stat
        .split_whitespace()
        .next()
        .and_then(|v| v.parse::<f64>().ok());
    ns.unwrap_or(0.0) * 1e-9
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

/// FNV-1a over the bits of every recorded sample and the step count.
fn digest(r: &PassageResult) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let words = std::iter::once(r.steps)
        .chain(r.t_s.iter().map(|x| x.to_bits()))
        .chain(r.data.iter().flatten().map(|x| x.to_bits()));
    for w in words {
        for b in w.to_le_bytes() {
            h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

/// One random passage of the bundled scenario at `speed_km_h` over realisation 0 of seed 1: the
/// profile covers the timeline with Δx = λ_min/8 and a lead-in taper 2λ_max (spectra.md §5.6).
fn random_passage_s(speed_km_h: f64) -> (f64, f64, u64, u64) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/lowspeed-tongji-5span.toml");
    let scenario = Scenario::load(&path).unwrap();
    let irr = scenario.irregularity.as_ref().unwrap();
    let mut g = scenario.build_guideway().unwrap();
    let mut car = scenario.build_vehicle().unwrap();
    let mut cfg = scenario.passage_config(speed_km_h / 3.6);
    cfg.lead_in_m = 2.0 * irr.lambda_max_m;
    let tl = cfg.timeline(car.point_offsets_m(), g.length_m());
    let spectrum = Catalogue::bundled()
        .unwrap()
        .resolve(&irr.spectrum, &BTreeMap::new())
        .unwrap();
    let band = WavelengthBand::new(irr.lambda_min_m, irr.lambda_max_m).unwrap();
    let dx = irr.lambda_min_m / 8.0;
    let grid = ProfileGrid::new(tl.x_max_m - tl.x_min_m + 2.0 * dx, dx, tl.x_min_m).unwrap();
    let mut synth = ProfileSynthesizer::new(
        &spectrum,
        &band,
        grid,
        Amplitudes::Random,
        irr.allow_extrapolation,
    )
    .unwrap();
    let mut profile = synth.generate(&mut realization_rng(1, 0).unwrap());
    profile.apply_lead_in_taper(2.0 * irr.lambda_max_m).unwrap();
    let (t, c) = (Instant::now(), thread_cpu_s());
    let r = run_passage(&mut g, car.as_mut(), &profile, &cfg).unwrap();
    (
        t.elapsed().as_secs_f64(),
        thread_cpu_s() - c,
        r.steps,
        digest(&r),
    )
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
            "5-span car passage at 60 km/h, l_e = {le} m: {wall:.3} s wall, {cpu:.3} s CPU, {steps} steps"
        );
    }
    for _ in 0..3 {
        let (wall, cpu, steps, d) = random_passage_s(60.0);
        println!(
            "random passage at 60 km/h (bundled scenario, seed 1, realisation 0): {wall:.3} s \
             wall, {cpu:.3} s CPU, {steps} steps, digest {d:016x}"
        );
    }
}
