#!/usr/bin/env bash
# The default scene: glass and lactose-like spheres tribo-charged in a closed
# steel box (fix tribo/condenser), with its outputs in OUTDIR:
#   log.liggghts, dump.box (LIGGGHTS text), box.h5 (HDF5, units as attributes),
#   events.h5 (one record per collision), charge_vs_impacts.png (+ .csv),
#   impact_stats.csv.
# usage: inputs/box-flow/run.sh [OUTDIR] [-var NAME VALUE ...]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
out=${1:-$root/out/box-flow}; shift || true
mkdir -p "$out"
drv="$root/build/bin/liggghts-tribo"
py=/usr/bin/python3
export PYTHONPATH="$root/postproc${PYTHONPATH:+:$PYTHONPATH}"
steps=1000000; dt=1e-8
echo "box-flow: 512 glass spheres in a steel box, $steps steps of $dt s -> $out"
(cd "$out" && "$drv" -in "$here/in.box" -log log.liggghts -echo none -screen none \
   -var steps $steps -var dt $dt -var every 10000 -var rest 0.95 -var frac2 0 -var log events.h5 "$@")
grep -E 'tribo/condenser' "$out/log.liggghts" | sed 's/^/  /'
# q_eq and n_c of each type from the fix's report
qeq=$(grep -oE 'type [0-9]+ vs wall [^:]*: q_eq = [-0-9.e+]+' "$out/log.liggghts" | awk '{print $2":"$NF}' | paste -sd' ')
nc=$(grep -oE 'type [0-9]+ vs wall [^:]*: q_eq = [-0-9.e+]+ C \(Eq. 24, R = [0-9.e+-]+ m\), n_c = [0-9.e+-]+' "$out/log.liggghts" | awk '{print $2":"$NF}' | paste -sd' ')
$py -m tribopost dump2h5 "$out/dump.box" -o "$out/box.h5" --dt $dt --no-progress
$py -m tribopost impact-stats "$out/events.h5" --dump "$out/dump.box" -o "$out/impact_stats.csv"
# n_c of Eq. 25 scales as v^-0.8: evaluate it at the mean particle-wall impact speed of the run
vref=$(grep -oE 'n_c = [0-9.e+-]+ at [0-9.e+-]+ m/s' "$out/log.liggghts" | head -1 | awk '{print $5}')
vpw=$(awk -F, '$1 == "pw_speed_mean" {print $2}' "$out/impact_stats.csv" 2>/dev/null || true)
[ -n "$vpw" ] || vpw=$($py -c "import h5py,numpy as n; e=h5py.File('$out/events.h5')['events']; print(n.mean(e['vn'][:][e['wall'][:]>=0]))")
nc=$($py -c "import sys; v=float('$vpw'); vr=float('$vref'); print(' '.join(t.split(':')[0]+':'+repr(float(t.split(':')[1])*(v/vr)**-0.8) for t in '$nc'.split()))")
echo "  Eq. 27 curve: n_c at the mean particle-wall impact speed $vpw m/s: $nc"
$py -m tribopost charge-vs-impacts "$out/dump.box" --qeq $qeq --nc $nc -o "$out/charge_vs_impacts.png"
echo "box-flow: outputs in $out"
ls "$out"
