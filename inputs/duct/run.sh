#!/usr/bin/env bash
# One coupled duct run (DEM + coupler + triboGasFoam):
#   inputs/duct/run.sh OUTDIR [NAME VALUE ...]
# NAME VALUE pairs set the variables of in.duct (lz, tend, mdot, alpha, images, seed, every, eevery, dt)
# and of the gas: ddt 0|1 (d(eps)/dt in the gas continuity equation, default 1, docs/duct-scene.md),
# cells N (cells across the duct, each way, default 10), dzcell D (cell length along it, m, default 5e-4).
# Outputs in OUTDIR: dump.duct (+ duct.h5 with units), log.liggghts, checks.h5 (coupling checks),
# case/ (the gas), run-coupled logs.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
out=${1:?usage: run.sh OUTDIR [NAME VALUE ...]}; shift
mkdir -p "$out"; out=$(cd "$out" && pwd)
declare -A var=([lz]=0.02 [tend]=3e-3 [mdot]=1e-5 [alpha]=100 [images]=1 [seed]=12345 [every]=4000 [eevery]=1 [dt]=5e-8 [ddt]=1 [cells]=10 [dzcell]=5e-4)
while [ $# -gt 0 ]; do
  [ $# -ge 2 ] || { echo "run.sh: variable '$1' has no value" >&2; exit 2; }
  case "$1" in lz|tend|mdot|alpha|images|seed|every|eevery|dt|ddt|cells|dzcell) ;; *) echo "run.sh: unknown variable '$1' (value '$2')" >&2; exit 2;; esac
  var[$1]=$2; shift 2
done
py=/usr/bin/python3
# a whole number of coupling intervals (1.5e-5 s: one CFD step, a whole number of DEM steps)
var[tend]=$($py -c "print(repr(max(1, round(${var[tend]} / 1.5e-5)) * 1.5e-5))")
$py -c "import sys; n = 1.5e-5 / ${var[dt]}; sys.exit(0 if n >= 1 and abs(n - round(n)) < 1e-6 * n else 1)" ||
  { echo "run.sh: dt ${var[dt]} does not divide the coupling interval 1.5e-5 s" >&2; exit 2; }
export PYTHONPATH="$root/postproc${PYTHONPATH:+:$PYTHONPATH}"
"$root/cfd-coupler/setup-coupling.sh" >/dev/null
# the gas: by default 10 x 10 cells across (200 um = 3.3 particle diameters), 500 um along the
# duct (Courant number 0.6 at the 20 m/s centre velocity and the CFD step 1.5e-5 s)
[[ "${var[cells]}" =~ ^[1-9][0-9]*$ ]] || { echo "run.sh: variable 'cells' expects a positive integer, got '${var[cells]}'" >&2; exit 2; }
nxy=${var[cells]}
nz=$($py -c "
import sys
try:
    dz = float('${var[dzcell]}')
except ValueError:
    dz = -1.0
if not dz > 0: sys.exit(\"run.sh: variable 'dzcell' expects a positive length in m, got '${var[dzcell]}'\")
print(max(1, round(${var[lz]} / dz)))")
rm -rf "$out/case" && cp -r "$here/case" "$out/case"
sed -e "s/@LZ@/${var[lz]}/g; s/@NXY@/$nxy/g; s/@NZ@/$nz/g" "$here/case/system/blockMeshDict.in" > "$out/case/system/blockMeshDict"
sed -e "s/@TEND@/${var[tend]}/; s/@WRITE@/100000/" "$here/case/system/controlDict.in" > "$out/case/system/controlDict"
rm -f "$out/case/system/"*.in
case "${var[ddt]}" in
  0) ddt=off ;; 1) ddt=on ;;
  *) echo "run.sh: variable 'ddt' expects 0 or 1, got '${var[ddt]}'" >&2; exit 2 ;;
esac
sed -i "s/^ddtVoidfraction .*;/ddtVoidfraction $ddt;/" "$out/case/constant/couplingProperties"
( . "$root/cfd-coupler/openfoam-env.sh" && cd "$out/case" && blockMesh > log.blockMesh 2>&1 ) ||
  { echo "run.sh: blockMesh failed, see $out/case/log.blockMesh" >&2; exit 1; }
$py "$root/cfd-coupler/tools/duct_inlet.py" "$out/case" --umean 10 > /dev/null
dvars=()
for k in "${!var[@]}"; do case "$k" in ddt|cells|dzcell) ;; *) dvars+=(--dem-var "$k" "${var[$k]}");; esac; done
$py "$root/cfd-coupler/run-coupled.py" --dir "$out" --dem-input "$here/in.duct" "${dvars[@]}" \
    --dem-var dumpfile "$out/dump.duct" --cfd-case "$out/case" -- \
    --mode two-way --interval 1.5e-5 --drag gidaspow --model A --voidfraction divided \
    --grid -0.001 -0.001 0 0.001 0.001 "${var[lz]}" $nxy $nxy "$nz" \
    --rho-g 1.29 --mu-g 1.8e-5 --gravity -9.81 0 0 --log "$out/checks.h5" --progress 10
$py -m tribopost dump2h5 "$out/dump.duct" -o "$out/duct.h5" --dt ${var[dt]} --no-progress > /dev/null
