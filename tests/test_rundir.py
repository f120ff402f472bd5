"""A coupled run's directory (cfd-coupler/tribocoupler/rundir.py): a tiny coupled run (a fixed bed,
direct data path: the coupler's socket and the CFD rank's coupler.sock.cfd0) leaves no socket in its
run directory, so shutil.copytree copies it; rundir.copy skips sockets and fifos of any directory."""
import os
import shutil
import socket
import stat
import sys

import pytest

from harness import ROOT
from test_coupling_cfd import fixed_bed, openfoam_built  # noqa: F401

sys.path.insert(0, str(ROOT / "cfd-coupler"))
from tribocoupler import rundir  # noqa: E402


def specials(d):
    return [os.path.join(r, n) for r, ds, fs in os.walk(d) for n in ds + fs
            if stat.S_ISSOCK(os.lstat(os.path.join(r, n)).st_mode)
            or stat.S_ISFIFO(os.lstat(os.path.join(r, n)).st_mode)]


def test_a_coupled_run_leaves_no_socket_and_its_directory_copies(tmp_path, openfoam_built):  # noqa: F811
    out, case, _ = fixed_bed(tmp_path, end=0.002, data_path="direct")
    assert out.returncode == 0, out.runner + out.coupler[-2000:] + out.stdout[-2000:]
    assert "direct data path" in out.stdout
    run = tmp_path / "run"
    assert (run / "coupler.log").exists() and not specials(run), specials(run)
    shutil.copytree(run, tmp_path / "copy", symlinks=True)
    assert (tmp_path / "copy" / "coupler.log").read_text() == (run / "coupler.log").read_text()


def test_remove_sockets_and_copy(tmp_path):
    run = tmp_path / "run"
    (run / "sub").mkdir(parents=True)
    (run / "dem.log").write_text("log\n")
    (run / "sub" / "x").write_text("x\n")
    socks = []
    for name in ("coupler.sock", "coupler.sock.cfd0", "sub/s"):
        s = socket.socket(socket.AF_UNIX)
        s.bind(str(run / name))
        socks.append(s)
    os.mkfifo(run / "fifo")
    other = tmp_path / "elsewhere.sock"         # an endpoint outside the run directory (long paths)
    s = socket.socket(socket.AF_UNIX)
    s.bind(str(other))
    socks.append(s)
    os.symlink(run / "coupler.sock", run / "link")   # a symlink is kept (copied as a link)
    with pytest.raises(shutil.Error):
        shutil.copytree(run, tmp_path / "plain", symlinks=True)
    rundir.copy(run, tmp_path / "copy", ignore=shutil.ignore_patterns("*.log"))
    c = tmp_path / "copy"
    assert sorted(os.listdir(c)) == ["link", "sub"] and os.listdir(c / "sub") == ["x"]
    assert os.path.islink(c / "link")
    gone = rundir.remove_sockets(run, f"ipc://{other}")
    assert sorted(p.name for p in gone) == ["coupler.sock", "coupler.sock.cfd0", "elsewhere.sock", "fifo"]
    assert specials(run) == [str(run / "sub" / "s")] and not other.exists() and (run / "dem.log").exists()
    for s in socks:
        s.close()
