#!/usr/bin/env bash
# The duct paper's parameter study (Figs. 2-4):
#   inputs/duct/scenes.sh OUTDIR [reduced|full] [JOBS]
# 16 coupled runs: alpha 10 30 100 300 x images off/on x 10 and 100 mg/s, in the paper's duct
# (2 mm x 2 mm x 2 cm). JOBS runs at a time (default: the number of cores; one coupled run keeps
# one core busy, its DEM and CFD sides take turns).
#   reduced (default): 6 ms simulated (about two residence times), 10 ms for the pair at 100 mg/s and
#     alpha 300 (the gathering at the plates needs the full duct), electrostatics every 20 steps
#     (1e-6 s); the figures pool the last 3 ms of every run;
#   images: only 100 mg/s and alpha 300, images on and off, 16 ms (the gathering at the plates
#     builds up over about 8 ms; about 14 min on 2 cores), the figures pool t >= 8 ms;
#   tiny: 4 mm, 0.45 ms (the test of this script);
#   literal[:SWITCH,...]: the paper's literal numerics (docs/duct-scene.md, inputs/duct/literal.sets;
#     all four switches, or those listed) on the key cases of issue 15 - 10 mg/s alpha 100,
#     100 mg/s alpha 30 and 300, images off and on - 6 ms, restart points every 1.5 ms
#     (resumable as `full`); not a recommended set-up: it reproduces the paper's numerics;
#   full: the paper's 0.2 s with the recommended electrostatics (docs/duct-scene.md, measured: below 1 %
#     RMS force error at 1/6.2 of the CPU time of the paper's method every 2 steps): the
#     converged method at tol 1e-3 with its cutoff for an RMS error of 3e-3, updated every 6 steps at alpha 300
#     and every 4 at the other alphas (images: 0.82-0.84 % at alpha 300, 0.83 % at alpha 30, 0.64-0.69 % at
#     alpha 100, 0.70-0.99 % at alpha 10; inputs/duct/accuracy_states.sh), the changed
#     charges' terms at every step where a charge changed (refresh incremental; without images, fix
#     electro/coulomb: every 7 steps and a full update where a charge changed); see
#     docs/duct-scene.md for its measured cost before starting it; restart points every 1.5 simulated ms:
#     the same command again skips the finished runs and resumes the others from their latest restart point.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
out=${1:?usage: scenes.sh OUTDIR [reduced|images|full|tiny|literal[:SWITCH,...]] [JOBS]}; mode=${2:-reduced}
jobs=${3:-$(nproc)}
[[ "$jobs" =~ ^[1-9][0-9]*$ ]] || { echo "scenes.sh: JOBS '$jobs' is not a positive integer" >&2; exit 2; }
lz=0.02
tlong=""                                            # longer simulated time of the alpha 300, 100 mg/s pair
every=4000                                          # dump interval, steps (0.2 ms)
dt=5e-8                                             # DEM step, s (docs/duct-scene.md: why not 1e-7)
literal=""                                          # the literal switches (run.sh literal ...)
esets=()                                            # other electrostatics keys (run.sh SECTION.KEY VALUE)
case "$mode" in
  literal|literal:*)
    literal=${mode#literal}; literal=${literal#:}; literal=${literal:-all}; mode=literal
    tend=6e-3; eevery=20; tpool=3e-3; restart=1.5e-3
    # the contact switch runs at the paper's 1e-7 s: the same 0.2 ms between dumps
    if [ "$literal" = all ] || [[ ",$literal," == *,contact,* ]]; then dt=1e-7; every=2000; fi ;;
  reduced) tend=6e-3; eevery=20; tpool=3e-3; restart=0; tlong=1e-2 ;;  # electrostatics every 1e-6 s: 4.3 % RMS force error on the full duct (docs/duct-scene.md)
  # full: restart points every 1.5 ms; the recommended electrostatics (docs/duct-scene.md: 0.82-0.84 % RMS force error on the full duct; the refresh and the interval per run in launch)
  full)    tend=0.2;  eevery=7; tpool=0.01; restart=1.5e-3; esets=(electrostatics.method converged electrostatics.tol 1e-3 electrostatics.cutoff_rms 3e-3) ;;
  tiny)    tend=4.5e-4; eevery=20; tpool=3e-4; restart=1.5e-4; lz=0.004 ;;  # the study script's own test
  images)  tend=1.6e-2; eevery=20; tpool=8e-3; restart=1.5e-3 ;;  # the images effect: 100 mg/s, alpha 300 only
  *) echo "scenes.sh: mode '$mode' is not 'reduced', 'images', 'full', 'tiny' or 'literal[:SWITCH,...]'" >&2; exit 2 ;;
