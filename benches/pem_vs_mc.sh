#!/usr/bin/env bash
# Issue 15: speed and convergence of the pseudo-excitation method on the bundled scenario at one
# speed. Times `maglev pem --lines M` for each M, prints the peak sigma(t) of every channel over the
# analysis window per M and its change against the largest M, then times the `maglev run` of N
# passages at that speed (the Monte Carlo that gives sigma(t) to about +-4.5 % for N = 1000), and
# compares sigma(t) with pem's own Monte Carlo band (`--monte-carlo MC`): fraction of the window's
# samples inside the 95 % chi-square band and the ratio of window mean squares.
# Needs python3 with numpy and pyarrow (PYTHON=...). MAGLEV=path skips the release build.
# Usage: bash benches/pem_vs_mc.sh   (env: SPEED=80 LINES="40 80 160" N=1000 MC=200)
set -euo pipefail
cd "$(dirname "$0")/.."
speed=${SPEED:-80}
lines=${LINES:-40 80 160}
n=${N:-1000}
mc=${MC:-200}
source benches/python_env.sh
if [ -z "${MAGLEV:-}" ]; then cargo build --release --quiet; MAGLEV=./target/release/maglev; fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sed "s/^speeds_km_h = .*/speeds_km_h = [$speed.0]/" scenarios/lowspeed-tongji-5span.toml > "$work/one.toml"
for m in $lines; do
    /usr/bin/time -f "pem --lines $m: %e s wall, %U s user" "$MAGLEV" --threads 2 pem "$work/one.toml" \
        --speed-km-h "$speed" --lines "$m" --out "$work/pem$m" --force > "$work/pem$m.log"
done
/usr/bin/time -f "run --realizations $n: %e s wall, %U s user" "$MAGLEV" --threads 2 run "$work/one.toml" \
    --realizations "$n" --seed 1 --out "$work/mc" --force > "$work/mc.log"
last=${lines##* }
"$MAGLEV" --threads 2 pem "$work/one.toml" --speed-km-h "$speed" --lines "$last" \
    --monte-carlo "$mc" --seed 3 --out "$work/band" --force > "$work/band.log"
"$PYTHON" - "$work" "$lines" <<'PY'
import sys
import numpy as np
import pyarrow.parquet as pq
work, lines = sys.argv[1], [int(m) for m in sys.argv[2].split()]

def table(path):
    t = pq.read_table(path)
    return t.to_pydict(), float(t.schema.metadata[b"analysis_t_start_s"])

peaks = {}
for m in lines:
    d, t0 = table(f"{work}/pem{m}/sigma.parquet")
    ts, ch, s = np.array(d["t_s"]), np.array(d["channel"]), np.array(d["sigma"])
    peaks[m] = {c: s[(ch == c) & (ts >= t0)].max() for c in dict.fromkeys(d["channel"])}
ref = peaks[lines[-1]]
print("peak sigma(t) per channel, and its change against M =", lines[-1])
for c in ref:
    print(f"{c:22}" + "".join(f"  M={m}: {peaks[m][c]:.5e} ({(peaks[m][c] / ref[c] - 1) * 100:+.3f} %)" for m in lines))
d, t0 = table(f"{work}/band/sigma.parquet")
b = pq.read_table(f"{work}/band/sigma_mc.parquet").to_pydict()
for c in ref:
    sel = lambda t: [i for i, (x, y) in enumerate(zip(t["channel"], t["t_s"])) if x == c and y >= t0]
    i, j = sel(d), sel(b)
    s = np.array(d["sigma"])[i]
    lo, hi, sm = (np.array(b[k])[j] for k in ("sigma_low", "sigma_high", "sigma"))
    print(f"{c:22} inside the MC band at {np.mean((s >= lo) & (s <= hi)):.2f} of the samples; "
          f"window mean square pem/MC {np.sum(s**2) / np.sum(sm**2):.3f}")
PY
