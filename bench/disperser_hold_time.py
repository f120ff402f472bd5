#!/usr/bin/python3
"""The hold time of the disperser's held gas (`scene.py study --gas held --hold H`;
docs/disperser-scene.md, "The hold time, an accuracy knob") against its error and its gas cost,
side by side in one run.  The pulse's gas alone is solved once, to the longest hold (scene.held_gas:
the all-holes mesh, two gas ranks, stored every 4e-5 s).  The same store is held from each shorter
hold too (freeze_store), and the reduced study's five cases are replayed on each held gas.

* Error: the largest difference of the five cases' charge fractions (total charge / N q_eq, in
  points) from the reference's.  The reference is the five cases replayed on a real store of the
  whole pulse (--reference CASE: the reconstructed case of a `scene.py gas-store` run of the same
  sets, its gas mesh beside it; made in about 70 min of 2 cores at the defaults), or without one on the longest hold.
* Gas cost: the gas solver's CPU up to each hold (rank 0's ExecutionTime at that time in the one
  solve's log; the reference's at its end).

  /usr/bin/python3 bench/disperser_hold_time.py OUT [--holds 4.8e-4 1e-3 2e-3] [--reference CASE]
                   [--sets NAME] [--set NAME=VALUE] [--plot-only]

Every hold is a whole number of the store's interval (scene.HELD_WRITE, 4e-5 s) and not after the
pulse's end, checked before the gas solve.  Not run by `make bench`: one gas solve (about 6 min of
2 cores at the defaults for 2 ms; 25 min before session 15's PISO gas) and one study per hold (about
3 min each since session 16's replay step).  Writes
OUT/hold-time.csv and OUT/hold-time.png and prints each hold's error and its gas CPU against the
reference's.  A rerun in the same OUT reuses the gas (if held.json matches), every OUT/hold-H/held
and every study whose figures/table4_6.csv exists: change the cases' sets in another OUT.
"""
import argparse
import csv
import re
import sys
from pathlib import Path

from benchutil import ROOT, pyplot, save_figure, write_csv
from tribocoupler.argtypes import finite
from tribocoupler.foamlog import solver_cpu

sys.path.insert(0, str(ROOT / "inputs" / "disperser"))
import freeze_store  # noqa: E402
import scene as S  # noqa: E402

CASES = S.DEFAULT_CASES
# points of N q_eq: the standard error of the charge of one 343-particle sample (the page's paragraph on
# particle-particle charging: two lattice seeds)
SCATTER = 1.6


def fractions(study):
    """{case: charge / N q_eq, %} of a study's figures/table4_6.csv."""
    with open(Path(study) / "figures" / "table4_6.csv") as fh:
        return {r["run []"]: 100 * float(r["fraction_of_n_q_eq [1]"]) for r in csv.DictReader(fh)}


def gas_cpu(log, t, who="disperser_hold_time"):
    """The gas solver's CPU (s) at the first step that reaches time t in its log (t None: its last);
    an error names the bench `who` and the log."""
    try:
        return solver_cpu(Path(log).read_text(errors="replace"), t)
    except ValueError as e:
        raise SystemExit(f"{who}: {log}: {e}") from None


