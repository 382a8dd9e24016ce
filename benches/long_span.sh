#!/usr/bin/env bash
# Set-up cost of a long span: the moving-force validation scenario with one span of SPAN_M metres
# (default 924, 1 m elements), one smooth passage at 100 km/h, whole process. The critical time
# step of the span is part of every scenario parse; with a dense eigen-solve of every mode it took
# about two minutes here, with the Sturm bisection of guideway::omega_max milliseconds, so the
# time printed is the passage itself.
# Usage: bash benches/long_span.sh [MAGLEV]   (default target/release/maglev)
set -euo pipefail
cd "$(dirname "$0")/.."
m=$(realpath "${1:-target/release/maglev}")
span=${SPAN_M:-924}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sed "s/^span_length_m = 24.0/span_length_m = $span.0/" scenarios/validation-moving-force-1span.toml \
    > "$work/long.toml"
grep -q "^span_length_m = $span.0" "$work/long.toml" || { echo "span_length_m not replaced" >&2; exit 1; }
/usr/bin/time -f "one $span m span, smooth passage at 100 km/h: %e s wall, %U s user, %M KB" \
    "$m" simulate "$work/long.toml" --speed-km-h 100 --smooth --out "$work/out" --force > /dev/null
