#!/usr/bin/env python3
"""How the time per step grows with the number of charged particles and with ranks.

Each electrostatics method on the duct-like configuration of bench/electro_accuracy.py at its
density (60 um particles, |q| = 0.2..1 q_sat, 80 % of one sign, gap L = 2 mm, width 2 mm,
5000 particles per 80 mm of length): the length grows with the number of particles N, so
that the particles within a cutoff stay the same.  Methods: fix electro/coulomb (cutoff
3 L), fix electro/plates method paper (nim 2) and method converged (tol 1e-6), fix
electro/ewald (the same box periodic, accuracy 1e-11 N, about 0.5 % of the mean force,
cutoff 1 mm).  Time per step is the fix's own timer per evaluation, wall and CPU time
(slowest rank; on a machine shared with other jobs the CPU time is the measure, the wall time
also counts the waits for a core), the pair list built once at setup and kept (the particles
do not move: no time integration), on 1 and 2 ranks (cut along the duct; 2 ranks' CPU time
includes MPI's busy waiting for the other rank).  Then the coupler (the real tribocoupler daemon, analytic
gas, divided void fraction) per coupling interval against the number of particles, by
bench/coupling_bench.py.  Prints the times, the ratios 2 ranks / 1 rank and the growth
exponent b of t = a N^b (least squares over the measured N) of each.

  bench/electro_scaling.py [--quick] [--out docs]   -> electro-scaling.{csv,png}
  bench/electro_scaling.py --instructions [--nmax 10000] [--out docs] -> electro-scaling-ir.csv
     instructions per evaluation under valgrind instead of time (a loaded machine): the
     difference of a run of one step and one of none (the list build at setup cancels), on 1
     rank and on 2 ranks (the larger rank) at the largest N; no coupler
     --quick: N = 1e3, 3e3, 1e4 (2 ranks at 1e4 only), coupler 1e3 and 1e4
     default: N = 1e3 .. 1e5, 2 ranks at each N, coupler 1e3 .. 1e5

The driver is build/bin/liggghts-tribo, or $TRIBO_LIGGGHTS.
"""
import argparse
import csv
import math
import re
import subprocess
import tempfile
from pathlib import Path

import numpy as np

import benchutil  # noqa: E402  (paths, driver, CSV, figures of the benches)
from tribocoupler.argtypes import integer  # noqa: E402

import electro_run  # noqa: E402  (the driver of the electro benches)

ROOT = Path(__file__).resolve().parent.parent
L, W, LEN5000, R, QSAT = 2e-3, 2e-3, 80e-3, 30e-6, 3.05e-13

METHODS = [
    ("coulomb", "fix el all electro/coulomb cutoff {rc}".format(rc=3 * L), "f"),
    ("plates paper", f"fix el all electro/plates axis y lo 0 hi {L} method paper", "f"),
    ("plates converged", f"fix el all electro/plates axis y lo 0 hi {L} method converged tol 1e-6", "f"),
    ("ewald", "fix el all electro/ewald accuracy 1e-11 cutoff 1e-3", "p"),
]


def fft_size(n):
    """The smallest m >= n with no prime factors but 2, 3, 5 (as the fix chooses its mesh)."""
    m = max(n, 1)
    while True:
        r = m
        for f in (2, 3, 5):
            while r % f == 0:
                r //= f
        if r == 1:
            return m
        m += 1


def ewald_fixes(work, ns):
    """electro/ewald at each N with the splitting and the mesh spacing the fix chooses for the
    smallest N at accuracy 1e-11 N (the same accuracy at the same density: the mesh grows with
    the length, beyond the 1024 points per axis the automatic choice allows)."""
    fix = METHODS[-1][1]
    (work / "in.probe").write_text(script(f"data.{ns[0]}", fix, "p", 0, ""))
    out = subprocess.run(benchutil.driver_cmd("in.probe", electro_run.DRIVER),
                         cwd=work, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                         errors="replace", timeout=3600).stdout
    m = re.search(r"mesh (\d+) x (\d+) x (\d+), alpha (\S+) 1/m", out)
    if not m:
        raise SystemExit(f"no P3M parameters in the output:\n{out[-3000:]}")
    nx, ny, nz, alpha = int(m.group(1)), int(m.group(2)), int(m.group(3)), float(m.group(4))
    fixes = {}
    for n in ns:
        mz = fft_size(math.ceil(nz * n / ns[0]))
        if mz <= 4096:   # the fix's largest mesh per axis
            fixes[n] = f"fix el all electro/ewald cutoff 1e-3 alpha {alpha!r} mesh {nx} {ny} {mz}"
        else:
            print(f"ewald at N = {n}: skipped, its mesh would need {mz} points along the duct (at most 4096)")
    return fixes


