#!/usr/bin/env bash
# Whole-process CPU time of two everyday commands, and the size of what they write: a smooth
# 5-span passage of the bundled car at 60 km/h (`simulate --smooth`, every channel recorded) and
# a small Monte Carlo job (`run --realizations 6 --threads 1`, 3 speeds). Each is repeated REPEAT
# times (default 5) and the median user+system CPU time printed: CPU time, because wall time on a
# shared machine varies by tens of per cent. Give a second binary to compare two builds.
# Usage: bash benches/process_time.sh [MAGLEV [OTHER_MAGLEV]]   (default target/release/maglev)
set -euo pipefail
cd "$(dirname "$0")/.."
repeat=${REPEAT:-5}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

median_cpu() { # the command's median user+system CPU seconds over $repeat runs
    for _ in $(seq "$repeat"); do
        /usr/bin/time -f "%U %S" -o "$work/t" "$@" > /dev/null
        awk '{ printf "%.3f\n", $1 + $2 }' "$work/t"
    done | sort -n | awk '{ a[NR] = $1 } END { print a[int((NR + 1) / 2)] }'
}

for m in "${@:-target/release/maglev}"; do
    m=$(realpath "$m")
    sim=$(median_cpu "$m" simulate scenarios/lowspeed-tongji-5span.toml --speed-km-h 60 --smooth \
        --out "$work/sim" --force)
    size=$(stat -c %s "$work/sim/timeseries.parquet")
    run=$(median_cpu "$m" --threads 1 run --realizations 6 --out "$work/run" --force)
    echo "$m: simulate --smooth ${sim} s CPU (timeseries.parquet ${size} bytes); run --realizations 6 --threads 1 ${run} s CPU"
done
