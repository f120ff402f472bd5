#!/usr/bin/env python3
"""HIT gas: error against cost for the time-step knob (Courant number, rk2/rk3) and the
interpolation knob (Lagrange order 2/4/6/8), side by side in one run.

Time step: from a stationary 32^3 state (spun up here, or --state CHECKPOINT), advance --t with each
Courant number and scheme; error = ||u - u_ref|| / ||u_ref|| against RK3 at Courant 0.025, and the
relative error of the dissipation.  Interpolation: velocity and vorticity at 2000 random points
against the exact Fourier series of the same state (direct sum over all modes), RMS error over u'
(omega'), and the cost per particle.  Writes hit-timestep.csv/.png, hit-interp.csv to --out.
"""
import argparse
import sys
import time
from pathlib import Path

import numpy as np

import benchutil  # noqa: E402  (paths, driver, CSV, figures of the benches)
from tribocoupler.argtypes import finite  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "cfd-coupler"))
import hit  # noqa: E402


def stationary(a):
    if a.state:
        return hit.HIT.load_checkpoint(a.state)
    h = hit.HIT(n=32, nu=0.01, power=0.013, cfl=0.5, dt=0.05)
    h.random_field(0.1)
    h.advance(60.0)
    return h


def copy(h, cfl, scheme):
    g = h.resampled(h.grid.n)
    g.cfl, g.scheme, g.dt_max = cfl, scheme, 10.0
    return g


def fourier_sum(h, pts, uh):
    """Exact value of the truncated Fourier series at the points: Re sum weight u_hat exp(i k.x)."""
    g = h.grid
    sel = g.mask & (g.weight > 0)
    kx, ky, kz = (np.broadcast_to(k, g.shape_hat)[sel] for k in g.kvec)
    coef = uh[:, sel] * np.broadcast_to(g.weight, g.shape_hat)[sel]
    out = np.empty((len(pts), uh.shape[0]))
    for i in range(0, len(pts), 200):
        p = pts[i:i + 200] - np.asarray(h.origin)
        ph = np.exp(1j * (np.outer(p[:, 0], kx) + np.outer(p[:, 1], ky) + np.outer(p[:, 2], kz)))
        out[i:i + 200] = (ph @ coef.T).real
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default=str(ROOT / "out" / "bench"))
    p.add_argument("--state", help="stationary checkpoint (default: spin one up at 32^3, nu 0.01)")
    p.add_argument("--t", type=finite, default=2.0)
    a = p.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    h0 = stationary(a)
    s0 = hit.statistics(h0)
    print(f"state: {h0.grid.n}^3, nu {h0.nu}, Re_lambda {s0['Re_lambda']:.1f}, tau_eta {s0['tau_eta']:.3f} s, "
          f"T_e {s0['T_e']:.2f} s; advance {a.t} s")
    ref = copy(h0, 0.025, "rk3")
    ref.advance(a.t)
    uref, eref = ref.velocity(), ref.dissipation()
    rows = []
    for scheme in ("rk3", "rk2"):
        for cfl in (0.1, 0.2, 0.4, 0.8, 1.2, 1.6):
            g = copy(h0, cfl, scheme)
            t0 = time.process_time()
            steps = g.advance(a.t)
            cpu = time.process_time() - t0
            u = g.velocity()
            if not np.all(np.isfinite(u)):
                err, derr = np.inf, np.inf
            else:
                err = float(np.sqrt(np.mean((u - uref) ** 2) / np.mean(uref ** 2)))
                derr = abs(g.dissipation() / eref - 1)
            rows.append((scheme, cfl, steps, a.t / steps, cpu, err, derr))
            print(f"{scheme} Courant {cfl:4.2f}: {steps:4d} steps, mean dt {a.t / steps:.4f} s "
                  f"(tau_eta/dt {s0['tau_eta'] * steps / a.t:5.1f}), CPU {cpu:6.2f} s, ||du||/||u|| {err:.2e}, "
                  f"eps error {derr:.2e}", flush=True)
    benchutil.write_csv(out / "hit-timestep.csv", rows,
                        ["scheme", "courant", "steps", "mean_dt_s", "cpu_s", "u_rel_error", "eps_rel_error"])
    # interpolation
    rng = np.random.default_rng(2024)
    pts = rng.uniform(0, h0.grid.length, (2000, 3))
    uh = np.concatenate([h0.u_hat, h0.grid.curl(h0.u_hat)])
    exact = fourier_sum(h0, pts, uh)
    urms, wrms = np.sqrt(np.mean(exact[:, :3] ** 2)), np.sqrt(np.mean(exact[:, 3:] ** 2))
    irows = []
    for refine in (1, 2):
        hr = h0.resampled(refine * h0.grid.n)
        t0 = time.process_time()
        fields = np.concatenate([hr.velocity(), hr.vorticity()])
        t_fields = time.process_time() - t0
        for order in (2, 4, 6, 8):
            hit.interpolate(fields, pts[:10], hr.grid.dx, h0.origin, order)
            t0 = time.process_time()
            for _ in range(3):
                v = hit.interpolate(fields, pts, hr.grid.dx, h0.origin, order)
            cost = (time.process_time() - t0) / 3 / len(pts)
            eu = np.sqrt(np.mean((v[:, :3] - exact[:, :3]) ** 2)) / urms
            ew = np.sqrt(np.mean((v[:, 3:] - exact[:, 3:]) ** 2)) / wrms
            irows.append((refine, order, cost * 1e6, t_fields * 1e3, eu, ew))
            print(f"interpolation refine {refine} order {order}: {cost * 1e6:6.2f} us/particle (u and omega) + "
                  f"{t_fields * 1e3:.0f} ms for the node fields, RMS error u {eu:.2e} u', omega {ew:.2e} omega'",
                  flush=True)
    print(f"(grid step: {h0.grid.n}^3 step cost ~ "
          f"{rows[2][4] / rows[2][2] * 1e3:.1f} ms CPU = interpolating "
          f"{rows[2][4] / rows[2][2] / (irows[1][2] * 1e-6):.0f} particles at order 4)")
    benchutil.write_csv(out / "hit-interp.csv", irows,
                        ["refine", "order", "us_per_particle", "ms_node_fields", "u_rms_rel_error",
                    "omega_rms_rel_error"])
    plot(rows, irows, out)


