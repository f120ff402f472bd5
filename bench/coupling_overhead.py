#!/usr/bin/python3
"""What the coupling costs a scene, side by side in one run (docs/tribocoupler.md, "What the
coupling costs a scene"): the coupled bed (inputs/coupled-bed/scene.toml, from its start) and
the duct scene with the duct full (inputs/duct/scene.toml, continued from a restart point of
a full duct, ~2450 particles: a run from the empty duct measures its start-up, not the scene),
each as

  off       the DEM alone (the scene's DEM script without fix cfd/coupling): no gas force;
  frozen    a frozen uniform gas (effects.coupling = "analytic") with ONE coupling interval
            over the whole run: the same drag of every step as the coupled runs (the physics)
            and no exchange but the first and the last;
  daemon    two-way, every particle through the coupler daemon (coupling.data_path "daemon");
  direct    two-way, the direct data path;
  overlap   two-way, the direct path overlapped (coupling.overlap = true).

The coupling's overhead is what a coupled run costs beyond `frozen` (which has the per-step
drag too, a part of the physics), against the coupled run:

  CPU overhead   (cpu - cpu_frozen) / cpu, cpu the DEM process's CPU time (user + system,
                 wait4 of a wrapper around liggghts-tribo): the work the coupling adds;
  fix exchange   the fix's own CPU time in the exchanges (fix cfd/coupling vector [8], thread
                 CPU clock, without the waits) over the DEM CPU: the same work measured inside,
                 without the scatter of two processes' CPU times;
  wall overhead  (loop - loop_frozen) / loop, loop LIGGGHTS' "Loop time" of the DEM rank: with
                 the waits for the gas solver; on a machine shared with other jobs it scatters
                 by the load (printed with the run).

For the coupled runs it also prints, per interval: the DEM's own time (loop minus the wall time
in the fix, vector [5]), the gas solver's CPU time (cfd.log ExecutionTime), the exchange's CPU
time and the wall time the DEM spent in the fix, with the model of the wait of the overlapped
path on one core per process, max(0, CFD - DEM) + exchange (synchronous paths: CFD + exchange).

Per coupling interval (`--scenes bed`: the DEM script prints a thermo row with the loop's wall
time every interval, the gas solver writes a timing row per exchange, TRIBO_COUPLER_TIMING,
cfd-coupler/solver/common/triboGasCoupler.H) it prints medians and the 10-90 % percentiles over
the intervals, not means: on the DEM side its own time (the interval's wall time minus the wall
time in the fix), the exchange's CPU and the wait (the fix's wall time minus its CPU); on the
CFD side the gas step's wall and CPU time (from the end of one exchange to the start of the
next), the exchange's CPU and its wait for the DEM ranks. Next to them `gas alone`: the gas
solver by itself, from the overlapped run's last stored gas with the particles' fields
(voidfraction, Ksl, Us, Fexp) frozen, over the same simulated time: the bench prints the
coupled DEM loop against max(DEM alone, gas alone), the two parts' times side by side, and the
exchange's share of the interval separately.

With --instructions the same variants run with the DEM under valgrind (callgrind, shorter:
--bed-time 0.02 and one duct interval unless given), and it prints instruction counts, which
do not depend on the machine's load: of the DEM's run (Verlet::run, inclusive) and its ratio to
`frozen`, of the fix's exchanges (FixCfdCoupling::exchange, inclusive) and their share of the run,
of the fix's per-step work (post_force without the exchanges: the drag of every step). The gas
solver and the coupler run without valgrind, their deadlines (cfd.timeout, coupling.timeout)
VALGRIND_SLOWDOWN = 50 times the scenes' 30 s; a variant whose run fails all the same is skipped
with a message (the others are printed).

  /usr/bin/python3 bench/coupling_overhead.py [--scenes bed,duct] [--bed-time S]
      [--duct-from DIR] [--duct-window S] [--eevery N] [--csv FILE] [--keep DIR] [--instructions]

--duct-from: a duct run directory with restart.<step> files and case/<time> (its latest common
point is used; it is copied, never changed). TRIBO_LIGGGHTS selects the DEM driver.
"""
import argparse
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import benchutil  # noqa: E402  (paths, driver, CSV, figures of the benches)
from tribocoupler.argtypes import finite, integer  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "cfd-coupler"))
from tribocoupler import scene as scenes  # noqa: E402

