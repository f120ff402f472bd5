#!/usr/bin/python3
"""The gas's numerics of the disperser's held study (`scene.py study --gas held`; the time step
`cfd_dt` and the PIMPLE outer correctors `cfd_outer`; docs/disperser-scene.md, "The gas's numerics
on the held study's mesh") against their error and their gas cost, side by side in one run: the
held study (its own gas solve, held at 2 ms, and the five cases) once per variant.

* Error: the largest difference of the five cases' charge fractions (total charge / N q_eq, in
  points) from the reference variant's (--reference, default the first).
* Gas cost: the gas solver's CPU (rank 0 of 2) up to the hold, from the variant's own solver log.
* A variant whose gas diverges (a FOAM FATAL ERROR before the hold: a negative temperature here)
  is a row with the time it reached and no error; any other failure stops the bench.

  /usr/bin/python3 bench/disperser_gas_numerics.py OUT [--variant NAME=SET,SET ...] [--reference NAME]
                   [--sets NAME] [--set NAME=VALUE] [--plot-only]

The default variants: cfd_dt 1e-6 s and 2e-6 s with 3 outer correctors (the held study's until
session 14: 2e-6 s), the same with 1 (PISO; the held study's since session 15: 1e-6 s), and 4e-6 s
with 3; the reference the first, and solved first.  Not run by `make bench`: one gas solve
(1-20 min of 2 cores) and one study (about 3 min) per variant.  Writes OUT/gas-numerics.csv and
OUT/gas-numerics.png and prints each variant's error and its gas CPU against the reference's.  A rerun in
the same OUT reuses every variant whose figures/table4_6.csv or diverged.json exists (OUT/NAME), if
its sets (OUT/NAME/variant.json) are the variant's; other sets are refused.
"""
import argparse
import csv
import json
import re
import sys
from pathlib import Path

from benchutil import ROOT, pyplot, save_figure, write_csv
from disperser_hold_time import CASES, SCATTER, fractions, gas_cpu
from tribocoupler.foamlog import last_time, solver_cpu

sys.path.insert(0, str(ROOT / "inputs" / "disperser"))
import scene as S  # noqa: E402

VARIANTS = {
    "dt-1e-6": ["cfd_dt=1e-6", "cfd_outer=3"],
    "dt-2e-6": ["cfd_dt=2e-6", "cfd_outer=3"],         # the held study's until session 14
    "piso-dt-1e-6": ["cfd_dt=1e-6", "cfd_outer=1"],    # the held study's since session 15 (--sets piso)
    "piso-dt-2e-6": ["cfd_dt=2e-6", "cfd_outer=1"],
    "dt-4e-6": ["cfd_dt=4e-6", "cfd_outer=3"],
}


def variant(text):
    """NAME=SET,SET (the --set items of a variant; NAME= alone: the defaults)."""
    name, eq, sets = text.partition("=")
    if not eq or not re.fullmatch(r"[A-Za-z0-9_+-][A-Za-z0-9_.+-]*", name):
        raise argparse.ArgumentTypeError(f"--variant {text!r}: expected NAME=SET,SET (NAME of letters, digits, "
                                         f"._+-, not starting with a dot)")
    items = [x for x in sets.split(",") if x]
    for x in items:
        if "=" not in x:
            raise argparse.ArgumentTypeError(f"--variant {text!r}: {x!r} is not NAME=VALUE")
    return name, items


def variant_table(given, default, who="disperser_gas_numerics"):
    """{name: sets} of the --variant items `given` (in order), or `default` without any; a name
    given twice is an error naming it (by the bench `who`)."""
    names = [n for n, _ in given or []]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise SystemExit(f"{who}: --variant {dup[0]} given twice")
    return dict(given) if given else dict(default)


def gas_scene(extra, name, who="disperser_gas_numerics"):
    """The held gas's (Scene, Params) of a variant (scene.held_sets: what held_gas solves); an error
    names the bench `who` and the variant."""
    try:
        return S.parse_sets(S.held_sets(extra) + ["gas_model=coupled"])
    except SystemExit as e:
        raise SystemExit(f"{who}: --variant {name}: {e}") from None


