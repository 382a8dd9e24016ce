#!/usr/bin/env bash
# Issue 16: cost of subset simulation on scenarios/rare-sprung-mass-1span.toml (|mass acceleration|
# beyond each threshold, N samples per level): p, CoV and passages spent from the final row of
# rare.parquet, the passages that 10 % CoV would take (CoV^2 ~ 1/N) and crude Monte Carlo's
# (1 - p)/(0.01 p). Needs python3 with pyarrow (PYTHON=...). MAGLEV=path skips the release build.
# Usage: bash benches/rare_cost.sh   (env: THRESHOLDS="0.5 0.55 0.6" N=1000)
set -euo pipefail
cd "$(dirname "$0")/.."
thresholds=${THRESHOLDS:-0.5 0.55 0.6}
n=${N:-1000}
source benches/python_env.sh
if [ -z "${MAGLEV:-}" ]; then cargo build --release --quiet; MAGLEV=./target/release/maglev; fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for x in $thresholds; do
    /usr/bin/time -f "threshold $x: %e s wall" "$MAGLEV" --threads 2 rare scenarios/rare-sprung-mass-1span.toml \
        --speed-km-h 100 --channel mass_accel_m_s2 --barrier abs --threshold "$x" \
        --samples-per-level "$n" --seed 1 --out "$work/r$x" --force > "$work/r$x.log"
    "$PYTHON" - "$work/r$x/rare.parquet" "$x" <<'PY'
import sys
import pyarrow.parquet as pq
r = [row for row in pq.read_table(sys.argv[1]).to_pylist() if row["is_final"]][0]
p, cov, spent = r["cumulative_p"], r["cov"], r["passages_spent"]
print(f"threshold {sys.argv[2]}: p = {p:.3e}, CoV {cov:.3f}, {spent} passages; for 10 % CoV "
      f"{spent * (cov / 0.1) ** 2:.3g} passages against {(1 - p) / (0.01 * p):.3g} for crude Monte Carlo")
PY
done