PY = "/usr/bin/python3"
DRIVER = str(benchutil.DRIVER)
SCENES = {
    "bed": (ROOT / "inputs" / "coupled-bed" / "scene.toml", "gas.velocity=[0.8,0.0,0.0]"),
    "duct": (ROOT / "inputs" / "duct" / "scene.toml", "gas.velocity=[0.0,0.0,20.0]"),
}
VARIANTS = {
    "frozen": ["effects.coupling=analytic"],
    "daemon": ["coupling.data_path=daemon"],
    "direct": ["coupling.data_path=direct"],
    "overlap": ["coupling.data_path=direct", "coupling.overlap=true"],
}
# the coupled bed's first 0.05 s (50 intervals): the particles fall onto the bottom, few contacts
# (76 pairs against 550-710 later, bench/coupling_cpu_account.py): a DEM interval shorter than the
# gas step, where the overlapped DEM waits for the gas; its share is reported apart
FALL_INTERVALS = 50
# the full duct of docs/duct-scene.md's costliest run (100 mg/s, images, alpha 300)
DUCT_FROM = Path("/work/perf-duct/new")
DUCT_SETS = ["flow.mass_rate=1e-4", "charging.alpha=300", 'effects.electrostatics="plates"']


WRAPPER = """#!/usr/bin/python3
import os, subprocess, sys
p = subprocess.Popen(sys.argv[1:])
_, st, ru = os.wait4(p.pid, 0)
with open(os.environ["TRIBO_BENCH_CPU"], "a") as f:
    f.write(f"{ru.ru_utime + ru.ru_stime}\\n")
sys.exit(os.waitstatus_to_exitcode(st))
"""


CALLGRIND = False   # --instructions: the DEM under valgrind --tool=callgrind
VALGRIND_SLOWDOWN = 50   # the DEM under callgrind is about this much slower: the peers' deadlines


def wrapped(run):
    """(command prefix, env) that record the CPU time of the DEM processes in run/cpu.txt."""
    run.mkdir(parents=True, exist_ok=True)
    w = run / "cpu-wrapper.py"
    w.write_text(WRAPPER)
    w.chmod(0o755)
    drv = run / "liggghts-cpu"
    vg = f"valgrind --tool=callgrind --callgrind-out-file={run}/callgrind.%p.out " if CALLGRIND else ""
    drv.write_text(f"#!/bin/sh\nexec {w} {vg}{DRIVER} \"$@\"\n")
    drv.chmod(0o755)
    return str(drv), dict(os.environ, TRIBO_BENCH_CPU=str(run / "cpu.txt"), TRIBO_LIGGGHTS=str(drv))


def cpu_time(run):
    return max(float(x) for x in (run / "cpu.txt").read_text().split())


def loop_time(text):
    m = re.findall(r"Loop time of ([0-9.eE+-]+) on", text)
    if not m:
        raise SystemExit("no 'Loop time' in the DEM output:\n" + text[-3000:])
    return sum(float(x) for x in m)


def nsteps_of(path, sets):
    """The scene's DEM steps per coupling interval (coupling_nsteps of its DEM variables)."""
    return dict(scenes.liggghts_vars(scenes.load(path, sets)))["coupling_nsteps"]


def dem_alone(path, sets, run):
    """The scene's DEM script without the coupling fix, with the scene's variables."""
    s = scenes.load(path, sets)
    src = s.resolve(s["dem"]["input"]).read_text()
    text = re.sub(r"^(fix\s+\S+\s+\S+\s+cfd/coupling.*)$", r"# \1", src, flags=re.M)
    text = re.sub(r"\bf_cpl\[\d+\]", "step", text)
    text = per_interval_script(text, "${coupling_nsteps}")
    run.mkdir(parents=True, exist_ok=True)
    (run / "in.alone").write_text(text)
    drv, env = wrapped(run)
    cmd = benchutil.driver_cmd("in.alone", drv)
    for n, v in scenes.liggghts_vars(s):
        cmd += ["-var", n, v]
    t0 = time.time()
    r = subprocess.run(cmd, cwd=run, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                       timeout=7200)
    if r.returncode:
        raise SystemExit(r.stdout[-3000:])
    own = intervals_of(thermo_rows(r.stdout, ("CPU",)), "CPU")
    return dict(loop=loop_time(r.stdout), cpu=cpu_time(run), wall=time.time() - t0, own=own)


