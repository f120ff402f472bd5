#!/usr/bin/env bash
# setup-openfoam.sh - build the project's OpenFOAM v1912 solvers against
# Debian's OpenFOAM package.
#
# Debian 12 ships OpenFOAM v1912 (package `openfoam`, libraries in /usr/lib)
# without headers or wmake.  This script
#   1. installs the Debian packages it needs (openfoam, g++, make, ...),
#   2. fetches the matching Debian source package (`apt-get source`, with a
#      private deb-src list; the system's apt sources are not changed) into a
#      cache outside the repository,
#   3. builds wmake's tools and the lnInclude header trees there,
#   4. builds every solver under cfd-coupler/solver/*/ into build/openfoam/bin
#      (objects in build/openfoam/src, nothing is written into solver/).
#
# It is idempotent: steps 1-3 are skipped when the cache stamp matches, and
# a solver is rebuilt only when one of its source files changed.
#
# Concurrent runs are safe (build-lock.sh): steps 2-4 hold the build dir's lock
# (<build dir>/.lock, exclusive: one build per build dir; `make run`, `make test`
# and a test's own call can start at once) and the cache's lock
# ($CACHE_DIR/.lock: exclusive while steps 2-3 write the cache, shared while
# the solvers build against it, so another checkout cannot re-prepare the cache
# under a link).  A lock not had within TRIBO_BUILD_LOCK_WAIT s (default 1800)
# is an error that names its file.  Each build dir is its own (default: the
# checkout's build/openfoam).
#
# Usage: cfd-coupler/setup-openfoam.sh [--force] [--jobs N] [--check] [--help]
#   --force    redo steps 2-4 even if the stamps say they are done
#   --jobs N   make jobs for wmake (default 1, at most 2)
#   --check    only report whether everything is in place (exit 0 if yes)
#
# Environment:
#   TRIBO_OPENFOAM_CACHE  cache dir (default /var/cache/tribo-openfoam if
#                         writable, else ${XDG_CACHE_HOME:-$HOME/.cache}/tribo-openfoam)
#   TRIBO_OPENFOAM_BUILD  build dir (default <repo>/build/openfoam)
#   TRIBO_BUILD_LOCK_WAIT seconds to wait for a lock (default 1800)
#
# Afterwards:  . cfd-coupler/openfoam-env.sh   (puts triboGasFoam and
#              triboRhoGasFoam on PATH)

set -euo pipefail

SCRIPT_DIR="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
REPO_ROOT="$(cd "$SCRIPT_DIR/.." && pwd)"
SOLVER_ROOT="$SCRIPT_DIR/solver"
BUILD_DIR="${TRIBO_OPENFOAM_BUILD:-$REPO_ROOT/build/openfoam}"
BIN_DIR="$BUILD_DIR/bin"

# Source trees that need lnInclude (part of the cache stamp)
LNINCLUDE_DIRS="OpenFOAM OSspecific/POSIX finiteVolume meshTools"
# More trees, added to a prepared cache on demand and recorded apart
# ($CACHE_DIR/stamp-extra), so that checkouts that need fewer trees share the
# cache without redoing it (add here when a solver includes more;
# thermophysicalModels/basic, transportModels/compressible: fluidThermo for
# triboRhoGasFoam)
LNINCLUDE_EXTRA="thermophysicalModels/basic transportModels/compressible"
# Debian packages needed to fetch the source and to build
APT_PACKAGES="openfoam g++ make dpkg-dev bzip2 xz-utils python3"
STAMP_VERSION=2   # bump when the cache layout or preparation changes

FORCE=0
JOBS=1
CHECK_ONLY=0

msg()  { printf 'setup-openfoam: %s\n' "$*"; }
# shellcheck source=../build-lock.sh
. "$REPO_ROOT/build-lock.sh"
die()  { printf 'setup-openfoam: ERROR: %s\n' "$*" >&2; exit 1; }

