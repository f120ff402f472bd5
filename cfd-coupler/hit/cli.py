"""Command line of the HIT gas: `python3 -m hit run ...` (with cfd-coupler/ on PYTHONPATH) or
`cfd-coupler/hit/cli.py run ...`.  See docs/hit.md."""
import argparse
import math
import sys
import time
from pathlib import Path

if __package__ in (None, ""):                      # run as a script
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    __package__ = "hit"

from hit.solver import HIT, SCHEMES          # noqa: E402
from hit.spectral import BACKENDS, DEALIAS   # noqa: E402
from hit.output import RunFile, write_vtk    # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from tribocoupler.argtypes import number as _num   # noqa: E402


PHYSICS = {"n": 32, "length": 2 * math.pi, "nu": 0.01, "rho": 1.0, "power": 0.1, "kf": 5.0, "cfl": 0.5,
           "dt": 0.01, "scheme": "rk3", "dealias": "sphere", "energy": 0.5, "seed": 12345, "fft": "auto"}


def parser():
    p = argparse.ArgumentParser(prog="hit", description="forced homogeneous isotropic turbulence")
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run (or continue) a DNS", description="defaults: " + ", ".join(
        f"--{k} {v:.6g}" if isinstance(v, float) else f"--{k} {v}" for k, v in PHYSICS.items()))
    r.add_argument("--out", required=True, help="output directory (run.h5, checkpoint.h5, *.vtk)")
    r.add_argument("--n", type=_num(int, 4), default=None, help="nodes per side (even)")
    r.add_argument("--length", type=_num(float, 0, True), default=None, help="box side, m")
    r.add_argument("--nu", type=_num(float, 0, True), default=None, help="kinematic viscosity, m^2/s")
    r.add_argument("--rho", type=_num(float, 0, True), default=None, help="gas density, kg/m^3")
    r.add_argument("--power", type=_num(float, 0), default=None, help="injected power, W/kg")
    r.add_argument("--kf", type=_num(float, 0, True), default=None, help="forcing band |n| <= kf")
    r.add_argument("--cfl", type=_num(float, 0), default=None, help="Courant number (0: fixed --dt)")
    r.add_argument("--dt", type=_num(float, 0, True), default=None, help="fixed step or its bound, s")
    r.add_argument("--scheme", choices=SCHEMES, default=None, help="default rk3")
    r.add_argument("--dealias", choices=DEALIAS, default=None, help="default sphere")
    r.add_argument("--energy", type=_num(float, 0, True), default=None,
                   help="initial kinetic energy, m^2/s^2 (random field)")
    r.add_argument("--seed", type=_num(int, 0), default=None)
    r.add_argument("--t-end", type=_num(float, 0, True), required=True, help="end time, s")
    r.add_argument("--stats-every", type=_num(float, 0, True), default=0.1, help="s")
    r.add_argument("--fields-every", type=_num(float, 0), default=0.0, help="s (0: only at the end)")
    r.add_argument("--restart", help="continue from this checkpoint (its parameters are used)")
    r.add_argument("--workers", type=_num(int, 1), default=1, help="FFT threads")
    r.add_argument("--fft", choices=BACKENDS, default=None, help="FFT library (default auto)")
    r.add_argument("--quiet", action="store_true")
    return p


def run(a):
    given = [k for k in PHYSICS if getattr(a, k) is not None]
    if a.restart and given:
        raise SystemExit(f"hit run: --{given[0].replace('_', '-')} cannot be combined with --restart "
                         "(the checkpoint's parameters are used)")
    for k, v in PHYSICS.items():
        if getattr(a, k) is None:
            setattr(a, k, v)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    if a.restart:
        h = HIT.load_checkpoint(a.restart, workers=a.workers)
    else:
        try:
            h = HIT(n=a.n, length=a.length, nu=a.nu, rho=a.rho, power=a.power, kf=a.kf, cfl=a.cfl,
                    dt=a.dt, scheme=a.scheme, dealias=a.dealias, workers=a.workers, backend=a.fft)
        except ValueError as e:
            raise SystemExit(f"hit run: {e}")
        h.random_field(a.energy, seed=a.seed)
    if a.t_end <= h.t:
        raise SystemExit(f"hit run: --t-end {a.t_end} is not after the checkpoint's time {h.t}")
    rf = RunFile(out / "run.h5", h)
    rf.stats(h)
    rf.spectrum(h)
    t0 = time.perf_counter()
    steps0 = h.step_count
    next_field = h.t + a.fields_every if a.fields_every > 0 else math.inf
    while h.t < a.t_end:
        h.advance(min(a.stats_every, a.t_end - h.t))
        s = rf.stats(h)
        rf.spectrum(h)
        if h.t >= next_field * (1 - 1e-12):
            rf.fields(h)
            write_vtk(out / f"velocity_{h.step_count:08d}.vtk", h)
            next_field += a.fields_every
        if not a.quiet:
            print(f"t {h.t:9.4f} step {h.step_count:7d} dt {h.last_dt:.3e} q {s['q']:.4e} eps {s['eps']:.4e} "
                  f"Re_lambda {s.get('Re_lambda', 0):6.2f} kmax_eta {s.get('kmax_eta', 0):.3f}", flush=True)
    rf.fields(h)
    write_vtk(out / "velocity_final.vtk", h)
    rf.f.attrs["cost_per_step_s"] = (time.perf_counter() - t0) / max(1, h.step_count - steps0)
    rf.close()
    h.save_checkpoint(out / "checkpoint.h5")
    return 0


def main(argv=None):
    a = parser().parse_args(argv)
    if a.cmd == "run":
        return run(a)
    return 2


if __name__ == "__main__":
    sys.exit(main())
