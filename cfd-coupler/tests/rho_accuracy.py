#!/usr/bin/env python3
"""Accuracy against cost of triboRhoGasFoam, and the paper's pulse (docs).

    rho_accuracy.py [--out DIR] [--work DIR] [--quick]

Runs the cases of cfd-coupler/cases/rho-* with the built solver (after
setup-openfoam.sh and with openfoam-env.sh sourced):

  * rho-shocktube at 50/100/200/400 cells (dt 1e-5 s) and at 200 cells with
    dt 2e-5, 1e-5, 5e-6 s: L1 errors of rho, u, p against the exact Riemann
    solution, CPU seconds;
  * rho-nozzle with 10/20/40 cells across the exit (dt 2e-6, 1e-6, 5e-7 s):
    exit speed and mass flow against the isentropic expansion 1.5 -> 1 bar;
  * rho-nozzle over the whole pulse (25 ms): the exit speed against time.

Writes DIR/triboRhoGasFoam-accuracy.csv/.png and
DIR/triboRhoGasFoam-pulse.csv/.png (default DIR: docs/).  --quick skips the
400-cell shock tube, the 40-cell nozzle and the pulse.  Not a test: the
checks are in run_solver_checks.sh.
"""
import argparse
import csv
import os
import re
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.dirname(HERE))
import check_results as cr  # noqa: E402
from tribocoupler.foamlog import solver_cpu  # noqa: E402

CASES = os.path.join(os.path.dirname(HERE), "cases")
ROOT = os.path.dirname(os.path.dirname(HERE))
NOZZLE = dict(cp=1005.0, p0=1.5e5, T0=298.15, pe=1e5, area=1e-6)


def sh(cmd, cwd, log):
    with open(os.path.join(cwd, log), "w") as fh:
        r = subprocess.run(cmd, cwd=cwd, stdout=fh, stderr=subprocess.STDOUT, timeout=1800)
    if r.returncode != 0:
        raise SystemExit("%s failed in %s (see %s)" % (cmd[0], cwd, log))


def setkey(path, key, value):
    with open(path) as fh:
        text = fh.read()
    new, n = re.subn(r"(?m)^(\s*%s)\s+[^;]*;" % re.escape(key), r"\g<1> %s;" % value, text)
    if n == 0:
        raise SystemExit("no key %s in %s" % (key, path))
    with open(path, "w") as fh:
        fh.write(new)


def cpu_seconds(case):
    with open(os.path.join(case, "log.triboRhoGasFoam")) as fh:
        return solver_cpu(fh.read())


def copy_case(name, work, tag):
    d = os.path.join(work, tag)
    shutil.rmtree(d, ignore_errors=True)
    shutil.copytree(os.path.join(CASES, name), d)
    return d


def sod(work, nx, dt):
    d = copy_case("rho-shocktube", work, "sod_%d_%g" % (nx, dt))
    setkey(os.path.join(d, "system", "blockMeshDict"), "nx", nx)
    setkey(os.path.join(d, "system", "controlDict"), "deltaT", dt)
    sh(["blockMesh"], d, "log.blockMesh")
    sh(["setFields"], d, "log.setFields")
    sh(["postProcess", "-func", "writeCellCentres", "-time", "0"], d, "log.cellCentres")
    sh(["triboRhoGasFoam"], d, "log.triboRhoGasFoam")
    _, _, _, _, _, l1 = cr.sod_errors(d, 1005.0)
    return l1, cpu_seconds(d)


