#!/usr/bin/python3
"""Where the CPU of a coupled bed run goes, per process and thread, per coupling interval
(docs/tribocoupler.md, "What the 2 % goal means under this measurement"): the DEM, the gas
solver, the coupler daemon (handshake, supervision, the check log), run-coupled.py (and, with
--run-coupled of an older copy, its log-copy thread) and ZeroMQ's I/O threads of each process.

It runs the coupled bed (inputs/coupled-bed/scene.toml, from its start, the DEM script printing
a thermo row every interval as in bench/coupling_overhead.py) through run-coupled.py and samples
every process below it every --sample s: /proc/PID/task/TID/schedstat (the thread's CPU time in
ns, exact, and the time it waited on a run queue for a core) and status (voluntary and
involuntary context switches: the wake-ups). The window is from the end of the coupler's
handshake to the last sample with every part alive with all its threads; the number of intervals in it is counted
from the DEM's thermo rows. Printed per interval: CPU ms, run-queue wait ms and wake-ups of
every thread, and the sums per process.

  /usr/bin/python3 bench/coupling_cpu_account.py [--time 0.3] [--variant overlap|direct|daemon]
      [--run-coupled PATH] [--set KEY=VALUE ...] [--keep DIR] [--sample 0.05]

--run-coupled: the run script to run (default this tree's; e.g. /work/main/cfd-coupler/run-coupled.py
for the one before); its parts are this tree's (TRIBO_LIGGGHTS, build/openfoam).
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import benchutil  # noqa: F401  (paths)
from tribocoupler.argtypes import finite  # noqa: E402
import coupling_overhead as co

ROOT = Path(__file__).resolve().parent.parent
SCENE = ROOT / "inputs" / "coupled-bed" / "scene.toml"
PY = "/usr/bin/python3"


def children(root):
    """PIDs of root and all its descendants."""
    parent = {}
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as f:
                    s = f.read()
                parent[int(d)] = int(s[s.rindex(")") + 2:].split()[1])
            except (OSError, ValueError):
                pass
    out, todo = [], [root]
    while todo:
        p = todo.pop()
        out.append(p)
        todo += [c for c, pp in parent.items() if pp == p]
    return out


def label(pid):
    try:
        cmd = open(f"/proc/{pid}/cmdline", "rb").read().split(b"\0")
    except OSError:
        return None
    txt = b" ".join(cmd).decode(errors="replace")
    for key, name in (("run-coupled.py", "run-coupled"), ("tribocoupler.py", "daemon"),
                      ("cpu-wrapper", "cpu-wrapper"), ("liggghts", "dem"), ("triboGasFoam", "gas"),
                      ("triboRhoGasFoam", "gas"), ("mpirun", "mpirun")):
        if key in txt:
            return name
    return os.path.basename(cmd[0].decode(errors="replace"))


def sample(root, names):
    """{(pid, tid): (cpu ns, run-queue wait ns, voluntary, involuntary switches)} of every thread."""
    out = {}
    for pid in children(root):
        if pid not in names:
            lab = label(pid)
            if lab is None:
                continue
            names[pid] = lab
        try:
            tids = os.listdir(f"/proc/{pid}/task")
        except OSError:
            continue
        for tid in tids:
            base = f"/proc/{pid}/task/{tid}"
            try:
                run, wait, _ = (int(x) for x in open(f"{base}/schedstat").read().split())
                st = open(f"{base}/status").read()
                comm = open(f"{base}/comm").read().strip()
            except (OSError, ValueError):
                continue
            vol = int(re.search(r"^voluntary_ctxt_switches:\s+(\d+)", st, re.M).group(1))
            inv = int(re.search(r"^nonvoluntary_ctxt_switches:\s+(\d+)", st, re.M).group(1))
            names[(pid, int(tid))] = comm
            out[(pid, int(tid))] = (run, wait, vol, inv)
    return out


def cpu_stat():
    """The machine's (user+nice+system+irq+softirq, idle+iowait, steal) jiffies (/proc/stat)."""
    v = [int(x) for x in open("/proc/stat").readline().split()[1:9]]
    return (v[0] + v[1] + v[2] + v[5] + v[6], v[3] + v[4], v[7])