def data_file(path, n, seed=1):
    """n particles at random in a duct of length 80 mm n / 5000 (overlaps allowed: nothing
    moves, the forces of overlapping pairs are clamped at contact); a LAMMPS data file."""
    rng = np.random.default_rng(seed)
    length = LEN5000 * n / 5000
    x = rng.uniform([-W / 2 + R, R, 0.0], [W / 2 - R, L - R, length], (n, 3))
    q = QSAT * rng.uniform(0.2, 1.0, n) * rng.choice([-1, 1], n, p=[0.2, 0.8])
    lines = ["duct-like charges", "", f"{n} atoms", "1 atom types", "",
             f"{-W / 2} {W / 2} xlo xhi", f"{-0.1 * L} {1.1 * L} ylo yhi",
             f"{-0.01 * length} {1.01 * length} zlo zhi", "", "Atoms", ""]
    lines += [f"{k + 1} 1 {p[0]!r} {p[1]!r} {p[2]!r} {2 * R} 1050 {qk!r}" for k, (p, qk) in enumerate(zip(x, q))]
    path.write_text("\n".join(lines) + "\n")


def script(data, fix, bnd, steps, procs):
    return electro_run.granular_head(f"{bnd} {bnd} {bnd}", f"{procs}\nread_data {data}", [3e9], [0.35], 0.97,
                                     0.46, 2e-5) + f"{fix}\nrun {steps}\n"


def time_per_step(work, n, fix, bnd, steps, nprocs):
    """The fix's wall and CPU time per evaluation, s (slowest rank)."""
    tag = f"{n}_{nprocs}_{abs(hash(fix)) % 10**6}"
    (work / f"in.{tag}").write_text(script(f"data.{n}", fix, bnd, steps,
                                           "processors 1 1 2" if nprocs == 2 else ""))
    cmd = benchutil.driver_cmd(f"in.{tag}", electro_run.DRIVER)
    if nprocs > 1:
        # a waiting rank yields its core (on a shared machine it would spin in MPI and count the
        # other rank's waits for a core as its own CPU time)
        cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "--mca", "mpi_yield_when_idle", "1",
               "-np", str(nprocs)] + cmd
    out = subprocess.run(cmd, cwd=work, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                         errors="replace", timeout=7200).stdout
    m = re.search(r"electro/\w+: (\S+) s in (\d+) evaluations.*?CPU time (\S+) s", out)
    if "ERROR" in out or not m:
        raise SystemExit(f"run failed ({fix}, N {n}, {nprocs} ranks):\n{out[-3000:]}")
    return float(m.group(1)) / int(m.group(2)), float(m.group(3)) / int(m.group(2))


def instructions_per_step(work, n, fix, bnd, nprocs):
    """Instructions of one evaluation of the fix (the larger rank), by valgrind callgrind."""
    ir = []
    for steps in (0, 1):
        tag = f"ir{n}_{nprocs}_{steps}_{abs(hash(fix)) % 10**6}"
        (work / f"in.{tag}").write_text(script(f"data.{n}", fix, bnd, steps,
                                               "processors 1 1 2" if nprocs == 2 else ""))
        cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file=cg.{tag}.%p",
               "--toggle-collect=LAMMPS_NS::FixElectroBase::evaluate*",
               *benchutil.driver_cmd(f"in.{tag}", electro_run.DRIVER)]
        if nprocs > 1:
            cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(nprocs)] + cmd
        p = subprocess.run(cmd, cwd=work, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                           errors="replace", timeout=7200)
        if p.returncode != 0 or "ERROR" in p.stdout:
            raise SystemExit(f"valgrind run failed ({fix}, N {n}):\n{p.stdout[-3000:]}")
        per_rank = []
        for f in sorted(work.glob(f"cg.{tag}.*")):
            m = re.search(r"^summary:\s*(\d+)", f.read_text(), re.M)
            per_rank.append(int(m.group(1)))
            f.unlink()
        ir.append(per_rank)
    return max(b - a for a, b in zip(sorted(ir[0]), sorted(ir[1])))


