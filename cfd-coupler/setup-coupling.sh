#!/usr/bin/env bash
# setup-coupling.sh - what the CFD-DEM coupling needs on Debian 12, then the
# OpenFOAM build (cfd-coupler/setup-openfoam.sh: triboGasFoam).  Idempotent;
# quick when everything is in place.  Called by ./setup.sh.
#
#   libzmq5       ZeroMQ, loaded at run time by fix cfd/coupling and by
#                 triboGasFoam (dlopen: no headers or link flags needed)
#   python3-zmq   pyzmq for the coupler daemon (cfd-coupler/coupler/)
#   python3-h5py, python3-numpy  the daemon's arrays and check log
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
pkgs=(libzmq5 python3-zmq python3-numpy python3-h5py)
"$here/../ensure-packages.sh" setup-coupling "${pkgs[@]}"
exec "$here/setup-openfoam.sh" "$@"
