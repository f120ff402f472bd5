#!/usr/bin/env python3
"""What the costliest duct run costs per simulated ms, and at what electrostatic force error
(docs/duct-scene.md "Full-scale recipe and its cost"; issue 14 item 4).

From one restart point of the costliest run (100 mg/s, alpha 300, images, the duct full), each
candidate continues the run with the same command, `inputs/duct/run.sh OUT ... resume 1`, on a
fresh copy of the restart folder; one at a time, side by side in one invocation:

  bench/duct_cost.py cost --from RUNDIR --out OUTDIR [--tend T] [--only NAME,...]
      -> OUTDIR/cost.csv: per candidate the DEM loop (LIGGGHTS' loop time, wall), the
         electrostatics' wall and CPU time (the fix's timer), the whole command's wall and CPU
         time (user + sys of every process: coupler, DEM ranks, gas solver), the load average,
         and the last thermo line (particles, inserted, deleted, charges: for 1 against 2 ranks)
  bench/duct_cost.py errors --from RUNDIR --out OUTDIR [--steps K]
      -> OUTDIR/errors.csv: the RMS electrostatic force error of each method and update interval
         on the same state: in.duct DEM-only from the same restart point, K steps, every method
         evaluated at every step (the trajectories differ only by the force differences, far
         below anything that matters in K steps); with update interval N the force held from
         step s - s % N is compared with the reference at step s (averaged over the K steps).
         Error as in bench/electro_accuracy.py: |F - F_ref| per particle over the mean |F_ref|,
         RMS over particles (and steps); the reference is method converged tol 1e-9.

A candidate is NAME=DRIVER:RANKS:SET,SET,... with DRIVER `new` (build/bin/liggghts-tribo of
this tree or $TRIBO_LIGGGHTS), `old` (the session-4 start build, /work/main/build, or
$TRIBO_LIGGGHTS_OLD) or the path of another liggghts-tribo (e.g. a build of main), SETs run.sh NAME VALUE pairs written NAME=VALUE.  The default candidates
are the table of docs/duct-scene.md.  Use a quiet machine or compare CPU times: wall times on a
shared machine scatter.
"""
import argparse
import csv
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "cfd-coupler"))
from tribocoupler.argtypes import finite, integer  # noqa: E402
from tribocoupler import rundir, scene as scenes  # noqa: E402

sys.path.insert(0, str(ROOT / "tests"))
from harness import ELECTRO_DUMP, electro_snapshots  # noqa: E402  (the force dump and its reader)

NEW = os.environ.get("TRIBO_LIGGGHTS", str(ROOT / "build" / "bin" / "liggghts-tribo"))
OLD = os.environ.get("TRIBO_LIGGGHTS_OLD", "/work/main/build/bin/liggghts-tribo")
# the deadlines of the exchanges raised: an evaluation interval of the old build on a loaded machine
# can exceed the scene's 30 s between two exchanges
RUN = ["mdot", "1e-4", "alpha", "300", "images", "1", "restart", "1.5e-3", "every", "4000",
       "coupling.timeout", "900", "cfd.timeout", "900"]
CONV = "electrostatics.method=converged"
RC = "electrostatics.refresh=charge"
INC = "electrostatics.refresh=incremental"
CANDIDATES = [
    ("old-paper-e2", "old:1:eevery=2"),
    ("paper-e2", "new:1:eevery=2"),
    ("conv1e-2-e10-rc", f"new:1:eevery=10,{CONV},electrostatics.tol=1e-2,{RC}"),
    ("conv1e-3-e10-rc", f"new:1:eevery=10,{CONV},electrostatics.tol=1e-3,{RC}"),
    ("conv1e-2-e10-rc-np2", f"new:2:eevery=10,{CONV},electrostatics.tol=1e-2,{RC}"),
    ("conv1e-2-e7-rc", f"new:1:eevery=7,{CONV},electrostatics.tol=1e-2,{RC}"),
    ("conv1e-3-rms3e-3-e7-rc", f"new:1:eevery=7,{CONV},electrostatics.tol=1e-3,electrostatics.cutoff_rms=3e-3,{RC}"),
    ("conv1e-3-rms3e-3-e7-inc", f"new:1:eevery=7,{CONV},electrostatics.tol=1e-3,electrostatics.cutoff_rms=3e-3,{INC}"),
    ("conv1e-3-rms3e-3-e6-inc", f"new:1:eevery=6,{CONV},electrostatics.tol=1e-3,electrostatics.cutoff_rms=3e-3,{INC}"),
]
ERROR_METHODS = [
    ("paper", []),
    ("conv1e-3", [CONV, "electrostatics.tol=1e-3"]),
    ("conv1e-4", [CONV, "electrostatics.tol=1e-4"]),
    ("conv1e-2", [CONV, "electrostatics.tol=1e-2"]),
    ("conv3e-2", [CONV, "electrostatics.tol=3e-2"]),
    ("conv1e-3-rms3e-3", [CONV, "electrostatics.tol=1e-3", "electrostatics.cutoff_rms=3e-3"]),
    # free space (images 0, fix electro/coulomb, the scene's cutoff): its error is that of the held
    # forces only; measure it against --reference coulomb (the same fix every step)
    ("coulomb", ['effects.electrostatics="coulomb"']),
]
EVERIES = (1, 2, 5, 10, 20, 40)


