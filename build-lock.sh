# build-lock.sh - sourced by the build scripts (setup.sh, cfd-coupler/setup-openfoam.sh): the one
# lock around a build step that writes shared state (a checkout's build/ that `make run`, `make test`
# and a test's own setup call can build at once; the OpenFOAM source cache that every checkout reads).
#
#   build_lock FD FILE MODE WHO
#       opens FILE (created if missing) on file descriptor FD and takes flock(1) on it, MODE -x
#       (exclusive: the step writes) or -s (shared: the step only reads what an exclusive holder
#       writes).  Waits at most TRIBO_BUILD_LOCK_WAIT seconds (default 1800), then prints an error
#       naming FILE, the waited time and the last exclusive holder, and exits 1.  An exclusive holder
#       writes "pid PID WHO since DATE" into FILE for that message.  The lock ends when FD is closed
#       (`exec FD>&-`) or the process exits; calling it again on the same FD with another MODE
#       converts the lock (flock's conversion is not atomic: re-check the state after it).
#   WHO names the caller in the messages.
build_lock() {
    local fd=$1 file=$2 mode=$3 who=$4 wait=${TRIBO_BUILD_LOCK_WAIT:-1800}
    case "$mode" in -x|-s) ;; *) echo "$who: ERROR: build_lock: MODE must be -x or -s, got '$mode'" >&2; exit 1 ;; esac
    case "$wait" in ''|*[!0-9]*) echo "$who: ERROR: TRIBO_BUILD_LOCK_WAIT must be whole seconds, got '$wait'" >&2; exit 1 ;; esac
    command -v flock >/dev/null 2>&1 || { echo "$who: ERROR: flock not found (Debian package util-linux)" >&2; exit 1; }
    mkdir -p "$(dirname "$file")" && eval "exec $fd>>\"\$file\"" \
        || { echo "$who: ERROR: cannot open the lock file $file" >&2; exit 1; }
    if ! flock -n "$mode" "$fd"; then
        echo "$who: waiting for the lock $file (another build holds it: $(head -n 1 "$file" 2>/dev/null || true); at most $wait s)" >&2
        if ! flock -w "$wait" "$mode" "$fd"; then
            echo "$who: ERROR: waited $wait s for the lock $file, still held by a running process (a flock ends with its process; last holder: $(head -n 1 "$file" 2>/dev/null || true)); TRIBO_BUILD_LOCK_WAIT sets the wait" >&2
            exit 1
        fi
    fi
    if [ "$mode" = -x ]; then
        printf 'pid %s %s since %s\n' "$$" "$who" "$(date -u +%FT%TZ)" > "$file"
    fi
}
