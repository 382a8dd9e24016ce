#!/usr/bin/env bash
# SSI-cov speed against pyOMA2 (issue 10): 6 channels × 135 000 samples (90 min at 25 Hz), 50
# block rows, orders up to 80, on the same synthetic record. A benchmark, not a test.
#
#   bash benches/ssi_vs_pyoma2.sh        # needs network access to PyPI once (pyOMA-2 into a venv)
#
# maglev: `frequency --method ssi --decimate 1 --block-rows 50 --max-order 80` — FFT correlations,
# one SVD, orders 2, 4, … 80, stabilisation, clustering, harmonic check — the whole process from
# reading the .npy file; once without the record bootstrap (`--bootstrap 0`, what pyOMA2 does)
# and once with the default 999 resamples. pyOMA2: `SSI(method="cov", br=50, ordmax=80)`, run()
# (Hankel/Toeplitz, SVD, poles of every order 0 … 80 and its stabilisation labels), timed in
# process, and once with step=2 (even orders, as maglev). Wall and CPU (user + sys) times are
# printed: the machine is shared, so CPU time is the fairer number.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=target/pyoma2-venv
WORK=target/ssi-bench
mkdir -p "$WORK"
if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV"
  "$VENV/bin/pip" install --quiet --disable-pip-version-check pyOMA-2 numpy scipy
fi
cargo build --release --quiet
"$VENV/bin/python" - "$WORK/record.npy" <<'PY'
import sys
import numpy as np
from scipy.signal import lfilter
fs, n, l = 25.0, 135_000, 6
rng = np.random.default_rng(2026)
modes = [(0.8, 0.015), (1.1, 0.02), (2.4, 0.02), (3.3, 0.015), (5.1, 0.02), (7.6, 0.025)]
phi = rng.standard_normal((l, len(modes)))
q = np.zeros((len(modes), n))
for m, (f, z) in enumerate(modes):
    w = 2 * np.pi * f
    r = np.exp(-z * w / fs)
    a = [1.0, -2 * r * np.cos(w * np.sqrt(1 - z * z) / fs), r * r]
    q[m] = lfilter([1.0], a, rng.standard_normal(n + 5000))[5000:]
y = phi @ q + 0.1 * rng.standard_normal((l, n))
np.save(sys.argv[1], y.T.copy())
PY
COLS=col0,col1,col2,col3,col4,col5
run_maglev() {
  /usr/bin/time -f "%e %U %S" -o "$WORK/time.txt" target/release/maglev frequency "$WORK/record.npy" \
    --columns "$COLS" --fs 25 --method ssi --decimate 1 --block-rows 50 --max-order 80 \
    --band 0.1,10 "$@" --out "$WORK/modal.parquet" --force > "$WORK/maglev.txt"
  read -r wall user sys < "$WORK/time.txt"
  echo "maglev $*: wall ${wall} s, cpu $(echo "$user + $sys" | bc) s"
}
run_maglev --bootstrap 0
run_maglev --bootstrap 999
cat "$WORK/maglev.txt"
"$VENV/bin/python" - "$WORK/record.npy" <<'PY'
import sys, time, os
import numpy as np
from pyoma2.setup.single import SingleSetup
from pyoma2.algorithms.ssi import SSI
data = np.load(sys.argv[1])
for step in (1, 2):
    t0, c0 = time.perf_counter(), time.process_time()
    setup = SingleSetup(data, fs=25.0)
    alg = SSI(name="ssicov", method="cov", br=50, ordmax=80, step=step)
    setup.add_algorithms(alg)
    setup.run_by_name("ssicov")
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    print(f"pyOMA2 SSIcov br=50 ordmax=80 step={step}: wall {wall:.2f} s, cpu {cpu:.2f} s")
PY
