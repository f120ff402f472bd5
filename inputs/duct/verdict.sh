#!/usr/bin/env bash
# The runs that decide issue 15 (docs/duct-scene.md, "Verdict"): does the paper's critical-charge
# runaway and strong gathering at the plates come from time or from its numerics?
#   inputs/duct/verdict.sh OUTDIR [10mg|100mg|all|tiny] [JOBS] [TEND10] [TEND100]
#   10mg  (default): 10 mg/s, alpha 100 (the paper's runaway case, Fig. 4: 2.21e-13 C): the correct
#         numerics with images on and off, and with images the paper's literal numerics
#         (inputs/duct/literal.sets) all together and one switch at a time; TEND10 (default 0.05 s);
#   100mg: 100 mg/s, alpha 30 and 300, images on: the correct numerics and the literal ones
#         without `every` (contact, mirror, axial; electrostatics every 20 steps = 2e-6 s: `every`
#         costs 10x, see the docs); TEND100 (default 0.016 s);
#   all:  both; tiny: a 4 mm version of the first two runs, TEND10 default 4.5e-4 s (the script's test).
# JOBS runs at a time (default 2). Every run writes restart points every 1.5 ms: the same command
# again skips the runs that reached their end time and resumes the others (also to a later
# TEND10/TEND100). Then the time series (tribopost duct-series) of each group: OUTDIR/*.png + csv.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
out=${1:?usage: verdict.sh OUTDIR [10mg|100mg|all|tiny] [JOBS] [TEND10] [TEND100]}
stage=${2:-10mg}; jobs=${3:-2}; tend10=${4:-0.05}; tend100=${5:-0.016}
[ "$stage" = tiny ] && tend10=${4:-4.5e-4}
[[ "$jobs" =~ ^[1-9][0-9]*$ ]] || { echo "verdict.sh: JOBS '$jobs' is not a positive integer" >&2; exit 2; }
py=/usr/bin/python3
for v in "$tend10" "$tend100"; do
  $py -c "import sys, math; v = float(sys.argv[1]); sys.exit(0 if math.isfinite(v) and v > 0 else 1)" "$v" \
    2>/dev/null || { echo "verdict.sh: end time '$v' is not a positive number (s)" >&2; exit 2; }
done
lz=0.02; restart=1.5e-3
# NAME MDOT IMAGES ALPHA TEND LITERAL(- = correct numerics)
specs=()
case "$stage" in
  10mg|100mg|all) ;;
  tiny) lz=0.004; restart=1.5e-4 ;;
  *) echo "verdict.sh: stage '$stage' is not '10mg', '100mg', 'all' or 'tiny'" >&2; exit 2 ;;
esac
if [ "$stage" = tiny ]; then
  specs=("correct_m1e-5_i1_a100 1e-5 1 100 $tend10 -" "literal-all_m1e-5_i1_a100 1e-5 1 100 $tend10 all")
fi
if [ "$stage" = 10mg ] || [ "$stage" = all ]; then
  specs+=("correct_m1e-5_i1_a100 1e-5 1 100 $tend10 -" "correct_m1e-5_i0_a100 1e-5 0 100 $tend10 -")
  for sw in all contact mirror axial every; do specs+=("literal-${sw}_m1e-5_i1_a100 1e-5 1 100 $tend10 $sw"); done
fi
if [ "$stage" = 100mg ] || [ "$stage" = all ]; then
  # the literal runs first (the correct alpha 300 run repeats docs/duct-scene.md's images pair)
  for a in 300 30; do specs+=("literal-contact+mirror+axial_m1e-4_i1_a$a 1e-4 1 $a $tend100 contact,mirror,axial"); done
  for a in 30 300; do specs+=("correct_m1e-4_i1_a$a 1e-4 1 $a $tend100 -"); done
