#!/usr/bin/env python3
"""fix electro/plates: two builds side by side (before / after a change), alternating, best of
3 repeats, on the 5000 particles of bench/electro_accuracy.py: ms per evaluation (wall and CPU
time of the fix's own timer) of the paper method (N_im 2) and of the converged method's settings,
and their ratios to the paper method of the same build. A setting the before build does not know
(a new keyword) is run by the after build only.

  bench/electro_plates_ab.py BEFORE_DRIVER [AFTER_DRIVER (default: this tree's build)]
  bench/electro_plates_ab.py --instructions [DRIVER]   -> instructions per step of each setting
      under valgrind (the fix's post_force over 4 steps: sources, list checks, pairs; they do not
      depend on the machine's load) and their ratios to the paper method
"""
import re
import sys
import tempfile
from pathlib import Path

import electro_accuracy as ea
import electro_run

ROOT = Path(__file__).resolve().parent.parent
INSTR = sys.argv[1:2] == ["--instructions"]
args = sys.argv[2:] if INSTR else sys.argv[1:]
if INSTR:
    drivers = {"this": Path(args[0]) if args else ROOT / "build" / "bin" / "liggghts-tribo"}
else:
    drivers = {"before": Path(args[0]),
               "after": Path(args[1]) if len(args) > 1 else ROOT / "build" / "bin" / "liggghts-tribo"}
x, q = ea.configuration(5000)
base = ea.head(x, q)
plates = f"fix el all electro/plates axis y lo 0 hi {ea.L}"
cases = {"paper N_im=2": "method paper nim 2",
         "converged 1e-6": "method converged tol 1e-6",
         "converged 1e-3": "method converged tol 1e-3",
         "converged 1e-6 rms 1e-6": "method converged tol 1e-6 cutoff rms 1e-6",
         "converged 1e-6 rms 1e-6 modes rms": "method converged tol 1e-6 cutoff rms 1e-6 modes rms",
         "converged 1e-3 rms 2.5e-3": "method converged tol 1e-3 cutoff rms 2.5e-3",
         "converged 2.5e-3 rms 2.5e-3": "method converged tol 2.5e-3 cutoff rms 2.5e-3",
         "converged 1e-3 farfield mesh": "method converged tol 1e-3 farfield mesh",
         "converged 1e-3 farfield mesh meshtol 3e-3": "method converged tol 1e-3 farfield mesh meshtol 3e-3",
         "converged 1e-3 farfield mesh meshtol 1e-2": "method converged tol 1e-3 farfield mesh meshtol 1e-2"}
best, cpu, unknown = {}, {}, set()
if INSTR:
    steps, ir = 4, {}
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for cn, a in cases.items():
            (work / "in.ir").write_text(base + f"{plates} {a}\nfix integr all nve/sphere\nrun {steps}\n")
            ir[cn] = electro_run.callgrind([str(drivers["this"]), "-in", "in.ir", "-log", "none", "-echo", "none"],
                                           work, ["LAMMPS_NS::FixElectroBase::post_force*"]) / steps
            print(f"{cn}: {ir[cn]:.4g} instructions per step, / paper N_im=2 = "
                  f"{ir[cn] / ir['paper N_im=2']:.3f}", flush=True)
    sys.exit(0)
with tempfile.TemporaryDirectory() as tmp:
    work = Path(tmp)
    for rep in range(3):
        for dn, d in drivers.items():
            electro_run.DRIVER = d
            for cn, args in cases.items():
                if (dn, cn) in unknown:
                    continue
                try:
                    out, t = electro_run.run_fix(work, base, f"{plates} {args}", 20, "ab")
                except RuntimeError:
                    unknown.add((dn, cn))     # a keyword this build does not have
                    continue
                m = re.search(r"electro/\w+: \S+ s in (\d+) evaluations.*?CPU time (\S+) s", out)
                c = float(m.group(2)) / int(m.group(1)) if m else float("nan")   # old builds: no CPU time
                best[(dn, cn)] = min(best.get((dn, cn), 1e9), t)
                cpu[(dn, cn)] = c if (dn, cn) not in cpu else min(cpu[(dn, cn)], c)
                print(rep, dn, cn, f"{t * 1e3:.1f} ms (CPU {c * 1e3:.1f} ms)", flush=True)
for dn in drivers:
    p, pc = best[(dn, "paper N_im=2")], cpu[(dn, "paper N_im=2")]
    print(dn, " ".join(f"{cn}: {best[(dn, cn)] * 1e3:.1f} ms (CPU {cpu[(dn, cn)] * 1e3:.1f})"
                       for cn in cases if (dn, cn) in best))
    print(dn, "| / paper N_im=2, wall (CPU): " + ", ".join(
        f"{cn} {best[(dn, cn)] / p:.3f} ({cpu[(dn, cn)] / pc:.3f})" for cn in cases if (dn, cn) in best and cn != "paper N_im=2"))
