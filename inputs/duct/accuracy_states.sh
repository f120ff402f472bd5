#!/usr/bin/env bash
# The states of the full duct at which bench/duct_cost.py errors measures the electrostatic force
# error of the `full` study's settings at the alphas not covered by the verdict's runs
# (docs/duct-scene.md "Incremental charge updates"; issue 14 item 4):
#   inputs/duct/accuracy_states.sh OUTDIR [TEND] [ALPHA ...]
# 100 mg/s, images on, the 2 cm duct, run as the verdict's correct runs (inputs/duct/verdict.sh: the
# paper's method every 20 steps = 1e-6 s, dt 5e-8 s, dumps every 0.2 ms) to TEND (default 15 ms) with
# restart points every 1.5 ms, alphas 10 and 100 by default, all at once (nice 10); the same
# command again resumes them.
#   inputs/duct/accuracy_states.sh OUTDIR errors STEP [ALPHA ...]
# then measures, one alpha after the other, at the restart point STEP (240000 = 12 ms, 300000 = 15 ms)
# of each run: OUTDIR/atSTEP-aA holds a link to that restart file alone (`errors` reads the latest
# one), and `bench/duct_cost.py errors --steps 300 --alpha A` compares the converged method at tol 1e-3,
# cutoff rms 3e-3, every 1, every 3-7 with refresh incremental and every 7 with refresh charge against
# tol 1e-9 on the same 300 DEM steps (OUTDIR/errors-STEP-aA/errors-selected.csv, the log beside it).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
out=${1:?usage: accuracy_states.sh OUTDIR [TEND] [ALPHA ...] | OUTDIR errors STEP [ALPHA ...]}
mkdir -p "$out"; out=$(cd "$out" && pwd)
if [ "${2:-}" = errors ]; then
  step=${3:?usage: accuracy_states.sh OUTDIR errors STEP [ALPHA ...]}; shift 3
  alphas=("$@"); [ ${#alphas[@]} -gt 0 ] || alphas=(10 100)
  c=conv1e-3-rms3e-3
  sel="$c:1:none,$c:3:incremental,$c:4:incremental,$c:5:incremental,$c:6:incremental,$c:7:incremental,$c:7:charge"
  for a in "${alphas[@]}"; do
    src="$out/m1e-4_i1_a$a/restart.$step" d="$out/at$step-a$a"
    [ -e "$src" ] || { echo "accuracy_states.sh: no $src" >&2; exit 2; }
    mkdir -p "$d"; ln -sf "$src" "$d/"
    mkdir -p "$out/errors-$step-a$a"
    nice -n 10 /usr/bin/python3 "$root/bench/duct_cost.py" errors --from "$d" --out "$out/errors-$step-a$a" --steps 300 \
        --alpha "$a" --select "$sel" 2>&1 | tee "$out/errors-$step-a$a/errors.log"
  done
  exit 0
fi
tend=${2:-1.5e-2}; shift $(( $# >= 2 ? 2 : 1 ))
alphas=("$@"); [ ${#alphas[@]} -gt 0 ] || alphas=(10 100)
pids=()
for a in "${alphas[@]}"; do
  d="$out/m1e-4_i1_a$a" more=()
  if compgen -G "$d/restart.*" > /dev/null; then more=(resume 1); fi
  nice -n 10 "$here/run.sh" "$d" lz 0.02 tend "$tend" mdot 1e-4 images 1 alpha "$a" eevery 20 \
      every 4000 dt 5e-8 restart 1.5e-3 ${more[@]+"${more[@]}"} >> "$d.log" 2>&1 &
  pids+=($!)
done
rc=0; for p in "${pids[@]}"; do wait "$p" || rc=1; done
exit $rc
