#!/usr/bin/env python3
"""What the DEM time step costs the JKR contact (pair_style gran model jkr, the
particles of tests/test_pair_gran_jkr.py: r = 10 um, E = 1e8 Pa, gamma = 0.01 J/m^2, no damping):
against the steps per contact time (touch to break of an impact at 3 v_c),

  - the critical sticking velocity (bisection between stick and rebound, four
    phases of the first touching step) against the closed form sqrt(2 W / m*),
  - the hysteresis energy lost in an impact at 3 v_c against W, over eight phases
    of the first touching step (the force jumps to -8/9 F_C there),
  - the pull-off force (largest tension while pulling apart at v_c) against F_C.

  bench/jkr_timestep.py [--out docs]  -> jkr-timestep.{csv,png}
"""
import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import benchutil  # noqa: E402  (paths, driver, CSV, figures of the benches)

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
import jkr_ref as J  # noqa: E402
import test_pair_gran_jkr as T  # noqa: E402
from harness import run  # noqa: E402

FC, A0, DC = J.scales(T.GAMMA, T.R_PP, T.E_PP)
VC = J.critical_velocity(T.GAMMA, T.R_PP, T.E_PP, T.M_P / 2)
W = J.hysteresis_energy(T.GAMMA, T.R_PP, T.E_PP)


def contact_time(tmp, dt):
    """Touch (separation 0 on approach) to break (separation delta_c) at 3 v_c."""
    trace = 'fix pr all print 1 "$(step) ${sep}" file sep.txt screen no'
    out = run(T.impact_script(3 * VC, dt=dt, extra=trace), tmp / "tc")
    assert out.returncode == 0, out.stdout[-2000:]
    s = np.loadtxt(out.workdir / "sep.txt")
    touch = s[np.argmax(s[:, 1] <= 0), 0]
    after = s[:, 0] > touch
    brk = s[after][np.argmax(s[after][:, 1] > DC), 0]
    return (brk - touch) * dt


def critical_velocity(tmp, dt, phase, iters=8):
    """Bisection; the gap is shifted so that the first touching step falls at the
    given phase (0..1) of a step."""
    lo, hi = 0.8 * VC, 1.2 * VC
    for k in range(iters):
        mid = 0.5 * (lo + hi)
        sep, vr = T.impact(tmp, f"vc{k}", mid, dt=dt, gap=2e-7 + mid * dt * phase)
        if sep > DC and vr > 0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def hysteresis_errors(tmp, dt, phases=8):
    v = 3 * VC
    errs = []
    for p in range(phases):
        sep, vr = T.impact(tmp, f"w{p}", v, dt=dt, gap=2e-7 + v * dt * p / phases)
        errs.append(0.5 * (T.M_P / 2) * (v ** 2 - vr ** 2) / W - 1)
    return errs


def pull_off(tmp, dt):
    out = run(T.pull_script(v=VC, dt=dt).replace("print 20", "print 1"), tmp / "pull")
    assert out.returncode == 0, out.stdout[-2000:]
    return np.loadtxt(out.workdir / "pull.txt")[:, 1].max()


def cost_ratio(tmp, n=6, steps=3000):
    """CPU time of a run of an (n+1)^3 simple-cubic block of touching spheres (every
    sphere in 6 contacts, overlap delta_0) with model jkr against model hertz, both
    with their tangential models: what the Newton solve and the larger contact
    history cost."""
    d0 = J.zero_load_overlap(A0, T.R_PP)
    spacing = 2 * T.R_P - d0
    times = {}
    for name, model in (("hertz", "pair_style gran model hertz tangential history\npair_coeff * *\n"),
                        ("jkr", T.pair_model("jkr", "off"))):
        script = T.head(L=n * 2 * T.R_P) + model + f"""timestep 1e-9
lattice sc {spacing}
region blk block 0 {n} 0 {n} 0 {n}
create_atoms 1 region blk
set atom * diameter {2 * T.R_P} density {T.RHO}
fix integr all nve/sphere
run {steps}
"""
        out = run(script, tmp / f"cost_{name}")
        assert out.returncode == 0, out.stdout[-2000:]
        line = [l for l in out.stdout.splitlines() if l.startswith("Loop time")][-1]
        times[name] = float(line.split()[3])
    return times


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--out", default=str(ROOT / "docs"))
    a = ap.parse_args()
    t0 = time.time()
    rows = []
    with tempfile.TemporaryDirectory() as tmpd:
        tmp = Path(tmpd)
        tc = contact_time(tmp, 2.5e-10)
        print(f"contact time at 3 v_c ({3 * VC:.4f} m/s): {tc:.3e} s; v_c {VC:.5f} m/s, "
              f"W {W:.4e} J, F_C {FC:.4e} N, delta_c {DC:.4e} m", flush=True)
        for dt in (2e-8, 1e-8, 5e-9, 2e-9, 1e-9, 5e-10, 2.5e-10):
            vcs = [critical_velocity(tmp, dt, p / 4) for p in range(4)]
            we = hysteresis_errors(tmp, dt)
            po = pull_off(tmp, dt)
            row = dict(dt=dt, steps_per_contact=tc / dt, vc_rel_error_min=min(vcs) / VC - 1,
                       vc_rel_error_max=max(vcs) / VC - 1,
                       W_rel_error_min=min(we), W_rel_error_max=max(we), pulloff_rel_error=po / FC - 1)
            rows.append(row)
            print(f"dt {dt:8.1e}: {tc / dt:7.0f} steps per contact; v_c {100 * row['vc_rel_error_min']:+6.2f} .. "
                  f"{100 * row['vc_rel_error_max']:+6.2f} % (bisection +-{100 * 0.2 / 2 ** 8:.2f} %), W {100 * min(we):+6.2f} .. {100 * max(we):+6.2f} %,"
                  f" pull-off {100 * row['pulloff_rel_error']:+7.3f} %", flush=True)
        times = cost_ratio(tmp)
        print(f"cost: {7 ** 3} spheres in 6 contacts each, 3000 steps: hertz {times['hertz']:.3f} s, "
              f"jkr {times['jkr']:.3f} s, ratio jkr/hertz {times['jkr'] / times['hertz']:.2f}", flush=True)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    benchutil.write_csv(out / "jkr-timestep.csv", rows)
    plt = benchutil.pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 4))
    n = [r["steps_per_contact"] for r in rows]
    ax.loglog(n, [max(abs(r["vc_rel_error_min"]), abs(r["vc_rel_error_max"]), 1e-4) for r in rows], "o-",
              label="critical sticking velocity (worst of 4 phases)")
    ax.loglog(n, [max(abs(r["W_rel_error_min"]), abs(r["W_rel_error_max"])) for r in rows], "s-",
              label="hysteresis energy (worst of 8 phases)")
    ax.loglog(n, [max(abs(r["pulloff_rel_error"]), 1e-7) for r in rows], "^-", label="pull-off force (pulled at v_c)")
    ax.axhline(0.2 / 2 ** 8, color="grey", lw=0.8, ls=":")
    ax.annotate("bisection resolution", (n[0], 0.2 / 2 ** 8), fontsize=7, va="bottom")
    ax.set_xlabel("DEM steps per contact time (touch to break at 3 v_c)")
    ax.set_ylabel("relative error against the closed form")
    ax.legend(fontsize=8)
    ax.set_title("JKR contact: time step against error", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "jkr-timestep.png", dpi=120)
    print(f"wrote {out / 'jkr-timestep.csv'} and .png in {time.time() - t0:.0f} s")


if __name__ == "__main__":
    main()
