#!/usr/bin/env python3
"""HIT gas: statistics and cost per step against the grid size (the resolution knob), with Table 1 of
the turbulence paper and Debian OpenFOAM's dnsFoam (cost per step at 32^3) side by side.

One forced case (L = 2 pi, P_in, nu, band |n| <= 5) is spun up at --base nodes, then copied onto each
grid of --sizes (Fourier modes zero-padded/truncated), relaxed for --t-relax and averaged over --t-avg.
Prints one row per grid and the ratios to the finest grid; writes hit-resolution.csv/.png to --out.

    /usr/bin/python3 bench/hit_resolution.py --out out/bench [--nu 0.01] [--sizes 16 24 32 48 64]
"""
import argparse
import csv
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import benchutil  # noqa: E402  (paths, driver, CSV, figures of the benches)
from tribocoupler.argtypes import finite, integer  # noqa: E402
from tribocoupler.foamlog import execution_times  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "cfd-coupler"))
import hit  # noqa: E402

# Table 1 of the turbulence paper (dimensionless; 128^3, L = 2 pi)
TABLE1 = dict(q=0.104, eps=0.013, u_rms=0.263, nu=0.001, eta=0.017, tau_eta=0.280, T_e=5.40, Re_lambda=74.8)
KEYS = ["q", "eps", "u_rms", "eta", "tau_eta", "Re_lambda", "L_int", "T_e", "T_L", "eta_over_L", "kmax_eta",
        "skewness", "flatness"]


def spin_up(a, out):
    path = out / f"hit-spin-n{a.base}-nu{a.nu:g}-P{a.power:g}-t{a.t_spin:g}.h5"
    if path.exists():
        return hit.HIT.load_checkpoint(path)
    h = hit.HIT(n=a.base, nu=a.nu, power=a.power, kf=5, cfl=a.cfl, dt=a.dt)
    h.random_field(a.energy, seed=a.seed)
    t0 = time.perf_counter()
    h.advance(a.t_spin)
    print(f"spin-up at {a.base}^3 to t = {a.t_spin}: {h.step_count} steps, {time.perf_counter() - t0:.0f} s",
          flush=True)
    h.save_checkpoint(path)
    return h


def averaged(h, t_relax, t_avg, every=0.5):
    h.advance(t_relax)
    rows, spectra, steps, wall = [], [], 0, 0.0
    while len(rows) * every < t_avg - 1e-9:
        t0 = time.process_time()
        steps += h.advance(every)
        wall += time.process_time() - t0
        rows.append(hit.statistics(h))
        spectra.append(hit.spectrum(h)[1])
    mean = {k: float(np.mean([r[k] for r in rows])) for k in KEYS}
    std = {k: float(np.std([r[k] for r in rows])) for k in KEYS}
    return mean, std, hit.spectrum(h)[0], np.mean(spectra, axis=0), wall / steps, steps


def dnsfoam_cost(n=32, steps=20):
    """CPU seconds per step of dnsFoam (its ExecutionTime) on the boxTurb16 tutorial refined to n^3
    (None if unavailable)."""
    tut = Path("/var/cache/tribo-openfoam/openfoam-1912.200626/tutorials/DNS/dnsFoam/boxTurb16")
    env = ROOT / "cfd-coupler" / "openfoam-env.sh"
    if not tut.is_dir() or not shutil.which("dnsFoam"):
        return None
    with tempfile.TemporaryDirectory() as d:
        case = Path(d) / "box"
        shutil.copytree(tut, case)
        u0 = case / "0" / "U"                     # boxTurb writes it: start from a uniform field
        u0.write_text(re.sub(r"internalField.*?\n\s*boundaryField", "internalField   uniform (0 0 0);\n\n"
                             "boundaryField", u0.read_text(), flags=re.S))
        bm = case / "system" / "blockMeshDict"
        bm.write_text(bm.read_text().replace("(16 16 16)", f"({n} {n} {n})"))
        cd = case / "system" / "controlDict"
        txt = cd.read_text().replace("endTime         10;", f"endTime         {0.025 * steps};")
        cd.write_text(txt.replace("writeInterval   0.25;", "writeInterval   100;"))
        script = (f". {env} 2>/dev/null; cd {case} && blockMesh > log.blockMesh 2>&1 && boxTurb > log.boxTurb 2>&1 "
                  f"&& dnsFoam > log.dnsFoam 2>&1")
        r = subprocess.run(["bash", "-c", script], timeout=600)
        if r.returncode != 0:
            return None
        times = [cpu for _, cpu in execution_times((case / "log.dnsFoam").read_text())]
        if len(times) < 3:
            return None
        return (times[-1] - times[0]) / (len(times) - 1)


