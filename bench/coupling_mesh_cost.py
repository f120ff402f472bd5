#!/usr/bin/python3
"""The cost of the coupling on any mesh (coupling.locate = "mesh", docs/coupling-mesh.md) side by
side with the uniform-grid direct path, in real coupled runs (liggghts-tribo + triboGasFoam) of
the fixed bed of bench/coupling_paths.py (8 particles per cell of 2.5 d, 20 exchanges of 10 DEM
steps, 1 + 1 ranks): time per exchange (fix cfd/coupling vector [5]: the DEM side's wall time in
the exchanges, which includes the CFD rank's locate and spreading) for the grid path (divided)
and the mesh path with 1, 14, 64 and 256 sample points, and the ratio to the grid path.

  /usr/bin/python3 bench/coupling_mesh_cost.py [--n 10000] [--out docs]
"""
import argparse
import csv
import sys
import tempfile
import time
from pathlib import Path

import benchutil  # noqa: E402  (paths, driver, CSV, figures of the benches)
from tribocoupler.argtypes import integer  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "bench"))
from coupling_paths import H, bed, bed_script  # noqa: E402
from coupling_util import MU, RHO_G, foam_case, run_coupled  # noqa: E402


def run(tmp, n, locate, samples, nint=20):
    nx, ny, nz = bed(n)
    L = (nx * H, ny * H, nz * H)
    dt_dem, steps = 1e-5, 10
    T = dt_dem * steps
    case = foam_case(tmp / "case", (0, 0, 0), L, (nx, ny, nz), 0.5, end=nint * T, dt=T, timeout=60)
    script = bed_script(L, dt_dem, nint * steps)
    extra = ["--locate", "mesh", "--samples", samples] if locate == "mesh" else \
        ["--voidfraction", "divided", "--grid", 0, 0, 0, *L, nx, ny, nz]
    t0 = time.time()
    out = run_coupled(script, tmp / "run", ["--mode", "two-way", "--interval", T, "--drag", "gidaspow",
                                            "--rho-g", RHO_G, "--mu-g", MU, "--timeout", 60,
                                            "--data-path", "direct", *extra],
                      cfd_case=case, timeout=1800)
    if out.returncode != 0:
        raise SystemExit(out.runner[-2000:] + out.coupler[-2000:])
    last = out.thermo()[-1]
    return dict(n=int(last["Atoms"]), locate=locate, samples=samples if locate == "mesh" else "",
                t_exchange=last["cpl[5]"] / max(last["cpl[1]"], 1), wall=time.time() - t0)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--n", type=integer, nargs="+", default=[1000, 10000],
                    help="particle counts (the figure: the largest)")
    ap.add_argument("--out", default=str(ROOT / "docs"))
    ap.add_argument("--figure-only", action="store_true", help="redraw the figure from the csv files")
    a = ap.parse_args()
    if a.figure_only:
        with open(Path(a.out) / "coupling-mesh-cost.csv") as f:
            rows = [dict(r, t_exchange=float(r["t_exchange"]), n=int(r["n"])) for r in csv.DictReader(f)]
        return figure(rows, Path(a.out))
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for n in a.n:
            ref = run(tmp / f"grid{n}", n, "grid", 0)
            rows.append(ref)
            print(f"N = {ref['n']}, 1+1 ranks: grid path (divided) {1e3 * ref['t_exchange']:8.2f} ms per exchange",
                  flush=True)
            for ns in (1, 14, 64, 256):
                r = run(tmp / f"mesh{n}-{ns}", n, "mesh", ns)
                rows.append(r)
                print(f"N = {r['n']}, 1+1 ranks: mesh path, {ns:3d} samples {1e3 * r['t_exchange']:8.2f} ms per "
                      f"exchange ({1e6 * r['t_exchange'] / r['n']:6.2f} us per particle), ratio to the grid path "
                      f"{r['t_exchange'] / ref['t_exchange']:5.2f}", flush=True)
    out = Path(a.out)
    benchutil.write_csv(out / "coupling-mesh-cost.csv", rows)
    print(f"wrote {out / 'coupling-mesh-cost.csv'}")
    figure(rows, out)


def figure(rows, out):
    """Error (bench/coupling_samples.py, docs/coupling-samples.csv) against time per exchange."""
    plt = benchutil.pyplot()
    with open(out / "coupling-samples.csv") as f:
        err = {r["samples"]: r for r in csv.DictReader(f)}
    fig, ax = plt.subplots(figsize=(5.5, 4))
    nmax = max(r["n"] for r in rows)
    mesh = [r for r in rows if r["locate"] == "mesh" and r["n"] == nmax]
    grid = [r for r in rows if r["locate"] == "grid" and r["n"] == nmax][0]
    for q, mk in (("1.0", "o"), ("2.0", "s"), ("4.0", "^")):
        t = [1e3 * r["t_exchange"] for r in mesh]
        e = [float(err[str(r["samples"])][f"h_over_d_{q}"]) for r in mesh]
        line, = ax.loglog(t, e, mk + "-", label=f"mesh path, h/d = {float(q):g}")
        for ti, ei, r in zip(t, e, mesh):
            ax.annotate(str(r["samples"]), (ti, ei), textcoords="offset points", xytext=(4, 4), fontsize=7)
        ax.loglog([1e3 * grid["t_exchange"]], [float(err["divided"][f"h_over_d_{q}"])], mk,
                  color=line.get_color(), mfc="none", ms=9)
    benchutil.save_figure(fig, ax, out / "coupling-mesh-accuracy.png",
                          f"time per exchange, ms ({mesh[0]['n']} particles, 1 + 1 ranks)",
                          "fraction of particle volume in wrong cells",
                          "sample points per particle (labels); open: grid path, divided")


if __name__ == "__main__":
    main()
