#!/usr/bin/env bash
# The duct paper's parameter study (Figs. 2-4), reduced so that it runs in minutes:
#   inputs/duct/scenes.sh OUTDIR [reduced|full]
# reduced (default): duct 1 cm, 3 ms simulated, alpha 10 30 100 300, images off/on,
#   10 and 100 mg/s (16 coupled runs), electrostatics every 10 steps;
#   full: Table III sizes (2 cm, 0.2 s), electrostatics every step - see docs/duct-scene.md
#   for its measured cost before starting it.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
out=${1:?usage: scenes.sh OUTDIR [reduced|full]}; mode=${2:-reduced}
case "$mode" in
  reduced) lz=0.01; tend=3e-3; eevery=10 ;;   # electrostatics every 10 steps: ~1.5 % force error
  full)    lz=0.02; tend=0.2; eevery=1 ;;
  *) echo "scenes.sh: mode '$mode' is neither 'reduced' nor 'full'" >&2; exit 2 ;;
esac
mkdir -p "$out"; out=$(cd "$out" && pwd)
export PYTHONPATH="$root/postproc${PYTHONPATH:+:$PYTHONPATH}"
py=/usr/bin/python3
runs=()
start=$(date +%s)
n=0; total=16
for mdot in 1e-5 1e-4; do
  for images in 0 1; do
    for alpha in 10 30 100 300; do
      n=$((n + 1))
      d="$out/m${mdot}_i${images}_a${alpha}"
      now=$(date +%s)
      eta=$([ $n -gt 1 ] && echo "$(( (now - start) * (total - n + 1) / (n - 1) )) s" || echo "?")
      echo "duct: run $n/$total: mass flow $mdot kg/s, images $images, alpha $alpha (ETA $eta)"
      "$here/run.sh" "$d" lz $lz tend $tend mdot $mdot images $images alpha $alpha eevery $eevery > "$d.log" 2>&1 ||
        { echo "duct: run $d failed:" >&2; tail -20 "$d.log" >&2; exit 1; }
      runs+=("$mdot:$alpha:$images:$d/dump.duct")
    done
  done
done
echo "duct: $total runs in $(( $(date +%s) - start )) s"
# the figures: pool the second half of each run (the duct has filled; 1 ms residence per cm)
last=$((${#runs[@]} > 0 ? 8 : 1))
pdfs=(); pdfs100=(); means=()
for r in "${runs[@]}"; do
  IFS=: read -r mdot alpha images dump <<< "$r"
  im=$([ "$images" = 1 ] && echo on || echo off)
  means+=("$mdot:$alpha:$im:$dump")
  if [ "$mdot" = 1e-5 ]; then pdfs+=("$alpha:$im:$dump"); else pdfs100+=("$alpha:$im:$dump"); fi
done
$py -m tribopost duct-pdfs --run "${pdfs[@]}" --last $last --qsat 3.05e-13 --ylo -1e-3 --yhi 1e-3 \
    --title "10 mg/s (Fig. 2)" -o "$out/fig2_pdfs_10mg.png"
$py -m tribopost duct-pdfs --run "${pdfs100[@]}" --last $last --qsat 3.05e-13 --ylo -1e-3 --yhi 1e-3 \
    --title "100 mg/s (Fig. 3)" -o "$out/fig3_pdfs_100mg.png"
$py -m tribopost duct-mean-charge --run "${means[@]}" --last $last -o "$out/fig4_mean_charge.png"
$py -m tribopost duct-picture "$out/m1e-4_i1_a300/dump.duct" --qsat 3.05e-13 --ylo -1e-3 --yhi 1e-3 \
    -o "$out/duct_picture.png" --vtk "$out/duct_particles.vtk"
echo "duct: figures and their data in $out"
ls "$out"/*.png "$out"/*.csv "$out"/*.vtk
