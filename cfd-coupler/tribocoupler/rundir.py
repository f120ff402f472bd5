"""A coupled run's directory: the transport's socket files out of it at the end of a run, and copies
of it without them.

The coupler binds `ipc://RUN/coupler.sock` and, on the direct data path, every CFD rank
`ipc://RUN/coupler.sock.cfdN` (a run directory whose path is too long for a socket: in /tmp,
`tribo-coupler-PID.sock*`).  ZeroMQ leaves those files behind when a process ends, and
shutil.copytree fails on a socket; run-coupled removes them when its parts have stopped
(remove_sockets), and copy() copies a run directory without sockets and fifos.
"""
import os
import shutil
import stat
from pathlib import Path


def is_special(path):
    """True for a socket or a fifo (not followed through a symlink)."""
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        return False
    return stat.S_ISSOCK(mode) or stat.S_ISFIFO(mode)


def remove_sockets(run, endpoint=None):
    """Removes the sockets and fifos in the run directory `run` (not below it) and those of an ipc
    endpoint `ipc://PATH` (PATH and PATH.*); returns the removed paths."""
    cands = [p for p in Path(run).iterdir()] if Path(run).is_dir() else []
    if endpoint and endpoint.startswith("ipc://"):
        base = Path(endpoint[len("ipc://"):])
        cands += [base] + list(base.parent.glob(base.name + ".*"))
    gone = []
    for p in dict.fromkeys(cands):
        if is_special(p):
            try:
                p.unlink()
                gone.append(p)
            except FileNotFoundError:
                pass
    return gone


def copy(src, dst, ignore=None):
    """shutil.copytree(src, dst, symlinks=True) without sockets and fifos; `ignore` as copytree's
    (e.g. shutil.ignore_patterns(...)) ignores more."""
    def skip(d, names):
        out = {n for n in names if is_special(os.path.join(d, n))}
        return out | set(ignore(d, names) if ignore else ())
    return shutil.copytree(src, dst, symlinks=True, ignore=skip)
