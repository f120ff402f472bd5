#!/usr/bin/env python3
"""What periodic Coulomb accuracy costs in time: fix electro/ewald, every knob, and LAMMPS
side by side on the same charges.

N like charges (the turbulence paper's case: one sign, 0.5-1 x 1e-13 C) at random in a
periodic 1 mm box. The reference forces are a plain Ewald sum in numpy (tests/ewald_ref.py,
converged to round-off). Each knob is varied with the others at their defaults (order 5,
mesh and splitting chosen by the fix from 'accuracy'): the requested accuracy, the order,
the mesh (at a fixed splitting), the update interval (on moving charges: the force held
since the last evaluation against the fresh one). Times are the fix's own timer per
evaluation (per step for 'every'); the real-space cutoff at accuracy 1e-4, beside LAMMPS pppm
at the same cutoff. Then LAMMPS (Debian `lammps`, installed if missing:
pair_style coul/long with pair_modify table 0 + kspace_style pppm, and ewald, with
kspace_modify force ACC, units si)
on the same charges at the same requested accuracies: errors against the same reference,
time of pair + kspace per step, and the ratio; and with LAMMPS forced to our splitting,
mesh and order, the largest difference of the forces. The paper's image-box sum
('images 2') is timed and its bias printed.

  bench/ewald_accuracy.py [--n 2000] [--out docs]   -> ewald-accuracy.{csv,png}
  bench/ewald_accuracy.py --instructions             -> instructions per step of ours and of LAMMPS
      pppm (pair + kspace) at accuracy 1e-4 and the cutoffs 0.1-0.28 mm, under valgrind (no files)
"""
import argparse
import csv
import math
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

import benchutil  # noqa: E402  (paths, driver, CSV, figures of the benches)
from tribocoupler.argtypes import finite, integer  # noqa: E402

import electro_run  # noqa: E402  (the one run of an electro fix for these benches)

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
from ewald_ref import ewald, surface_term  # noqa: E402

L, RAD = 1e-3, 10e-6         # box edge; particle radius (no two overlap: nothing is clamped)


def configuration(n, seed=1):
    """n like charges at random in the box, no two closer than 2 RAD (periodically)."""
    rng = np.random.default_rng(seed)
    pts = []
    while len(pts) < n:
        p = rng.uniform(0, L, 3)
        if pts:
            d = np.asarray(pts) - p
            d -= L * np.round(d / L)
            if np.min(np.sum(d * d, axis=1)) < (2 * RAD) ** 2:
                continue
        pts.append(p)
    return np.array(pts), rng.uniform(0.5, 1.0, n) * 1e-13


def head(x, q, vel=False):
    lines = [electro_run.granular_head("p p p", f"region reg block 0 {L!r} 0 {L!r} 0 {L!r} units box\ncreate_box 1 reg",
                                       [70e9], [0.22], 0.9, 0.5, 1e-5)]
    if vel:   # about 1 m/s: 1e-7 m per step; no contacts (dt is far above their time scale)
        lines.append("neigh_modify exclude type 1 1")
    lines += electro_run.charged_atoms(x, q, 2 * RAD, 2500, vz=0.0 if vel else None)
    return "\n".join(lines) + "\n"


def run_fix(work, base, fix, steps, tag, dump_every=None):
    out, t = electro_run.run_fix(work, base, fix, steps, tag, dump_every)
    p = re.search(r"mesh (\d+) x (\d+) x (\d+), alpha (\S+) 1/m", out)
    info = {"mesh": int(p.group(1)), "alpha": float(p.group(4))} if p else {"mesh": 0, "alpha": float("nan")}
    return t, info


def rms(f):
    return float(np.sqrt(np.mean(np.sum(f ** 2, axis=1))))


def lammps(work, x, q, kspace, rc, steps, tag, modify="", repeats=1):
    """The fastest of `repeats` runs."""
    best = None
    for _ in range(repeats):
        r = lammps_once(work, x, q, kspace, rc, steps, tag, modify)
        best = r if best is None or r[1] < best[1] else best
    return best


