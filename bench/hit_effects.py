#!/usr/bin/python3
"""The cost of the HIT gas's fluid-force effects in the coupler (`--mode hit`, one exchange of
tribocoupler.hitgas.HitGas.compute: gas advance + interpolation + forces), side by side in one
run, with ratios to the drag-only exchange: effects none, lift, magnus, torque, all three, and
two-way.  32^3 gas, 1e4 particles.

  /usr/bin/python3 bench/hit_effects.py [--n 32] [--particles 10000] [--repeat 5]
"""
import argparse
import sys
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "cfd-coupler"))
from tribocoupler.argtypes import integer  # noqa: E402
import hit  # noqa: E402
from tribocoupler.hitgas import HitGas  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=integer, default=32)
    ap.add_argument("--particles", type=integer, default=10000)
    ap.add_argument("--repeat", type=integer, default=5)
    a = ap.parse_args()
    L, nu, rho = 7e-4, 1e-5, 1.0
    tmp = Path(tempfile.mkdtemp())
    h = hit.HIT(n=a.n, length=L, nu=nu, rho=rho, power=1.3e4, kf=2, cfl=0.5, dt=5e-6)
    h.random_field(2.0, k_peak=2, seed=12345)
    h.save_checkpoint(tmp / "gas.h5")
    rng = np.random.default_rng(1)
    N = a.particles
    x = rng.uniform(0, L, (N, 3))
    v = rng.normal(0, 0.5, (N, 3))
    d = np.full(N, 2e-5)
    rp = np.full(N, 13.0)
    om = rng.normal(0, 1e4, (N, 3))
    T = 1.44e-6
    rows = []
    for effects, coupling in (("none", "one-way"), ("lift", "one-way"), ("magnus", "one-way"),
                              ("torque", "one-way"), ("lift,magnus,torque", "one-way"),
                              ("none", "two-way"), ("lift,magnus,torque", "two-way")):
        args = SimpleNamespace(hit_state=str(tmp / "gas.h5"), hit_workers=1, grid=[0, 0, 0, L, L, L, a.n, a.n, a.n],
                               rho_g=rho, mu_g=rho * nu, hit_effects=effects, hit_coupling=coupling,
                               hit_order=4, hit_kernel="peskin4", drag="difelice", interval=T, eps_min=0.2)
        g = HitGas(args)
        g.compute(0, x, v, d, rp, om if g.spin else None, np.zeros(3), 28)
        ts = []
        for k in range(1, a.repeat + 1):
            t0 = time.perf_counter()
            g.compute(k, x, v, d, rp, om if g.spin else None, np.zeros(3), 28)
            ts.append(time.perf_counter() - t0)
        rows.append((effects, coupling, float(np.median(ts))))
    base = rows[0][2]
    print(f"HIT gas {a.n}^3, {N} particles, one exchange (gas advance of one interval + interpolation + forces)")
    print(f"{'effects':<20} {'coupling':<8} {'time (ms)':>10} {'ratio':>7}")
    for e, c, t in rows:
        print(f"{e:<20} {c:<8} {t * 1e3:10.2f} {t / base:7.3f}")


if __name__ == "__main__":
    main()