def thermo_rows(text, keys):
    """The values of `keys` in every thermo row of a LIGGGHTS output that has them all."""
    lines = text.splitlines()
    out = []
    for i, line in enumerate(lines):
        head = line.split()
        if head and head[0] == "Step" and all(k in head for k in keys):
            for row in lines[i + 1:]:
                v = row.split()
                if len(v) != len(head):
                    break
                try:
                    out.append({k: float(v[head.index(k)]) for k in keys})
                except ValueError:
                    break
    return out


def last_thermo(text, keys):
    """The values of `keys` in the last thermo row of a LIGGGHTS output."""
    out = thermo_rows(text, keys)
    if not out:
        raise SystemExit(f"no thermo row with {keys}:\n" + text[-2000:])
    return out[-1]


def per_interval_script(text, nsteps):
    """A DEM script that prints the loop's wall time (thermo `cpu`, s) in a thermo row every
    coupling interval of nsteps steps."""
    text = re.sub(r"^(thermo_style custom .*?)\s*$", r"\1 cpu", text, count=1, flags=re.M)
    return re.sub(r"^(run\s)", f"thermo {nsteps}\nthermo_modify format float %.12g\n\\1", text, count=1,
                  flags=re.M)


def intervals_of(rows, key):
    """Per interval: the differences of a cumulative thermo value between successive rows."""
    v = [r[key] for r in rows]
    return [b - a for a, b in zip(v, v[1:])]


def cfd_timing(run):
    """Per exchange of the gas solver's rank 0 (TRIBO_COUPLER_TIMING rows, s): gas step wall and
    CPU since the last exchange, the exchange's wall and CPU, its wait; the first exchange left
    out (no gas step before it). None without the file."""
    f = run / "timing-cfd.0"
    if not f.exists():
        return None
    rows = [[float(x) for x in line.split()] for line in f.read_text().splitlines() if line.strip()]
    cols = ("gas_wall", "gas_cpu", "ex_wall", "ex_cpu", "wait")
    return {c: [r[1 + i] for r in rows[1:]] for i, c in enumerate(cols)}


def pct(v):
    """(median, 10 %, 90 % percentile) of a list, nan if empty."""
    if not v:
        return (math.nan,) * 3
    v = sorted(v)

    def q(f):
        x = f * (len(v) - 1)
        i = int(x)
        return v[i] if i + 1 >= len(v) else v[i] + (x - i) * (v[i + 1] - v[i])
    return q(0.5), q(0.1), q(0.9)


def cfd_cpu(run):
    """The gas solver's CPU time of the run (its last ExecutionTime minus its first), s; None
    without a gas solver."""
    log = run / "cfd.log"
    if not log.exists():
        return None
    t = [float(x) for x in re.findall(r"^ExecutionTime = ([0-9.eE+-]+) s", log.read_text(), flags=re.M)]
    return t[-1] - t[0] if len(t) > 1 else None


class RunFailed(SystemExit):
    """A coupled run exited non-zero (the message: the tails of its output and of the coupler's log)."""


