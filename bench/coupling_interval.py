#!/usr/bin/env python3
"""What the coupling interval costs.

1. A 50 um particle relaxing to a uniform gas flow (coupler in analytic mode: the DEM, the
   daemon and the exchange, no OpenFOAM), coupling intervals from 2 tau to tau/200 with the
   implicit and the explicit form of the drag; the maximum relative error of the velocity
   against u (1 - exp(-t/tau)) (Stokes drag, Di Felice with eps = 1) and the wall time.
2. Two-way, where the gas changes: the homogeneous suspension of tests/test_coupling_dpmfoam.py
   (periodic box, 64 particles of 100 um, mass loading 16, released at 0.5 m/s into gas at rest,
   Gidaspow, model B; liggghts-tribo + triboGasFoam, direct data path), coupling intervals from
   1 to 100 CFD steps, synchronous and overlapped (coupling.overlap: the DEM uses the gas of
   the previous exchange); the largest error of the mean particle and gas velocities against
   the two-way ODE (over v0), and the wall time of each run side by side (ratio).

  bench/coupling_interval.py [--out docs] [--part 1|2]
      -> coupling-interval.{csv,png}, coupling-interval-twoway.csv
"""
import argparse
import csv
import math
import sys
import tempfile
import time
from pathlib import Path

import benchutil  # noqa: E402  (paths, driver, CSV, figures of the benches)
from tribocoupler.argtypes import integer  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
from coupling_util import MU, dem_script, run_coupled  # noqa: E402
from test_fix_cfd_coupling import BIG, one_particle  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--out", default=str(ROOT / "docs"))
    ap.add_argument("--part", type=integer, choices=(1, 2), default=None, help="only this part")
    a = ap.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = relaxation(out) if a.part in (None, 1) else read_rows(out / "coupling-interval.csv")
    two = twoway(out) if a.part in (None, 2) else read_twoway(out / "coupling-interval-twoway.csv")
    plot(out, rows, two)


def read_rows(path):
    with open(path) as fh:
        return [(r["force"], float(r["intervals_per_tau"]), float(r["interval_s"]), float(r["max_rel_error"]),
                 float(r["wall_s"])) for r in csv.DictReader(fh)]


def read_twoway(path):
    if not path.exists():
        return []
    with open(path) as fh:
        return [dict(r, **{k: float(r[k]) for k in r if k != "scheme"}) for r in csv.DictReader(fh)]


