#!/usr/bin/python3
"""What the coupling costs a scene, side by side in one run (docs/tribocoupler.md): the coupled
bed (inputs/coupled-bed/scene.toml) and a short run of the duct scene (inputs/duct/scene.toml),
each

  off       the DEM alone (the scene's DEM script without fix cfd/coupling);
  frozen    a frozen, uniform gas (effects.coupling = "analytic": the exchange through the
            coupler daemon, no gas solver);
  daemon    two-way, every particle through the coupler daemon (coupling.data_path "daemon");
  direct    two-way, the direct data path;
  overlap   two-way, the direct path overlapped (coupling.overlap = true).

Printed per variant: the DEM loop time (LIGGGHTS' "Loop time", the DEM ranks' wall time of the
run), its ratio to `off`, and the coupling overhead (loop - loop_off) / loop, i.e. the part of
the wall time the coupling adds (exchange, drag, waiting for the gas solver); the CPU time of
the DEM processes (user + system, a wrapper around liggghts-tribo reads it with wait4) and its
overhead (cpu - cpu_off) / cpu: the work the coupling adds to the DEM ranks, without the waits
(on a machine shared with other jobs the wall times measure the sharing as much as the
coupling); the fix's own time (fix cfd/coupling vector [5]: wall time in the exchanges, with
the waits for the other side; [7]: its CPU time, exchanges and the drag of every step, without
the waits) against the loop and the DEM CPU time: the profile of the overhead; and the wall
time of the whole run (with start-up).  The goal of issue 16: <= 2 %
with the direct path.

  /usr/bin/python3 bench/coupling_overhead.py [--scenes bed,duct] [--bed-time S] [--duct-time S]
      [--csv FILE]
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import benchutil  # noqa: E402  (paths, driver, CSV, figures of the benches)

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "cfd-coupler"))
from tribocoupler import scene as scenes  # noqa: E402

PY = "/usr/bin/python3"
DRIVER = str(benchutil.DRIVER)
SCENES = {
    "bed": (ROOT / "inputs" / "coupled-bed" / "scene.toml", "gas.velocity=[0.8,0.0,0.0]"),
    "duct": (ROOT / "inputs" / "duct" / "scene.toml", "gas.velocity=[0.0,0.0,10.0]"),
}
VARIANTS = {
    "frozen": ["effects.coupling=analytic"],
    "daemon": ["coupling.data_path=daemon"],
    "direct": ["coupling.data_path=direct"],
    "overlap": ["coupling.data_path=direct", "coupling.overlap=true"],
}


WRAPPER = """#!/usr/bin/python3
import os, subprocess, sys
p = subprocess.Popen(sys.argv[1:])
_, st, ru = os.wait4(p.pid, 0)
with open(os.environ["TRIBO_BENCH_CPU"], "a") as f:
    f.write(f"{ru.ru_utime + ru.ru_stime}\\n")