def coupled(path, sets, run, extra_args=(), nsteps_scene=None):
    """A coupled run of the scene; its DEM script prints the fix's wall time in exchanges
    (f_cpl[5]), its CPU time (f_cpl[7]) and that of the exchanges alone (f_cpl[8]) too.
    nsteps_scene: the scene's interval in DEM steps where the run's differs (the frozen gas),
    for what the DEM script does once per interval (the duct's insertion)."""
    _, env = wrapped(run)
    s = scenes.load(path, sets)
    src = s.resolve(s["dem"]["input"]).read_text()
    text = re.sub(r"^(thermo_style custom .*?)\s*$", r"\1 f_cpl[1] f_cpl[5] f_cpl[7] f_cpl[8]", src,
                  count=1, flags=re.M)
    text = per_interval_script(text, "${coupling_nsteps}")
    if nsteps_scene is not None:
        text = text.replace("${coupling_nsteps}", str(nsteps_scene))
    (run / "in.timed").write_text(text)
    env = dict(env, TRIBO_COUPLER_TIMING=str(run / "timing-cfd"))
    sets = sets + [f"dem.input={str(run / 'in.timed')!r}".replace("'", '"')]
    t0 = time.time()
    cmd = [PY, str(ROOT / "cfd-coupler" / "run-coupled.py"), str(path), "--dir", str(run), "--quiet", "--force",
           *extra_args]
    for kv in sets:
        cmd += ["--set", kv]
    r = subprocess.run(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=7200)
    if r.returncode:
        raise RunFailed(r.stdout[-3000:] + (run / "coupler.log").read_text()[-2000:])
    log = (run / "dem.log").read_text()
    keys = ("cpl[1]", "cpl[5]", "cpl[7]", "cpl[8]", "CPU")
    th = last_thermo(log, keys)
    rows = thermo_rows(log, keys)
    wall, fix, ex = (intervals_of(rows, k) for k in ("CPU", "cpl[5]", "cpl[8]"))
    return dict(loop=loop_time(log), cpu=cpu_time(run), wall=time.time() - t0, nex=th["cpl[1]"],
                fix_wall=th["cpl[5]"], fix_cpu=th["cpl[7]"], ex_cpu=th["cpl[8]"], cfd_cpu=cfd_cpu(run),
                own=[w - f for w, f in zip(wall, fix)], iv_ex=ex, iv_wait=[f - e for f, e in zip(fix, ex)],
                iv_wall=wall, cfd=cfd_timing(run))


def gas_alone(src, run, duration, nint):
    """The gas solver alone (coupler off) from the last stored gas of the coupled run `src`
    (its case/<t> with voidfraction, Ksl, Us and Fexp: the particles' fields, kept frozen: no
    readCouplingFields), run twice: over one coupling interval and over `duration` s (nint
    intervals); the difference of the two processes' CPU (wait4) and wall times is the time of
    nint - 1 intervals of the gas alone, without the start-up (OpenFOAM's ExecutionTime counts
    in 10 ms ticks: too coarse per interval)."""
    from tribocoupler import foamcase
    case = src / "case"
    times = [(t, n) for t, n in foamcase.stored_times(case) if (case / n / "Ksl").exists()]
    if not times:
        raise SystemExit(f"{case}: no stored gas with the particles' fields (Ksl)")
    t, name = times[-1]
    rc = run_coupled()
    env = rc.foam_cfd_env()
    out = {}
    for label, span in (("short", duration / nint), ("full", duration)):
        d = run / label
        if d.exists():
            shutil.rmtree(d)
        d.mkdir(parents=True)
        dst = d / "case"
        for sub in ("constant", "system", name):
            shutil.copytree(case / sub, dst / sub, symlinks=True)
        cp = dst / "constant" / "couplingProperties"
        cp.write_text(re.sub(r"^coupler\s+on\s*;", "coupler off;", cp.read_text(), flags=re.M))
        cd = dst / "system" / "controlDict"
        text = re.sub(r"startFrom\s+\w+\s*;", "startFrom latestTime;", cd.read_text())
        cd.write_text(re.sub(r"endTime\s+[^;]+;", f"endTime {t + span!r};", text))
        w = d / "cpu-wrapper.py"
        w.write_text(WRAPPER)
        w.chmod(0o755)
        t0 = time.time()
        with open(d / "cfd.log", "w") as log:
            r = subprocess.run([str(w), rc.case_solver(dst), "-case", str(dst)], env=dict(env, TRIBO_BENCH_CPU=str(
                d / "cpu.txt")), stdout=log, stderr=subprocess.STDOUT, timeout=7200)
        if r.returncode:
            raise SystemExit("gas alone failed:\n" + (d / "cfd.log").read_text()[-3000:])
        out[label] = (cpu_time(d), time.time() - t0)
    n = max(1, nint - 1)
    return dict(loop_cpu=(out["full"][0] - out["short"][0]) * nint / n, wall=out["full"][1],
                cpu=out["full"][0], iv_cpu=(out["full"][0] - out["short"][0]) / n,
                iv_wall=(out["full"][1] - out["short"][1]) / n, start=t)


