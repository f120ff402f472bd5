# openfoam-env.sh - source this to run Debian's OpenFOAM v1912 and the
# project's solvers (built by cfd-coupler/setup-openfoam.sh):
#
#     . cfd-coupler/openfoam-env.sh
#     cd mycase && blockMesh && triboGasFoam
#
# Debian's package puts the binaries in /usr/bin, the libraries in /usr/lib
# and the etc files in /usr/share/openfoam/etc.  Its etc/bashrc derives
# WM_PROJECT_DIR=/usr/share/openfoam from its own location, then runs
# etc/config.sh/setup, which calls bin/foamEtcFile and bin/foamCleanPath
# that the package does not ship (errors on every source).  The binaries
# only need WM_PROJECT_DIR (to find etc/controlDict), so this file sets the
# variables that Debian's bashrc sets, without running the broken part.
#
# Safe to source from scripts using `set -eu`; sourcing twice is harmless.
# Returns non-zero (without exiting the caller) if something is missing.

_tribo_env_main() {
    local here root bin
    here="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")" && pwd)"
    root="$(cd "$here/.." && pwd)"
    bin="${TRIBO_OPENFOAM_BUILD:-$root/build/openfoam}/bin"

    local foamdir="${TRIBO_FOAM_PROJECT_DIR:-/usr/share/openfoam}"
    if [ ! -f "$foamdir/etc/controlDict" ]; then
        echo "openfoam-env: Debian OpenFOAM not found in $foamdir (run $here/setup-openfoam.sh)" >&2
        return 1
    fi

    # As in Debian's /usr/share/openfoam/etc/bashrc
    export WM_PROJECT=OpenFOAM
    export WM_PROJECT_VERSION=v1912
    export WM_PROJECT_DIR="$foamdir"
    export WM_COMPILER_TYPE=system WM_COMPILER=Gcc
    export WM_PRECISION_OPTION=DP WM_LABEL_SIZE=32 WM_COMPILE_OPTION=Opt
    export WM_MPLIB=SYSTEMOPENMPI
    export FOAM_ETC="$foamdir/etc"
    export FOAM_API=1912

    # The project's solvers
    export TRIBO_OPENFOAM_BIN="$bin"
    export FOAM_USER_APPBIN="$bin"
    case ":$PATH:" in
        *":$bin:"*) ;;
        *) export PATH="$bin:$PATH" ;;
    esac

    if [ ! -x "$bin/triboGasFoam" ]; then
        echo "openfoam-env: $bin/triboGasFoam missing (run $here/setup-openfoam.sh)" >&2
        return 1
    fi
    return 0
}

_tribo_env_rc=0
_tribo_env_main || _tribo_env_rc=$?
unset -f _tribo_env_main
# shellcheck disable=SC2317
return $_tribo_env_rc 2>/dev/null || exit $_tribo_env_rc