def run_variant(d, name, extra, log, who="disperser_gas_numerics"):
    """The held study in d with the variant's sets `extra`: {case: fraction %}, or None if its gas
    diverged (a FOAM FATAL ERROR before the hold: then d/diverged.json holds where, and a rerun
    reuses it).  d/variant.json records the sets: a rerun with other sets is refused (an error by the
    bench `who`)."""
    d.mkdir(parents=True, exist_ok=True)
    rec = d / "variant.json"
    if rec.exists() and json.loads(rec.read_text()) != extra:
        raise SystemExit(f"{who}: {d} was made with the sets {json.loads(rec.read_text())}, "
                         f"not --variant {name}'s {extra}: remove it or choose another OUT")
    rec.write_text(json.dumps(extra))
    if (d / "diverged.json").exists():
        return None
    if not (d / "figures" / "table4_6.csv").exists():
        try:
            S.study(d, extra, jobs=2, cases=CASES, log=log, gas="held")
        except SystemExit as e:
            log_ = d / "gas" / "cfd.log"
            text = log_.read_text(errors="replace") if log_.exists() else ""
            if "FOAM FATAL" in text and last_time(text) < S.HELD_HOLD and not (d / "held").exists():
                at = last_time(text)
                (d / "diverged.json").write_text(json.dumps({"time": at, "cpu": solver_cpu(text)}))
                log(f"{who}: {name}: the gas diverged at {at:g} s ({e})")
                return None
            raise
    return fractions(d)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out")
    ap.add_argument("--variant", type=variant, action="append", metavar="NAME=SET,SET",
                    help=f"a variant (repeatable; default: {', '.join(VARIANTS)})")
    ap.add_argument("--reference", help="the variant the others are compared with (default the first)")
    ap.add_argument("--sets", action="append", default=[], metavar="NAME")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--plot-only", action="store_true", help="redraw the figure from OUT/gas-numerics.csv")
    a = ap.parse_args(argv)
    out = Path(a.out).resolve()
    if a.plot_only and (a.variant or a.reference):
        raise SystemExit("disperser_gas_numerics: --plot-only redraws OUT/gas-numerics.csv: no --variant or "
                         "--reference")
    if not a.plot_only:
        variants = variant_table(a.variant, VARIANTS)
        ref_name = a.reference or next(iter(variants))
        if ref_name not in variants:
            raise SystemExit(f"disperser_gas_numerics: --reference {ref_name}: not a variant "
                             f"({', '.join(variants)})")
        extra = S.expand_sets(a.sets, a.set)
        scenes = {n: gas_scene([*extra, *v], n)[0] for n, v in variants.items()}   # all parse before any solve
        runs = {}
        for name in [ref_name] + [n for n in variants if n != ref_name]:       # the reference first
            runs[name] = run_variant(out / name, name, [*extra, *variants[name]], print)
            if name == ref_name and runs[name] is None:
                raise SystemExit(f"disperser_gas_numerics: the reference {ref_name}'s gas diverged")
        ref, rows = runs[ref_name], []
        for name in variants:
            s, f = scenes[name], runs[name]
            row = {"variant []": name, "cfd_dt [s]": s.cfd_dt, "cfd_outer []": s.cfd_outer}
            if f is None:
                div = json.loads((out / name / "diverged.json").read_text())
                row.update({"gas_cpu [s]": div["cpu"] if div["cpu"] is not None else 0.0,
                            "diverged_at [s]": div["time"]})
            else:
                row.update({"gas_cpu [s]": gas_cpu(out / name / "gas" / "cfd.log", S.HELD_HOLD,
                                                      "disperser_gas_numerics"),
                            "diverged_at [s]": ""})
            row.update({f"{c} [%]": (f[c] if f else "") for c in CASES})
            row["error [points]"] = max(abs(f[c] - ref[c]) for c in CASES) if f else ""
            row["reference []"] = ref_name
            rows.append(row)
        write_csv(out / "gas-numerics.csv", rows)
    with open(out / "gas-numerics.csv") as fh:
        rows = list(csv.DictReader(fh))
    ref = next(r for r in rows if r["variant []"] == rows[0]["reference []"])
    cpu_ref = float(ref["gas_cpu [s]"])
    print(f"{'variant':>14} {'cfd_dt [s]':>10} {'outer':>5} {'gas CPU [s]':>12} {'of the ref':>10} "
          f"{'error [points]':>15}")
    for r in rows:
        err = f"{float(r['error [points]']):15.2f}" if r["error [points]"] else \
            f"{'diverged at ' + format(1e3 * float(r['diverged_at [s]']), 'g') + ' ms':>15}"
        print(f"{r['variant []']:>14} {float(r['cfd_dt [s]']):10.3g} {r['cfd_outer []']:>5} "
              f"{float(r['gas_cpu [s]']):12.0f} {float(r['gas_cpu [s]']) / cpu_ref:10.3f} {err}")
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.4, 3.8))
    for outer, mk in (("3", "o"), ("1", "s")):
        sel = [r for r in rows if r["cfd_outer []"] == outer and r["error [points]"]
               and r["variant []"] != ref["variant []"]]
        if sel:
            ax.plot([float(r["gas_cpu [s]"]) for r in sel], [float(r["error [points]"]) for r in sel], mk,
                    label="1 outer corrector (PISO)" if outer == "1" else f"{outer} outer correctors")
        for r in sel:
            ax.annotate(f"dt {float(r['cfd_dt [s]']):g}", (float(r["gas_cpu [s]"]), float(r["error [points]"])),
                        textcoords="offset points", xytext=(4, 4), fontsize=8)
    ymax = max([SCATTER] + [float(r["error [points]"]) for r in rows if r["error [points]"]]) * 1.25
    # a diverged variant: a cross near the top (one row each), at the CPU it spent before it failed
    for k, r in enumerate(r for r in rows if r["diverged_at [s]"]):
        y = (0.93 - 0.08 * k) * ymax
        ax.plot(float(r["gas_cpu [s]"]), y, "x", color="C3", ms=8)
        ax.annotate(f"dt {float(r['cfd_dt [s]']):g}, outer {r['cfd_outer []']}: diverged at "
                    f"{1e3 * float(r['diverged_at [s]']):.2g} ms", (float(r["gas_cpu [s]"]), y),
                    textcoords="offset points", xytext=(7, -3), fontsize=7, color="C3")
    ax.axvline(cpu_ref, color="0.5", ls=":", label=f"the reference ({ref['variant []']}): {cpu_ref:.0f} s")
    ax.axhline(SCATTER, color="0.5", ls="--", label=f"scatter of one 343-particle sample ({SCATTER:g})")
    ax.set_xlim(left=0)
    ax.set_ylim(0, ymax)
    save_figure(fig, ax, out / "gas-numerics.png", "gas CPU to the hold, rank 0 of 2 [s]",
                "largest error of 5 cases [points]", "held gas: the gas's numerics, error against gas CPU")
    return 0


if __name__ == "__main__":
    sys.exit(main())
