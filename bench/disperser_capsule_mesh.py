#!/usr/bin/python3
"""The capsule's cells of the disperser's held study (`geom.capsule_level`: the refinement of the
whole capsule on the all-holes mesh; docs/disperser-scene.md, "Accuracy knobs") against their
effect on the charge and their gas cost, side by side in one run: the held study (its own mesh and
gas solve, held at 2 ms, and the five cases) once per mesh.

* The charge: the five cases' fractions of N q_eq and the mean of the four 109 um cases; the error
  is the largest difference of the five from the finest mesh's, in points.
* The extrapolation: with three meshes of ratio 2 the mean's observed order p = log2((f1 - f2) /
  (f2 - f3)) and its Richardson limit f3 + (f3 - f2) / (2^p - 1), when the differences shrink
  monotonically; otherwise none (said so).
* Gas cost: the gas solver's CPU (rank 0 of 2) up to the hold, from each mesh's own solver log.

  /usr/bin/python3 bench/disperser_capsule_mesh.py OUT [--variant NAME=SET,SET ...] [--sets NAME]
                   [--set NAME=VALUE] [--plot-only]

The default meshes: the capsule's cells at 0.55, 0.275 (the held study's) and 0.1375 mm, the
finest with gas steps of 0.5 us (PISO's Courant number as the others' at 1 us); the finest is the
reference, and solved first.  Not run by `make bench`: the finest mesh's gas alone is about 95 min
of 2 cores.  Writes OUT/capsule-mesh.csv and OUT/capsule-mesh.png.  A rerun in the same OUT reuses
every mesh whose figures/table4_6.csv exists (OUT/NAME, its sets in OUT/NAME/variant.json; other
sets are refused), as disperser_gas_numerics.py does.
"""
import argparse
import csv
import json
import math
import sys
from pathlib import Path

from benchutil import ROOT, pyplot, save_figure, write_csv
from disperser_gas_numerics import gas_scene, run_variant, variant, variant_table
from disperser_hold_time import CASES, SCATTER, gas_cpu

sys.path.insert(0, str(ROOT / "inputs" / "disperser"))
import scene as S  # noqa: E402

VARIANTS = {
    "capsule-0.55": ["geom.capsule_level=1"],
    "capsule-0.275": ["geom.capsule_level=2"],                     # the held study's (--sets fine-capsule)
    "capsule-0.1375": ["geom.capsule_level=3", "cfd_dt=5e-7"],
}
MEAN_OF = [c for c in CASES if c.endswith("-109") or c.endswith("-109-pp-off")]
PAPER = 79.0        # %, glass 109 um (Fig. 8)
WHO = "disperser_capsule_mesh"


