#!/usr/bin/python3
"""A cost model of one exchange of the direct data path per rank, fitted to the measured rows of
bench/coupling_paths.py (docs/coupling-paths.csv: a fixed bed, 1e3 to 1e5 particles at 1 + 1
ranks, 2e4 at 1+1, 2+1, 1+2, 2+2 DEM + CFD ranks on this 2-core machine):

    t = o(P, C) (a + b N/P + e N/C) + c m(P, C)

N particles (cells N/8), P DEM ranks, C CFD ranks; b: the per-particle work of a DEM rank
(locate, deposit, drag), e: the per-cell work of a CFD rank (void fraction, fields, grad p),
a: the fixed cost of an exchange (the reduction, headers, the wait), c: the cost of one message
on the busiest DEM rank, m = ceil(C/P) + 3 C messages (senders, deposit, sources out,
cellvalues in; every DEM rank of the bed touches every CFD rank); o = max(1, (P + C)/cores):
processes beyond the cores share them (this machine has 2).  Non-negative linear least squares
in the relative error; prints the parameters, measured against model with the ratio, and the model's
time per exchange beyond this machine (one core per rank, o = 1); plots docs/coupling-cost-model.png.

  /usr/bin/python3 bench/coupling_cost_model.py [--csv docs/coupling-paths.csv] [--out docs]
      [--path direct|overlap] [--cores 2]
"""
import argparse
import csv
import math
from pathlib import Path

import numpy as np

import benchutil  # noqa: E402  (paths, driver, CSV, figures of the benches)
from tribocoupler.argtypes import integer  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def messages(P, C, touched=None):
    """Messages of the busiest DEM rank per exchange: senders to its share of the CFD ranks, and
    deposit, sources out and cellvalues in for each CFD rank it touches (all of them in the bed;
    at most `touched` when its subdomain overlaps only that many CFD subdomains)."""
    t = C if touched is None else min(C, touched)
    return math.ceil(C / P) + 3 * t


def design(N, P, C, cores):
    o = max(1.0, (P + C) / cores)
    return [o, o * N / P, o * N / C, messages(P, C)]


def predict(coef, n, p, c, touched=8):
    """Time per exchange with one core per rank."""
    return coef[0] + coef[1] * n / p + coef[2] * n / c + coef[3] * messages(p, c, touched)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--csv", default=str(ROOT / "docs" / "coupling-paths.csv"))
    ap.add_argument("--out", default=str(ROOT / "docs"))
    ap.add_argument("--path", default="direct")
    ap.add_argument("--cores", type=integer, default=2)
    a = ap.parse_args()
    with open(a.csv) as fh:
        rows = [r for r in csv.DictReader(fh) if r["path"] == a.path]
    if not rows:
        raise SystemExit(f"no rows of path {a.path} in {a.csv}")
    N = np.array([float(r["n"]) for r in rows])
    P = np.array([int(r["dem"]) for r in rows])
    C = np.array([int(r["cfd"]) for r in rows])
    t = np.array([float(r["t_exchange"]) for r in rows])
    X = np.array([design(n, p, c, a.cores) for n, p, c in zip(N, P, C)])
    from scipy.optimize import nnls

    def fit(keep):
        w = 1 / t[keep]
        return nnls(X[keep] * w[:, None], t[keep] * w)[0]   # every cost is >= 0
    keep = np.ones(len(t), bool)
    coef = fit(keep)
    # a row 4 times off the model is the scheduler of a shared machine, not the coupling: refit
    # without it (printed)
    off = (t / (X @ coef) > 4) | (t / (X @ coef) < 0.25)
    if off.any() and (~off).sum() >= X.shape[1]:
        keep = ~off
        coef = fit(keep)
    names = ("a (s)", "b (s per particle)", "e (s per particle, CFD side)", "c (s per message)")
    print(f"cost model of the {a.path} path: t = o (a + b N/P + e N/C) + c m, o = max(1, (P+C)/{a.cores})")
    for nm, v in zip(names, coef):
        print(f"  {nm:30s} {v: .3e}")
    model = X @ coef
    print(f"{'N':>8s} {'P+C':>5s} {'measured ms':>12s} {'model ms':>9s} {'measured/model':>15s}")
    for n, p, c, tm, tp, k in zip(N, P, C, t, model, keep):
        print(f"{int(n):8d} {p}+{c:<3d} {1e3 * tm:12.2f} {1e3 * tp:9.2f} {tm / tp:15.2f}"
              + ("" if k else "  (left out of the fit: > 4x off)"))
    rms = math.sqrt(np.mean((t[keep] / model[keep] - 1) ** 2))
    print(f"rms relative misfit {rms:.2f}")
    print("the model beyond this machine (one core per rank, o = 1; a DEM rank touching at most 8 CFD "
          "ranks), time per exchange:")
    for n, p, c in ((1e6, 8, 8), (1e6, 64, 16), (1e7, 64, 16), (1e7, 256, 64), (1e7, 1024, 256)):
        tt = predict(coef, n, p, c)
        print(f"  N = {n:8.0e}, {p:5d} DEM + {c:4d} CFD ranks: {1e3 * tt:9.2f} ms "
              f"(particles {1e3 * coef[1] * n / p:7.2f}, cells {1e3 * coef[2] * n / c:7.2f}, "
              f"messages {1e3 * coef[3] * messages(p, c, 8):7.2f} ms)")
    plt = benchutil.pyplot()
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.5))
    ax = axs[0]
    sel = (P == 1) & (C == 1)
    order = np.argsort(N[sel])
    ax.loglog(N[sel][order], 1e3 * t[sel][order], "o", label="measured, 1 + 1 ranks")
    nn = np.logspace(3, 7, 50)
    ax.loglog(nn, [1e3 * (np.array(design(n, 1, 1, a.cores)) @ coef) for n in nn], "-", label="model, 1 + 1")
    for p, c, ls in ((16, 4, "--"), (256, 64, ":")):
        ax.loglog(nn, [1e3 * predict(coef, n, p, c) for n in nn], ls, label=f"model, {p} + {c} (one core each)")
    ax.set_xlabel("particles N")
    ax.set_ylabel("time per exchange, ms")
    ax.set_title(f"{a.path} path: t = o (a + b N/P + e N/C) + c m", fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    ax = axs[1]
    lab = [f"{int(n / 1000)}k\n{p}+{c}" for n, p, c in zip(N, P, C)]
    x = np.arange(len(t))
    ax.bar(x - 0.2, 1e3 * t, 0.4, label="measured")
    ax.bar(x + 0.2, 1e3 * model, 0.4, label="model")
    for k in np.where(~keep)[0]:
        ax.annotate("not fitted", (x[k] - 0.2, 1e3 * t[k]), fontsize=7, ha="center", va="bottom")
    ax.set_xticks(x)
    ax.set_xticklabels(lab, fontsize=8)
    ax.set_yscale("log")
    ax.set_ylabel("time per exchange, ms")
    ax.set_title(f"fit to the rows of coupling-paths.csv (rms misfit {rms:.0%}; {a.cores} cores)", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / "coupling-cost-model.png", dpi=120)
    print(f"wrote {out / 'coupling-cost-model.png'}")


if __name__ == "__main__":
    main()