def study(d, extra, log):
    """The five cases in d (skipped if d/figures holds their table: a rerun resumes)."""
    if not (d / "figures" / "table4_6.csv").exists():
        S.study(d, extra, jobs=2, cases=CASES, log=log)
    return fractions(d)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out")
    ap.add_argument("--holds", type=finite, nargs="+", default=[4.8e-4, 1e-3, S.HELD_HOLD])
    ap.add_argument("--reference", help="the reconstructed case of a real store of the whole pulse")
    ap.add_argument("--sets", action="append", default=[], metavar="NAME")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--plot-only", action="store_true", help="redraw the figure from OUT/hold-time.csv")
    a = ap.parse_args(argv)
    out = Path(a.out).resolve()
    if not a.plot_only:
        holds = sorted(set(a.holds))
        extra = S.expand_sets(a.sets, a.set)
        s = S.parse_sets(S.held_sets(extra) + ["gas_model=coupled"])[0]
        pulse = s.pulse_time
        for h in holds:      # before the gas solve: each hold a stored time of the one store
            S.hold_steps(h, s, "disperser_hold_time", "--holds")
        log = print
        longest = S.held_gas(out, extra, holds[-1], log)
        rows = []
        runs = {}
        for h in holds:
            d = out / f"hold-{h:g}"
            store = longest if h == holds[-1] else d / "held"
            if h != holds[-1] and not store.exists():
                try:
                    freeze_store.freeze(out / "gas" / "case", store, h, pulse)
                except ValueError as e:
                    raise SystemExit(f"disperser_hold_time: --holds {h:g}: {e}") from None
            runs[h] = study(d, S.replay_sets(d, extra, store, out / "gas" / "gasmesh"), log)
            rows.append({"hold [s]": h, "gas_cpu [s]": gas_cpu(out / "gas" / "cfd.log", h)})
        if a.reference:
            ref_case = Path(a.reference).resolve()
            d = out / "reference"
            ref = study(d, S.replay_sets(d, extra, ref_case, ref_case.parent / "gasmesh"), log)
            rows.append({"hold [s]": pulse, "gas_cpu [s]": gas_cpu(ref_case.parent / "cfd.log", None)})
            runs[pulse] = ref
        else:
            ref = runs[holds[-1]]
        for r in rows:
            f = runs[r["hold [s]"]]
            r.update({f"{c} [%]": f[c] for c in CASES})
            r["error [points]"] = max(abs(f[c] - ref[c]) for c in CASES)
            r["reference []"] = "real store" if a.reference else f"hold {holds[-1]:g} s"
        write_csv(out / "hold-time.csv", rows)
    with open(out / "hold-time.csv") as fh:
        rows = list(csv.DictReader(fh))
    cpu_ref = float(rows[-1]["gas_cpu [s]"])
    print(f"{'hold [ms]':>10} {'gas CPU [s]':>12} {'of the ref':>10} {'error [points]':>15}")
    for r in rows:
        print(f"{1e3 * float(r['hold [s]']):10.3g} {float(r['gas_cpu [s]']):12.0f} "
              f"{float(r['gas_cpu [s]']) / cpu_ref:10.3f} {float(r['error [points]']):15.2f}")
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5, 3.6))
    pts = [(float(r["gas_cpu [s]"]), float(r["error [points]"]), float(r["hold [s]"])) for r in rows]
    shown = [p for p in pts if p[1] > 0]
    if not shown:
        print("disperser_hold_time: no hold differs from the reference: no figure")
        return 0
    ax.loglog([p[0] for p in shown], [p[1] for p in shown], "o-", label=f"against the {rows[0]['reference []']}")
    for x, y, h in shown:
        ax.annotate(f"{1e3 * h:g} ms", (x, y), textcoords="offset points", xytext=(4, 4), fontsize=8)
    ax.axvline(cpu_ref, color="0.5", ls=":", label=f"the reference's gas: {cpu_ref:.0f} s")
    ax.axhline(SCATTER, color="0.5", ls="--", label=f"scatter of one 343-particle sample ({SCATTER:g})")
    from matplotlib.ticker import FormatStrFormatter, NullFormatter
    ax.set_yticks([y for y in (0.1, 0.2, 0.5, 1, 2, 5, 10) if min(p[1] for p in shown) / 2 < y < 2 * max(p[1] for p in shown)])
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_formatter(FormatStrFormatter("%g"))
        axis.set_minor_formatter(NullFormatter())
    save_figure(fig, ax, out / "hold-time.png", "gas CPU to the hold, rank 0 of 2 [s]",
                "largest error of 5 cases [points]",
                "held gas: charge / N q_eq error against gas CPU")
    return 0


if __name__ == "__main__":
    sys.exit(main())