esac
mkdir -p "$out"; out=$(cd "$out" && pwd)
export PYTHONPATH="$root/postproc${PYTHONPATH:+:$PYTHONPATH}"
py=/usr/bin/python3
"$root/cfd-coupler/setup-coupling.sh" >/dev/null   # once, not in every parallel run
if [ "$mode" = tiny ]; then every=1000; fi
# the costliest runs first (the cost grows with the number of particles, i.e. with mdot)
specs=()
if [ "$mode" = images ]; then
  specs=(1e-4:1:300 1e-4:0:300)
elif [ "$mode" = literal ]; then
  specs=(1e-4:1:300 1e-4:0:300 1e-4:1:30 1e-4:0:30 1e-5:1:100 1e-5:0:100)
else
  for mdot in 1e-4 1e-5; do
    for images in 1 0; do
      for alpha in 300 100 30 10; do specs+=("$mdot:$images:$alpha"); done
    done
  done
fi
total=${#specs[@]}
# the end time of a run: tlong for the images pair at 100 mg/s, alpha 300, if set
run_tend() { if [ -n "$tlong" ] && [ "${1%:*:*}" = 1e-4 ] && [ "${1##*:}" = 300 ]; then echo "$tlong"; else echo "$tend"; fi; }
# relative cost, measured: 100 mg/s about 12x 10 mg/s at 6 ms, growing with the simulated time
weight() {
  local w=1; if [ "${1%%:*}" = 1e-4 ]; then w=12; fi
  $py -c "print(max(1, round($w * $(run_tend "$1") / $tend)))"
}
wtotal=0; for s in "${specs[@]}"; do wtotal=$((wtotal + $(weight "$s"))); done
declare -A pid_spec=()
wdone=0; ndone=0; next=0
start=$(date +%s)
fail() {
  echo "duct: run $1 failed:" >&2; tail -20 "$1.log" >&2
  for p in "${!pid_spec[@]}"; do kill -- "$p" 2>/dev/null || true; done
  exit 1
}
launch() {
  IFS=: read -r mdot images alpha <<< "$1"
  local d="$out/m${mdot}_i${images}_a${alpha}"
  local more=(${esets[@]+"${esets[@]}"}) ee=$eevery
  if [ "$mode" = full ]; then
    # images (fix electro/plates): the changed charges' terms only, every 6 steps at alpha 300 and 4
    # at the others (<= 1 % RMS, docs/duct-scene.md); free space (fix electro/coulomb): every 7, refresh charge
    if [ "$images" = 1 ]; then
      more+=(electrostatics.refresh incremental); ee=4
      if [ "$alpha" = 300 ]; then ee=6; fi
    else
      more+=(electrostatics.refresh charge)
    fi
  fi
  if [ -n "$literal" ]; then more+=(literal "$literal"); fi
  local resumable=0; if [ "$mode" != reduced ]; then resumable=1; fi
  [ $resumable = 1 ] || : > "$d.log"
  if [ $resumable = 1 ] && [ -e "$d/finished" ]; then
    echo "duct: $((next + 1))/$total: mass flow $mdot kg/s, images $images, alpha $alpha: finished before"
    true & pid_spec[$!]=$1
    return
  fi
  local resumed=""
  if [ $resumable = 1 ] && compgen -G "$d/restart.*" > /dev/null; then more+=(resume 1); resumed=" (resumed)"; fi
  echo "duct: start $((next + 1))/$total: mass flow $mdot kg/s, images $images, alpha $alpha$resumed"
  "$here/run.sh" "$d" lz $lz tend "$(run_tend "$1")" mdot $mdot images $images alpha $alpha eevery $ee \
      every $every dt $dt restart $restart "${more[@]}" >> "$d.log" 2>&1 &
  pid_spec[$!]=$1
}
while [ $ndone -lt $total ]; do
  while [ $next -lt $total ] && [ ${#pid_spec[@]} -lt "$jobs" ]; do launch "${specs[$next]}"; next=$((next + 1)); done
  fin=""; rc=0
  wait -n -p fin "${!pid_spec[@]}" || rc=$?
  s=${pid_spec[$fin]}; unset "pid_spec[$fin]"
  IFS=: read -r mdot images alpha <<< "$s"
  [ $rc -eq 0 ] || fail "$out/m${mdot}_i${images}_a${alpha}"
  ndone=$((ndone + 1)); wdone=$((wdone + $(weight "$s")))
  el=$(( $(date +%s) - start ))
  # ETA from the cost done so far, the runs in flight counted half done
  wrun=0; for p in "${!pid_spec[@]}"; do wrun=$((wrun + $(weight "${pid_spec[$p]}"))); done
  echo "duct: done $ndone/$total (mass flow $mdot, images $images, alpha $alpha) after $el s, ETA $(( el * (2 * (wtotal - wdone) - wrun) / (2 * wdone + wrun) )) s"
done
echo "duct: $total runs in $(( $(date +%s) - start )) s ($jobs at a time)"
# the figures: pool the last (tend - tpool) of every run (the duct has filled; for the longer
# pair that is its last 3 ms too)
last=$($py -c "print(int(round(($tend - $tpool) / ($every * $dt))) + 1)")
pdfs=(); pdfs100=(); means=()
for s in "${specs[@]}"; do
  IFS=: read -r mdot images alpha <<< "$s"
  dump="$out/m${mdot}_i${images}_a${alpha}/dump.duct"
  im=$([ "$images" = 1 ] && echo on || echo off)
  means+=("$mdot:$alpha:$im:$dump")
  if [ "$mdot" = 1e-5 ]; then pdfs+=("$alpha:$im:$dump"); else pdfs100+=("$alpha:$im:$dump"); fi
done
if [ "$mode" = images ]; then
  $py -m tribopost duct-pdfs --run "${pdfs100[@]}" --last $last --qsat 3.05e-13 --ylo -1e-3 --yhi 1e-3 \
      --title "100 mg/s, alpha 300, t >= 8 ms" -o "$out/images_pdfs.png"
else
  $py -m tribopost duct-pdfs --run "${pdfs[@]}" --last $last --qsat 3.05e-13 --ylo -1e-3 --yhi 1e-3 \
      --title "10 mg/s (Fig. 2)" -o "$out/fig2_pdfs_10mg.png"
  $py -m tribopost duct-pdfs --run "${pdfs100[@]}" --last $last --qsat 3.05e-13 --ylo -1e-3 --yhi 1e-3 \
      --title "100 mg/s (Fig. 3)" -o "$out/fig3_pdfs_100mg.png"
  $py -m tribopost duct-mean-charge --run "${means[@]}" --last $last -o "$out/fig4_mean_charge.png"
fi
$py -m tribopost duct-picture "$out/m1e-4_i1_a300/dump.duct" --qsat 3.05e-13 --ylo -1e-3 --yhi 1e-3 \
    -o "$out/duct_picture.png" --vtk "$out/duct_particles.vtk"
echo "duct: figures and their data in $out"
ls "$out"/*.png "$out"/*.csv "$out"/*.vtk