def run_coupled():
    """cfd-coupler/run-coupled.py as a module (its OpenFOAM environment and solver of a case)."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("run_coupled", ROOT / "cfd-coupler" / "run-coupled.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def restart_point(src, dt):
    """(restart file, its step, the gas time directory) of the latest point of a duct run with
    both a DEM restart file and a gas time directory."""
    times = {}
    for d in (src / "case").iterdir():
        try:
            times[round(float(d.name) / dt)] = d
        except ValueError:
            pass
    steps = sorted((int(f.name.split(".")[1]) for f in src.glob("restart.*") if f.name.split(".")[1].isdigit()),
                   reverse=True)
    for st in steps:
        if st in times and st > 0:
            return src / f"restart.{st}", st, times[st]
    raise SystemExit(f"{src}: no restart.<step> with a gas time directory case/<step dt>")


def duct_copy(run, rfile, gas_time):
    """A fresh run directory with a copy of the restart file and of the gas case at that time."""
    run.mkdir(parents=True, exist_ok=True)
    shutil.copy2(rfile, run / rfile.name)
    case = gas_time.parent
    for d in case.iterdir():
        if d.name in ("constant", "system") or d == gas_time:
            shutil.copytree(d, run / "case" / d.name, symlinks=True)
    return run / rfile.name


def instructions(run):
    """Instruction counts of the DEM process of a run (callgrind): its run loop, the fix's
    exchanges, the fix's post_force (exchanges and the drag of every step)."""
    (out,) = run.glob("callgrind.*.out")
    text = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--threshold=100", str(out)],
                          stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, check=True).stdout

    def ir(pattern):
        m = re.search(r"^\s*([0-9,]+) \([ 0-9.]+%\)\s+\S*" + pattern, text, flags=re.M)
        return float(m.group(1).replace(",", "")) if m else 0.0
    return dict(ir_run=ir(r"LAMMPS_NS::Verlet::run\(int\)"), ir_ex=ir(r"LAMMPS_NS::FixCfdCoupling::exchange\(\)"),
                ir_pf=ir(r"LAMMPS_NS::FixCfdCoupling::post_force\(int\)"))


def report_ir(name, note, res):
    """Prints one scene's instruction counts side by side and returns their csv rows."""
    fz = res["frozen"]
    print(f"{name}: {note}; instructions of the DEM process (callgrind)", flush=True)
    print("  variant   DEM run (Ir)   x frozen   exchanges (Ir)  share of the run   per-step drag (Ir)  share",
          flush=True)
    rows = []
    for var, r in res.items():
        step = r["ir_pf"] - r["ir_ex"]
        print(f"  {var:8s} {r['ir_run']:14.4g} {r['ir_run'] / fz['ir_run']:9.4f}   {r['ir_ex']:14.4g}"
              f"   {100 * r['ir_ex'] / r['ir_run']:8.3f} %      {step:14.4g}    {100 * step / r['ir_run']:6.2f} %",
              flush=True)
        rows.append(dict(scene=name, variant=var, ir_run=r["ir_run"], ir_x_frozen=r["ir_run"] / fz["ir_run"],
                         ir_exchange=r["ir_ex"], exchange_share=r["ir_ex"] / r["ir_run"], ir_step_drag=step,
                         step_drag_share=step / r["ir_run"]))
    return rows


def load():
    try:
        return os.getloadavg()[0]
    except OSError:
        return float("nan")


