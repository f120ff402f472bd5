#!/usr/bin/env bash
# The states of the full duct at which bench/duct_cost.py errors measures the electrostatic force
# error of the `full` study's settings at the alphas not covered by the verdict's runs
# (docs/duct-scene.md "Incremental charge updates"; issue 14 item 4):
#   inputs/duct/accuracy_states.sh OUTDIR [TEND] [ALPHA ...]
# 100 mg/s, images on, the 2 cm duct, run as the verdict's correct runs (inputs/duct/verdict.sh: the
# paper's method every 20 steps = 1e-6 s, dt 5e-8 s, dumps every 0.2 ms) to TEND (default 15 ms) with
# restart points every 1.5 ms, alphas 10 and 100 by default, two at a time (nice 10); the same
# command again resumes them. Then, at a restart point R (a copy of OUTDIR/m1e-4_i1_aA with only
# restart.R in it: `errors` reads the latest one):
#   bench/duct_cost.py errors --from DIR --out OUT --steps 300 --alpha A \
#     --select conv1e-3-rms3e-3:4:incremental,conv1e-3-rms3e-3:5:incremental,...
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
out=${1:?usage: accuracy_states.sh OUTDIR [TEND] [ALPHA ...]}; tend=${2:-1.5e-2}; shift $(( $# >= 2 ? 2 : 1 ))
alphas=("$@"); [ ${#alphas[@]} -gt 0 ] || alphas=(10 100)
mkdir -p "$out"; out=$(cd "$out" && pwd)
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
