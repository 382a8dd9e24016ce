#!/usr/bin/env bash
# How often the PD magnet current clamps at 0 A in random passages of the bundled scenario, as a
# function of the irregularity's shortest wavelength lambda_min (issue 11, defect 4). Per lambda_min
# and speed: passages with any clamp, clamped magnets per passage, clamped time summed over the
# magnets (magnet-ms), passages ending in contact, and the largest |gap deviation| and the current
# range over all magnets; plus one smooth passage per speed. The clamp is the PD derivative term:
# K_d dh/dt < -I0 when the gap closes faster than I0/K_d = 17 mm/s. Needs python3 with pyarrow (PYTHON=...; default target/bench-venv).
# MAGLEV=path/to/maglev skips the release build.
# Usage: bash benches/clamp_vs_lambda_min.sh   (env: LAMBDAS="1 1.5 2 3 5" SPEEDS="60 80 100"
#        SEEDS=8 passages per cell, seeds 1..SEEDS; SCENARIO=scenarios/lowspeed-tongji-5span.toml)
set -euo pipefail
cd "$(dirname "$0")/.."
scenario=${SCENARIO:-scenarios/lowspeed-tongji-5span.toml}
lambdas=${LAMBDAS:-1 1.5 2 3 5}
speeds=${SPEEDS:-60 80 100}
nseeds=${SEEDS:-8}
source benches/python_env.sh
if [ -z "${MAGLEV:-}" ]; then cargo build --release --quiet; MAGLEV=./target/release/maglev; fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
grep -q '^lambda_min_m = ' "$scenario" || { echo "no lambda_min_m line in $scenario" >&2; exit 2; }
for v in $speeds; do
    "$MAGLEV" simulate "$scenario" --speed-km-h "$v" --smooth \
        --out "$work/smooth_v$v" --force > "$work/smooth_v$v.log" 2>&1 || true
    for lam in $lambdas; do
        sed "s/^lambda_min_m = [0-9.]*/lambda_min_m = $lam/" "$scenario" > "$work/lam$lam.toml"
        for s in $(seq 1 "$nseeds"); do
            d="$work/lam${lam}_v${v}_s$s"
            "$MAGLEV" simulate "$work/lam$lam.toml" --speed-km-h "$v" \
                --irregularity-seed "$s" --out "$d" --force > "$d.log" 2>&1 || true
        done
    done
done
"$PYTHON" - "$work" <<'PY'
import glob, os, re, sys
from collections import defaultdict
import numpy as np, pyarrow.parquet as pq

work = sys.argv[1]
cells = defaultdict(list)
for log in sorted(glob.glob(f"{work}/*.log")):
    d = log[:-4]
    name = os.path.basename(d)
    m = re.match(r"(?:lam([0-9.]+)|smooth)_v([0-9.]+)(?:_s([0-9]+))?$", name)
    lam = m[1] or "smooth"
    v = float(m[2])
    text = open(log).read()
    path = f"{d}/timeseries.parquet"
    if not os.path.exists(path):
        contact = "struck the rail" in text
        if not contact:
            sys.exit(f"{name}: simulate failed:\n{text}")
        cells[(lam, v)].append(dict(contact=True))
        continue
    t = pq.read_table(path)
    md = t.schema.metadata
    events = md.get(b"events", b"none").decode()
    dt = float(md[b"time_step_s"].decode())
    magnets, steps, t_first = set(), 0, []
    for e in re.finditer(r"current clamped at 0 A x(\d+) at magnet (\d+) \(first t = ([0-9.e+-]+) s", events):
        steps += int(e[1]); magnets.add(int(e[2])); t_first.append(float(e[3]))
    gap = max(np.abs(np.asarray(t[c])).max() for c in t.column_names if c.endswith("_gap_dev_m"))
    cur = [c for c in t.column_names if c.endswith("_current_a")]
    imax = max(np.asarray(t[c]).max() for c in cur) if cur else float("nan")
    imin = min(np.asarray(t[c]).min() for c in cur) if cur else float("nan")
    cells[(lam, v)].append(dict(contact=False, magnets=len(magnets), steps=steps, dt=dt,
                                t_first=min(t_first) if t_first else None, gap=gap, imax=imax, imin=imin))

def key(k):
    return (k[0] != "smooth", float(k[0]) if k[0] != "smooth" else 0.0, k[1])

print(f"{'lambda_min':>10} {'v km/h':>6} {'f=v/lmin':>8} {'N':>3} {'clamped':>8} {'contact':>7} "
      f"{'magnets/pass':>12} {'clamped magnet-ms/pass':>22} {'max|gap dev| mm':>15} {'I range A':>14}")
for k in sorted(cells, key=key):
    rows = cells[k]
    ok = [r for r in rows if not r["contact"]]
    n_cl = sum(1 for r in ok if r["steps"] > 0)
    n_ct = sum(1 for r in rows if r["contact"])
    f = "-" if k[0] == "smooth" else f"{k[1] / 3.6 / float(k[0]):.1f}"
    mag = np.mean([r["magnets"] for r in ok]) if ok else float("nan")
    ms = np.mean([r["steps"] * r["dt"] * 1e3 for r in ok]) if ok else float("nan")
    gap = max(r["gap"] for r in ok) * 1e3 if ok else float("nan")
    ir = f"{min(r['imin'] for r in ok):.1f}..{max(r['imax'] for r in ok):.1f}" if ok else "-"
    print(f"{k[0]:>10} {k[1]:6.0f} {f:>8} {len(rows):3d} {n_cl:4d}/{len(ok):<3d} {n_ct:7d} "
          f"{mag:12.1f} {ms:22.2f} {gap:15.3f} {ir:>14}")
PY