def report(name, note, res, nint):
    """Prints one scene's variants side by side and returns their csv rows."""
    fz = res["frozen"]
    print(f"{name}: {note}; {nint} coupling intervals", flush=True)
    print("  variant   DEM loop   x off  x frozen | DEM CPU   x frozen  CPU overhead | fix exchange CPU "
          "| wall overhead | load", flush=True)
    rows = []
    for var, r in res.items():
        if var == "gas alone":
            continue
        cover = (r["cpu"] - fz["cpu"]) / r["cpu"]
        wover = (r["loop"] - fz["loop"]) / r["loop"]
        ex = r.get("ex_cpu", 0.0)
        print(f"  {var:8s} {r['loop']:8.2f} s {r['loop'] / res['off']['loop']:6.3f} {r['loop'] / fz['loop']:7.3f}"
              f"  | {r['cpu']:7.2f} s {r['cpu'] / fz['cpu']:7.3f}  {100 * cover:9.2f} %  | "
              f"{1e3 * ex:8.1f} ms {100 * ex / r['cpu']:5.2f} % | {100 * wover:10.2f} %  | {r['load']:.1f}",
              flush=True)
        rows.append(dict(scene=name, variant=var, intervals=nint, loop_s=r["loop"], loop_x_off=r["loop"] / res["off"]["loop"],
                         loop_x_frozen=r["loop"] / fz["loop"], dem_cpu_s=r["cpu"], cpu_x_frozen=r["cpu"] / fz["cpu"],
                         cpu_overhead=cover, fix_exchange_cpu_s=ex, fix_exchange_share=ex / r["cpu"],
                         fix_cpu_s=r.get("fix_cpu", 0.0), fix_wall_s=r.get("fix_wall", 0.0), wall_overhead=wover,
                         cfd_cpu_s=r.get("cfd_cpu") or 0.0, load=r["load"], wall_s=r["wall"]))
    print("  per interval (ms):  DEM own   CFD CPU   exchange CPU   in the fix (wall)   model "
          "max(0, CFD - DEM) + exchange (overlap) / CFD + exchange (synchronous)", flush=True)
    for var in ("daemon", "direct", "overlap"):
        r = res[var]
        n = max(1.0, r["nex"] - 1)
        dem = (r["loop"] - r["fix_wall"]) / n
        cfd = (r["cfd_cpu"] or 0.0) / n
        ex = r["ex_cpu"] / r["nex"]
        model = (max(0.0, cfd - dem) if var == "overlap" else cfd) + ex
        print(f"  {var:8s}          {1e3 * dem:8.2f}  {1e3 * cfd:8.2f}  {1e3 * ex:10.3f}     "
              f"{1e3 * r['fix_wall'] / n:12.2f}        {1e3 * model:10.2f}", flush=True)
    rows += report_intervals(name, res, FALL_INTERVALS if name == "bed" else 0)
    return rows


def fmt(v):
    """'median [p10-p90]' of a list of seconds, in ms."""
    m, lo, hi = pct(v)
    return f"{1e3 * m:7.3f} [{1e3 * lo:.3f}-{1e3 * hi:.3f}]"