def nozzle(work, n, dt, end=None):
    d = copy_case("rho-nozzle", work, "nozzle_%d_%g_%s" % (n, dt, end))
    setkey(os.path.join(d, "system", "blockMeshDict"), "n", n)
    setkey(os.path.join(d, "system", "blockMeshDict"), "n2", 2 * n)
    cd = os.path.join(d, "system", "controlDict")
    setkey(cd, "deltaT", dt)
    with open(cd) as fh:
        text = fh.read()
    # the function objects every 10 us (indented entries), fields as in the case
    text = re.sub(r"(?m)^(        writeInterval)\s+\d+;", r"\g<1> %d;" % round(1e-5 / dt), text)
    if end is not None:
        text = re.sub(r"(?m)^endTime\s+[^;]*;", "endTime         %g;" % end, text)
        text = re.sub(r"(?m)^writeInterval\s+[^;]*;", "writeInterval   0.005;", text)
    with open(cd, "w") as fh:
        fh.write(text)
    sh(["blockMesh"], d, "log.blockMesh")
    sh(["triboRhoGasFoam"], d, "log.triboRhoGasFoam")
    return d, cpu_seconds(d)


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=os.path.join(ROOT, "docs"))
    ap.add_argument("--work", default=None)
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv[1:])
    work = args.work or tempfile.mkdtemp(prefix="rho-accuracy.")
    os.makedirs(work, exist_ok=True)

    rows = []
    for nx in (50, 100, 200) + (() if args.quick else (400,)):
        l1, cpu = sod(work, nx, 1e-5)
        rows.append(["sod", "cells", nx, 1e-5, cpu, l1[0], l1[1], l1[2]])
        print("sod %4d cells dt 1e-5: L1 rho %.4f u %.4f p %.4f, %.2f s" % (nx, l1[0], l1[1], l1[2], cpu))
    for dt in (2e-5, 5e-6):
        l1, cpu = sod(work, 200, dt)
        rows.append(["sod", "dt", 200, dt, cpu, l1[0], l1[1], l1[2]])
        print("sod  200 cells dt %g: L1 rho %.4f u %.4f p %.4f, %.2f s" % (dt, l1[0], l1[1], l1[2], cpu))
    for n, dt in ((10, 2e-6), (20, 1e-6)) + (() if args.quick else ((40, 5e-7),)):
        d, cpu = nozzle(work, n, dt)
        r = cr.nozzle_result(d, **NOZZLE)
        rows.append(["nozzle", "cells", n, dt, cpu, r["err_u"], r["err_m"], r["u"]])
        print("nozzle %2d cells dt %g: exit %.1f m/s (err %.4f), mass flow err %.4f, %.2f s"
              % (n, dt, r["u"], r["err_u"], r["err_m"], cpu))
    with open(os.path.join(args.out, "triboRhoGasFoam-accuracy.csv"), "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["case", "knob", "cells", "dt_s", "cpu_s",
                    "sod_L1_rho|nozzle_err_u", "sod_L1_u|nozzle_err_mdot", "sod_L1_p|nozzle_u_m_per_s"])
        w.writerows(rows)

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    for knob, mk in (("cells", "o-"), ("dt", "s--")):
        sel = [r for r in rows if r[0] == "sod" and (r[1] == knob or (knob == "dt" and r[2] == 200 and r[3] == 1e-5))]
        sel.sort(key=lambda r: r[4])
        for k, name in ((5, "rho"), (6, "u"), (7, "p")):
            ax[0].loglog([r[4] for r in sel], [r[k] for r in sel], mk,
                         label="L1(%s), %s" % (name, "cells 50-400" if knob == "cells" else "dt at 200 cells"))
    ax[0].set_xlabel("CPU time [s]")
    ax[0].set_ylabel("L1 error (relative)")
    ax[0].set_title("Sod shock tube vs exact Riemann solution, t = 7 ms")
    ax[0].legend(fontsize=7)
    sel = [r for r in rows if r[0] == "nozzle"]
    ax[1].loglog([r[4] for r in sel], [r[5] for r in sel], "o-", label="exit speed")
    ax[1].loglog([r[4] for r in sel], [r[6] for r in sel], "s-", label="mass flow")
    for r in sel:
        ax[1].annotate("%d cells" % r[2], (r[4], r[5]), fontsize=7)
    ax[1].set_xlabel("CPU time [s] (0.5 ms of the pulse)")
    ax[1].set_ylabel("relative error vs isentropic 1.5 -> 1 bar")
    ax[1].set_title("nozzle jet")
    ax[1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(args.out, "triboRhoGasFoam-accuracy.png"), dpi=110)

    if args.quick:
        return 0
    d, cpu = nozzle(work, 10, 2e-6, end=0.025)
    base = os.path.join(d, "postProcessing")
    t_u = [(r[0], r[1]) for r in _series(base, "outletU")]
    t_m = dict((round(r[0], 9), r[1]) for r in _series(base, "outletMass"))
    exact = cr.nozzle_result(d, **NOZZLE)["exact"]
    with open(os.path.join(args.out, "triboRhoGasFoam-pulse.csv"), "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t_s", "exit_u_m_per_s", "exit_mdot_kg_per_s"])
        for t, u in t_u:
            w.writerow([t, u, t_m.get(round(t, 9), "")])
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot([1e3 * t for t, _ in t_u], [u for _, u in t_u], label="triboRhoGasFoam, exit (area average)")
    ax.axhline(exact["u"], ls="--", color="k", label="isentropic 1.5 -> 1 bar: %.1f m/s" % exact["u"])
    ax.axhline(200, ls=":", color="r", label="paper: jets > 200 m/s")
    ax.set_xlabel("t [ms]")
    ax.set_ylabel("jet speed [m/s]")
    ax.set_title("inlet total pressure 1 -> 1.5 bar in 0.1 ms, held to 20 ms (CPU %.0f s)" % cpu,
                 fontsize=8)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(args.out, "triboRhoGasFoam-pulse.png"), dpi=110)
    print("pulse: 25 ms in %.1f s CPU; exit speed at 10 ms %.2f m/s" %
          (cpu, min(t_u, key=lambda r: abs(r[0] - 0.01))[1]))
    return 0


def _series(base, name):
    d = os.path.join(base, name)
    rows = []
    for sub in sorted(os.listdir(d), key=float):
        for f in sorted(os.listdir(os.path.join(d, sub))):
            if f.endswith(".dat"):
                rows += cr.read_dat(os.path.join(d, sub, f))
    return rows


if __name__ == "__main__":
    sys.exit(main(sys.argv))