def lammps_once(work, x, q, kspace, rc, steps, tag, modify=""):
    """Forces and (pair + kspace) time per step of LAMMPS on the same charges."""
    data = [f"LAMMPS data\n\n{len(q)} atoms\n1 atom types\n\n0 {L!r} xlo xhi\n0 {L!r} ylo yhi\n0 {L!r} zlo zhi\n",
            "Masses\n\n1 1.0\n\nAtoms # charge\n"]
    data += [f"{k} 1 {qk!r} {p[0]!r} {p[1]!r} {p[2]!r}" for k, (p, qk) in enumerate(zip(x, q), 1)]
    (work / f"{tag}.data").write_text("\n".join(data) + "\n")
    lmp = ["units si", "atom_style charge", "boundary p p p", "atom_modify map array",
           f"read_data {tag}.data", f"pair_style coul/long {rc!r}", "pair_coeff * *",
           "pair_modify table 0",   # analytic erfc: the default table floors the error at ~1e-4
           f"kspace_style {kspace}", modify, "neighbor 1e-5 bin", "neigh_modify one 20000 page 200000",
           f"dump d all custom 1 f_{tag}.txt id fx fy fz", 'dump_modify d format line "%d %.17g %.17g %.17g"',
           "run 0", "undump d", "fix nve all nve", "timestep 1e-30", f"run {steps}"]
    (work / f"in.{tag}").write_text("\n".join(lmp) + "\n")
    lo = subprocess.run(benchutil.driver_cmd(f"in.{tag}", "lmp"), cwd=work,
                        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=3600).stdout
    if "ERROR" in lo:
        raise RuntimeError(lo[-3000:])
    pair_t = float(re.findall(r"^Pair\s*\|\s*\S+\s*\|\s*(\S+)", lo, re.M)[-1])
    ks = re.findall(r"^Kspace\s*\|\s*\S+\s*\|\s*(\S+)", lo, re.M)
    t = (pair_t + (float(ks[-1]) if ks else 0.0)) / steps
    g = re.findall(r"G vector \(1/distance\) = (\S+)", lo)
    grid = re.findall(r"grid = (\d+) (\d+) (\d+)", lo)
    return electro_run.read_forces(work / f"f_{tag}.txt")[0], t, (float(g[-1]) if g else float("nan")), \
        (int(grid[-1][0]) if grid else 0)


def plot(rows, n, out):
    """ewald-accuracy.png from the rows (the fresh evaluations, error 0, are the references of
    'every' and 'kspace_every' and are left out)."""
    plt = benchutil.pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    for knob, marker in (("accuracy", "o"), ("order", "s"), ("mesh", "D"), ("every", "^"), ("kspace_every", "v"),
                         ("cutoff", "p"),
                         ("lammps-pppm", "x"), ("lammps-ewald", "+"), ("lammps-pppm-cutoff", "*")):
        sel = [r for r in rows if r[0] == knob and float(r[3]) > 0]
        if not sel:
            continue
        ax.loglog([float(r[4]) for r in sel], [float(r[3]) for r in sel], marker + "-", label=knob, ms=6)
        for r in sel:
            ax.annotate(r[1], (float(r[4]), float(r[3])), fontsize=7, xytext=(3, 3), textcoords="offset points")
    ax.set_xlabel(f"time per step (ms), {n} charges (fix: its timer; LAMMPS: pair + kspace)")
    ax.set_ylabel("RMS force error / RMS force")
    ax.set_title("fix electro/ewald: accuracy against time (like charges, periodic box)", fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "ewald-accuracy.png", dpi=120)


