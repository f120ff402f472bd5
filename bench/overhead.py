#!/usr/bin/env python3
"""What an effect costs: the same granular flow (inputs/box-flow, >= 10,000
spheres with wall and pair contacts) run side by side with and without it,
alternating, best of R repeats.  Prints the ratio of loop times (wall clock, LIGGGHTS'
"Loop time") as the last line, and before it the ratio of the processes' CPU times (user +
system, the whole run), which a machine shared with other jobs disturbs less.

  bench/overhead.py condenser   # fix tribo/condenser against no charging
  bench/overhead.py area        # fix tribo/area against no charging
  bench/overhead.py log         # tribo/condenser with the event log against without
options: --n 22 (spheres per box edge) --steps 4000 --repeats 3 --skin 0.5
         --driver PATH (another liggghts-tribo build, e.g. to compare before/after)
         --instructions (count instructions under valgrind instead: the loop's instructions,
           a run of STEPS minus a run of 0 steps, with/without - deterministic, for a machine
           shared with other jobs where times vary by 2x; cache misses are not counted)
"""
import argparse
import re
import subprocess
import tempfile
from pathlib import Path

import benchutil  # noqa: E402  (paths, driver, CSV, figures of the benches)
from tribocoupler.argtypes import finite, integer  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
DRIVER = benchutil.DRIVER
BOX = ROOT / "inputs" / "box-flow" / "in.box"

CASES = {  # name: (variables without the effect, variables with it)
    "condenser": ({"tribo": 0}, {"tribo": 1, "model": "condenser"}),
    "area": ({"tribo": 0}, {"tribo": 1, "model": "area"}),
    "log": ({"tribo": 1, "model": "condenser"},
            {"tribo": 1, "model": "condenser", "log": "events.h5"}),
}


def run(work, n, steps, skin, extra, driver=DRIVER):
    var = {"n": n, "box": n * 1.25 * 100e-6, "steps": steps, "every": 1000, "speed": 2.0,
           "dump": 0, "skin": skin, **extra}
    cmd = benchutil.driver_cmd(str(BOX), driver)
    for k, v in var.items():
        cmd += ["-var", k, str(v)]
    c0 = benchutil.children_cpu()
    out = subprocess.run(cmd, cwd=work, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                         text=True, errors="replace", timeout=1800).stdout
    cpu = benchutil.children_cpu() - c0
    loop = float(re.search(r"^Loop time of (\S+)", out, re.M).group(1))
    fix = re.search(r"tribo/\w+: (\S+) s in \d+ steps", out)
    rows = [l.split() for l in out.splitlines() if re.match(r"^\s+\d+\s+\d+\s+\S+\s+\S+\s+\S+", l)]
    return loop, float(fix.group(1)) if fix else 0.0, rows[-1], cpu


def instructions(work, n, steps, skin, extra, driver):
    """Instructions of the whole run (valgrind cachegrind without cache simulation)."""
    var = {"n": n, "box": n * 1.25 * 100e-6, "steps": steps, "every": 1000, "speed": 2.0,
           "dump": 0, "skin": skin, **extra}
    cmd = ["valgrind", "--tool=cachegrind", "--cache-sim=no", "--cachegrind-out-file=/dev/null",
           *benchutil.driver_cmd(BOX, driver)]
    for k, v in var.items():
        cmd += ["-var", k, str(v)]
    p = subprocess.run(cmd, cwd=work, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                       text=True, errors="replace", timeout=7200)
    m = re.search(r"I\s+refs:\s+([\d,]+)", p.stdout)
    if p.returncode != 0 or not m:
        raise SystemExit(f"valgrind run failed ({' '.join(cmd)}):\n{p.stdout[-2000:]}")
    return int(m.group(1).replace(",", ""))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("what", choices=sorted(CASES))
    ap.add_argument("--n", type=integer, default=22)
    ap.add_argument("--steps", type=integer, default=4000)
    ap.add_argument("--repeats", type=integer, default=3)
    ap.add_argument("--skin", type=finite, default=0.5)
    ap.add_argument("--driver", default=str(DRIVER))
    ap.add_argument("--instructions", action="store_true")
    a = ap.parse_args()
    off, on = CASES[a.what]
    if a.instructions:
        with tempfile.TemporaryDirectory() as work:
            loop = {}
            for name, extra in (("without", off), ("with", on)):
                full = instructions(work, a.n, a.steps, a.skin, extra, a.driver)
                start = instructions(work, a.n, 0, a.skin, extra, a.driver)
                loop[name] = full - start
                print(f"{name}: {full:,} instructions, {start:,} of them before the loop, "
                      f"loop {loop[name]:,}", flush=True)
        print(f"{a.n ** 3} spheres, {a.steps} steps")
        print(f"{a.what} overhead (loop instructions): with/without = "
              f"{loop['with'] / loop['without']:.4f}")
        return
    t_off, t_on, t_fix, c_off, c_on = [], [], [], [], []
    with tempfile.TemporaryDirectory() as work:
        for r in range(a.repeats):
            l0, _, _, u0 = run(work, a.n, a.steps, a.skin, off, a.driver)
            l1, f1, last, u1 = run(work, a.n, a.steps, a.skin, on, a.driver)
            t_off.append(l0), t_on.append(l1), t_fix.append(f1), c_off.append(u0), c_on.append(u1)
            print(f"repeat {r + 1}: without {l0:.4f} s, with {l1:.4f} s (inside the fix {f1:.4f} s); "
                  f"CPU time without {u0:.3f} s, with {u1:.3f} s", flush=True)
    print(f"{a.n ** 3} spheres, {a.steps} steps; final thermo row: {' '.join(last)}")
    if a.what != "log":
        print(f"time inside the fix / loop time without it: {min(t_fix) / min(t_off):.4f}")
    print(f"{a.what} CPU time: with/without = {min(c_on) / min(c_off):.4f}")
    print(f"{a.what} overhead: with/without = {min(t_on) / min(t_off):.4f}")


if __name__ == "__main__":
    main()