while [ $# -gt 0 ]; do
    case "$1" in
        --force) FORCE=1 ;;
        --jobs) shift; JOBS="${1:-}" ;;
        --jobs=*) JOBS="${1#--jobs=}" ;;
        --check) CHECK_ONLY=1 ;;
        -h|--help) sed -n '2,/^$/p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
        *) die "unknown option: $1 (see --help)" ;;
    esac
    shift
done
case "$JOBS" in
    1|2) ;;
    *) die "--jobs must be 1 or 2 (the machines have 2 cores), got '$JOBS'" ;;
esac

START_TIME=$(date +%s)

# ------------------------------------------------------------------ cache dir
if [ -n "${TRIBO_OPENFOAM_CACHE:-}" ]; then
    CACHE_DIR="$TRIBO_OPENFOAM_CACHE"
elif [ "$(id -u)" = 0 ] || { [ -d /var/cache/tribo-openfoam ] && [ -w /var/cache/tribo-openfoam ]; }; then
    CACHE_DIR=/var/cache/tribo-openfoam
else
    CACHE_DIR="${XDG_CACHE_HOME:-$HOME/.cache}/tribo-openfoam"
fi
case "$CACHE_DIR/" in
    "$REPO_ROOT"/*) die "cache dir $CACHE_DIR is inside the repository; choose another TRIBO_OPENFOAM_CACHE" ;;
esac

# ------------------------------------------------------------------ helpers
as_root() {
    if [ "$(id -u)" = 0 ]; then
        "$@"
    elif command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then
        sudo "$@"
    else
        die "need root to run: $*  (run it as root, or re-run this script as root)"
    fi
}

# First archive URI that the system's apt sources use for "$CODENAME main"
find_debian_mirror() {
    local f
    for f in /etc/apt/sources.list.d/*.sources; do
        [ -f "$f" ] || continue
        awk -v suite="$CODENAME" 'BEGIN { RS = ""; IGNORECASE = 1 }
            {
                uris = ""; ok = 0; comp = 0
                n = split($0, lines, "\n")
                for (i = 1; i <= n; i++) {
                    if (lines[i] ~ /^URIs:/)       { split(lines[i], w, /[ \t]+/); uris = w[2] }
                    if (lines[i] ~ /^Suites:/)     { if ((" " lines[i] " ") ~ (" " suite " ")) ok = 1 }
                    if (lines[i] ~ /^Components:/) { if ((" " lines[i] " ") ~ / main /) comp = 1 }
                    if (lines[i] ~ /^Enabled:[ \t]*no/) ok = 0
                }
                if (ok && comp && uris != "") { print uris; exit }
            }' "$f"
    done
    for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list; do
        [ -f "$f" ] || continue
        sed -E 's/\[[^]]*\]//' "$f" | awk -v suite="$CODENAME" \
            '$1 == "deb" && $3 == suite { for (i = 4; i <= NF; i++) if ($i == "main") { print $2; exit } }'
    done
}

pkg_installed() {
    [ "$(dpkg-query -W -f='${Status}' "$1" 2>/dev/null)" = "install ok installed" ]
}

missing_packages() {
    local p out=""
    for p in $APT_PACKAGES; do
        pkg_installed "$p" || out="$out $p"
    done
    echo "${out# }"
}

# ------------------------------------------------------------- 1. packages
command -v dpkg-query >/dev/null 2>&1 || die "dpkg-query not found: this script needs Debian 12 (bookworm)"
if [ -r /etc/os-release ]; then
    # shellcheck disable=SC1091
    . /etc/os-release
    if [ "${ID:-}" != debian ] || [ "${VERSION_CODENAME:-}" != bookworm ]; then
        msg "warning: tested on Debian 12 (bookworm), this is ${PRETTY_NAME:-unknown}"
    fi
fi
CODENAME="${VERSION_CODENAME:-bookworm}"

MISSING="$(missing_packages)"
if [ -n "$MISSING" ]; then
    [ "$CHECK_ONLY" = 1 ] && { msg "missing Debian packages: $MISSING"; exit 1; }
    msg "installing Debian packages: $MISSING"
    export DEBIAN_FRONTEND=noninteractive
    as_root apt-get update -q >/dev/null || die "apt-get update failed"
    # shellcheck disable=SC2086
    as_root apt-get install -y -q --no-install-recommends $MISSING \
        || die "apt-get install $MISSING failed"
    MISSING="$(missing_packages)"
    [ -z "$MISSING" ] || die "packages still missing after install: $MISSING"
fi

SRC_VERSION="$(dpkg-query -W -f='${source:Version}' openfoam)"   # e.g. 1912.200626-1
UPSTREAM_VERSION="${SRC_VERSION%-*}"; UPSTREAM_VERSION="${UPSTREAM_VERSION#*:}"
case "$UPSTREAM_VERSION" in
    1912.*) ;;
    *) die "Debian's openfoam is $SRC_VERSION; this project needs OpenFOAM v1912 (Debian 12)" ;;
esac

LIBOPENFOAM="$(dpkg -L libopenfoam 2>/dev/null | grep '/libOpenFOAM\.so$' | head -n1 || true)"
[ -n "$LIBOPENFOAM" ] && [ -f "$LIBOPENFOAM" ] || die "libOpenFOAM.so not found in package libopenfoam"
FOAM_LIBDIR="$(dirname "$LIBOPENFOAM")"
DEBIAN_PROJECT_DIR="$(dirname "$(dirname "$(dpkg -L openfoam | grep '/etc/bashrc$' | head -n1)")")"
[ -f "$DEBIAN_PROJECT_DIR/etc/controlDict" ] || die "Debian OpenFOAM etc dir not found (looked in $DEBIAN_PROJECT_DIR/etc)"

# ------------------------------------------------------- 2./3. source cache
SRC_DIR="$CACHE_DIR/openfoam-$UPSTREAM_VERSION"
STAMP="$CACHE_DIR/stamp"
WM_OPTIONS_VALUE=linux64GccDPInt32Opt
STAMP_EXTRA="$CACHE_DIR/stamp-extra"
STAMP_WANT="stamp=$STAMP_VERSION source=$SRC_VERSION libdir=$FOAM_LIBDIR lnInclude=$LNINCLUDE_DIRS"

cache_ready() {
    [ -f "$STAMP" ] && [ "$(cat "$STAMP")" = "$STAMP_WANT" ] \
        && [ -x "$SRC_DIR/platforms/tools/linux64Gcc/wmkdepend" ] \
        && [ -d "$SRC_DIR/src/OpenFOAM/lnInclude" ]
}

# Build environment for wmake (the same settings Debian built its packages with:
# Gcc, double precision, 32-bit labels, see debian/rules of the source package)
foam_build_env() {
    export WM_PROJECT=OpenFOAM WM_PROJECT_VERSION=v1912
    export WM_PROJECT_DIR="$SRC_DIR" WM_DIR="$SRC_DIR/wmake"
    export WM_ARCH=linux64 WM_COMPILER=Gcc WM_COMPILER_TYPE=system WM_COMPILER_LIB_ARCH=64
    export WM_PRECISION_OPTION=DP WM_LABEL_SIZE=32 WM_LABEL_OPTION=Int32
    export WM_COMPILE_OPTION=Opt WM_OPTIONS=$WM_OPTIONS_VALUE
    export WM_MPLIB=SYSTEMOPENMPI WM_OSTYPE=POSIX
    export FOAM_SRC="$SRC_DIR/src" LIB_SRC="$SRC_DIR/src"
    export FOAM_LIBBIN="$FOAM_LIBDIR" FOAM_EXT_LIBBIN="$FOAM_LIBDIR"
    export FOAM_APPBIN="$BIN_DIR" FOAM_USER_APPBIN="$BIN_DIR" FOAM_USER_LIBBIN="$BUILD_DIR/lib"
    export WM_NCOMPPROCS="$JOBS"
    export PATH="$SRC_DIR/wmake:$PATH"
    unset MAKEFLAGS MFLAGS MAKELEVEL FOAM_EXTRA_CXXFLAGS
}

CACHE_LOCK="$CACHE_DIR/.lock"
if [ "$CHECK_ONLY" = 0 ]; then
    # one build per build dir, and the cache unchanged while this one reads it
    build_lock 8 "$BUILD_DIR/.lock" -x setup-openfoam
    mkdir -p "$CACHE_DIR" || die "cannot create cache dir $CACHE_DIR"
    build_lock 9 "$CACHE_LOCK" -s setup-openfoam
fi
if [ "$FORCE" = 1 ] || ! cache_ready; then
    [ "$CHECK_ONLY" = 1 ] && { msg "OpenFOAM source cache not prepared in $CACHE_DIR"; exit 1; }
    build_lock 9 "$CACHE_LOCK" -x setup-openfoam

    if [ "$FORCE" = 1 ] || ! cache_ready; then
        rm -f "$STAMP" "$STAMP_EXTRA"
        if [ "$FORCE" = 1 ] || [ ! -f "$SRC_DIR/wmake/wmake" ] || [ ! -f "$SRC_DIR/META-INFO/api-info" ]; then
            msg "fetching Debian source package openfoam=$SRC_VERSION into $CACHE_DIR"
            # Private apt configuration: a deb-src entry for the same mirror
            # as the system's bookworm entry, its own lists and cache dirs.
            APT_DIR="$CACHE_DIR/apt"
            mkdir -p "$APT_DIR/lists/partial" "$APT_DIR/cache/archives/partial"
            MIRROR="$(find_debian_mirror | head -n1)"
            MIRROR="${MIRROR:-http://deb.debian.org/debian}"
            KEYRING=/usr/share/keyrings/debian-archive-keyring.gpg
            {
                echo "Types: deb-src"
                echo "URIs: $MIRROR"
                echo "Suites: $CODENAME"
                echo "Components: main"
                [ -f "$KEYRING" ] && echo "Signed-By: $KEYRING"
            } > "$APT_DIR/sources.sources"
            APT_OPTS=(-o "Dir::Etc::SourceList=$APT_DIR/sources.sources"
                      -o "Dir::Etc::SourceParts=$APT_DIR/none"
                      -o "Dir::State::Lists=$APT_DIR/lists"
                      -o "Dir::Cache=$APT_DIR/cache")
            [ "$(id -u)" = 0 ] && APT_OPTS+=(-o "APT::Sandbox::User=root")
            apt-get "${APT_OPTS[@]}" update -q > "$CACHE_DIR/apt-update.log" 2>&1 \
                || { tail -n 20 "$CACHE_DIR/apt-update.log" >&2; die "apt-get update (deb-src $MIRROR $CODENAME) failed"; }
            TMP_SRC="$(mktemp -d "$CACHE_DIR/tmp.XXXXXX")"
            if ! (cd "$TMP_SRC" && apt-get "${APT_OPTS[@]}" source -q "openfoam=$SRC_VERSION") \
                    > "$CACHE_DIR/apt-source.log" 2>&1; then
                tail -n 20 "$CACHE_DIR/apt-source.log" >&2
                rm -rf "$TMP_SRC"
                die "apt-get source openfoam=$SRC_VERSION failed (log: $CACHE_DIR/apt-source.log)"
            fi
            EXTRACTED="$(find "$TMP_SRC" -mindepth 1 -maxdepth 1 -type d -name 'openfoam-*' | head -n1)"
            [ -n "$EXTRACTED" ] && [ -f "$EXTRACTED/wmake/wmake" ] \
                || { rm -rf "$TMP_SRC"; die "unexpected layout of the openfoam source package"; }
            rm -rf "$SRC_DIR"
            mv "$EXTRACTED" "$SRC_DIR"
            rm -rf "$TMP_SRC" "$APT_DIR/cache"
        fi

        foam_build_env
        msg "building wmake tools"
        (cd "$SRC_DIR/wmake/src" && nice -n 10 make) > "$CACHE_DIR/wmake-src.log" 2>&1 \
            || { tail -n 30 "$CACHE_DIR/wmake-src.log" >&2; die "building wmake tools failed (log: $CACHE_DIR/wmake-src.log)"; }

        msg "creating lnInclude trees: $LNINCLUDE_DIRS"
        for d in $LNINCLUDE_DIRS; do
            [ -d "$SRC_DIR/src/$d" ] || die "no source dir src/$d in $SRC_DIR"
            (cd "$SRC_DIR/src" && wmakeLnInclude -u "$d") >> "$CACHE_DIR/lnInclude.log" 2>&1 \
                || die "wmakeLnInclude $d failed (log: $CACHE_DIR/lnInclude.log)"
        done

        # wmake links with -L$WM_PROJECT_DIR/platforms/$WM_OPTIONS/lib:
        # point it at Debian's library dir
        mkdir -p "$SRC_DIR/platforms/$WM_OPTIONS_VALUE"
        ln -sfn "$FOAM_LIBDIR" "$SRC_DIR/platforms/$WM_OPTIONS_VALUE/lib"

        echo "$STAMP_WANT" > "$STAMP"
        msg "OpenFOAM build environment ready in $SRC_DIR"
    fi
    build_lock 9 "$CACHE_LOCK" -s setup-openfoam
    cache_ready || die "the cache $CACHE_DIR changed while this build waited for its lock (another checkout prepared it differently); run again"
fi

# -------------------------------------------------- 3b. extra lnInclude trees
extra_missing() {
    local d out=""
    for d in $LNINCLUDE_EXTRA; do
        if [ ! -d "$SRC_DIR/src/$d/lnInclude" ] || ! grep -qxF "$d" "$STAMP_EXTRA" 2>/dev/null; then
            out="$out $d"
        fi
    done
    echo "${out# }"
}
if [ -n "$(extra_missing)" ]; then
    [ "$CHECK_ONLY" = 1 ] && { msg "lnInclude trees missing in $CACHE_DIR: $(extra_missing)"; exit 1; }
    build_lock 9 "$CACHE_LOCK" -x setup-openfoam
    MISSING_EXTRA="$(extra_missing)"
    if [ -n "$MISSING_EXTRA" ]; then
        foam_build_env
        msg "creating lnInclude trees: $MISSING_EXTRA"
        for d in $MISSING_EXTRA; do
            [ -d "$SRC_DIR/src/$d" ] || die "no source dir src/$d in $SRC_DIR"
            (cd "$SRC_DIR/src" && wmakeLnInclude -u "$d") >> "$CACHE_DIR/lnInclude.log" 2>&1 \
                || die "wmakeLnInclude $d failed (log: $CACHE_DIR/lnInclude.log)"
            echo "$d" >> "$STAMP_EXTRA"
        done
    fi
    build_lock 9 "$CACHE_LOCK" -s setup-openfoam
    cache_ready || die "the cache $CACHE_DIR changed while this build waited for its lock (another checkout prepared it differently); run again"
fi

# ------------------------------------------------------------- 4. solvers
SOLVERS=()
for mk in "$SOLVER_ROOT"/*/Make/files; do
    [ -f "$mk" ] || continue
    SOLVERS+=("$(basename "$(dirname "$(dirname "$mk")")")")