def instructions(x, q, F, steps=2):
    """Instructions per step (a run of `steps` steps minus one of none: the setup cancels) of our
    whole evaluation and of LAMMPS' pair + kspace compute, at accuracy 1e-4 and each cutoff."""
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        data = [f"LAMMPS data\n\n{len(q)} atoms\n1 atom types\n\n0 {L!r} xlo xhi\n0 {L!r} ylo yhi\n0 {L!r} zlo zhi\n",
                "Masses\n\n1 1.0\n\nAtoms # charge\n"]
        data += [f"{k} 1 {qk!r} {p[0]!r} {p[1]!r} {p[2]!r}" for k, (p, qk) in enumerate(zip(x, q), 1)]
        (work / "l.data").write_text("\n".join(data) + "\n")
        acc = 1e-4 * F
        for rc in (1e-4, 1.4e-4, 2e-4, 2.8e-4):
            ours, theirs = [], []
            for n in (0, steps):
                (work / "in.o").write_text(head(x, q) + f"fix el all electro/ewald accuracy {acc!r} cutoff {rc!r}\n"
                                           f"run {n}\n")
                ours.append(electro_run.callgrind(benchutil.driver_cmd("in.o", electro_run.DRIVER), work, ["LAMMPS_NS::FixElectroBase::evaluate*"]))
                lmp = ["units si", "atom_style charge", "boundary p p p", "atom_modify map array",
                       "read_data l.data", f"pair_style coul/long {rc!r}", "pair_coeff * *", "pair_modify table 0",
                       "kspace_style pppm 1e-4", f"kspace_modify force {acc!r}", "neighbor 1e-5 bin",
                       "neigh_modify one 20000 page 200000", "fix nve all nve", "timestep 1e-30", f"run {n}"]
                (work / "in.l").write_text("\n".join(lmp) + "\n")
                theirs.append(electro_run.callgrind(benchutil.driver_cmd("in.l", "lmp"), work,
                                                    ["LAMMPS_NS::PairCoulLong::compute*", "LAMMPS_NS::PPPM::compute*"]))
            io, il = (ours[1] - ours[0]) / steps, (theirs[1] - theirs[0]) / steps
            print(f"instructions per step, accuracy 1e-4, cutoff {rc * 1e3:g} mm: ours {io:.4g}, LAMMPS pppm "
                  f"(pair + kspace) {il:.4g}: ratio ours/LAMMPS = {io / il:.3f}", flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--n", type=integer, default=2000)
    ap.add_argument("--out", default=str(ROOT / "docs"))
    ap.add_argument("--timing-steps", type=integer, default=10)
    ap.add_argument("--cutoff", type=finite, default=2e-4)
    ap.add_argument("--repeats", type=integer, default=3, help="timings: the fastest of this many runs")
    ap.add_argument("--plot-only", action="store_true", help="redraw the PNG from OUT/ewald-accuracy.csv")
    ap.add_argument("--instructions", action="store_true",
                    help="instructions per step against LAMMPS pppm at each cutoff (valgrind; no files)")
    a = ap.parse_args()
    out = Path(a.out)
    if a.plot_only:
        with open(out / "ewald-accuracy.csv") as fh:
            rows = list(csv.reader(fh))[1:]
        plot(rows, a.n, out)
        return
    x, q = configuration(a.n)
    rc = a.cutoff
    print(f"{a.n} like charges in a periodic {L * 1e3:g} mm box, real-space cutoff {rc * 1e3:g} mm", flush=True)
    fr, _ = ewald(x, q, L, nreal=1)
    F = rms(fr)
    print(f"reference (numpy Ewald): RMS force {F:.4e} N", flush=True)
    rows = []
    if a.instructions:
        instructions(x, q, F)
        return

    def row(knob, value, err, t, info, note=""):
        rows.append((knob, value, err, err / F, t * 1e3, info.get("mesh", 0), info.get("alpha", float("nan")), note))
        print(f"{knob:9s} {str(value):>8s}  RMS error {err:9.3e} N ({err / F:8.2e} of the RMS force)  "
              f"{t * 1e3:8.3f} ms  mesh {info.get('mesh', 0):4d}  alpha {info.get('alpha', float('nan')):9.4g} "
              f"{note}", flush=True)

    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        base = head(x, q)

        def timed(b, fix, steps, tag):
            """Fastest of a.repeats runs (the machine may be shared)."""
            best = None
            for _ in range(a.repeats):
                t, info = run_fix(work, b, fix, steps, tag)
                best = (t, info) if best is None or t < best[0] else best
            return best

        def fix_case(fix, tag):
            run_fix(work, base, fix, 0, tag, 1)
            f = electro_run.read_forces(work / f"f_{tag}.txt")[0]
            t, info = timed(base, fix, a.timing_steps, tag + "t")
            return rms(f - fr), t, info

        for rel in (1e-2, 1e-3, 1e-4, 1e-5, 1e-6):
            err, t, info = fix_case(f"fix el all electro/ewald accuracy {rel * F!r} cutoff {rc!r}", f"a{rel:g}")
            row("accuracy", f"{rel:g}", err, t, info, f"requested {rel * F:.3e} N")
        for p in (3, 4, 5, 6, 7):   # order 2 needs a 270^3 mesh for 1e-4 (7.5 s per step)
            err, t, info = fix_case(f"fix el all electro/ewald accuracy {1e-4 * F!r} cutoff {rc!r} order {p}", f"p{p}")
            row("order", str(p), err, t, info, "accuracy 1e-4")
        alpha = 2.6 / rc                         # real-space error ~1e-4 of the force
        for m in (8, 16, 24, 32, 48, 64):
            err, t, info = fix_case(f"fix el all electro/ewald cutoff {rc!r} alpha {alpha!r} mesh {m} {m} {m}", f"m{m}")
            row("mesh", str(m), err, t, info, f"alpha {alpha:.4g}")
        # update interval on moving charges
        mov = head(x, q, vel=True)
        fix = f"fix el all electro/ewald accuracy {1e-5 * F!r} cutoff {rc!r}"
        run_fix(work, mov, fix, 100, "mv", 1)
        f1 = electro_run.read_forces(work / "f_mv.txt")
        t1, info = timed(mov, fix, a.timing_steps, "mvt")
        for every in (1, 5, 20, 100):
            errs = [rms(f1[s - s % every] - f1[s]) for s in sorted(f1) if s > 0]
            err = float(np.sqrt(np.mean(np.square(errs))))
            row("every", str(every), err, t1 / every, info, "accuracy 1e-5, 1 m/s, dt 1e-7 s (error of holding)")
        # the mesh part held for kspace_every evaluations: the force after M - 1 steps (the most
        # stale) against a fresh evaluation at the same positions
        for M in (1, 5, 20, 100):
            fixm = f"{fix} kspace_every {M}"
            script = mov + fixm + ("\ndump d all custom 1 f_km.txt id x y z f_el[1] f_el[2] f_el[3]\n"
                                   'dump_modify d format "%d %.17g %.17g %.17g %.17g %.17g %.17g"\n')
            if M > 1:
                script += "fix integr all nve/sphere\n"
            (work / "in.km").write_text(script + f"run {M - 1}\n")
            o = subprocess.run(benchutil.driver_cmd("in.km", electro_run.DRIVER), cwd=work,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=3600).stdout
            if "ERROR" in o:
                raise RuntimeError(o[-3000:])
            snap = electro_run.read_forces(work / "f_km.txt")[M - 1]
            xs, fm = np.mod(snap[:, :3], L), snap[:, 3:]
            run_fix(work, head(xs, q), fix, 0, "kmf", 1)
            ff = electro_run.read_forces(work / "f_kmf.txt")[0]
            tm, info = timed(mov, fixm, max(M, a.timing_steps), "kmt")
            row("kspace_every", str(M), rms(fm - ff), tm, info, "accuracy 1e-5, 1 m/s, dt 1e-7 s, worst step")
        # the paper's image-box sum
        t_im, _ = timed(base, "fix el all electro/ewald images 2", 1, "im2t")
        run_fix(work, base, "fix el all electro/ewald images 2", 0, "im2", 1)
        fi = electro_run.read_forces(work / "f_im2.txt")[0]
        s = surface_term(x, q, L)
        print(f"images 2: {t_im * 1e3:.1f} ms per evaluation; RMS difference from Ewald {rms(fi - fr):.3e} N "
              f"({rms(fi - fr) / F:.3f} of the RMS force), surface term {rms(s):.3e} N, "
              f"left after it {rms(fi - fr - s) / F:.2e}", flush=True)
        rows.append(("images", "2", rms(fi - fr), rms(fi - fr) / F, t_im * 1e3, 0, float("nan"),
                     f"bias; after the surface term {rms(fi - fr - s) / F:.2e}"))
        # the peer
        if shutil.which("lmp") is None:
            subprocess.run([str(ROOT / "ensure-packages.sh"), "ewald_accuracy", "lammps"], check=True)
        for rel in (1e-3, 1e-4, 1e-5):
            acc = rel * F
            fe, te, infoe = fix_case(f"fix el all electro/ewald accuracy {acc!r} cutoff {rc!r}", f"c{rel:g}")
            for style in ("pppm", "ewald"):
                fl, tl, g, grid = lammps(work, x, q, f"{style} 1e-4", rc, a.timing_steps, f"l{style}{rel:g}",
                                         f"kspace_modify force {acc!r}", a.repeats)
                el = rms(fl - fr)
                print(f"peer {style:5s} accuracy {rel:g}: LAMMPS error {el:9.3e} N ({el / F:.2e}), "
                      f"{tl * 1e3:8.3f} ms/step (pair + kspace, G {g:.4g}, grid {grid}); ours {fe:9.3e} N "
                      f"({fe / F:.2e}) {te * 1e3:8.3f} ms; time ratio ours/LAMMPS = {te / tl:.3f}", flush=True)
                rows.append((f"lammps-{style}", f"{rel:g}", el, el / F, tl * 1e3, grid, g, f"ours/LAMMPS time {te / tl:.3f}"))
        # the real-space cutoff, at accuracy 1e-4, with LAMMPS pppm at the same cutoff
        for rc2 in (1e-4, 1.4e-4, 2e-4, 2.8e-4):
            acc = 1e-4 * F
            err, t, info = fix_case(f"fix el all electro/ewald accuracy {acc!r} cutoff {rc2!r}", f"rc{rc2:g}")
            row("cutoff", f"{rc2 * 1e3:g}mm", err, t, info, "accuracy 1e-4")
            fl, tl, g, grid = lammps(work, x, q, "pppm 1e-4", rc2, a.timing_steps, f"lrc{rc2:g}",
                                     f"kspace_modify force {acc!r}", a.repeats)
            el = rms(fl - fr)
            print(f"peer pppm cutoff {rc2 * 1e3:g} mm accuracy 1e-4: LAMMPS error {el / F:.2e}, {tl * 1e3:.3f} ms "
                  f"(grid {grid}); ours {err / F:.2e}, {t * 1e3:.3f} ms; time ratio ours/LAMMPS = {t / tl:.3f}",
                  flush=True)
            rows.append(("lammps-pppm-cutoff", f"{rc2 * 1e3:g}mm", el, el / F, tl * 1e3, grid, g,
                         f"ours/LAMMPS time {t / tl:.3f}"))
        # same splitting, mesh and order: the same method, forces alike to far below the accuracy
        err, t, info = fix_case(f"fix el all electro/ewald accuracy {1e-5 * F!r} cutoff {rc!r}", "same")
        fo = electro_run.read_forces(work / "f_same.txt")[0]
        m = info["mesh"]
        fl, tl, g, grid = lammps(work, x, q, "pppm 1e-4", rc, a.timing_steps, "lsame",
                                 f"kspace_modify gewald {info['alpha']!r} mesh {m} {m} {m} order 5", a.repeats)
        d = np.abs(fo - fl).max()
        print(f"peer pppm with our alpha {info['alpha']:.6g}, mesh {m}^3, order 5: largest force difference "
              f"{d:.3e} N ({d / F:.2e} of the RMS force; each is {err / F:.2e} from the reference, "
              f"LAMMPS {rms(fl - fr) / F:.2e}); time ratio ours/LAMMPS = {t / tl:.3f}", flush=True)
        rows.append(("lammps-same", f"{m}", d, d / F, tl * 1e3, m, info["alpha"], f"max |ours - LAMMPS|; ours/LAMMPS time {t / tl:.3f}"))
    out.mkdir(parents=True, exist_ok=True)
    benchutil.write_csv(out / "ewald-accuracy.csv", rows,
                        ["knob", "value", "rms_error_N", "rms_error_over_rms_force", "ms_per_step", "mesh", "alpha_per_m", "note"])
    plot(rows, a.n, out)


if __name__ == "__main__":
    main()