def restart_point(src):
    steps = sorted(int(p.name.split(".")[1]) for p in Path(src).glob("restart.*"))
    if not steps:
        raise SystemExit(f"duct_cost: {src} has no restart.* files")
    return steps[-1]


def parse_candidate(text):
    driver, ranks, sets = (text.split(":", 2) + [""])[:3]
    if not (driver in ("old", "new") or os.access(driver, os.X_OK)) or not ranks.isdigit():
        raise SystemExit(f"duct_cost: candidate '{text}': expected old|new|DRIVER-PATH:RANKS:NAME=VALUE,...")
    args = []
    for kv in filter(None, sets.split(",")):
        name, _, value = kv.partition("=")
        args += [name, value]
    if int(ranks) > 1:
        args += ["dem.ranks", ranks]
    return {"old": OLD, "new": NEW}.get(driver, driver), args


def dem_numbers(log):
    text = Path(log).read_text(errors="replace")
    out = {}
    m = re.search(r"Loop time of (\S+) on (\d+) procs for (\d+) steps with (\d+) atoms", text)
    out["loop_s"], out["procs"], out["steps"], out["atoms"] = float(m[1]), int(m[2]), int(m[3]), int(m[4])
    m = re.search(r"electro/\w+: (\S+) s in (\d+) evaluations(.*)", text)
    out["el_wall_s"], out["el_evals"] = float(m[1]), int(m[2])
    c = re.search(r"CPU time (\S+) s", m[3])   # the session-4 build does not report it
    out["el_cpu_s"] = float(c[1]) if c else float("nan")
    thermo = [l.split() for l in text.splitlines() if re.match(r"^\s*\d+ \S+\s+\d+ ", l)]
    out["last_thermo"] = " ".join(thermo[-1]) if thermo else ""
    return out


def cost(a):
    src = Path(a.src).resolve()
    step0 = restart_point(src)
    dt = 5e-8
    t0 = step0 * dt
    tend = t0 + a.tend
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    cands = CANDIDATES if not a.only else [c for c in CANDIDATES if c[0] in a.only.split(",")]
    cands += [tuple(c.split("=", 1)) for c in a.candidate]
    rows = []
    for name, spec in cands:
        driver, args = parse_candidate(spec)
        d = out / name
        if d.exists():
            shutil.rmtree(d)
        rundir.copy(src, d, ignore=shutil.ignore_patterns("*.before-*", "duct.h5", "finished"))
        # resume keeps the case as written (--keep-case): its solver deadline too
        cp = d / "case/constant/couplingProperties"
        cp.write_text(re.sub(r"couplerTimeout\s+[^;]+;", "couplerTimeout 900;", cp.read_text()))
        cmd = [str(ROOT / "inputs/duct/run.sh"), str(d), "tend", repr(tend), *RUN, *args, "resume", "1"]
        env = dict(os.environ, TRIBO_LIGGGHTS=driver)
        load0 = os.getloadavg()[0]
        r0 = os.times()
        w0 = time.time()
        with open(d / "bench.log", "w") as f:
            p = subprocess.run(["nice", "-n", str(a.nice), *cmd], stdout=f, stderr=subprocess.STDOUT, env=env)
        wall = time.time() - w0
        r1 = os.times()
        load1 = os.getloadavg()[0]
        if p.returncode != 0:
            raise SystemExit(f"duct_cost: {name} failed (rc {p.returncode}), see {d / 'bench.log'}")
        cpu = (r1.children_user - r0.children_user) + (r1.children_system - r0.children_system)
        n = dem_numbers(d / "dem.log")
        sim_ms = n["steps"] * dt * 1e3
        row = dict(name=name, driver=driver, ranks=n["procs"], args=" ".join(args), sim_ms=sim_ms,
                   atoms=n["atoms"], el_evals=n["el_evals"], dem_loop_s=n["loop_s"], el_wall_s=n["el_wall_s"],
                   el_cpu_s=n["el_cpu_s"], run_wall_s=wall, run_cpu_s=cpu,
                   dem_loop_s_per_ms=n["loop_s"] / sim_ms, run_wall_s_per_ms=wall / sim_ms,
                   run_cpu_s_per_ms=cpu / sim_ms, el_cpu_s_per_ms=n["el_cpu_s"] / sim_ms,
                   load=f"{load0:.1f}-{load1:.1f}", last_thermo=n["last_thermo"])
        rows.append(row)
        print(f"{name:18s} ranks {row['ranks']} evals {row['el_evals']:5d}  DEM loop {row['dem_loop_s_per_ms']:7.1f} s/ms"
              f"  electro CPU {row['el_cpu_s_per_ms']:7.1f} s/ms  run wall {row['run_wall_s_per_ms']:7.1f} s/ms"
              f"  run CPU {row['run_cpu_s_per_ms']:7.1f} s/ms  load {row['load']}", flush=True)
        with open(out / "cost.csv", "a", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(row))
            if f.tell() == 0:
                w.writeheader()
            w.writerow(row)
    base = next((r for r in rows if r["name"] == "old-paper-e2"), rows[0])
    print(f"ratios against {base['name']} (this invocation, side by side):")
    for r in rows:
        print(f"  {r['name']:18s} DEM loop {r['dem_loop_s'] / base['dem_loop_s']:6.3f}  electro CPU "
              f"{r['el_cpu_s'] / base['el_cpu_s']:6.3f}  run wall {r['run_wall_s'] / base['run_wall_s']:6.3f}"
              f"  run CPU {r['run_cpu_s'] / base['run_cpu_s']:6.3f}")
    return rows


