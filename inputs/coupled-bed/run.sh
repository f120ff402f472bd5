#!/usr/bin/env bash
# The coupled fluidised bed in one command: ./run.sh [OUTDIR] [DEM_RANKS] [CFD_RANKS]
# Builds triboGasFoam if needed, copies the OpenFOAM case into OUTDIR and runs
# coupler + liggghts-tribo + triboGasFoam (0.6 s simulated, about 20 s).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
out="$(mkdir -p "${1:-out/coupled-bed}" && cd "${1:-out/coupled-bed}" && pwd)"
"$root/cfd-coupler/setup-coupling.sh" >/dev/null
rm -rf "$out/case" && cp -r "$here/case" "$out/case"
exec /usr/bin/python3 "$root/cfd-coupler/run-coupled.py" --dir "$out" \
    --dem-input "$here/in.bed" --dem-np "${2:-1}" --cfd-case "$out/case" --cfd-np "${3:-1}" -- \
    --mode two-way --interval 1e-3 --drag gidaspow --model A --voidfraction divided \
    --grid 0 0 0 0.1 0.005 0.005 40 2 2 --rho-g 1.2 --mu-g 1.8e-5 --gravity -9.81 0 0 \
    --log checks.h5 --progress 2