def plot(rows, irows, out):
    plt = benchutil.pyplot()
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    for scheme, m in (("rk3", "o-"), ("rk2", "s--")):
        r = [x for x in rows if x[0] == scheme and np.isfinite(x[5])]
        ax[0].loglog([x[4] for x in r], [x[5] for x in r], m, label=f"{scheme}: velocity")
        ax[0].loglog([x[4] for x in r], [x[6] for x in r], m, alpha=0.5, label=f"{scheme}: dissipation")
        for x in r:
            ax[0].annotate(f"{x[1]:g}", (x[4], x[5]), fontsize=7)
    ax[0].set_xlabel("CPU time (s)")
    ax[0].set_ylabel("relative error")
    ax[0].set_title("time step (labels: Courant number)")
    ax[0].legend(fontsize=8)
    for refine, m in ((1, "-"), (2, "--")):
        r = [x for x in irows if x[0] == refine]
        ax[1].semilogy([x[1] for x in r], [x[4] for x in r], "o" + m, label=f"velocity / u', refine {refine}")
        ax[1].semilogy([x[1] for x in r], [x[5] for x in r], "s" + m, label=f"vorticity / omega', refine {refine}")
        for x in r:
            ax[1].annotate(f"{x[2]:.1f} us", (x[1], x[4]), fontsize=7)
    ax[1].set_xlabel("Lagrange points per axis")
    ax[1].set_ylabel("RMS error")
    ax[1].set_title("interpolation at particles (labels: cost/particle)")
    ax[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "hit-knobs.png", dpi=120)


if __name__ == "__main__":
    main()
