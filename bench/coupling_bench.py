#!/usr/bin/python3
"""Coupling benchmarks (prints ratios):

 1. coupler time per interval vs particle count (1e3, 1e4, 1e5), centre and
    divided void fraction: the real tribocoupler daemon over a Unix socket,
    fed by a stand-in DEM rank (the protocol of fix cfd/coupling); the round
    trip and the daemon's own compute time (from its HDF5 check log);
 2. coupling overhead fraction of a DEM run: liggghts-tribo with 4096
    settling spheres, fix cfd/coupling every 50 steps (analytic gas) vs the
    same run without the fix.

  /usr/bin/python3 bench/coupling_bench.py [--quick]
"""
import json
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import zmq

import benchutil  # noqa: E402  (paths, driver, CSV, figures of the benches)

ROOT = Path(__file__).resolve().parent.parent
COUPLER = ROOT / "cfd-coupler" / "coupler" / "tribocoupler.py"
RUNNER = ROOT / "cfd-coupler" / "run-coupled.py"
DRIVER = str(benchutil.DRIVER)
sys.path.insert(0, str(ROOT / "tests"))
from coupling_util import granular_head  # noqa: E402  (the test scenes' granular box)
PY = "/usr/bin/python3"


def coupler_per_interval(n, vf, tmp, nint=20):
    d = 1e-3
    L = (n * np.pi / 6 * d ** 3 / 0.3) ** (1 / 3)       # solid fraction 0.3
    nc = max(1, int(L / (3 * d)))
    ep = f"ipc://{tmp}/b.sock"
    log = tmp / f"b-{n}-{vf}.h5"
    c = subprocess.Popen([PY, str(COUPLER), "--endpoint", ep, "--mode", "analytic",
                          "--interval", "1e-4", "--grid", "0", "0", "0", *[str(L)] * 3,
                          *[str(nc)] * 3, "--rho-g", "1.2", "--mu-g", "1.8e-5",
                          "--gas-u", "0", "0", "1", "--voidfraction", vf, "--log", str(log),
                          "--progress", "1e9"], stdout=subprocess.DEVNULL)
    ctx = zmq.Context()
    s = ctx.socket(zmq.DEALER)
    s.setsockopt(zmq.LINGER, 0)
    s.connect(ep)
    s.send_multipart([json.dumps({"type": "hello", "role": "dem", "protocol": 1, "units": "si",
                                  "rank": 0, "nranks": 1, "dt": 1e-6}).encode()])
    assert s.poll(30000)
    s.recv_multipart()
    rng = np.random.default_rng(1)
    data = np.column_stack([rng.uniform(0, L, (n, 3)), rng.normal(0, 0.1, (n, 3)),
                            np.full(n, d), np.full(n, 2500.0)])
    rt = []
    for k in range(nint):
        t0 = time.perf_counter()
        s.send_multipart([json.dumps({"type": "particles", "exchange": k, "n": n}).encode(),
                          data.tobytes()])
        assert s.poll(60000)
        s.recv_multipart()
        rt.append(time.perf_counter() - t0)
    s.send_multipart([b'{"type":"bye"}'])
    c.wait(30)
    s.close()
    ctx.term()
    import h5py
    with h5py.File(log) as f:
        tc = f["t_compute"][2:]
    return float(np.median(rt[2:])), float(np.median(tc))


def loop_time(stdout):
    m = re.search(r"Loop time of ([0-9.eE+-]+)", stdout)
    return float(m.group(1)) if m else float("nan")


def dem_overhead(tmp, every=50, steps=2000):
    body = granular_head("0 0.016 0 0.016 0 0.032", 5e-6, "neighbor 2e-4 bin") + """\
lattice sc 1e-3
region fill block 0.25 15.75 0.25 15.75 0.25 15.75 units lattice
create_atoms 1 region fill
set group all diameter 1e-3 density 2500
fix integr all nve/sphere
fix grav all gravity 9.81 vector 0 0 -1
fix wz all wall/gran model hertz tangential history primitive type 1 zplane 0.0
%s
run %d
""" % ("%s", steps)
    plain = tmp / "plain"
    plain.mkdir()
    (plain / "in.dem").write_text(body % "")
    r = subprocess.run(benchutil.driver_cmd("in.dem"), cwd=plain,
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    t_plain = loop_time(r.stdout)
    cdir = tmp / "coupled"
    cdir.mkdir()
    (cdir / "in.dem").write_text(body % "fix cpl all cfd/coupling")
    r = subprocess.run([PY, str(RUNNER), "--dir", str(cdir), "--dem-input", str(cdir / "in.dem"),
                        "--quiet", "--", "--mode", "analytic", "--interval", str(every * 5e-6),
                        "--grid", "0", "0", "0", "0.016", "0.016", "0.032", "5", "5", "10",
                        "--voidfraction", "divided", "--rho-g", "1.2", "--mu-g", "1.8e-5",
                        "--gas-u", "0", "0", "0.3"], stdout=subprocess.PIPE, text=True)
    t_cpl = loop_time((cdir / "dem.log").read_text())
    return t_plain, t_cpl


def main():
    quick = "--quick" in sys.argv
    with tempfile.TemporaryDirectory() as td:
        tmp = Path(td)
        print("1. coupler per interval (1 DEM rank, analytic gas, HDF5 log on)")
        print(f"{'N':>8} {'voidfraction':>12} {'round trip ms':>14} {'compute ms':>11} "
              f"{'us/particle':>12}")
        for vf in ("centre", "divided"):
            prev = None
            for n in (1000, 10000) + (() if quick else (100000,)):
                rt, tc = coupler_per_interval(n, vf, tmp)
                ratio = f"  x{rt / prev:.1f} for x10 particles" if prev else ""
                print(f"{n:>8} {vf:>12} {rt * 1e3:>14.2f} {tc * 1e3:>11.2f} "
                      f"{rt / n * 1e6:>12.2f}{ratio}")
                prev = rt
        print("2. DEM run, 4096 spheres, 2000 steps, analytic gas, divided void fraction")
        for every in (50, 200):
            sub = tmp / f"every{every}"
            sub.mkdir()
            tp, tcpl = dem_overhead(sub, every=every)
            print(f"   coupling every {every:>3} steps: loop time without coupling {tp:.2f} s, "
                  f"with {tcpl:.2f} s: overhead {(tcpl - tp) / tp * 100:.1f} % "
                  f"(ratio {tcpl / tp:.2f})")


if __name__ == "__main__":
    main()
