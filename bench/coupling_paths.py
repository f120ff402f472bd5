#!/usr/bin/python3
"""The two data paths of the coupling side by side (docs/tribocoupler.md): the coupler daemon
holding every particle (`--data-path daemon`) against the ranks exchanging point to point
(`--data-path direct`) and the overlapped direct path (`--overlap`), in real coupled runs (liggghts-tribo + triboGasFoam) of a fixed bed of
N particles (8 per cell of 2.5 d), 20 exchanges of 10 DEM steps and 1 CFD step each:

 1. time per exchange against N (1e3 to 1e5), 1 DEM + 1 CFD rank;
 2. time per exchange against ranks (1+1, 2+1, 1+2, 2+2 DEM+CFD) at N = 2e4;

the time per exchange is the DEM side's wall time inside the exchanges (fix cfd/coupling
vector [5], the slowest rank) over the exchanges; printed with the ratios daemon / direct and
direct / overlapped (per exchange and of the whole run's wall time), and written to
docs/coupling-paths.csv (--out).

  /usr/bin/python3 bench/coupling_paths.py [--out docs] [--quick]
"""
import argparse
import sys
import tempfile
import time
from pathlib import Path

import benchutil  # noqa: E402  (paths, driver, CSV, figures of the benches)

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
from coupling_util import MU, RHO_G, foam_case, granular_head, run_coupled  # noqa: E402

D = 1e-3
H = 2.5 * D


def bed(n):
    """A box of cells of 2.5 d holding about n particles, 8 per cell: (nx, ny, nz, atoms)."""
    ncell = max(1, round(n / 8))
    ny = nz = max(1, round((ncell / 4) ** (1 / 3)))
    nx = max(1, round(ncell / (ny * nz)))
    return nx, ny, nz


def bed_script(L, dt_dem, nsteps):
    """The DEM script of the bench: a simple-cubic lattice of spheres (d, 2500 kg/m^3) at H/2 in the
    box L (m), coupled, run for nsteps with one thermo row at the end."""
    return granular_head(f"0 {L[0]!r} 0 {L[1]!r} 0 {L[2]!r}", dt_dem, "neighbor 1e-4 bin") + f"""
lattice sc {H / 2!r} origin 0.5 0.5 0.5
create_atoms 1 box
set group all diameter {D} density 2500
fix cpl all cfd/coupling timeout 60
thermo_style custom step atoms f_cpl[1] f_cpl[5]
thermo_modify format float %.10g
thermo {nsteps}
run {nsteps}
"""


def run(tmp, n, path, dem_np, cfd_np, nint=20):
    nx, ny, nz = bed(n)
    L = (nx * H, ny * H, nz * H)
    dt_dem, steps = 1e-5, 10
    T = dt_dem * steps
    end = nint * T
    case = foam_case(tmp / "case", (0, 0, 0), L, (nx, ny, nz), 0.5, end=end, dt=T, timeout=60)
    script = bed_script(L, dt_dem, nint * steps)
    t0 = time.time()
    out = run_coupled(script, tmp / "run", ["--mode", "two-way", "--interval", T, "--drag", "gidaspow",
                                            "--voidfraction", "divided", "--grid", 0, 0, 0, *L, nx, ny, nz,
                                            "--rho-g", RHO_G, "--mu-g", MU, "--timeout", 60,
                                            "--data-path", "daemon" if path == "daemon" else "direct"]
                      + (["--overlap"] if path == "overlap" else []),
                      dem_np=dem_np, cfd_case=case, cfd_np=cfd_np, timeout=1800)
    wall = time.time() - t0
    if out.returncode != 0:
        raise SystemExit(out.runner[-2000:] + out.coupler[-2000:])
    last = out.thermo()[-1]
    return dict(n=int(last["Atoms"]), path=path, dem=dem_np, cfd=cfd_np,
                t_exchange=last["cpl[5]"] / max(last["cpl[1]"], 1), wall=wall)


PATHS = ("daemon", "direct", "overlap")


def report(r, dn, cn):
    t = {p: r[p]["t_exchange"] for p in PATHS}
    print(f"N = {r['direct']['n']:7d}, {dn}+{cn} ranks: per exchange daemon {1e3 * t['daemon']:8.2f} ms, "
          f"direct {1e3 * t['direct']:8.2f} ms, overlapped {1e3 * t['overlap']:8.2f} ms; ratios daemon/direct "
          f"{t['daemon'] / t['direct']:5.2f}, direct/overlapped {t['direct'] / t['overlap']:5.2f} "
          f"(wall {r['direct']['wall'] / r['overlap']['wall']:5.2f})", flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--out", default=str(ROOT / "docs"))
    ap.add_argument("--quick", action="store_true", help="1e3 and 1e4 particles only, ranks 1+1 and 2+2")
    a = ap.parse_args()
    rows = []
    sizes = (1000, 10000) if a.quick else (1000, 10000, 100000)
    ranks = ((1, 1), (2, 2)) if a.quick else ((1, 1), (2, 1), (1, 2), (2, 2))
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for n in sizes:
            r = {p: run(tmp / f"{n}-{p}", n, p, 1, 1) for p in PATHS}
            rows += r.values()
            report(r, 1, 1)
        for dn, cn in ranks:
            r = {p: run(tmp / f"r{dn}{cn}-{p}", 20000, p, dn, cn) for p in PATHS}
            rows += r.values()
            report(r, dn, cn)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    benchutil.write_csv(out / "coupling-paths.csv", rows)
    print(f"wrote {out / 'coupling-paths.csv'}")


if __name__ == "__main__":
    main()
