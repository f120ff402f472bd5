#!/usr/bin/env bash
# One coupled duct run (DEM + coupler + triboGasFoam):
#   inputs/duct/run.sh OUTDIR [NAME VALUE ...]
# NAME VALUE pairs set the variables of in.duct (lz, tend, mdot, alpha, images, seed, every, eevery, dt)
# and of the gas: ddt 0|1 (d(eps)/dt in the gas continuity equation, default 1, docs/duct-scene.md),
# cells N (cells across the duct, each way, default 10), dzcell D (cell length along it, m, default 5e-4),
# and restart T (write a restart point every T simulated seconds, a multiple of 1.5e-5; default 0:
# none), resume 1 (continue OUTDIR from its latest restart point: the same command plus resume 1).
# Outputs in OUTDIR: dump.duct (+ duct.h5 with units), dem.log (thermo), checks.h5 (coupling
# checks), case/ (the gas), cfd.log, coupler.log, restart.<step> with restart.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
out=${1:?usage: run.sh OUTDIR [NAME VALUE ...]}; shift
mkdir -p "$out"; out=$(cd "$out" && pwd)
declare -A var=([lz]=0.02 [tend]=3e-3 [mdot]=1e-5 [alpha]=100 [images]=1 [seed]=12345 [every]=4000 [eevery]=1 [dt]=5e-8 [ddt]=1 [cells]=10 [dzcell]=5e-4 [restart]=0 [resume]=0)
while [ $# -gt 0 ]; do
  [ $# -ge 2 ] || { echo "run.sh: variable '$1' has no value" >&2; exit 2; }
  case "$1" in lz|tend|mdot|alpha|images|seed|every|eevery|dt|ddt|cells|dzcell|restart|resume) ;; *) echo "run.sh: unknown variable '$1' (value '$2')" >&2; exit 2;; esac
  var[$1]=$2; shift 2
done
py=/usr/bin/python3
# The numbers, checked before anything runs (passed as arguments, never pasted into code), and
# what follows from them: tend as a whole number of coupling intervals (1.5e-5 s: one CFD step, a
# whole number of DEM steps), the gas cells along the duct, the restart interval (intervals, steps).
derived=$($py - "${var[tend]}" "${var[dt]}" "${var[lz]}" "${var[dzcell]}" "${var[restart]}" <<'PY'
import math
import sys
TC = 1.5e-5  # the coupling interval, s


def num(name, text, ok, want):
    try:
        v = float(text)
    except ValueError:
        v = math.nan
    if not (math.isfinite(v) and ok(v)):
        sys.exit(f"run.sh: variable '{name}' expects {want}, got '{text}'")
    return v


tend = num("tend", sys.argv[1], lambda v: v > 0, "a positive time in s")
dt = num("dt", sys.argv[2], lambda v: v > 0, "a positive time step in s")
n = TC / dt
if not (n >= 1 and abs(n - round(n)) < 1e-6 * n):
    sys.exit(f"run.sh: dt {sys.argv[2]} does not divide the coupling interval 1.5e-5 s")
lz = num("lz", sys.argv[3], lambda v: v > 0, "a positive length in m")
dz = num("dzcell", sys.argv[4], lambda v: v > 0, "a positive length in m")
T = num("restart", sys.argv[5],
        lambda v: v == 0 or (v > 0 and round(v / TC) >= 1 and abs(round(v / TC) * TC - v) <= 1e-9 * v),
        "0 or a positive multiple of the coupling interval 1.5e-5 s")
rint = round(T / TC)
print(repr(max(1, round(tend / TC)) * TC), max(1, round(lz / dz)), rint, int(round(rint * TC / dt)))
PY
) || exit 2
read -r tend_whole nz rint rsteps <<< "$derived"
var[tend]=$tend_whole
[[ "${var[cells]}" =~ ^[1-9][0-9]*$ ]] || { echo "run.sh: variable 'cells' expects a positive integer, got '${var[cells]}'" >&2; exit 2; }
nxy=${var[cells]}   # gas cells across the duct, each way (default 10: 200 um = 3.3 particle
                    # diameters; 500 um along it: Courant 0.6 at the 20 m/s centre velocity)