def rows_in(log):
    """The DEM's thermo rows so far (lines that start with the step number of a row)."""
    try:
        return sum(1 for line in open(log) if re.match(r"^\s*\d+\s+[0-9.eE+-]+\s", line))
    except OSError:
        return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--time", type=finite, default=0.3, help="simulated time of the bed, s")
    ap.add_argument("--variant", default="overlap", choices=("overlap", "direct", "daemon"))
    ap.add_argument("--run-coupled", default=str(ROOT / "cfd-coupler" / "run-coupled.py"))
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--keep", type=Path, default=None)
    ap.add_argument("--sample", type=finite, default=0.05, help="sampling period, s")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmpd:
        run = (a.keep or Path(tmpd)) / f"bed-{a.variant}"
        run.mkdir(parents=True, exist_ok=True)
        sets = [f"run.end_time={a.time!r}", f"cfd.write_interval={a.time!r}"] + co.VARIANTS[a.variant] + a.set
        s = co.scenes.load(SCENE, sets)
        src = s.resolve(s["dem"]["input"]).read_text()
        # the bench's DEM script (a thermo row every interval) with the fix's wall time in exchanges
        # and the number of contacts at the interval's end
        src = re.sub(r"^(thermo_style custom .*?)\s*$",
                     "compute ncont all contact/atom\ncompute nc all reduce sum c_ncont\n"
                     r"\1 f_cpl[5] f_cpl[8] c_nc", src, count=1, flags=re.M)
        (run / "in.timed").write_text(co.per_interval_script(src, "${coupling_nsteps}"))
        sets += [f'dem.input="{run / "in.timed"}"']
        cmd = [PY, a.run_coupled, str(SCENE), "--dir", str(run), "--quiet", "--force"]
        for kv in sets:
            cmd += ["--set", kv]
        out = open(run / "run-coupled.out", "w")
        t0 = time.time()
        p = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT,
                             env=dict(os.environ, TRIBO_COUPLER_TIMING=str(run / "timing-cfd")))
        names, first, last, most = {}, None, None, {}
        parts = ("dem", "gas", "daemon")
        while p.poll() is None:
            t = time.time()
            smp = sample(p.pid, names)
            nthr = {x: sum(1 for k in smp if names[k[0]] == x) for x in parts}
            # every part alive with all its threads (at the end ZeroMQ's I/O threads go first)
            full = all(nthr[x] and nthr[x] >= most.get(x, 0) for x in parts)
            for x in parts:
                most[x] = max(most.get(x, 0), nthr[x])
            if full:
                log = run / "coupler.log"
                if first is None and log.exists() and "handshake done" in log.read_text():
                    first = (t, smp, rows_in(run / "dem.log"), cpu_stat())
                elif first is not None:
                    last = (t, smp, rows_in(run / "dem.log"), cpu_stat())
            time.sleep(a.sample)
        wall = time.time() - t0
        if p.returncode or first is None or last is None:
            raise SystemExit(f"the run failed ({p.returncode}): {(run / 'run-coupled.out').read_text()[-2000:]}")
        (t1, s1, r1, c1), (t2, s2, r2, c2) = first, last
        nint = r2 - r1
        load = os.getloadavg()[0]
        print(f"bed, {a.variant}, {a.time:g} s ({a.run_coupled}): window {t2 - t1:.2f} s of wall, {nint} "
              f"intervals ({(t2 - t1) / nint * 1e3:.2f} ms each), whole run {wall:.1f} s, load {load:.1f}")
        hz = os.sysconf("SC_CLK_TCK")
        busy, idle, steal = ((y - x) / hz / nint * 1e3 for x, y in zip(c1, c2))
        print(f"  the machine ({os.cpu_count()} CPUs) per interval: busy {busy:.2f} ms, idle {idle:.2f} ms, "
              f"stolen by the hypervisor {steal:.2f} ms (/proc/stat, all processes)")
        print(f"  {'process':12s} {'thread':16s} {'CPU ms/int':>10s} {'runq ms/int':>11s} "
              f"{'vol sw/int':>10s} {'invol/int':>9s}")
        per_proc = {}
        for k in sorted(s2, key=lambda k: (names[k[0]], k[1])):
            b = s2[k]
            a0 = s1.get(k, (0, 0, 0, 0))
            d = [(y - x) / nint for x, y in zip(a0, b)]
            pp = per_proc.setdefault(names[k[0]], [0.0] * 4)
            for i in range(4):
                pp[i] += d[i]
            if d[0] * 1e-6 >= 0.0005 or d[2] >= 0.05:
                print(f"  {names[k[0]]:12s} {names[k]:16s} {d[0] * 1e-6:10.3f} {d[1] * 1e-6:11.3f} "
                      f"{d[2]:10.2f} {d[3]:9.2f}")
        print("  per process:")
        tot = 0.0
        for n, d in sorted(per_proc.items()):
            tot += d[0]
            print(f"  {n:12s} {'(all threads)':16s} {d[0] * 1e-6:10.3f} {d[1] * 1e-6:11.3f} {d[2]:10.2f} {d[3]:9.2f}")
        print(f"  {'all':12s} {'':16s} {tot * 1e-6:10.3f}")
        # the DEM's own time per interval (interval wall - wall in the fix) through the run
        rows = co.thermo_rows((run / "dem.log").read_text(), ("CPU", "cpl[5]", "cpl[8]", "nc", "Time"))
        wall, fix = co.intervals_of(rows, "CPU"), co.intervals_of(rows, "cpl[5]")
        own = [(w - f) * 1e3 for w, f in zip(wall, fix)]
        wait = [(f - e) * 1e3 for f, e in zip(fix, co.intervals_of(rows, "cpl[8]"))]
        nc = [r["nc"] / 2 for r in rows[1:]]
        print("  the DEM's own time per interval through the run, ms, median [10-90 %], and the contacts "
              "(particle pairs) at the intervals' ends, the DEM's wait in the fix (ms, median, 90 %), "
              "the gas step's wall and CPU time (medians):")
        gas = co.cfd_timing(run) or {"gas_wall": [], "gas_cpu": []}
        k = max(1, len(own) // 6)
        for i in range(0, len(own), k):
            m, lo, hi = co.pct(own[i:i + k])
            c = co.pct(nc[i:i + k])[0]
            wm, _, wh = co.pct(wait[i:i + k])
            gw, gc = (co.pct([x * 1e3 for x in gas[col][i:i + k]])[0] for col in ("gas_wall", "gas_cpu"))
            print(f"    t = {rows[i]['Time']:.3f}-{rows[min(i + k, len(rows) - 1)]['Time']:.3f} s  "
                  f"{m:7.2f} [{lo:6.2f}-{hi:6.2f}]  contacts {c:6.0f}  DEM wait {wm:6.3f} (90 %: {wh:6.3f})  "
                  f"gas step wall {gw:6.2f} CPU {gc:6.2f}")
        if len(own) > 2:
            import numpy as np
            o, c = np.array(own), np.array(nc)
            print(f"    correlation own time / contacts {np.corrcoef(o, c)[0, 1]:.2f}; own time of successive "
                  f"intervals {np.corrcoef(o[:-1], o[1:])[0, 1]:.2f}")


if __name__ == "__main__":
    main()
