#!/usr/bin/env bash
# Instructions executed by a smooth 5-span passage of the bundled car at 60 km/h (`maglev simulate
# --smooth`, whole process, every channel recorded), counted by valgrind's callgrind: the same
# count for the same binary whatever else the machine is doing, so two builds compare on a shared
# machine where CPU times vary by tens of per cent. Prints the total and the ten costliest
# functions of each binary. Counts, not seconds: vector instructions do up to 4 lanes of work.
# Usage: bash benches/instructions.sh [MAGLEV [OTHER_MAGLEV]]   (default target/release/maglev)
set -euo pipefail
cd "$(dirname "$0")/.."
command -v valgrind > /dev/null || { echo "valgrind is required (Debian package valgrind)" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for m in "${@:-target/release/maglev}"; do
    m=$(realpath "$m")
    valgrind --tool=callgrind --callgrind-out-file="$work/cg" "$m" simulate \
        scenarios/lowspeed-tongji-5span.toml --speed-km-h 60 --smooth --out "$work/sim" --force \
        > /dev/null 2> "$work/log"
    total=$(grep -o 'Collected : [0-9]*' "$work/log" | awk '{ print $3 }')
    echo "$m: $total instructions"
    callgrind_annotate --inclusive=no "$work/cg" 2> /dev/null | grep -E '^ *[0-9,]+ \(' \
        | sed -n '2,11p' | cut -c1-160
done
