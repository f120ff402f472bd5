#!/usr/bin/env bash
# Overhead of fix tribo/condenser: the same granular flow (inputs/box-flow,
# >= 10,000 spheres with wall and pair contacts) with and without the fix,
# side by side in one run, alternating, best of R repeats.  Last line: the ratio.
#   bench/condenser_overhead.sh [N_PER_EDGE=22] [STEPS=4000] [REPEATS=3]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
n=${1:-22}; steps=${2:-4000}; reps=${3:-3}
drv="$here/build/bin/liggghts-tribo"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
box=$(/usr/bin/python3 -c "print($n*1.25*100e-6)")
loop() {  # $1 = tribo flag ; prints the loop time in s
  (cd "$work" && "$drv" -in "$here/inputs/box-flow/in.box" -log none -echo none \
     -var n "$n" -var box "$box" -var steps "$steps" -var every "$steps" -var tribo "$1" -var speed 2.0 -var dump 0) |
    awk '/^Loop time of/ {print $4}'
}
best0=1e9; best1=1e9
for r in $(seq "$reps"); do
  t0=$(loop 0); t1=$(loop 1)
  echo "repeat $r: without fix ${t0} s, with fix ${t1} s"
  best0=$(/usr/bin/python3 -c "print(min($best0,$t0))"); best1=$(/usr/bin/python3 -c "print(min($best1,$t1))")
done
(cd "$work" && "$drv" -in "$here/inputs/box-flow/in.box" -log none -echo none \
   -var n "$n" -var box "$box" -var steps "$steps" -var every "$steps" -var tribo 1 -var speed 2.0 -var dump 0) |
  awk '/^ *Step/ {h=1; next} /^Loop/ {h=0} h && NF==7 {last=$0} END {split(last,a," "); printf "particles: %s, p-p collisions: %s, p-w collisions: %s in %s steps\n", a[2], a[4], a[5], a[1]}'
/usr/bin/python3 -c "print(f'tribo/condenser overhead: with/without = {$best1/$best0:.4f} (best of $reps, {$best0:.3f} s vs {$best1:.3f} s)')"
