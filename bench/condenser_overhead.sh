#!/usr/bin/env bash
# Overhead of fix tribo/condenser: the same granular flow (inputs/box-flow,
# >= 10,000 spheres with wall and pair contacts) with and without the fix,
# side by side in one run, alternating, best of R repeats.  Two measures:
# the ratio of loop times (noisy on a shared 2-core machine) and the fix's
# own timer (time inside the fix / loop time without it).  Last line: the ratio.
#   bench/condenser_overhead.sh [N_PER_EDGE=22] [STEPS=4000] [REPEATS=3] [SKIN=0.5]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
n=${1:-22}; steps=${2:-4000}; reps=${3:-3}; skin=${4:-0.5}
drv="$here/build/bin/liggghts-tribo"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
box=$(/usr/bin/python3 -c "print($n*1.25*100e-6)")
run() {  # $1 = tribo flag
  (cd "$work" && "$drv" -in "$here/inputs/box-flow/in.box" -log none -echo none \
     -var n "$n" -var box "$box" -var steps "$steps" -var every "$steps" -var tribo "$1" \
     -var speed 2.0 -var dump 0 -var skin "$skin")
}
: > "$work/t0"; : > "$work/t1"; : > "$work/tf"
for r in $(seq "$reps"); do
  run 0 > "$work/o0"; run 1 > "$work/o1"
  t0=$(awk '/^Loop time of/ {print $4}' "$work/o0"); t1=$(awk '/^Loop time of/ {print $4}' "$work/o1")
  tf=$(awk '/tribo\/condenser: .* s in [0-9]+ steps/ {print $4}' "$work/o1")
  echo "repeat $r: loop without fix ${t0} s, with fix ${t1} s, inside the fix ${tf} s"
  echo "$t0" >> "$work/t0"; echo "$t1" >> "$work/t1"; echo "$tf" >> "$work/tf"
done
/usr/bin/python3 - "$work" <<'PY'
import sys, re
w = sys.argv[1]
t0 = min(map(float, open(w + "/t0").read().split()))
t1 = min(map(float, open(w + "/t1").read().split()))
tf = min(map(float, open(w + "/tf").read().split()))
out = open(w + "/o1").read()
rows = [l.split() for l in out.splitlines() if re.match(r"^\s*\d+\s+\d+\s+\S+\s+\d+\s+\d+", l)]
last = rows[-1]
print(f"particles {last[1]}, p-p collisions {last[3]}, p-w collisions {last[4]} in {last[0]} steps")
print(f"fix time / loop time without the fix: {tf / t0:.4f}")
print(f"tribo/condenser overhead: with/without = {t1 / t0:.4f} (best of loop times {t1:.3f} s / {t0:.3f} s)")
PY