def instructions_main(a):
    ns = [n for n in (1000, 3000, 10000, 30000, 100000) if n <= a.nmax]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for n in ns:
            data_file(work / f"data.{n}", n)
        print(f"{'method':18s} {'N':>7s} {'ranks':>5s} {'instructions':>14s} {'per particle':>13s} "
              f"{'2 ranks/1':>9s}", flush=True)
        for name, fix, bnd in METHODS:
            for n in ns:
                i1 = instructions_per_step(work, n, fix, bnd, 1)
                rows.append((name, n, 1, i1))
                line = f"{name:18s} {n:7d} {1:5d} {i1:14.4g} {i1 / n:13.4g}"
                if n == ns[-1]:
                    i2 = instructions_per_step(work, n, fix, bnd, 2)
                    rows.append((name, n, 2, i2))
                    line += f"\n{name:18s} {n:7d} {2:5d} {i2:14.4g} {i2 / n:13.4g} {i2 / i1:9.3f}"
                print(line, flush=True)
    print("growth exponent b of instructions = a N^b (1 rank):")
    for name, _, _ in METHODS:
        sel = [r for r in rows if r[0] == name and r[2] == 1]
        print(f"  {name:18s} b = {exponent([r[1] for r in sel], [r[3] for r in sel]):.2f} "
              f"(N = {sel[0][1]} .. {sel[-1][1]})")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    benchutil.write_csv(out / "electro-scaling-ir.csv", rows,
                        ["method", "n_particles", "ranks", "instructions_per_step"])


