#!/usr/bin/python3
"""The store interval of a replay (cfd.replay, docs/replay.md) against its error and cost, side by
side in one run: the nozzle pulse (cfd-coupler/cases/rho-nozzle, 1 -> 1.5 bar in 0.1 ms) with four
free 53 um spheres, 0.5 ms (the rise and the first 0.4 ms of the jet), coupling every 10 us.
Reference: the live one-way run (the gas solved beside the particles; equal to the replay of a
store at every exchange, tests/test_coupling_replay.py).  For store intervals of 1, 2, 5, 10, 25
exchanges (subsampled from one gas-only run stored at every exchange): the largest velocity error
of a sphere over all exchanges relative to the largest speed, and the CPU time of the gas side
(the solver's ExecutionTime) against the live run's.

  /usr/bin/python3 bench/replay_accuracy.py [--out docs] [--end 5e-4] [--plot-only]
"""
import argparse
import csv
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from benchutil import pyplot, save_figure, write_csv
from tribocoupler.argtypes import finite  # noqa: E402
from tribocoupler.foamlog import solver_cpu  # noqa: E402
from test_coupling_replay import NOZZLE, _subsampled, _template, nozzle_scene, snapshots  # noqa: E402
from coupling_util import PY, RUNNER  # noqa: E402

INTERVAL = 1e-5


def run(scene, d, *extra):
    r = subprocess.run([PY, str(RUNNER), str(scene), "--dir", str(d), "--quiet", "--force", *extra],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=1800)
    if r.returncode != 0:
        raise SystemExit(r.stdout[-3000:])


def cpu(d):
    """The gas solver's CPU time (its last ExecutionTime line), s."""
    return solver_cpu((d / "cfd.log").read_text())


def error(ref, got):
    """Largest |v - v_ref| over the exchanges and the spheres present in both, / largest |v_ref|."""
    e, vmax = 0.0, 0.0
    for step, a in ref.items():
        b = got[step]
        ids = np.intersect1d(a[:, 0], b[:, 0])
        va = a[np.isin(a[:, 0], ids)][:, 4:7]
        vb = b[np.isin(b[:, 0], ids)][:, 4:7]
        e = max(e, float(np.max(np.linalg.norm(va - vb, axis=1))))
        vmax = max(vmax, float(np.max(np.linalg.norm(va, axis=1))))
    return e / vmax, vmax


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent.parent / "docs"))
    ap.add_argument("--end", type=finite, default=5e-4)
    ap.add_argument("--plot-only", action="store_true", help="redraw the figure from the csv")
    a = ap.parse_args()
    out = Path(a.out)
    if a.plot_only:
        return plot(out)
    with tempfile.TemporaryDirectory(prefix="replay-acc-") as tmp:
        tmp = Path(tmp)
        tmpl = _template(tmp / "template", NOZZLE)
        run(nozzle_scene(tmp / "gas", tmpl, a.end), tmp / "gas" / "run", "--gas-only")
        run(nozzle_scene(tmp / "live", tmpl, a.end), tmp / "live" / "run")
        ref = snapshots(tmp / "live" / "run" / "dump.p")
        live_cpu = cpu(tmp / "live" / "run")
        store = tmp / "gas" / "run" / "case"
        size = sum(f.stat().st_size for f in (store / "0.0001").rglob("*") if f.is_file())
        rows = []
        for m in (1, 2, 5, 10, 25):
            sub = _subsampled(store, tmp / f"store-{m}", m, INTERVAL) if m > 1 else store
            d = tmp / f"replay-{m}"
            run(nozzle_scene(d, tmpl, a.end, replay=sub), d / "run")
            err, vmax = error(ref, snapshots(d / "run" / "dump.p"))
            c = cpu(d / "run")
            rows.append(dict(store_interval_s=m * INTERVAL, exchanges_per_store=m, max_velocity_error=err,
                             cfd_cpu_s=c, live_cfd_cpu_s=live_cpu, cpu_ratio=c / live_cpu,
                             stored_times=round(a.end / (m * INTERVAL)) + 1, bytes_per_stored_time=size))
            print(f"store every {m:2d} exchanges ({m * INTERVAL * 1e6:5.0f} us): velocity error {err:.3e} "
                  f"of {vmax:.1f} m/s; gas CPU {c:.2f} s vs live {live_cpu:.2f} s ({c / live_cpu:.3f})", flush=True)
    print(f"wrote {write_csv(out / 'replay-accuracy.csv', rows)}")
    plot(out)


def plot(out):
    """docs/replay-accuracy.png from docs/replay-accuracy.csv."""
    with open(out / "replay-accuracy.csv") as f:
        rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5, 3.6))
    rows = [r for r in rows if r["exchanges_per_store"] > 1]      # every exchange stored: exact (0)
    ds = np.array([r["store_interval_s"] for r in rows]) * 1e6
    err = np.array([r["max_velocity_error"] for r in rows])
    ax.loglog(ds, err, "o-", label="replay of the nozzle pulse (53 um)")
    for k, st in ((1, "k--"), (2, "k:")):
        ax.loglog(ds, err[0] * (ds / ds[0]) ** k, st, lw=0.8, label=f"slope {k}")
    for r, x, y in zip(rows, ds, err):
        ax.annotate(f"gas CPU {r['cpu_ratio']:.2f} x live", (x, y), textcoords="offset points",
                    xytext=(4, -11), fontsize=7)
    save_figure(fig, ax, out / "replay-accuracy.png", "store interval (us); exchanges every 10 us (stored at "
                "each: error 0)", "max |v - v_live| / max |v_live|")


if __name__ == "__main__":
    main()