fi
mkdir -p "$out"; out=$(cd "$out" && pwd)
export PYTHONPATH="$root/postproc${PYTHONPATH:+:$PYTHONPATH}"
"$root/cfd-coupler/setup-coupling.sh" >/dev/null
launch() {
  read -r name mdot images alpha tend lit <<< "$1"
  local d="$out/$name" more=() dt=5e-8 every=4000
  if [ "$lit" != - ]; then
    more=(literal "$lit")
    if [ "$lit" = all ] || [[ ",$lit," == *,contact,* ]]; then dt=1e-7; every=2000; fi   # 0.2 ms between dumps
  fi
  # done before, to this end time or later
  if [ -e "$d/finished" ] && [ -e "$d/tend" ] && $py -c "import sys; sys.exit(0 if float(sys.argv[1]) >= float(sys.argv[2]) else 1)" "$(cat "$d/tend")" "$tend"; then
    echo "verdict: $name: finished before (to $(cat "$d/tend") s)"; true & return
  fi
  local how="start"
  if compgen -G "$d/restart.*" > /dev/null; then more+=(resume 1); how="resume"; fi
  echo "verdict: $how $name (to $tend s)"
  ( nice -n 10 "$here/run.sh" "$d" lz $lz tend "$tend" mdot "$mdot" images "$images" alpha "$alpha" eevery 20 \
        every $every dt $dt restart $restart "${more[@]}" >> "$d.log" 2>&1 && echo "$tend" > "$d/tend" ) &
}
# a failed run (the paper's contacts can blow a run up) does not stop the others: it is reported
# and left out of the figures if it wrote no duct.h5 (its text dump can still be read)
start=$(date +%s); failed=0
for s in "${specs[@]}"; do
  while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do wait -n || failed=$((failed + 1)); done
  launch "$s"
done
while [ "$(jobs -rp | wc -l)" -gt 0 ]; do wait -n || failed=$((failed + 1)); done
echo "verdict: ${#specs[@]} runs in $(( $(date +%s) - start )) s ($jobs at a time), $failed failed (see $out/*.log)"
# the time series, one figure per group of runs
# (windows of 10 ms, drift from 10 ms at 10 mg/s; windows of 4 ms, drift from 8 ms at 100 mg/s,
# where the gathering builds up over 8 ms; the curves smoothed; dotted: the paper's mean charges,
# Fig. 4, 2.21e-13 C at 10 mg/s, alpha 100, and 6.3e-14 C at 100 mg/s, alpha 30)
series() {  # OUTNAME TITLE "duct-series options" NAME...
  local fig=$1 title=$2 opts=$3; shift 3
  local runs=()
  for n in "$@"; do [ -e "$out/$n/duct.h5" ] && runs+=("$n:$out/$n/duct.h5"); done
  [ ${#runs[@]} -gt 0 ] || return 0
  # shellcheck disable=SC2086
  $py -m tribopost duct-series --run "${runs[@]}" --qsat 3.05e-13 --title "$title" $opts -o "$out/$fig.png"
}
t10=$($py -c "print(min(0.01, 0.5 * $tend10))")
series verdict_10mg "10 mg/s, alpha 100" "--window 1e-2 --trend $t10 1 --trend-block 5e-3 --smooth 2e-3 --ref-q 2.21e-13" correct_m1e-5_i1_a100 correct_m1e-5_i0_a100 literal-all_m1e-5_i1_a100 \
  literal-contact_m1e-5_i1_a100 literal-mirror_m1e-5_i1_a100 literal-axial_m1e-5_i1_a100 literal-every_m1e-5_i1_a100
series verdict_100mg "100 mg/s, images on" "--window 4e-3 --trend 8e-3 1 --trend-block 2e-3 --smooth 1e-3 --ref-q 6.3e-14" correct_m1e-4_i1_a300 literal-contact+mirror+axial_m1e-4_i1_a300 \
  correct_m1e-4_i1_a30 literal-contact+mirror+axial_m1e-4_i1_a30
ls "$out"/*.png "$out"/*.csv 2>/dev/null || true
