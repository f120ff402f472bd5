#!/usr/bin/env python3
"""fix electro/plates: two builds side by side (before / after a kernel change), alternating,
best of 3 repeats, on the 5000 particles of bench/electro_accuracy.py: ms per evaluation of the
paper method (N_im 2) and the converged method (tol 1e-6, 1e-3), and their ratios.

  bench/electro_plates_ab.py BEFORE_DRIVER [AFTER_DRIVER (default: this tree's build)]
"""
import sys
import tempfile
from pathlib import Path

import electro_accuracy as ea
import electro_run

ROOT = Path(__file__).resolve().parent.parent
drivers = {"before": Path(sys.argv[1]),
           "after": Path(sys.argv[2]) if len(sys.argv) > 2 else ROOT / "build" / "bin" / "liggghts-tribo"}
x, q = ea.configuration(5000)
base = ea.head(x, q)
plates = f"fix el all electro/plates axis y lo 0 hi {ea.L}"
cases = {"paper N_im=2": "method paper nim 2", "converged 1e-6": "method converged tol 1e-6", "converged 1e-3": "method converged tol 1e-3"}
best = {}
with tempfile.TemporaryDirectory() as tmp:
    work = Path(tmp)
    for rep in range(3):
        for dn, d in drivers.items():
            electro_run.DRIVER = d
            for cn, args in cases.items():
                _, t = electro_run.run_fix(work, base, f"{plates} {args}", 20, "ab")
                best[(dn, cn)] = min(best.get((dn, cn), 1e9), t)
                print(rep, dn, cn, f"{t*1e3:.1f} ms", flush=True)
for dn in drivers:
    p = best[(dn, "paper N_im=2")]
    print(dn, " ".join(f"{cn}: {best[(dn, cn)]*1e3:.1f} ms" for cn in cases),
          f"| converged 1e-6 / paper = {best[(dn, 'converged 1e-6')] / p:.3f}, converged 1e-3 / paper = {best[(dn, 'converged 1e-3')] / p:.3f}")