def report_intervals(name, res, nfall=0):
    """Per coupling interval: medians and 10-90 % percentiles of the DEM's own time, its exchange
    CPU and wait, the gas step's wall and CPU, the CFD's exchange CPU and wait; then the coupled
    loops against max(DEM alone, gas alone) and the exchange's share of the interval. nfall > 0:
    the fix's wall share also over the first nfall intervals and over the rest apart."""
    rows = []
    if nfall:
        print(f"  the fix's wall time (exchange + wait) / the DEM's own time, summed over the intervals: all; "
              f"the first {nfall} (the bed's fall: few contacts, a DEM interval shorter than the gas step); "
              "the rest (the bed fluidised):", flush=True)
        for var, r in res.items():
            if var in ("gas alone", "off", "frozen") or not r.get("iv_ex"):
                continue
            fix = [e + w for e, w in zip(r["iv_ex"], r["iv_wait"])]
            sh = [sum(fix[s]) / sum(r["own"][s]) if r["own"][s] else math.nan
                  for s in (slice(None), slice(0, nfall), slice(nfall, None))]
            print(f"  {var:8s}  {100 * sh[0]:6.2f} %   {100 * sh[1]:6.2f} %   {100 * sh[2]:6.2f} %", flush=True)
            rows.append(dict(scene=name, variant=var + " fix wall share", all=sh[0], fall=sh[1], fluidised=sh[2]))
    print("  per interval, ms, median [10-90 % percentile]:", flush=True)
    print("  variant   DEM own                  DEM exchange CPU         DEM wait (fix wall - CPU)", flush=True)
    for var, r in res.items():
        if var == "gas alone" or not r.get("own"):
            continue
        ex, wait = r.get("iv_ex", []), r.get("iv_wait", [])
        print(f"  {var:8s}  {fmt(r['own']):24s} {fmt(ex) if ex else '-':24s} {fmt(wait) if wait else '-'}",
              flush=True)
        row = dict(scene=name, variant=var + " per interval", dem_own_ms=1e3 * pct(r["own"])[0])
        if ex:
            row.update(dem_exchange_cpu_ms=1e3 * pct(ex)[0], dem_wait_ms=1e3 * pct(wait)[0],
                       dem_wait_p90_ms=1e3 * pct(wait)[2])
        c = r.get("cfd")
        if c:
            row.update(cfd_gas_wall_ms=1e3 * pct(c["gas_wall"])[0], cfd_gas_cpu_ms=1e3 * pct(c["gas_cpu"])[0],
                       cfd_exchange_cpu_ms=1e3 * pct(c["ex_cpu"])[0], cfd_wait_ms=1e3 * pct(c["wait"])[0])
        rows.append(row)
    print("  variant   gas step wall            gas step CPU             CFD exchange CPU         CFD wait",
          flush=True)
    for var, r in res.items():
        c = r.get("cfd")
        if c:
            print(f"  {var:8s}  {fmt(c['gas_wall']):24s} {fmt(c['gas_cpu']):24s} {fmt(c['ex_cpu']):24s} "
                  f"{fmt(c['wait'])}", flush=True)
    g = res.get("gas alone")
    if g:
        print(f"  gas alone (particles' fields frozen, from t = {g['start']:g} s), mean per interval: CPU "
              f"{1e3 * g['iv_cpu']:.3f} ms, wall {1e3 * g['iv_wall']:.3f} ms; its loop's CPU {g['loop_cpu']:.2f} s, "
              f"the process's wall {g['wall']:.2f} s (CPU {g['cpu']:.2f} s), load {g['load']:.1f}", flush=True)
        fz = res["frozen"]
        parts = max(fz["loop"], g["loop_cpu"])
        print(f"  coupled DEM loop against max(DEM alone = frozen {fz['loop']:.2f} s, gas alone {g['loop_cpu']:.2f} s"
              f" CPU) = {parts:.2f} s:", flush=True)
        nint = max(1, len(fz["own"]))
        dem_cpu = fz["cpu"] / nint
        print(f"  CPU per interval: DEM alone (frozen) {1e3 * dem_cpu:.2f} ms, gas alone {1e3 * g['iv_cpu']:.2f} ms "
              f"(gas / DEM {g['iv_cpu'] / dem_cpu:.2f}: the overlapped DEM waits where the gas step is the longer)",
              flush=True)
        for var in ("daemon", "direct", "overlap"):
            r = res[var]
            own = pct(r["own"])[0]
            ex = pct(r["iv_ex"])[0]
            print(f"    {var:8s} loop {r['loop']:7.2f} s  x {r['loop'] / parts:6.3f}   exchange CPU {1e3 * ex:.3f} ms "
                  f"(median) = {100 * ex / dem_cpu:.2f} % of the DEM's CPU per interval, {100 * ex / own:.2f} % of "
                  f"its own wall time per interval ({1e3 * own:.2f} ms, median)", flush=True)
            rows.append(dict(scene=name, variant=var + " vs parts", loop_s=r["loop"], parts_s=parts,
                             loop_x_parts=r["loop"] / parts, exchange_share_cpu=ex / dem_cpu,
                             exchange_share_median=ex / own))
        rows.append(dict(scene=name, variant="gas alone", cfd_cpu_s=g["loop_cpu"], wall_s=g["wall"],
                         cfd_gas_cpu_ms=1e3 * g["iv_cpu"], cfd_gas_wall_ms=1e3 * g["iv_wall"], load=g["load"]))
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--scenes", default="bed,duct")
    ap.add_argument("--bed-time", type=finite, default=0.1, help="simulated time of the bed, s")
    ap.add_argument("--duct-from", type=Path, default=DUCT_FROM, help="a full duct's run directory")
    ap.add_argument("--duct-window", type=finite, default=6e-5, help="simulated time of the duct from its restart point, s")
    ap.add_argument("--eevery", type=integer, default=10, help="the duct's electrostatics.every")
    ap.add_argument("--csv", default=None)
    ap.add_argument("--keep", type=Path, default=None, help="keep the runs in this directory")
    ap.add_argument("--instructions", action="store_true", help="instruction counts (callgrind), shorter runs")
    a = ap.parse_args()
    global CALLGRIND
    CALLGRIND = a.instructions
    if a.instructions:
        a.bed_time = a.bed_time if "--bed-time" in sys.argv else 0.02
        a.duct_window = a.duct_window if "--duct-window" in sys.argv else 1.5e-5
    rows = []
    with tempfile.TemporaryDirectory() as tmpd:
        tmp = a.keep or Path(tmpd)
        for name in a.scenes.split(","):
            path, frozen_gas = SCENES[name]
            res = {}
            if name == "bed":
                # the gas stored once, at the end: where `gas alone` starts from
                base = [f"run.end_time={a.bed_time!r}", f"cfd.write_interval={a.bed_time!r}"]
                nint = round(a.bed_time / scenes.load(path, base)["coupling"]["interval"])
                note = f"{a.bed_time:g} s simulated from the start, 480 particles"
                prepare = lambda run: []  # noqa: E731
            else:
                if not (a.duct_from / "case").is_dir():
                    print(f"duct: skipped: no full duct run in {a.duct_from} (--duct-from: a directory of "
                          "inputs/duct/run.sh OUT mdot 1e-4 alpha 300 restart 1.5e-3 ..., run to a full duct)", flush=True)
                    continue
                s0 = scenes.load(path, DUCT_SETS)
                dt = s0["dem"]["dt"]
                rfile, step, gas = restart_point(a.duct_from, dt)
                t0 = step * dt
                nint = round(a.duct_window / s0["coupling"]["interval"])
                base = DUCT_SETS + [f"run.end_time={t0 + a.duct_window!r}", "run.restart_interval=0",
                                    f"electrostatics.every={a.eevery}", "dem.vars.resume=1",
                                    "dem.vars.every=1000000"]
                note = (f"{a.duct_window:g} s simulated from t = {t0:g} s ({rfile}), electrostatics every "
                        f"{a.eevery} steps")

                def prepare(run, rfile=rfile, gas=gas):
                    r = duct_copy(run, rfile, gas)
                    return [f'dem.vars.restartfile="{r}"']
            if a.instructions:   # the DEM is ~50x slower under valgrind: the peers wait longer (the
                # gas solver runs without valgrind; the duct's kept case takes them too, --keep-case)
                wait = VALGRIND_SLOWDOWN * 30.0
                base += [f"coupling.timeout={wait!r}", f"cfd.timeout={wait!r}"]
            nsteps = nsteps_of(path, base)
            run = tmp / f"{name}-off"
            res["off"] = dem_alone(path, base + prepare(run), run)
            res["off"]["load"] = load()
            if a.instructions:
                res["off"].update(instructions(tmp / f"{name}-off"))
            for var, sets in VARIANTS.items():
                run = tmp / f"{name}-{var}"
                extra = sets + prepare(run)
                kw = {}
                if var == "frozen":
                    # one interval over the whole run: the drag of every step, no exchange between
                    T = nint * scenes.load(path, base)["coupling"]["interval"]
                    extra += [frozen_gas, f"coupling.interval={T!r}", f"cfd.write_interval={T!r}"]
                    kw["nsteps_scene"] = nsteps
                args = ["--keep-case"] if name == "duct" else []
                try:
                    res[var] = coupled(path, base + extra, run, args, **kw)
                except RunFailed as e:
                    if not a.instructions:
                        raise
                    # under valgrind a variant that fails (e.g. a deadline) is skipped, not the bench
                    print(f"{name} {var}: skipped: the run under valgrind failed (kept in {run} with "
                          f"--keep):\n{str(e)[-1500:]}", flush=True)
                    continue
                res[var]["load"] = load()
                if a.instructions:
                    res[var].update(instructions(run))
            if name == "bed" and not a.instructions:
                res["gas alone"] = gas_alone(tmp / f"{name}-overlap", tmp / f"{name}-gas-alone", a.bed_time, nint)
                res["gas alone"]["load"] = load()
            if a.instructions and "frozen" not in res:
                print(f"{name}: skipped: no `frozen` run to compare with", flush=True)
                continue
            rows += report_ir(name, note, res) if a.instructions else report(name, note, res, nint)
    if a.csv:   # the rows' keys differ (per-variant, per-interval rows): one header of them all
        head = list(dict.fromkeys(k for r in rows for k in r))
        benchutil.write_csv(a.csv, [[r.get(k, "") for k in head] for r in rows], header=head)


if __name__ == "__main__":
    main()
