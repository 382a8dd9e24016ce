#!/usr/bin/env bash
# How much the output interval changes the low-passed acceleration extremes that `maglev run`
# reports (maxima.parquet, absmax after the zero-phase Butterworth of analysis.md §4). The
# element-scale modes (kHz) of the deck acceleration would alias into the filter's pass band if
# it were sampled at the recorded steps only; the anti-aliasing FIR (src/coupled/antialias.rs)
# keeps them out (1.7 % before it, 0.32 % with it). Runs the bundled scenario with
# output_interval_s = 1 ms (its default), 0.2 ms and 0.1 ms (the same Δt = 5e-5 s in all
# three) and prints, per acceleration
# channel, the largest relative difference of absmax over all speeds and realisations against
# the 0.1 ms record. Usage: bash benches/accel_sampling.sh [MAGLEV] (N=4 realisations, seed 1)
set -euo pipefail
cd "$(dirname "$0")/.."
maglev=$(realpath "${1:-target/release/maglev}")
source benches/python_env.sh
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for oi in 0.001 0.0002 0.0001; do
    sed "s/^output_interval_s = 0.001$/output_interval_s = $oi/" scenarios/lowspeed-tongji-5span.toml \
        > "$work/s$oi.toml"
    grep -q "^output_interval_s = $oi$" "$work/s$oi.toml"
    "$maglev" run "$work/s$oi.toml" --realizations "${N:-4}" --seed 1 --out "$work/r$oi" --force > /dev/null
done
"$PYTHON" - "$work" <<'PY'
import sys, pyarrow.parquet as pq
work = sys.argv[1]
def absmax(oi):
    t = pq.read_table(f"{work}/r{oi}/maxima.parquet").to_pylist()
    return {(r["speed_km_h"], r["realization"], r["channel"]): r["absmax"] for r in t
            if "accel" in r["channel"] and r["status"] == "ok"}
ref = absmax("0.0001")
for oi in ("0.001", "0.0002"):
    got = absmax(oi)
    worst = {}
    for k, v in ref.items():
        d = (got[k] - v) / v
        if abs(d) > abs(worst.get(k[2], (0.0,))[0]):
            worst[k[2]] = (d, k[0], k[1])
    for ch, (d, v, i) in sorted(worst.items()):
        print(f"output_interval_s = {oi}: {ch:24s} largest absmax difference {100 * d:+.2f} % "
              f"(at {v:g} km/h, realisation {i}) against 0.1 ms")
PY
