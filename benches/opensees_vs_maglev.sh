#!/usr/bin/env bash
# Side-by-side benchmark of issue 14: OpenSeesPy and `maglev simulate` on 20 constant moving
# forces (the car's magnet layout) over 5 spans, 1 m elements, zeta = 0.035, 60 km/h, both checked
# against the closed-form modal series. A benchmark, not a test: it prints times and errors.
#
# Needs the system BLAS/LAPACK that the openseespy wheel links (Debian: apt-get install libblas3
# liblapack3); the script makes a venv under target/ with openseespy, numpy and pyarrow.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/opensees-venv
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
"$venv/bin/python" -c "import openseespy.opensees, numpy, pyarrow" 2>/dev/null \
    || "$venv/bin/pip" install --quiet openseespy numpy pyarrow
cargo build --release --quiet
case=benches/opensees/twenty-forces-5span.toml
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for i in 1 2 3; do
    /usr/bin/time -f "maglev simulate (whole process): %e s wall, %U s user + %S s sys" \
        target/release/maglev simulate "$case" --speed-km-h 60 --smooth --out "$out" --force \
        > /dev/null
done
"$venv/bin/python" benches/opensees/opensees_20_forces.py "$out/timeseries.parquet"
