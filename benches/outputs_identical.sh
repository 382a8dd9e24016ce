#!/usr/bin/env bash
# Behaviour-preserving refactors (issue 17): runs every command on the bundled scenarios with two
# builds of maglev and compares what they wrote. Parquet files must hold the same schema (names,
# types, field metadata), the same values bit for bit and the same file metadata apart from
# git_commit and data_crc32 (which covers the bytes that record the commit); pictures must be
# byte-identical, printed reports identical apart from wall-clock times; and no command may take
# more than 25 % (+ 0.2 s) more CPU time. Prints one line per file and exits 1 on any difference.
# Needs python3 with pyarrow (PYTHON=...; default target/bench-venv). IGNORE_KEYS=a,b also leaves
# out file metadata keys a and b (a key the new build adds on purpose).
# Usage: bash benches/outputs_identical.sh OLD_MAGLEV NEW_MAGLEV
#   e.g. git worktree add /tmp/old HEAD~1 && (cd /tmp/old && cargo build --release) &&
#        cargo build --release && bash benches/outputs_identical.sh /tmp/old/target/release/maglev target/release/maglev
set -euo pipefail
cd "$(dirname "$0")/.."
old=$(realpath "$1")
new=$(realpath "$2")
source benches/python_env.sh
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
scen=$PWD/scenarios
frame=$PWD/tests/data/steel-frame-weimar/measurement_1.parquet

timed() { # $1 = label, then the command: appends "label user-CPU-seconds" to $times
    local label=$1
    shift
    /usr/bin/time -f "$label %U" -a -o "$times" "$@"
}

every_command() { # $1 = binary, run in the current folder
    local m=$1
    timed "spectra" "$m" spectra > spectra.txt
    for s in "$scen"/curved_*.toml; do
        b=$(basename "$s" .toml)
        timed "stab-$b" "$m" stability "$s" --out "stab-$b" > "stab-$b.txt"
        timed "resp-$b" "$m" curve-response "$s" --speed-km-h 200 --paths 8 --out "resp-$b" > "resp-$b.txt"
    done
    for s in lowspeed-tongji-5span tongji-3span-coarse validation-moving-force-1span \
        validation-sprung-mass-1span rare-sprung-mass-1span; do
        timed "modes-$s" "$m" modes "$scen/$s.toml" --out "modes-$s.parquet" > "modes-$s.txt"
        timed "sim-$s" "$m" simulate "$scen/$s.toml" --speed-km-h 60 --smooth --out "sim-$s" > "sim-$s.txt"
        timed "sweep-$s" "$m" sweep "$scen/$s.toml" --speeds 40:80:20 --out "sweep-$s" > "sweep-$s.txt"
    done
    timed "run" "$m" run --realizations 3 --out run > run.txt
    timed "run-sprung" "$m" run "$scen/rare-sprung-mass-1span.toml" --realizations 4 --out run-sprung > run-sprung.txt
    timed "pem" "$m" pem "$scen/rare-sprung-mass-1span.toml" --speed-km-h 60 --lines 40 --out pem > pem.txt
    timed "pem-mc" "$m" pem "$scen/rare-sprung-mass-1span.toml" --speed-km-h 60 --lines 20 --monte-carlo 8 \
        --out pem-mc > pem-mc.txt
    timed "rare" "$m" rare "$scen/rare-sprung-mass-1span.toml" --speed-km-h 100 --samples-per-level 40 \
        --seed 3 --out rare > rare.txt
    timed "irr" "$m" irregularity --spectrum german_low_vertical --length-m 200 --dx-m 0.25 \
        --wavelength-min-m 2 --wavelength-max-m 50 --realizations 2 --out irr.parquet > irr.txt
    timed "psd" "$m" psd irr.parquet --column irregularity_m --x-column x_m --out psd.parquet > psd.txt
    timed "freq" "$m" frequency "$frame" --columns vib_l,vib_r,vib_t,ref_x,ref_y --time-column t_s \
        --bootstrap 49 --out freq.parquet > freq.txt
    timed "plot" "$m" plot run/summary.parquet --out summary-plot.svg > plot.txt
}

for side in old new; do
    mkdir "$work/$side"
    times="$work/times-$side.txt"
    (cd "$work/$side" && every_command "${!side}")
done

"$PYTHON" - "$work/old" "$work/new" <<'PY'
import os, re, sys, pathlib
# CPU time per command, old against new: a refactor must not make a command slower
times = {}
for side in ("old", "new"):
    for line in (pathlib.Path(sys.argv[1]).parent / f"times-{side}.txt").read_text().splitlines():
        label, t = line.rsplit(" ", 1)
        times.setdefault(label, {})[side] = float(t)
slower = [(l, t["old"], t["new"]) for l, t in times.items() if t["new"] > 1.25 * t["old"] + 0.2]
for l, a, b in slower:
    print(f"SLOWER  {l}: {a:.2f} s -> {b:.2f} s CPU")
print(f"{len(times)} commands timed, {len(slower)} slower by > 25 % + 0.2 s")
import pyarrow.parquet as pq
old, new = map(pathlib.Path, sys.argv[1:3])
ignored = {b"git_commit", b"data_crc32"} | {k.encode() for k in os.environ.get("IGNORE_KEYS", "").split(",") if k}
files = sorted(p.relative_to(old) for p in old.rglob("*") if p.is_file())
extra = sorted(p.relative_to(new) for p in new.rglob("*") if p.is_file() and not (old / p.relative_to(new)).exists())
bad = 0
for f in files:
    a, b = old / f, new / f
    if not b.exists():
        print(f"MISSING {f}"); bad += 1; continue
    if f.suffix == ".parquet":
        ta, tb = pq.read_table(a), pq.read_table(b)
        ma = {k: v for k, v in (pq.read_metadata(a).metadata or {}).items() if k not in ignored}
        mb = {k: v for k, v in (pq.read_metadata(b).metadata or {}).items() if k not in ignored}
        sa, sb = ta.schema.remove_metadata(), tb.schema.remove_metadata()
        same_fields = all(x.metadata == y.metadata for x, y in zip(sa, sb))
        # ARROW:schema embeds the schema metadata, git_commit included: compare it decoded
        ma.pop(b"ARROW:schema", None); mb.pop(b"ARROW:schema", None)
        ok = sa.equals(sb) and same_fields and ma == mb and ta.equals(tb)
    elif f.suffix == ".txt":
        # printed reports: the same text apart from wall-clock times ("82 passages in 0.1 s")
        wall = lambda t: re.sub(r"in [0-9.]+ s\b", "in _ s", t)
        ok = wall(a.read_text()) == wall(b.read_text())
    else:
        ok = a.read_bytes() == b.read_bytes()
    print(("same    " if ok else "DIFFERS ") + str(f))
    bad += not ok
for f in extra:
    print(f"NEW     {f}"); bad += 1
print(f"{len(files)} files compared, {bad} differ")
sys.exit(1 if bad or slower else 0)
PY
