#!/usr/bin/env bash
# Issue 11, defect 3: the non-stationary Vanmarcke estimate against Monte Carlo on the bundled
# scenario. Runs `maglev run --realizations N --seed 1` and lists every acceleration row of
# exceedance.parquet with 0.05 <= p_mc <= 0.95: p_mc with its Wilson interval, the non-stationary
# Poisson and Vanmarcke estimates, their ratio to p_mc, and whether it is within a factor 2.
# Needs python3 with pyarrow (PYTHON=...; default target/bench-venv). MAGLEV=path skips the build.
# Usage: bash benches/exceedance_vs_mc.sh   (env: N=200)
set -euo pipefail
cd "$(dirname "$0")/.."
n=${N:-200}
source benches/python_env.sh
if [ -z "${MAGLEV:-}" ]; then cargo build --release --quiet; MAGLEV=./target/release/maglev; fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
/usr/bin/time -f "run: %e s wall, %U s user" "$MAGLEV" --threads 2 run --realizations "$n" --seed 1 \
    --out "$work/run" --force > "$work/run.log"
"$PYTHON" - "$work/run/exceedance.parquet" <<'PY'
import sys
import pyarrow.parquet as pq
rows = [r for r in pq.read_table(sys.argv[1]).to_pylist()
        if "accel" in r["channel"] and 0.05 <= r["p_mc"] <= 0.95]
print(f"{'km/h':>5} {'channel':22} {'k':>4} {'p_mc':>6} {'wilson':>13} {'poisson_ns':>10} {'vanm_ns':>8} {'ratio':>6}")
inside = within = 0
for r in rows:
    pv, pm = r["p_vanmarcke_nonstationary"], r["p_mc"]
    ratio = pv / pm
    within += 0.5 <= ratio <= 2
    inside += r["wilson_low"] <= pv <= r["wilson_high"]
    print(f"{r['speed_km_h']:5.0f} {r['channel']:22} {r['level_sigma']:4.1f} {pm:6.3f} "
          f"[{r['wilson_low']:.3f},{r['wilson_high']:.3f}] {r['p_poisson_nonstationary']:10.4f} {pv:8.4f} {ratio:6.3f}")
print(f"{within} of {len(rows)} rows within a factor 2; {inside} inside the Wilson interval; "
      f"ratio {min(r['p_vanmarcke_nonstationary'] / r['p_mc'] for r in rows):.2f}"
      f"..{max(r['p_vanmarcke_nonstationary'] / r['p_mc'] for r in rows):.2f}")
PY