def richardson(f):
    """(order p, limit) of three values on meshes halved in turn, or (None, None) unless the
    differences shrink monotonically."""
    d1, d2 = f[1] - f[0], f[2] - f[1]
    if d1 == 0 or d2 == 0 or (d1 > 0) != (d2 > 0) or abs(d2) >= abs(d1):
        return None, None
    p = math.log2(d1 / d2)
    return p, f[2] + d2 / (2 ** p - 1)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out")
    ap.add_argument("--variant", type=variant, action="append", metavar="NAME=SET,SET",
                    help=f"a mesh, coarsest first (repeatable; default: {', '.join(VARIANTS)})")
    ap.add_argument("--sets", action="append", default=[], metavar="NAME")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--plot-only", action="store_true", help="redraw the figure from OUT/capsule-mesh.csv")
    a = ap.parse_args(argv)
    out = Path(a.out).resolve()
    if a.plot_only and a.variant:
        raise SystemExit(f"{WHO}: --plot-only redraws OUT/capsule-mesh.csv: no --variant")
    if not a.plot_only:
        variants = variant_table(a.variant, VARIANTS, WHO)
        extra = S.expand_sets(a.sets, a.set)
        held = {n: gas_scene([*extra, *v], n, WHO) for n, v in variants.items()}    # all parse before any solve
        names = list(variants)
        runs = {}
        for name in [names[-1]] + names[:-1]:          # the finest (the reference) first
            runs[name] = run_variant(out / name, name, [*extra, *variants[name]], print, WHO)
            if runs[name] is None:
                raise SystemExit(f"{WHO}: {name}'s gas diverged (a shorter cfd_dt?)")
        ref = runs[names[-1]]
        rows = []
        for name in names:
            f, (s, p) = runs[name], held[name]
            mesh = json.loads((out / name / "gas" / "gasmesh" / "mesh.json").read_text())
            row = {"variant []": name, "capsule_cell [mm]": p.cell / 2 ** p.capsule_level,
                   "cells []": mesh["cells"], "cfd_dt [s]": s.cfd_dt,
                   "cfd_outer []": s.cfd_outer,
                   "gas_cpu [s]": gas_cpu(out / name / "gas" / "cfd.log", S.HELD_HOLD, WHO)}
            row.update({f"{c} [%]": f[c] for c in CASES})
            row["mean_109 [%]"] = sum(f[c] for c in MEAN_OF) / len(MEAN_OF)
            row["error [points]"] = max(abs(f[c] - ref[c]) for c in CASES)
            row["reference []"] = names[-1]
            rows.append(row)
        write_csv(out / "capsule-mesh.csv", rows)
    with open(out / "capsule-mesh.csv") as fh:
        rows = list(csv.DictReader(fh))
    h = [float(r["capsule_cell [mm]"]) for r in rows]
    mean = [float(r["mean_109 [%]"]) for r in rows]
    cpu = [float(r["gas_cpu [s]"]) for r in rows]
    print(f"{'mesh':>15} {'capsule cell':>12} {'cells':>8} {'gas CPU [s]':>11} {'glass 109 [%]':>13} "
          f"{'mean 109 [%]':>12} {'error [points]':>14}")
    for r in rows:
        print(f"{r['variant []']:>15} {float(r['capsule_cell [mm]']):12.4g} {r['cells []']:>8} "
              f"{float(r['gas_cpu [s]']):11.0f} {float(r['glass-109 [%]']):13.1f} {float(r['mean_109 [%]']):12.1f} "
              f"{float(r['error [points]']):14.2f}")
    for k in range(1, len(rows)):
        print(f"{rows[k]['variant []']} / {rows[k - 1]['variant []']}: gas CPU x{cpu[k] / cpu[k - 1]:.2f}, "
              f"mean 109 um {mean[k] - mean[k - 1]:+.1f} points")
    p, lim = richardson(mean[-3:]) if len(rows) >= 3 else (None, None)
    print(f"the mean of the 109 um cases: observed order {p:.2f}, Richardson limit {lim:.1f} %" if p is not None
          else "the mean of the 109 um cases: no Richardson limit (the differences do not shrink monotonically)")
    plt = pyplot()
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(9.6, 3.8))
    for c, mk in zip(CASES, "osv^D"):
        ax.plot(h, [float(r[f"{c} [%]"]) for r in rows], mk + "-", ms=4, lw=0.8, label=c)
    ax.plot(h, mean, "k*-", ms=8, lw=1.2, label="mean of the 109 um cases")
    if p is not None:
        ax.plot([0], [lim], "k*", mfc="none", ms=10, label=f"its Richardson limit (order {p:.2f})")
    ax.axhline(PAPER, color="C3", ls="--", label=f"paper, glass 109 um ({PAPER:g} %)")
    ax.set_xlim(left=0)
    ax.set_xlabel("capsule cell size [mm]")
    ax.set_ylabel("charge / N q_eq at 20 ms [%]")
    ax.set_title("held study: charge against the capsule's cells", fontsize=9)
    ax.legend(fontsize=7)
    sel = rows[:-1]
    bx.plot([float(r["gas_cpu [s]"]) for r in sel], [float(r["error [points]"]) for r in sel], "o")
    for r in sel:
        bx.annotate(f"{float(r['capsule_cell [mm]']):g} mm", (float(r["gas_cpu [s]"]), float(r["error [points]"])),
                    textcoords="offset points", xytext=(4, 4), fontsize=8)
    bx.axvline(cpu[-1], color="0.5", ls=":", label=f"the reference ({rows[-1]['variant []']}): {cpu[-1]:.0f} s")
    bx.axhline(SCATTER, color="0.5", ls="--", label=f"scatter of one 343-particle sample ({SCATTER:g})")
    bx.set_xlim(left=0)
    bx.set_ylim(bottom=0)
    save_figure(fig, bx, out / "capsule-mesh.png", "gas CPU to the hold, rank 0 of 2 [s]",
                "largest error of 5 cases [points]", "error against gas CPU")
    return 0


if __name__ == "__main__":
    sys.exit(main())