def exponent(ns, ts):
    ns, ts = np.asarray(ns, float), np.asarray(ts, float)
    ok = np.isfinite(ts) & (ts > 0)
    if ok.sum() < 2:
        return float("nan")
    return float(np.polyfit(np.log(ns[ok]), np.log(ts[ok]), 1)[0])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=str(ROOT / "docs"))
    ap.add_argument("--steps", type=integer, default=3, help="timed steps per run (default 3)")
    ap.add_argument("--instructions", action="store_true", help="count instructions under valgrind")
    names = [m[0] for m in METHODS] + ["coupler"]
    ap.add_argument("--methods", default=",".join(names),
                    help="comma-separated subset of: " + ", ".join(names) + " (default all)")
    ap.add_argument("--keep", help="an earlier electro-scaling.csv: its rows of the methods not run now "
                                   "join this run's in the table, the fit and the plot")
    ap.add_argument("--nmax", type=integer, default=10000, help="--instructions: the largest N (default 1e4)")
    a = ap.parse_args()
    a.methods = [m.strip() for m in a.methods.split(",")]
    for m in a.methods:
        if m not in names:
            raise SystemExit(f"--methods: unknown method '{m}' (known: {', '.join(names)})")
    if a.instructions:
        instructions_main(a)
        return
    ns = [1000, 3000, 10000] if a.quick else [1000, 3000, 10000, 30000, 100000]
    two_at = ns[-1:] if a.quick else ns
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for n in ns:
            data_file(work / f"data.{n}", n)
        print(f"{'method':18s} {'N':>7s} {'ranks':>5s} {'wall ms/step':>12s} {'CPU ms/step':>11s} "
              f"{'CPU us/particle':>15s} {'2 ranks/1 (CPU)':>15s}", flush=True)
        for name, fix0, bnd in METHODS:
            if name not in a.methods:
                continue
            fixes = ewald_fixes(work, ns) if name == "ewald" else {n: fix0 for n in ns}
            for n in [n for n in ns if n in fixes]:
                fix = fixes[n]
                t1, c1 = time_per_step(work, n, fix, bnd, a.steps, 1)
                rows.append((name, n, 1, t1 * 1e3, c1 * 1e3))
                line = f"{name:18s} {n:7d} {1:5d} {t1 * 1e3:12.3f} {c1 * 1e3:11.3f} {c1 / n * 1e6:15.3f}"
                if n in two_at:
                    t2, c2 = time_per_step(work, n, fix, bnd, a.steps, 2)
                    rows.append((name, n, 2, t2 * 1e3, c2 * 1e3))
                    line += (f"\n{name:18s} {n:7d} {2:5d} {t2 * 1e3:12.3f} {c2 * 1e3:11.3f} "
                             f"{c2 / n * 1e6:15.3f} {c2 / c1:15.3f}")
                print(line, flush=True)
        # the coupler, by coupling_bench's measurement (one DEM rank, the real daemon)
        import coupling_bench
        cn = [1000, 10000] if a.quick else [1000, 10000, 100000]
        for n in (cn if "coupler" in a.methods else []):
            sub = work / f"cpl{n}"
            sub.mkdir()
            rt, tc = coupling_bench.coupler_per_interval(n, "divided", sub, nint=20 if n <= 10000 else 6)
            rows.append(("coupler", n, 1, rt * 1e3, float("nan")))
            print(f"{'coupler':18s} {n:7d} {1:5d} {rt * 1e3:12.3f} {'':11s} {'':15s}   "
                  f"(wall per coupling interval; the daemon's compute {tc * 1e3:.3f} ms)", flush=True)
    if a.keep:
        with open(a.keep, newline="") as fh:
            kept = [(r[0], int(r[1]), int(r[2]), float(r[3]), float(r[4])) for r in list(csv.reader(fh))[1:]
                    if r[0] not in a.methods]
        print(f"kept from {a.keep}: the rows of {', '.join(sorted(set(r[0] for r in kept)))}")
        rows = kept + rows
        order = {name: k for k, name in enumerate(names)}
        rows.sort(key=lambda r: (order[r[0]], r[1], r[2]))
        print("growth exponent b of t = a N^b, 1 rank (electrostatics: CPU time; coupler: wall time):")
    expo = {}
    col = lambda name: 3 if name == "coupler" else 4
    for name in [m[0] for m in METHODS] + ["coupler"]:
        sel = [r for r in rows if r[0] == name and r[2] == 1]
        if not sel:
            continue
        expo[name] = exponent([r[1] for r in sel], [r[col(name)] for r in sel])
        wall = exponent([r[1] for r in sel], [r[3] for r in sel])
        sel2 = [r for r in rows if r[0] == name and r[2] == 2]
        extra = f", wall time {wall:.2f}" if name != "coupler" else ""
        if len(sel2) >= 2:
            extra += f", 2 ranks (CPU) {exponent([r[1] for r in sel2], [r[4] for r in sel2]):.2f}"
        print(f"  {name:18s} b = {expo[name]:.2f} (N = {sel[0][1]} .. {sel[-1][1]}){extra}")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    benchutil.write_csv(out / "electro-scaling.csv", rows,
                        ["method", "n_particles", "ranks", "wall_ms_per_step", "cpu_ms_per_step"])
    plt = benchutil.pyplot()
    fig, ax = plt.subplots(figsize=(7, 5))
    for (name, _, _), marker in zip(METHODS + [("coupler", "", "")], "osD^v"):
        for ranks, style in ((1, "-"), (2, "--")):
            sel = [r for r in rows if r[0] == name and r[2] == ranks]
            if not sel:
                continue
            lab = f"{name}, {ranks} rank{'s' if ranks > 1 else ''}"
            if ranks == 1 and name in expo:
                lab += f" (b = {expo[name]:.2f})"
            ax.loglog([r[1] for r in sel], [r[col(name)] for r in sel], marker + style, label=lab,
                      mfc="none" if ranks == 2 else None)
    nref = np.array([ns[0], ns[-1]], float)
    ax.set_xlabel("charged particles N (coupler: particles)")
    ax.set_ylabel("CPU time per step, ms (coupler: wall time per coupling interval)")
    ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    ax.set_xlim(nref[0] / 1.5, max(nref[1], 1e5 if not a.quick else nref[1]) * 1.5)
    fig.tight_layout()
    fig.savefig(out / "electro-scaling.png", dpi=120)


if __name__ == "__main__":
    main()
