#!/usr/bin/env bash
# Installs what the project needs on Debian 12 (idempotent; quick when all is
# there) and builds the plugin.  Called by `make run` and `make test`.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)

pkgs=(liggghts libliggghts-dev openmpi-bin libopenmpi-dev libhdf5-dev hdf5-tools
      python3-numpy python3-h5py python3-matplotlib python3-pytest python3-scipy
      python3-mpmath make g++ libzmq5 python3-zmq python3-pyfftw python3-gmsh libfftw3-dev)
"$here/ensure-packages.sh" setup "${pkgs[@]}"

nproc_=$(nproc 2>/dev/null || echo 2)
# one plugin build at a time in this checkout's build/ (`make run` and `make test` may start together)
. "$here/build-lock.sh"
build_lock 8 "$here/build/.lock" -x setup
make -s -C "$here/liggghts-plugin" -j"$nproc_" BUILD="$here/build"
exec 8>&-
# the gas solver (OpenFOAM v1912 application) and what the coupler needs
"$here/cfd-coupler/setup-coupling.sh"
