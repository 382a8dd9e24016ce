#!/usr/bin/env bash
# How much the car's coarse steps on the rigid ground ahead of the guideway
# (simulation.rigid_ground_multirate) change a random passage of the bundled scenario inside the
# analysis window (from the end of the 160 m taper on): per channel, the relative change of the
# window RMS and the largest sample difference relative to that RMS, against one Δt throughout.
# Usage: bash benches/multirate_window.sh [SPEED_KM_H...] (default 60 100; seed 7, realisation 0)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sed 's/^start_clearance_m = 0.05/start_clearance_m = 0.05\nrigid_ground_multirate = false/' \
    scenarios/lowspeed-tongji-5span.toml > "$work/single.toml"
for v in ${@:-60 100}; do
    ./target/release/maglev simulate scenarios/lowspeed-tongji-5span.toml --speed-km-h "$v" \
        --irregularity-seed 7 --out "$work/coarse$v" --force > /dev/null 2>&1
    ./target/release/maglev simulate "$work/single.toml" --speed-km-h "$v" \
        --irregularity-seed 7 --out "$work/single$v" --force > /dev/null 2>&1
    python3 - "$work/coarse$v/timeseries.parquet" "$work/single$v/timeseries.parquet" "$v" <<'PY'
import sys, numpy as np, pyarrow.parquet as pq
a, b, v = pq.read_table(sys.argv[1]), pq.read_table(sys.argv[2]), float(sys.argv[3])
t = np.asarray(b["t_s"])
w = t >= 160.0 / (v / 3.6)
rms_rel, worst, name_rms, name_worst = 0.0, 0.0, "", ""
for c in b.column_names[1:]:
    x, y = np.asarray(a[c])[w], np.asarray(b[c])[w]
    r = np.sqrt(np.mean(y * y))
    if r == 0.0:
        continue
    d_rms = abs(np.sqrt(np.mean(x * x)) / r - 1.0)
    d_max = np.abs(x - y).max() / r
    if d_rms > rms_rel:
        rms_rel, name_rms = d_rms, c
    if d_max > worst:
        worst, name_worst = d_max, c
print(f"{v:.0f} km/h: window RMS change <= {rms_rel:.2e} ({name_rms}); "
      f"largest sample difference <= {worst:.2e} of the RMS ({name_worst})")
PY
done