def hit_cost(n, steps=20):
    """CPU seconds per RK3 step of the HIT gas at n^3."""
    h = hit.HIT(n=n, nu=0.01, power=0.013, cfl=0.0, dt=0.01)
    h.random_field(0.1)
    h.step()
    t0 = time.process_time()
    for _ in range(steps):
        h.step()
    return (time.process_time() - t0) / steps


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default=str(ROOT / "out" / "bench"))
    p.add_argument("--nu", type=finite, default=0.01)
    p.add_argument("--power", type=finite, default=0.013)
    p.add_argument("--energy", type=finite, default=0.1)
    p.add_argument("--seed", type=integer, default=12345)
    p.add_argument("--base", type=integer, default=32)
    p.add_argument("--sizes", type=integer, nargs="+", default=[16, 24, 32, 48, 64])
    p.add_argument("--cfl", type=finite, default=0.5)
    p.add_argument("--dt", type=finite, default=0.05)
    p.add_argument("--t-spin", type=finite, default=60.0)
    p.add_argument("--t-relax", type=finite, default=10.0)
    p.add_argument("--t-avg", type=finite, default=20.0)
    p.add_argument("--no-dnsfoam", action="store_true")
    a = p.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    h0 = spin_up(a, out)
    res = []
    for n in a.sizes:
        mean, std, k, E, cost, steps = averaged(h0.resampled(n), a.t_relax, a.t_avg)
        res.append((n, mean, std, k, E, cost, steps))
        print(f"{n:4d}^3: {cost * 1e3:7.1f} ms CPU/step ({steps} steps)  "
              + "  ".join(f"{key} {mean[key]:.4g}+-{std[key]:.2g}" for key in KEYS), flush=True)
    ref = res[-1][1]
    print(f"\nratios to {a.sizes[-1]}^3 (nu = {a.nu}, P = {a.power}):")
    print("   n  ms/step " + " ".join(f"{k:>10s}" for k in KEYS))
    for n, mean, std, k, E, cost, steps in res:
        print(f"{n:4d} {cost * 1e3:8.1f} " + " ".join(f"{mean[key] / ref[key]:10.4f}" for key in KEYS))
    print("\nTable 1 (128^3, nu = 0.001): " + "  ".join(f"{k} {v}" for k, v in TABLE1.items()))
    with open(out / "hit-resolution.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["n", "ms_per_step", "steps"] + KEYS + [k + "_std" for k in KEYS])
        for n, mean, std, k, E, cost, steps in res:
            w.writerow([n, cost * 1e3, steps] + [mean[x] for x in KEYS] + [std[x] for x in KEYS])
    if not a.no_dnsfoam:
        c_hit, c_foam = hit_cost(32), dnsfoam_cost(32)
        if c_foam is None:
            print("dnsFoam: not available (OpenFOAM tutorials or dnsFoam missing)")
        else:
            print(f"\nCPU time per step at 32^3: hit (RK3, 3 stages) {c_hit * 1e3:.1f} ms, dnsFoam (PISO) "
                  f"{c_foam * 1e3:.1f} ms, ratio dnsFoam/hit {c_foam / c_hit:.1f}")
    plot(res, a, out)


def plot(res, a, out):
    plt = benchutil.pyplot()
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    for n, mean, std, k, E, cost, steps in res:
        ax[0].loglog(k, E, label=f"{n}$^3$ ($k_{{max}}\\eta$ = {mean['kmax_eta']:.2f})")
    k = res[-1][3]
    e, nu = res[-1][1]["eps"], a.nu
    ax[0].loglog(k[1:], 1.6 * e ** (2 / 3) * k[1:] ** (-5 / 3), "k--", label="1.6 $\\epsilon^{2/3} k^{-5/3}$")
    ax[0].set_xlabel("k (1/m)")
    ax[0].set_ylabel("E(k) (m$^3$/s$^2$)")
    ax[0].legend(fontsize=8)
    ax[0].set_title(f"time-averaged spectra, $\\nu$ = {nu}")
    ns = [r[0] for r in res]
    for key in ("q", "eps", "Re_lambda", "L_int", "eta"):
        ax[1].plot(ns, [r[1][key] / res[-1][1][key] for r in res], "o-", label=key)
    ax[1].set_xlabel("grid nodes per side")
    ax[1].set_ylabel(f"ratio to {ns[-1]}$^3$")
    ax[1].legend(fontsize=8)
    ax[1].grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "hit-resolution.png", dpi=120)


if __name__ == "__main__":
    main()