def dem_forces(work, src, step0, sets, steps, tag, driver, evaluations=False, nprocs=1, alpha=300):
    """in.duct DEM-only from restart.<step0>, the electrostatic force of every particle at every
    step of `steps` steps."""
    t0 = step0 * 5e-8
    s = scenes.load(ROOT / "inputs/duct/scene.toml",
                    sets=[*sets, "flow.mass_rate=1e-4", f"charging.alpha={alpha}", f"run.end_time={t0!r}",
                          "coupled=0", "every=100000000", "resume=1", f'restartfile="{src}/restart.{step0}"'])
    args = []
    for k, v in scenes.liggghts_vars(s):
        args += ["-var", k, v]
    script = (f"include {ROOT}/inputs/duct/in.duct\nundump d\n"
              + ELECTRO_DUMP.replace("dump.el", f"f_{tag}.txt") + f"run {steps}\n")
    (work / f"in.{tag}").write_text(script)
    mpi = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(nprocs)] if nprocs > 1 else []
    p = subprocess.run([*mpi, driver, "-in", f"in.{tag}", "-log", f"log.{tag}", "-echo", "none", *args], cwd=work,
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, errors="replace")
    if p.returncode != 0 or "ERROR" in p.stdout:
        raise SystemExit(f"duct_cost: the DEM run {tag} failed:\n{p.stdout[-3000:]}")
    m = re.findall(r"electro/(?:plates|coulomb): (\S+) s in (\d+) evaluations.*?CPU time (\S+) s", p.stdout)[-1]
    # {step: (ids, x y z fx fy fz)}: the forces in columns 3-5
    f = {k: (ids, v[:, 3:]) for k, (ids, v) in electro_snapshots(work / f"f_{tag}.txt").items()}
    # the evaluations of the `steps` steps (the fix's count; its setup's evaluation is not counted)
    return (f, float(m[2]) / int(m[1]), int(m[1])) if evaluations else (f, float(m[2]) / int(m[1]))


def rms_error(f, ref):
    e = np.linalg.norm(f - ref, axis=1) / np.linalg.norm(ref, axis=1).mean()
    return float(np.sqrt(np.mean(e ** 2)))