done
[ ${#SOLVERS[@]} -gt 0 ] || die "no solvers found under $SOLVER_ROOT/*/Make/files"

mkdir -p "$BUILD_DIR"
# (build/ is listed in the repository's .gitignore)

# the coupling client and the message layout, included by the solvers (Make/options: TRIBO_WIRE_DIR)
export TRIBO_WIRE_DIR="$SCRIPT_DIR/wire"
# headers shared by the gas solvers (coupling fields, coupler hook; Make/options: TRIBO_SOLVER_COMMON_DIR)
export TRIBO_SOLVER_COMMON_DIR="$SOLVER_ROOT/common"

solver_hash() {  # hash of the solver's sources, the wire and shared headers + the cache stamp
    (cd "$SOLVER_ROOT/$1" && find . -type f ! -path './Make/linux64*' ! -path './lnInclude/*' -print0 \
        | LC_ALL=C sort -z | xargs -0 sha256sum; sha256sum "$TRIBO_WIRE_DIR"/*.H "$TRIBO_WIRE_DIR"/*.h \
        "$TRIBO_SOLVER_COMMON_DIR"/*.H; cat "$STAMP"; { LC_ALL=C sort "$STAMP_EXTRA" 2>/dev/null || true; }) \
        | sha256sum | cut -d' ' -f1
}

STATUS=0
for s in "${SOLVERS[@]}"; do
    HASH_FILE="$BUILD_DIR/stamps/$s.sha256"
    want="$(solver_hash "$s")"
    if [ "$FORCE" = 0 ] && [ -x "$BIN_DIR/$s" ] && [ -f "$HASH_FILE" ] && [ "$(cat "$HASH_FILE")" = "$want" ]; then
        msg "$s is up to date ($BIN_DIR/$s)"
        continue
    fi
    if [ "$CHECK_ONLY" = 1 ]; then
        msg "$s needs building"; STATUS=1; continue
    fi
    foam_build_env
    STAGE="$BUILD_DIR/src/$s"
    mkdir -p "$STAGE" "$BIN_DIR" "$BUILD_DIR/stamps" "$BUILD_DIR/log"
    # Stage the sources (objects stay out of the repository).  If the set
    # of files changed, drop the objects so no stale dependency remains.
    new_list="$(cd "$SOLVER_ROOT/$s" && find . -type f ! -path './Make/linux64*' ! -path './lnInclude/*' | LC_ALL=C sort)"
    old_list="$(cd "$STAGE" && find . -type f ! -path './Make/linux64*' ! -path './lnInclude/*' | LC_ALL=C sort)"
    if [ "$FORCE" = 1 ] || [ "$new_list" != "$old_list" ]; then
        rm -rf "$STAGE" && mkdir -p "$STAGE"
    fi
    (cd "$SOLVER_ROOT/$s" && find . -type f ! -path './Make/linux64*' ! -path './lnInclude/*' -print0) \
        | while IFS= read -r -d '' f; do
            if ! cmp -s "$SOLVER_ROOT/$s/$f" "$STAGE/$f"; then
                mkdir -p "$(dirname "$STAGE/$f")"
                cp "$SOLVER_ROOT/$s/$f" "$STAGE/$f"
            fi
        done
    LOG="$BUILD_DIR/log/$s.log"
    msg "building $s (log: $LOG)"
    t0=$(date +%s)
    if (cd "$STAGE" && nice -n 10 wmake -j "$JOBS") > "$LOG" 2>&1 && [ -x "$BIN_DIR/$s" ]; then
        echo "$want" > "$HASH_FILE"
        msg "built $BIN_DIR/$s in $(( $(date +%s) - t0 )) s"
    else
        if grep -qE ': error|: fatal error|undefined reference' "$LOG"; then
            grep -E ': error|: fatal error|undefined reference' -A3 "$LOG" | head -n 40 >&2
        else
            tail -n 15 "$LOG" >&2
        fi
        # never leave a binary that does not match the sources
        rm -f "$HASH_FILE" "$BIN_DIR/$s"
        printf 'setup-openfoam: ERROR: building %s failed (log: %s)\n' "$s" "$LOG" >&2
        STATUS=1
    fi
done

[ "$STATUS" = 0 ] || exit "$STATUS"
msg "ready in $(( $(date +%s) - START_TIME )) s; use: . $SCRIPT_DIR/openfoam-env.sh"
