#!/usr/bin/env python3
"""HIT gas against Table 1 of the turbulence paper: a resolved 64^3 run (k_max eta ~ 1) at the
paper's injected power, its time-averaged statistics, spectrum (with the -5/3 range) and the
dimensionless ratios next to the paper's 128^3 values, and the measured cost of the paper-size
recipe (128^3, nu = 0.001, dt = 0.005).

    /usr/bin/python3 bench/hit_table1.py --out out/bench [--state SPUN_UP_32.h5] [--n 64] [--nu 0.004]

Writes hit-table1.h5 (statistics in time, spectra; units as attributes), hit-table1.csv,
hit-table1.png to --out.
"""
import argparse
import csv
import sys
import time
from pathlib import Path

import numpy as np

import benchutil  # noqa: E402  (paths, driver, CSV, figures of the benches)
from tribocoupler.argtypes import finite, integer  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "cfd-coupler"))
sys.path.insert(0, str(ROOT / "bench"))
import hit  # noqa: E402
from hit_resolution import TABLE1  # noqa: E402

KEYS = ["q", "eps", "u_rms", "eta", "tau_eta", "T_e", "T_L", "L_int", "Re_lambda", "eta_over_L", "kmax_eta"]


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default=str(ROOT / "out" / "bench"))
    p.add_argument("--state", help="spun-up checkpoint to start from (resampled to --n)")
    p.add_argument("--n", type=integer, default=64)
    p.add_argument("--nu", type=finite, default=0.004)
    p.add_argument("--power", type=finite, default=0.013)
    p.add_argument("--cfl", type=finite, default=0.5)
    p.add_argument("--t-relax", type=finite, default=25.0)
    p.add_argument("--t-avg", type=finite, default=30.0)
    p.add_argument("--paper-steps", type=integer, default=3, help="steps timed at 128^3 (0: skip)")
    a = p.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    if a.state:
        h = hit.HIT.load_checkpoint(a.state).resampled(a.n)
    else:
        h = hit.HIT(n=a.n, nu=a.nu, power=a.power)
        h.random_field(0.1)
    h.nu, h.power, h.cfl, h.dt_max = a.nu, a.power, a.cfl, 0.05
    t0 = time.perf_counter()
    h.advance(a.t_relax)
    print(f"{a.n}^3 nu {a.nu}: relaxed {a.t_relax} s in {h.step_count} steps, {time.perf_counter() - t0:.0f} s wall",
          flush=True)
    rf = hit.RunFile(out / "hit-table1.h5", h)
    rows, spectra = [], []
    c0, s0 = time.process_time(), h.step_count
    while len(rows) * 0.5 < a.t_avg - 1e-9:
        h.advance(0.5)
        rows.append(rf.stats(h))
        rf.spectrum(h)
        spectra.append(hit.spectrum(h)[1])
    cost = (time.process_time() - c0) / (h.step_count - s0)
    mean = {k: float(np.mean([r[k] for r in rows])) for k in KEYS}
    std = {k: float(np.std([r[k] for r in rows])) for k in KEYS}
    k, _ = hit.spectrum(h)
    E = np.mean(spectra, axis=0)
    rf.f.attrs["cpu_per_step_s"] = cost
    rf.fields(h)
    rf.close()
    hit.write_vtk(out / "hit-table1-velocity.vtk", h)
    # paper-size recipe: cost per step
    paper = None
    if a.paper_steps:
        g = h.resampled(128)
        g.nu, g.cfl, g.dt_max = 0.001, 0.0, 0.005
        g.step()
        c = time.process_time()
        for _ in range(a.paper_steps):
            g.step()
        paper = (time.process_time() - c) / a.paper_steps
    # derived: the paper's T_e read as u'^2/eps and as L/u'
    t1 = dict(TABLE1)
    t1.update(eta_over_L=None, L_int=None, T_L=None, kmax_eta=42 * 0.017)
    print(f"\n{'':12s} {'this run':>12s} {'+-':>9s} {'Table 1':>9s}")
    for key in KEYS:
        ref = t1.get(key)
        print(f"{key:12s} {mean[key]:12.4g} {std[key]:9.2g} {ref if ref is not None else '-':>9}")
    print("\nratios (this run | Table 1):")
    # Re_lambda = sqrt(15) T_e/tau_eta holds exactly when T_e = u'^2/eps: the paper's 74.8/(5.40/0.280)
    # = 3.88 = sqrt(15) to its rounding, so its T_e is u'^2/eps.  At the same eps and forcing band the
    # large scales (q, u', L_int) are nearly independent of nu, so Re_lambda at the paper's nu follows
    # from our u': Re_lambda(nu) = sqrt(15) u'^2 / sqrt(nu eps).
    re_at_paper_nu = np.sqrt(15) * mean["u_rms"] ** 2 / np.sqrt(TABLE1["nu"] * mean["eps"])
    ratios = [("Re_lambda/(T_e/tau_eta)", mean["Re_lambda"] / (mean["T_e"] / mean["tau_eta"]),
               TABLE1["Re_lambda"] / (TABLE1["T_e"] / TABLE1["tau_eta"])),
              ("q/(u')^2", mean["q"] / mean["u_rms"] ** 2, TABLE1["q"] / TABLE1["u_rms"] ** 2),
              ("C_eps = eps L_int/u'^3", mean["eps"] * mean["L_int"] / mean["u_rms"] ** 3, None),
              ("Re_lambda at nu = 0.001", re_at_paper_nu, TABLE1["Re_lambda"])]
    for name, ours, theirs in ratios:
        print(f"  {name:26s} {ours:9.4g} | {theirs if theirs is None else f'{theirs:.4g}'}")
    print(f"\nCPU per step: {a.n}^3 {cost * 1e3:.0f} ms")
    if paper:
        t_e = TABLE1["T_e"]
        print(f"paper-size recipe 128^3, dt 0.005: {paper:.2f} s CPU per step; 10 T_e = {10 * t_e / 0.005:.0f} "
              f"steps = {10 * t_e / 0.005 * paper / 3600:.1f} h")
    with open(out / "hit-table1.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["quantity", "this_run", "std", "table1"])
        for key in KEYS:
            w.writerow([key, mean[key], std[key], t1.get(key)])
        w.writerow(["n", a.n, "", 128])
        w.writerow(["cpu_per_step_s", cost, "", paper])
    plot(k, E, mean, rows, a, out)


def plot(k, E, mean, rows, a, out):
    plt = benchutil.pyplot()
    fig, ax = plt.subplots(1, 3, figsize=(14, 4))
    eps, eta = mean["eps"], mean["eta"]
    ax[0].loglog(k, E, "o-", ms=3, label=f"{a.n}$^3$, Re$_\\lambda$ = {mean['Re_lambda']:.1f}")
    ax[0].loglog(k, 1.6 * eps ** (2 / 3) * k ** (-5 / 3), "k--", label="1.6 $\\epsilon^{2/3}k^{-5/3}$")
    ax[0].set_xlabel("k (1/m)")
    ax[0].set_ylabel("E(k) (m$^3$/s$^2$)")
    ax[0].legend(fontsize=8)
    ax[1].semilogx(k * eta, E * k ** (5 / 3) / eps ** (2 / 3), "o-", ms=3)
    ax[1].axhline(1.6, color="k", ls="--", lw=0.8)
    ax[1].set_xlabel("k $\\eta$")
    ax[1].set_ylabel("E k$^{5/3}$ $\\epsilon^{-2/3}$")
    ax[1].set_title("compensated spectrum")
    t = [r["t"] for r in rows]
    for key, ref in (("q", 0.104), ("eps", 0.013), ("Re_lambda", 74.8)):
        ln = ax[2].plot(t, [r[key] / ref for r in rows], label=f"{key} / Table 1")
        ax[2].axhline(mean[key] / ref, color=ln[0].get_color(), ls=":")
    ax[2].set_xlabel("t (s)")
    ax[2].set_ylabel("ratio to Table 1")
    ax[2].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "hit-table1.png", dpi=120)


if __name__ == "__main__":
    main()