sys.exit(os.waitstatus_to_exitcode(st))
"""


def wrapped(run):
    """(command prefix, env) that record the CPU time of the DEM processes in run/cpu.txt."""
    run.mkdir(parents=True, exist_ok=True)
    w = run / "cpu-wrapper.py"
    w.write_text(WRAPPER)
    w.chmod(0o755)
    drv = run / "liggghts-cpu"
    drv.write_text(f"#!/bin/sh\nexec {w} {DRIVER} \"$@\"\n")
    drv.chmod(0o755)
    return str(drv), dict(os.environ, TRIBO_BENCH_CPU=str(run / "cpu.txt"), TRIBO_LIGGGHTS=str(drv))


def cpu_time(run):
    return max(float(x) for x in (run / "cpu.txt").read_text().split())


def loop_time(text):
    m = re.findall(r"Loop time of ([0-9.eE+-]+) on", text)
    if not m:
        raise SystemExit("no 'Loop time' in the DEM output:\n" + text[-3000:])
    return sum(float(x) for x in m)


def dem_alone(path, sets, run):
    """The scene's DEM script without the coupling fix, with the scene's variables."""
    s = scenes.load(path, sets)
    src = s.resolve(s["dem"]["input"]).read_text()
    text = re.sub(r"^(fix\s+\S+\s+\S+\s+cfd/coupling.*)$", r"# \1", src, flags=re.M)
    text = re.sub(r"\bf_cpl\[\d+\]", "step", text)
    run.mkdir(parents=True, exist_ok=True)
    (run / "in.alone").write_text(text)
    drv, env = wrapped(run)
    cmd = benchutil.driver_cmd("in.alone", drv)
    for n, v in scenes.liggghts_vars(s):
        cmd += ["-var", n, v]
    t0 = time.time()
    r = subprocess.run(cmd, cwd=run, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                       timeout=3600)
    if r.returncode:
        raise SystemExit(r.stdout[-3000:])
    return loop_time(r.stdout), cpu_time(run), time.time() - t0, 0.0, 0.0


def last_thermo(text, keys):
    """The values of `keys` in the last thermo row of a LIGGGHTS output."""
    lines = text.splitlines()
    out = None
    for i, line in enumerate(lines):
        head = line.split()
        if head and head[0] == "Step" and all(k in head for k in keys):
            for row in lines[i + 1:]:
                v = row.split()
                if len(v) != len(head):
                    break
                try:
                    out = {k: float(v[head.index(k)]) for k in keys}
                except ValueError:
                    break
    if out is None:
        raise SystemExit(f"no thermo row with {keys}:\n" + text[-2000:])
    return out


def coupled(path, sets, run):
    """A coupled run of the scene; its DEM script prints the fix's wall time in exchanges
    (f_cpl[5]) and CPU time (f_cpl[7]) too."""
    _, env = wrapped(run)
    s = scenes.load(path, sets)
    src = s.resolve(s["dem"]["input"]).read_text()
    text = re.sub(r"^(thermo_style custom .*?)\s*$", r"\1 f_cpl[5] f_cpl[7]", src, count=1, flags=re.M)
    (run / "in.timed").write_text(text)
    sets = sets + [f"dem.input={str(run / 'in.timed')!r}".replace("'", '"')]
    t0 = time.time()
    cmd = [PY, str(ROOT / "cfd-coupler" / "run-coupled.py"), str(path), "--dir", str(run), "--quiet", "--force"]
    for kv in sets:
        cmd += ["--set", kv]
    r = subprocess.run(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=3600)
    if r.returncode:
        raise SystemExit(r.stdout[-3000:] + (run / "coupler.log").read_text()[-2000:])
    log = (run / "dem.log").read_text()
    th = last_thermo(log, ("cpl[5]", "cpl[7]"))
    return loop_time(log), cpu_time(run), time.time() - t0, th["cpl[5]"], th["cpl[7]"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--scenes", default="bed,duct")
    ap.add_argument("--bed-time", type=float, default=0.1, help="simulated time of the bed, s")
    ap.add_argument("--duct-time", type=float, default=3e-4, help="simulated time of the duct, s")
    ap.add_argument("--csv", default=None)
    a = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in a.scenes.split(","):
            path, frozen_gas = SCENES[name]
            end = a.bed_time if name == "bed" else a.duct_time
            base = [f"run.end_time={end!r}", "run.restart_interval=0"] if name == "duct" else [f"run.end_time={end!r}"]
            if name == "duct":
                base += ["dem.vars.every=2000"]
            res = {"off": dem_alone(path, base, Path(tmp) / f"{name}-off")}
            for var, sets in VARIANTS.items():
                extra = sets + ([frozen_gas] if var == "frozen" else [])
                res[var] = coupled(path, base + extra, Path(tmp) / f"{name}-{var}")
            off, cpu_off = res["off"][:2]
            print(f"{name}: {end:g} s simulated", flush=True)
            for var, (loop, cpu, wall, t_ex, c_fix) in res.items():
                over, cover = (loop - off) / loop, (cpu - cpu_off) / cpu
                print(f"  {var:8s} DEM loop {loop:7.2f} s x{loop / off:5.2f} of off (overhead {100 * over:5.1f} %); "
                      f"DEM CPU {cpu:7.2f} s x{cpu / cpu_off:5.2f} ({100 * cover:5.1f} %); in the fix: wall "
                      f"{t_ex:6.2f} s = {100 * t_ex / loop:5.1f} % of the loop, CPU {c_fix:6.3f} s = "
                      f"{100 * c_fix / cpu:5.2f} % of the DEM CPU; whole run {wall:6.1f} s", flush=True)
                rows.append(dict(scene=name, variant=var, sim_time=end, loop_s=loop, ratio_off=loop / off,
                                 overhead=over, dem_cpu_s=cpu, cpu_overhead=cover, fix_wall_s=t_ex,
                                 fix_cpu_s=c_fix, fix_cpu_share=c_fix / cpu, wall_s=wall))
    if a.csv:
        benchutil.write_csv(a.csv, rows)


if __name__ == "__main__":
    main()
