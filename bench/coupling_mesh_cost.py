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

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "bench"))
from coupling_paths import D, H, bed  # noqa: E402
from coupling_util import MU, RHO_G, foam_case, granular_head, run_coupled  # noqa: E402


def run(tmp, n, locate, samples, nint=20):
    nx, ny, nz = bed(n)
    L = (nx * H, ny * H, nz * H)
    dt_dem, steps = 1e-5, 10
    T = dt_dem * steps
    case = foam_case(tmp / "case", (0, 0, 0), L, (nx, ny, nz), 0.5, end=nint * T, dt=T, timeout=60)
    script = granular_head(f"0 {L[0]!r} 0 {L[1]!r} 0 {L[2]!r}", dt_dem, "neighbor 1e-4 bin") + f"""
lattice sc {H / 2!r} origin 0.5 0.5 0.5
create_atoms 1 box
set group all diameter {D} density 2500
fix cpl all cfd/coupling timeout 60
thermo_style custom step atoms f_cpl[1] f_cpl[5]
thermo_modify format float %.10g
thermo {nint * steps}
run {nint * steps}
"""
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
    ap.add_argument("--n", type=int, default=10000)
    ap.add_argument("--out", default=str(ROOT / "docs"))
    a = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        ref = run(tmp / "grid", a.n, "grid", 0)
        rows.append(ref)
        print(f"N = {ref['n']}, 1+1 ranks: grid path (divided) {1e3 * ref['t_exchange']:8.2f} ms per exchange", flush=True)
        for ns in (1, 14, 64, 256):
            r = run(tmp / f"mesh{ns}", a.n, "mesh", ns)
            rows.append(r)
            print(f"N = {r['n']}, 1+1 ranks: mesh path, {ns:3d} samples {1e3 * r['t_exchange']:8.2f} ms per exchange, "
                  f"ratio to the grid path {r['t_exchange'] / ref['t_exchange']:5.2f}", flush=True)
    out = Path(a.out)
    with open(out / "coupling-mesh-cost.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"wrote {out / 'coupling-mesh-cost.csv'}")


if __name__ == "__main__":
    main()