def errors(a):
    src = Path(a.src).resolve()
    step0 = restart_point(src)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        methods = dict(ERROR_METHODS)
        rsets = [CONV, "electrostatics.tol=1e-9"] if a.reference == "converged" else methods[a.reference]
        ref, t_ref = dem_forces(work, src, step0, rsets, a.steps, "ref", NEW, alpha=a.alpha)
        print(f"reference ({'converged tol 1e-9' if a.reference == 'converged' else a.reference + ' every 1'}): "
              f"{len(ref)} snapshots of {len(ref[step0][0])} particles, "
              f"{t_ref * 1e3:.1f} ms CPU per evaluation", flush=True)
        if a.select:
            chosen = [(m, int(e), r) for m, e, r in (c.split(":") for c in a.select.split(","))]
        else:
            chosen = [(m, e, r) for m, _ in ERROR_METHODS for e in EVERIES for r in ("none", "charge")
                      if not (e == 1 and r == "charge")]
        for name, every, refresh in chosen:
            sets = methods[name]
            tag = f"{name}_e{every}_{refresh}"
            more = [f"electrostatics.every={every}", f"electrostatics.refresh={refresh}"]
            snaps, t, nev = dem_forces(work, src, step0, sets + more, a.steps, tag, NEW, evaluations=True,
                                       alpha=a.alpha)
            errs = []
            for s in sorted(ref):
                if s == step0:
                    continue
                ids, fr = ref[s]
                hid, fh = snaps[s]   # the force the fix applies at step s (held or fresh)
                # the particles present in both runs (an insertion may differ)
                common, ia, ib = np.intersect1d(ids, hid, return_indices=True)
                errs.append(rms_error(fh[ib, :3], fr[ia, :3]))
            rms = float(np.sqrt(np.mean(np.square(errs))))
            # the fix counts its setup's evaluation, its CPU time does not
            # (refresh incremental: steps per full evaluation; its CPU time includes the updates)
            steps_per_eval = a.steps / max(1, nev - 1) if refresh in ("charge", "incremental") else every
            t = t * nev / max(1, nev - 1)
            rows.append(dict(method=name, every=every, refresh=refresh, rms_error=rms,
                             steps_per_evaluation=steps_per_eval, cpu_ms_per_evaluation=t * 1e3,
                             cpu_ms_per_step=t * 1e3 / steps_per_eval))
            print(f"{name:9s} every {every:3d} refresh {refresh:6s}: RMS force error {rms:9.3e}, "
                  f"{steps_per_eval:5.2f} steps per evaluation, {t * 1e3:6.1f} ms CPU per evaluation, "
                  f"{t * 1e3 / steps_per_eval:6.2f} ms per step", flush=True)
        if a.ranks_check:
            sets = [CONV, "electrostatics.tol=1e-3"]
            one, _ = dem_forces(work, src, step0, sets, 0, "np1", NEW)
            two, _ = dem_forces(work, src, step0, sets, 0, "np2", NEW, nprocs=2)
            (i1, f1), (i2, f2) = one[step0], two[step0]
            assert np.array_equal(i1, i2)
            d = np.abs(f1[:, :3] - f2[:, :3]).max() / np.abs(f1[:, :3]).max()
            print(f"2 DEM ranks against 1, one evaluation of converged tol 1e-3 on the same state: largest "
                  f"force difference {d:.2e} of the largest force", flush=True)
    with open(out / ("errors.csv" if not a.select else "errors-selected.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("what", choices=["cost", "errors"])
    ap.add_argument("--from", dest="src", required=True, help="a duct run folder with restart.* and case/")
    ap.add_argument("--out", required=True)
    ap.add_argument("--tend", type=finite, default=1.95e-4, help="simulated time after the restart point, s")
    ap.add_argument("--only", default="", help="comma list of the default candidates to run")
    ap.add_argument("--candidate", action="append", default=[], help="NAME=old|new:RANKS:NAME=VALUE,...")
    ap.add_argument("--steps", type=integer, default=60, help="errors: DEM steps of the trajectory")
    ap.add_argument("--select", default="", help="errors: comma list of METHOD:EVERY:REFRESH (default: all of "
                    "paper, conv1e-3, conv1e-4, conv1e-2, conv3e-2 x every 1 2 5 10 20 40 x refresh none, charge)")
    ap.add_argument("--ranks-check", action="store_true", help="errors: also the forces of one evaluation on "
                    "2 DEM ranks against 1 (round-off)")
    ap.add_argument("--reference", default="converged", choices=["converged"] + [m for m, _ in ERROR_METHODS],
                    help="errors: the reference forces: method converged tol 1e-9 (default) or METHOD every step "
                    "(coulomb: the free-space runs' error of holding the forces)")
    ap.add_argument("--alpha", type=finite, default=300, help="errors: charging.alpha of the run at RUNDIR")
    ap.add_argument("--nice", type=integer, default=10)
    a = ap.parse_args()
    (cost if a.what == "cost" else errors)(a)


if __name__ == "__main__":
    main()
