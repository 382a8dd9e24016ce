#!/usr/bin/env bash
# Issue 13: what merging many parts costs. Runs K parts of 2 realisations each of the 2-span test
# scenario (80 km/h, seed 3), two at a time, merges the folder of parts, runs the same 2K
# realisations at once, and checks that the six tables are byte-identical. Prints the times, the
# merge's peak memory and the parts' disk size. MAGLEV=path skips the build.
# Usage: bash benches/merge_parts.sh   (env: K=100)
set -euo pipefail
cd "$(dirname "$0")/.."
k=${K:-100}
n=2
if [ -z "${MAGLEV:-}" ]; then cargo build --release --quiet; MAGLEV=$PWD/target/release/maglev; fi
MAGLEV=$(realpath "$MAGLEV")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sed -e 's/^spans = 5/spans = 2/' -e 's/^element_length_m = 1.0/element_length_m = 2.0/' \
    -e 's/^speeds_km_h = .*/speeds_km_h = [80.0]/' -e 's/^lambda_min_m = 3.0/lambda_min_m = 4.0/' \
    -e 's/^lambda_max_m = 80.0/lambda_max_m = 20.0/' scenarios/lowspeed-tongji-5span.toml \
    > "$work/small.toml"
cd "$work"
mkdir parts
start=$(date +%s.%N)
seq 0 $((k - 1)) | xargs -P 2 -I{} sh -c "\"$MAGLEV\" --threads 1 run small.toml --seed 3 \
    --first-realization \$(( {} * $n )) --realizations $n \
    --out parts/part-\$(printf %05d {}) > /dev/null"
echo "parts: $k x $n realisations in $(echo "$(date +%s.%N) - $start" | bc) s"
/usr/bin/time -f "merge of $k parts: %e s wall, %M kB peak" \
    "$MAGLEV" merge parts --realization-range 0..$((k * n)) --out merged > /dev/null
/usr/bin/time -f "one run of $((k * n)) realisations: %e s wall, %M kB peak" \
    "$MAGLEV" run small.toml --seed 3 --realizations $((k * n)) --out whole > /dev/null
status=0
for f in psd maxima exceedance summary comfort state; do
    if cmp -s "whole/$f.parquet" "merged/$f.parquet"; then echo "same $f"; else echo "DIFFERS $f"; status=1; fi
done
du -sh parts | tail -1
exit $status
