#!/usr/bin/env bash
# Times `maglev psd` against scipy.signal.welch on the same 10^7-sample Parquet file (issue 2).
# Both include reading the file. Usage: bash benches/welch_vs_scipy.sh [NPERSEG...]
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
python3 - "$work/rec.parquet" <<'PY'
import sys, numpy as np, pyarrow as pa, pyarrow.parquet as pq
x = np.random.default_rng(1).standard_normal(10_000_000)
pq.write_table(pa.table({"accel_m_s2": x}), sys.argv[1])
PY
for m1 in ${@:-256 1024 4096 16384 65536}; do
    t0=$(date +%s.%N)
    ./target/release/maglev psd "$work/rec.parquet" --column accel_m_s2 --fs 100 --nperseg "$m1" --unit m/s^2 \
      --out "$work/p$m1.parquet" --force > /dev/null
    t1=$(date +%s.%N)
    py=$(python3 - "$work/rec.parquet" "$m1" <<'PY'
import sys, time
t0 = time.perf_counter()
import pyarrow.parquet as pq
from scipy import signal
x = pq.read_table(sys.argv[1]).column("accel_m_s2").to_numpy()
signal.welch(x, fs=100, nperseg=int(sys.argv[2]))
print(time.perf_counter() - t0)
PY
)
    awk -v m="$m1" -v a="$t0" -v b="$t1" -v p="$py" \
      'BEGIN { r = b - a; printf "nperseg %6d: maglev psd %.3f s, scipy %.3f s, speed-up %.1fx\n", m, r, p, p / r }'
done