case "${var[resume]}" in 0|1) ;; *) echo "run.sh: variable 'resume' expects 0 or 1, got '${var[resume]}'" >&2; exit 2 ;; esac
case "${var[ddt]}" in
  0) ddt=off ;; 1) ddt=on ;;
  *) echo "run.sh: variable 'ddt' expects 0 or 1, got '${var[ddt]}'" >&2; exit 2 ;;
esac
export PYTHONPATH="$root/postproc${PYTHONPATH:+:$PYTHONPATH}"
"$root/cfd-coupler/setup-coupling.sh" >/dev/null
dvars=(--dem-var restartevery "$rsteps")
if [ "${var[resume]}" = 0 ]; then
  rm -rf "$out/case" "$out"/restart.* "$out/finished" && cp -r "$here/case" "$out/case"
  sed -e "s/@LZ@/${var[lz]}/g; s/@NXY@/$nxy/g; s/@NZ@/$nz/g" "$here/case/system/blockMeshDict.in" > "$out/case/system/blockMeshDict"
  wint=100000000; if [ "$rint" -gt 0 ]; then wint=$rint; fi   # gas time directories at restart points only
  sed -e "s/@TEND@/${var[tend]}/; s/@WRITE@/$wint/" "$here/case/system/controlDict.in" > "$out/case/system/controlDict"
  rm -f "$out/case/system/"*.in
  sed -i "s/^ddtVoidfraction .*;/ddtVoidfraction $ddt;/" "$out/case/constant/couplingProperties"
  ( . "$root/cfd-coupler/openfoam-env.sh" && cd "$out/case" && blockMesh > log.blockMesh 2>&1 ) ||
    { echo "run.sh: blockMesh failed, see $out/case/log.blockMesh" >&2; exit 1; }
  $py "$root/cfd-coupler/tools/duct_inlet.py" "$out/case" --umean 10 > /dev/null
else
  # continue from the latest time with both a DEM restart file and a gas time directory
  [ -d "$out/case" ] || { echo "run.sh: resume 1: $out holds no run to continue (no case/)" >&2; exit 2; }
  point=$($py "$root/cfd-coupler/tools/resume_point.py" --restart-root "$out/restart" --case "$out/case" \
      --dt "${var[dt]}" --dump "$out/dump.duct" --prune) || exit 2
  read -r rstep rtime <<< "$point"
  sed -i "s/endTime [^;]*;/endTime ${var[tend]};/" "$out/case/system/controlDict"   # tend may be new
  echo "run.sh: resuming $out from step $rstep (t = $rtime s)"
  rm -f "$out/finished"
  for f in dem.log cfd.log coupler.log checks.h5; do
    if [ -e "$out/$f" ]; then mv "$out/$f" "$out/$f.before-$rstep"; fi
  done
  dvars+=(--dem-var resume 1 --dem-var restartfile "$out/restart.$rstep")
fi
for k in "${!var[@]}"; do case "$k" in ddt|cells|dzcell|restart|resume) ;; *) dvars+=(--dem-var "$k" "${var[$k]}");; esac; done
$py "$root/cfd-coupler/run-coupled.py" --dir "$out" --dem-input "$here/in.duct" "${dvars[@]}" \
    --dem-var dumpfile "$out/dump.duct" --cfd-case "$out/case" -- \
    --mode two-way --interval 1.5e-5 --drag gidaspow --model A --voidfraction divided \
    --grid -0.001 -0.001 0 0.001 0.001 "${var[lz]}" $nxy $nxy "$nz" \
    --rho-g 1.29 --mu-g 1.8e-5 --gravity -9.81 0 0 --log "$out/checks.h5" --progress 10
$py -m tribopost dump2h5 "$out/dump.duct" -o "$out/duct.h5" --dt ${var[dt]} --no-progress > /dev/null
touch "$out/finished"   # scenes.sh full skips finished runs