def relaxation(out):
    d, rho, u = 50e-6, 1000.0, 0.01
    tau = rho * d ** 2 / (18 * MU)
    rows = []
    for force in ("implicit", "explicit"):
        for per_tau in (0.5, 1, 2, 5, 10, 20, 50, 200):
            T = tau / per_tau
            dt = min(T, tau / 200) / 1     # the DEM step resolves tau in any case
            n = max(1, round(T / dt))
            dt = T / n
            steps = int(round(3 * tau / T)) * n
            with tempfile.TemporaryDirectory() as tmp:
                t0 = time.time()
                res = run_coupled(dem_script(one_particle(d, rho, steps, thermo=max(1, steps // 300)), dt=dt,
                                             fix=f"fix cpl all cfd/coupling force {force} timeout 10"),
                                  Path(tmp), ["--mode", "analytic", "--interval", T, "--drag", "difelice",
                                              "--gas-u", u, 0, 0, *BIG])
                wall = time.time() - t0
            if res.returncode != 0:
                err = float("inf")
            else:
                err = 0.0
                for r in res.thermo():
                    if r["Time"] < 0.2 * tau:
                        continue
                    e = math.exp(-r["Time"] / tau)
                    v = r["vx"]
                    err = max(err, abs((u - v) / u - e) / e) if math.isfinite(v) else float("inf")
            rows.append((force, per_tau, T, err, wall))
            print(f"{force:8s} interval tau/{per_tau:<5g} = {T:9.3e} s: max error {err:9.3e}, wall {wall:6.2f} s",
                  flush=True)
    benchutil.write_csv(out / "coupling-interval.csv", rows,
                        ["force", "intervals_per_tau", "interval_s", "max_rel_error", "wall_s"])
    return rows


def twoway_run(tmp, T, overlap):
    """One run of the homogeneous suspension; (max |v - v_ode|/v0, max |u - u_ode|/v0, wall s)."""
    import numpy as np
    import test_coupling_dpmfoam as s
    from coupling_util import foam_field, granular_head
    case = s.tribo_case(tmp / "tribo")
    n = s.N
    atoms = "\n".join(f"create_atoms 1 single {(i + .5) * s.H!r} {(j + .5) * s.H!r} {(k + .5) * s.H!r}"
                      for k in range(n) for j in range(n) for i in range(n))
    times = [s.WRITE * s.DT * k for k in range(1, int(round(s.END / s.DT)) // s.WRITE + 1)]
    script = granular_head(f"0 {s.L!r} 0 {s.L!r} 0 {s.L!r}", 1e-6, "neighbor 1e-5 bin", boundary="p p p") + f"""\
{atoms}
set group all diameter {s.D!r} density {s.RHO_P!r}
velocity all set {s.V0!r} 0 0
fix integr all nve/sphere
fix cpl all cfd/coupling timeout 20
variable vm equal vcm(all,x)
thermo_style custom step time v_vm
thermo_modify format float %.15g
thermo {s.WRITE * 10}
run {int(round(s.END / 1e-6))}
"""
    t0 = time.time()
    r = run_coupled(script, tmp / "run", ["--mode", "two-way", "--interval", T, "--drag", "gidaspow", "--model", "B",
                                          "--grid", 0, 0, 0, s.L, s.L, s.L, n, n, n, "--rho-g", s.RHO_G,
                                          "--mu-g", MU, "--data-path", "direct"] + (["--overlap"] if overlap else []),
                    cfd_case=case)
    wall = time.time() - t0
    if r.returncode != 0:
        raise SystemExit(r.runner[-2000:] + r.coupler[-2000:])
    rows = {round(x["Time"] / s.DT): x["vm"] for x in r.thermo()}
    v = np.array([rows[round(t / s.DT)] for t in times])
    u = np.array([np.array(foam_field(case, f"{t:.8g}", "U"), float)[:, 0].mean() for t in times])
    ref = s.ode(times)
    return float(np.abs(v - ref[:, 0]).max() / s.V0), float(np.abs(u - ref[:, 1]).max() / s.V0), wall


def gas_tau():
    """The two-way relaxation time 1 / (K (1/m + n/(rho_g eps))) at the release slip, s."""
    import test_coupling_dpmfoam as s
    from coupling_util import k_gidaspow
    vp = math.pi * s.D ** 3 / 6
    eps = 1 - vp / s.H ** 3
    kb = k_gidaspow(eps, s.D, s.V0) / eps
    return 1 / (kb * (1 / (s.RHO_P * vp) + 1 / (s.H ** 3 * s.RHO_G * eps)))


def twoway(out):
    import test_coupling_dpmfoam as s
    tau = gas_tau()
    rows = []
    for steps in (1, 2, 5, 10, 20, 50, 100):
        T = steps * s.DT
        res = {}
        for scheme in ("synchronous", "overlapped"):
            with tempfile.TemporaryDirectory() as tmp:
                ev, eu, wall = twoway_run(Path(tmp), T, scheme == "overlapped")
            res[scheme] = (ev, eu, wall)
            rows.append(dict(scheme=scheme, cfd_steps=steps, interval_s=T, intervals_per_tau=tau / T,
                             err_v=ev, err_u=eu, wall_s=wall))
        a, b = res["synchronous"], res["overlapped"]
        print(f"two-way interval {steps:3d} CFD steps = tau/{tau / T:<6.3g}: max error v, u synchronous "
              f"{a[0]:8.2e} {a[1]:8.2e}, overlapped {b[0]:8.2e} {b[1]:8.2e}; wall {a[2]:6.2f} s, "
              f"{b[2]:6.2f} s, ratio synchronous/overlapped {a[2] / b[2]:5.2f}", flush=True)
    benchutil.write_csv(out / "coupling-interval-twoway.csv", rows)
    return rows


def plot(out, rows, two):
    plt = benchutil.pyplot()
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.5))
    ax = axs[0]
    for force, m in (("implicit", "o-"), ("explicit", "s-")):
        sel = [r for r in rows if r[0] == force and math.isfinite(r[3])]
        ax.loglog([r[1] for r in sel], [max(r[3], 1e-16) for r in sel], m, label=f"force {force}")
    ax.set_xlabel("exchanges per particle relaxation time tau")
    ax.set_ylabel("max relative error of u - v against exp(-t/tau)")
    ax.set_title("one particle, uniform gas (analytic)", fontsize=10)
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    ax = axs[1]
    for scheme, m in (("synchronous", "o-"), ("overlapped", "s--")):
        sel = [r for r in two if r["scheme"] == scheme]
        if sel:
            ax.loglog([r["intervals_per_tau"] for r in sel], [r["err_v"] for r in sel], m,
                      label=f"{scheme}: particles")
            ax.loglog([r["intervals_per_tau"] for r in sel], [r["err_u"] for r in sel], m, alpha=0.5,
                      label=f"{scheme}: gas")
    ax.set_xlabel("exchanges per two-way relaxation time")
    ax.set_ylabel("max |mean velocity - ODE| / v0")
    ax.set_title("two-way suspension (triboGasFoam, direct path)", fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "coupling-interval.png", dpi=120)


if __name__ == "__main__":
    main()
