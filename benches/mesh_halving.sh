#!/usr/bin/env bash
# Mesh-halving study of every default channel of the bundled scenario (issue 11, defect 10):
# random passages at guideway element lengths 1 m and 0.5 m (and 0.25 m for one speed and seed),
# peak on the physical side and sigma over the analysis window, raw and after the zero-phase
# order-4 Butterworth low-pass at 20/30/64/100 Hz (benches/mesh_halving.py). Needs python3 with
# numpy, scipy and pyarrow (set PYTHON=...; default target/bench-venv, made on first use).
# MAGLEV=path/to/maglev skips the release build.
# Usage: bash benches/mesh_halving.sh [OUT_CSV]   (env: SPEEDS="60 100" SEEDS="7 11"
#        FINE="100:7" = speed:seed pairs also run at 0.25 m; SCENARIO=scenarios/lowspeed-tongji-5span.toml)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/mesh_halving.csv}
scenario=${SCENARIO:-scenarios/lowspeed-tongji-5span.toml}
speeds=${SPEEDS:-60 100}
seeds=${SEEDS:-7 11}
fine=${FINE:-100:7}
source benches/python_env.sh
if [ -z "${MAGLEV:-}" ]; then cargo build --release --quiet; MAGLEV=./target/release/maglev; fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
grep -q '^element_length_m = ' "$scenario" || { echo "no element_length_m line in $scenario" >&2; exit 2; }
dirs=()
run() { # element length, speed, seed
    sed "s/^element_length_m = [0-9.]*/element_length_m = $1/" "$scenario" > "$work/le$1.toml"
    local d="$work/le$1_v$2_s$3"
    local t0=$(date +%s.%N)
    "$MAGLEV" simulate "$work/le$1.toml" --speed-km-h "$2" --irregularity-seed "$3" \
        --out "$d" --force > "$d.log" 2>&1 || { cat "$d.log" >&2; exit 1; }
    awk -v a="$t0" -v b="$(date +%s.%N)" -v l="$1" -v v="$2" -v s="$3" \
        'BEGIN { printf "l_e %s m, %s km/h, seed %s: %.1f s\n", l, v, s, b - a }' >&2
    dirs+=("$d")
}
for v in $speeds; do
    for s in $seeds; do
        run 1.0 "$v" "$s"
        run 0.5 "$v" "$s"
        case " $fine " in *" $v:$s "*) run 0.25 "$v" "$s" ;; esac
    done
done
"$PYTHON" benches/mesh_halving.py "$out" "${dirs[@]}"
echo "every value: $out" >&2
