#!/usr/bin/env python3
"""What electrostatic accuracy costs in time, in the real driver.

A duct-like configuration (gap L = 2 mm between the plates y = 0 and y = L,
width 2 mm, length 80 mm, 60 um particles with charges up to q_sat) is
evaluated by fix electro/plates with every method and knob; the forces are
compared with the converged method at tol 1e-12 and a 10 L cutoff (itself
checked against an independent reference in tests/test_fix_electro_plates.py), and the
time per evaluation is the fix's own timer.  The update interval is measured
on a moving configuration (axial 10 m/s, transverse 1 m/s, dt 1e-7 s).  Then the
free-space pairwise Coulomb force of fix electro/coulomb is compared with the
peer LAMMPS (Debian `lammps`, pair_style coul/cut, units si) on the same
particles.

  bench/electro_accuracy.py [--n 5000] [--out docs]   -> electro-accuracy.{csv,png}
  bench/electro_accuracy.py --only peer [--instructions]  -> the peer rows alone (no files),
      with --instructions also the instructions per step of both under valgrind
  bench/electro_accuracy.py --only mesh  -> the farfield mesh rows beside the paper method's, merged
      into the CSV (the other rows as the last full run measured them), the figure redrawn

The driver is build/bin/liggghts-tribo, or $TRIBO_LIGGGHTS.
"""
import argparse
import math
import re
import subprocess
import tempfile
from pathlib import Path

import numpy as np

import benchutil  # noqa: E402  (paths, driver, CSV, figures of the benches)
from tribocoupler.argtypes import integer  # noqa: E402

import electro_run  # noqa: E402  (the one run of an electro fix for these benches)

ROOT = Path(__file__).resolve().parent.parent
L, W, LEN, R, QSAT = 2e-3, 2e-3, 80e-3, 30e-6, 3.05e-13


def configuration(n, seed=1):
    """n non-overlapping particles (gap >= R/2) at random in the duct."""
    rng = np.random.default_rng(seed)
    pts, grid, h = [], {}, 2.5 * R
    while len(pts) < n:
        p = rng.uniform([-W / 2 + R, R, 0.0], [W / 2 - R, L - R, LEN])
        c = tuple((p // h).astype(int))
        near = [q for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dz in (-1, 0, 1)
                for q in grid.get((c[0] + dx, c[1] + dy, c[2] + dz), [])]
        if any(np.sum((pts[q] - p) ** 2) < (2.5 * R) ** 2 for q in near):
            continue
        grid.setdefault(c, []).append(len(pts))
        pts.append(p)
    x = np.array(pts)
    q = QSAT * rng.uniform(0.2, 1.0, n) * rng.choice([-1, 1], n, p=[0.2, 0.8])
    return x, q


def head(x, q, vel=False):
    lines = [electro_run.granular_head(
        "f f f", f"region reg block {-W / 2} {W / 2} {-0.1 * L} {1.1 * L} {-0.01 * LEN} {1.01 * LEN} units box\n"
        "create_box 2 reg", [3e9, 69e9], [0.35, 0.35], 0.97, 0.46, 2e-5)]
    lines += electro_run.charged_atoms(x, q, 2 * R, 1050, vz=10.0 if vel else None)
    return "\n".join(lines) + "\n"


def run_fix(work, base, fix, steps, tag, dump_every=None):
    """The fix's CPU time per evaluation, s (on a machine shared with other jobs the wall time also
    counts the waits for a core), and its cutoff, m."""
    out, t = electro_run.run_fix(work, base, fix, steps, tag, dump_every)
    m = re.search(r"electro/\w+: \S+ s in (\d+) evaluations.*?CPU time (\S+) s", out)
    if m and int(m.group(1)) > 0:
        t = float(m.group(2)) / int(m.group(1))
    cal = re.findall(r"calibrated at step .*?: cutoff (\S+) m", out)   # cutoff rms: the measured one
    if cal:
        return t, float(cal[-1])
    rc = re.search(r"cutoff (\S+) m\n", out)
    return t, float(rc.group(1)) if rc else float("nan")


def errors(f, ref):
    e = np.linalg.norm(f - ref, axis=1) / np.linalg.norm(ref, axis=1).mean()
    return float(np.sqrt(np.mean(e ** 2))), float(e.max())


def lammps_script(x, q, rc, steps, dump):
    """The peer's run: the same charges, pair_style coul/cut, units si."""
    lmp = ["units si", "atom_style charge", "boundary f f f", "atom_modify map array",
           f"region reg block {-W / 2} {W / 2} {-0.1 * L} {1.1 * L} {-0.01 * LEN} {1.01 * LEN} units box",
           "create_box 1 reg", "mass 1 1.0e-9", f"pair_style coul/cut {rc}", "pair_coeff * *",
           "neighbor 1e-5 bin", "neigh_modify one 20000 page 200000"]
    for k, p in enumerate(x, 1):
        lmp.append(f"create_atoms 1 single {p[0]!r} {p[1]!r} {p[2]!r}")
    for k, qk in enumerate(q, 1):
        lmp.append(f"set atom {k} charge {qk!r}")
    if dump:
        lmp += ["dump d all custom 1 f_lmp.txt id fx fy fz", 'dump_modify d format line "%d %.17g %.17g %.17g"',
                "run 0", "undump d"]
    lmp += ["fix nve all nve", f"run {steps}"]
    return "\n".join(lmp) + "\n"


def peer_instructions(work, base, x, q, rc, steps):
    """Instructions per step of the pair force: ours (the fix's whole evaluation: the sources,
    the list check and the pairs) and LAMMPS' pair style (PairCoulCut::compute, without its
    neighbour lists), each the difference of a run of `steps` steps and one of none (the
    list build at setup cancels)."""
    res = {}
    for name, toggle in (("ours", "LAMMPS_NS::FixElectroBase::evaluate*"),
                         ("lammps", "LAMMPS_NS::PairCoulCut::compute*")):
        ir = []
        for n in (0, steps):
            if name == "ours":
                (work / "in.ir").write_text(base + f"fix el all electro/coulomb cutoff {rc}\n"
                                            f"fix integr all nve/sphere\nrun {n}\n")
                cmd = benchutil.driver_cmd("in.ir", electro_run.DRIVER)
            else:
                (work / "in.ir").write_text(lammps_script(x, q, rc, n, False))
                cmd = benchutil.driver_cmd("in.ir", "lmp")
            ir.append(electro_run.callgrind(cmd, work, [toggle]))
        res[name] = (ir[1] - ir[0]) / steps
    return res["ours"], res["lammps"]


# farfield mesh (electro/plate_mesh.h): the direct part within `near`, the modes' far parts on a grid
MESH_CASES = [("converged", f"tol={t:g} farfield=mesh meshtol={e:g} near={n:g}L",
               f"method converged tol {t:g} farfield mesh meshtol {e:g} near {n * L!r}")
              for t, e, n in ((1e-3, 1e-3, 0.5), (1e-3, 3e-3, 0.5), (1e-3, 1e-2, 0.5), (1e-4, 1e-4, 0.8))]


# issue 14 item 2: the settings of the two goals, re-timed alternately with the paper method
GOAL_KNOBS = ("N_im=2", "tol=1e-06", "tol=1e-06 cutoff=rms 1e-06", "tol=1e-06 cutoff=rms 1e-06 modes=rms",
              "tol=0.001 cutoff=rms 0.0025", "tol=0.001 farfield=mesh meshtol=0.003 near=0.5L")


def retime_goals(work, base, plates, cases, rows, steps, reps):
    """A single timing scatters by 10-15 % even on a quiet machine (more than the goals' margins):
    the goal settings and the paper method run `reps` more times, alternating, and each row keeps
    its best CPU time per evaluation (the first timing included)."""
    args = {knob: a for _, knob, a in cases}
    best = {r[1]: r[5] for r in rows if r[1] in GOAL_KNOBS}
    for rep in range(reps):
        for knob in GOAL_KNOBS:
            if knob in args:
                t, _ = run_fix(work, base, f"{plates} {args[knob]}", steps, "goal")
                best[knob] = min(best[knob], t * 1e3)
    for i, r in enumerate(rows):
        if r[1] in best:
            rows[i] = r[:5] + (best[r[1]],)


def merge_mesh_rows(path, rows, n):
    """--only mesh: the mesh rows of this run replace those of the CSV (the other rows stay as
    measured by the last full run), after the converged rows with a cutoff; ratios printed."""
    import csv
    with open(path) as fh:
        old = list(csv.reader(fh))
    head, body = old[0], [r for r in old[1:] if "farfield=mesh" not in r[1]]
    mesh = [r for r in rows if "farfield=mesh" in r[1]]
    at = max(k for k, r in enumerate(body) if r[0] == "converged" and "cutoff" in r[1]) + 1
    new = body[:at] + [[str(v) for v in r] for r in mesh] + body[at:]
    with open(path, "w", newline="") as fh:
        csv.writer(fh).writerows([head] + new)
    plot([(r[0], r[1]) + tuple(float(v) if v else float("nan") for v in r[2:]) for r in new if r[0] != "peer"],
         path.parent, n)
    pap = next(r for r in rows if r[1] == "N_im=2")
    for r in rows:
        if r is not pap:
            print(f"{r[1]} / paper N_im 2 time per evaluation (CPU, this run): {r[5] / pap[5]:.3f} "
                  f"(errors {r[3]:.2e} vs {pap[3]:.2e})")


def peer(a, work, base, x, q):
    """Free-space Coulomb against LAMMPS coul/cut on the same charges: the row of the table."""
    rc = 3 * L
    o_t, t_ours = electro_run.run_fix(work, base, f"fix el all electro/coulomb cutoff {rc}", a.peer_steps,
                                      "coul_t")
    m = re.search(r"electro/\w+: \S+ s in (\d+) evaluations.*?CPU time (\S+) s", o_t)
    c_ours = float(m.group(2)) / int(m.group(1))
    out, _ = electro_run.run_fix(work, base, f"fix el all electro/coulomb cutoff {rc}", 0, "coul", 1)
    ours = electro_run.read_forces(work / "f_coul.txt")[0]
    (work / "in.lmp").write_text(lammps_script(x, q, rc, a.peer_steps, True))
    lo = subprocess.run(benchutil.driver_cmd("in.lmp", "lmp"), cwd=work,
                        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=3600).stdout
    pair_t = [float(v) for v in re.findall(r"^Pair\s*\|\s*\S+\s*\|\s*(\S+)", lo, re.M)]
    loop = float(re.findall(r"Loop time of (\S+)", lo)[-1])
    t_lmp = (pair_t[-1] if pair_t else loop) / a.peer_steps
    t_lmp_all = loop / a.peer_steps
    cpu_pct = float(re.findall(r"^([0-9.]+)% CPU use", lo, re.M)[-1])
    c_lmp = t_lmp * cpu_pct / 100.0   # the loop's CPU share (the pair is nearly all of the loop)
    theirs = electro_run.read_forces(work / "f_lmp.txt")[0]
    diff = np.abs(ours - theirs).max() / np.abs(theirs).max()
    print(f"peer: electro/coulomb vs LAMMPS coul/cut ({a.n} charges, cutoff {rc / L:g} L): "
          f"max force difference {diff:.3e} (relative to the largest force)")
    print(f"peer: time per step: ours {t_ours * 1e3:.3f} ms (sources re-sent and the listed pairs summed at "
          f"each step), LAMMPS pair {t_lmp * 1e3:.3f} ms, LAMMPS whole step (pair + neighbour lists + "
          f"integration) {t_lmp_all * 1e3:.3f} ms")
    print(f"peer: ratio ours/LAMMPS pair = {t_ours / t_lmp:.3f}, ours/LAMMPS step = {t_ours / t_lmp_all:.3f}")
    print(f"peer: CPU time per step (what counts on a shared machine): ours {c_ours * 1e3:.3f} ms, LAMMPS pair "
          f"{c_lmp * 1e3:.3f} ms (its pair time x the loop's {cpu_pct:g} % CPU use): ratio ours/LAMMPS pair = "
          f"{c_ours / c_lmp:.3f}")
    if a.instructions:
        i_ours, i_lmp = peer_instructions(work, base, x, q, rc, 4)
        print(f"peer: instructions per step: ours {i_ours:.4g}, LAMMPS pair {i_lmp:.4g}: "
              f"ratio ours/LAMMPS pair = {i_ours / i_lmp:.3f}")
    return ("peer", "coulomb vs LAMMPS", rc / L, diff, diff, c_ours * 1e3)   # CPU, as the other rows


def plot(rows, out, n):
    """electro-accuracy.png: RMS error against time per step of every row but the peer's."""
    plt = benchutil.pyplot()
    fig, ax = plt.subplots(figsize=(7, 5))
    for method, marker in (("paper", "s"), ("converged", "o")):
        sel = [r for r in rows if r[0] == method and not r[1].startswith("every") and "farfield" not in r[1]]
        ax.loglog([r[5] for r in sel], [r[3] for r in sel], marker, label=f"{method} (N_im, z_c / tol, cutoff)")
        for r in sel:
            ax.annotate(r[1], (r[5], r[3]), fontsize=7, xytext=(3, 3), textcoords="offset points")
    sel = [r for r in rows if "farfield=mesh" in r[1]]
    ax.loglog([r[5] for r in sel], [r[3] for r in sel], "D", label="converged, farfield mesh (tol, meshtol, near)")
    for r in sel:
        ax.annotate(r[1].replace("farfield=mesh ", ""), (r[5], r[3]), fontsize=7, xytext=(3, 3),
                    textcoords="offset points")
    sel = [r for r in rows if r[1].startswith("every")]
    ax.loglog([r[5] for r in sel], [r[3] for r in sel], "^", label="converged 1e-6, update interval")
    for r in sel:
        ax.annotate(r[1], (r[5], r[3]), fontsize=7, xytext=(3, -9), textcoords="offset points")
    ax.set_xlabel("time per step (ms), %d charged particles" % n)
    ax.set_ylabel("RMS force error / mean force")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "electro-accuracy.png", dpi=120)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--n", type=integer, default=5000)
    ap.add_argument("--out", default=str(ROOT / "docs"))
    ap.add_argument("--timing-steps", type=integer, default=20)
    ap.add_argument("--peer-steps", type=integer, default=200,
                    help="steps of the peer row's timing (20 steps scattered 0.4-1.1 in the ratio on a quiet machine)")
    ap.add_argument("--goal-repeats", type=integer, default=3,
                    help="the goal settings and the paper method re-timed this many more times, alternating; "
                         "their rows keep the best CPU time")
    ap.add_argument("--only", choices=["peer", "mesh"],
                    help="peer: only the peer comparison (writes no files); mesh: only the farfield mesh rows "
                         "beside the paper method's (merged into the CSV)")
    ap.add_argument("--instructions", action="store_true",
                    help="also count the peer row's instructions per step under valgrind (a loaded machine)")
    a = ap.parse_args()
    out = Path(a.out)
    x, q = configuration(a.n)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        base = head(x, q)
        if a.only == "peer":
            peer(a, work, base, x, q)
            return
        plates = f"fix el all electro/plates axis y lo 0 hi {L}"
        run_fix(work, base, f"{plates} method converged tol 1e-12 cutoff {10 * L}", 0, "ref", 1)
        ref = electro_run.read_forces(work / "f_ref.txt")[0]
        cases = [("paper", f"N_im={n}", f"method paper nim {n}") for n in (1, 2, 4, 8)]
        cases += [("paper", f"z_c={zc}L", f"method paper nim 2 zc {zc}") for zc in (2, 3, 4)]
        cases += [("converged", f"tol={t:g}", f"method converged tol {t:g}") for t in (1e-3, 1e-4, 1e-6, 1e-8)]
        cases += [("converged", f"tol=1e-6 cutoff={c}L", f"method converged tol 1e-6 cutoff {c * L}")
                  for c in (2, 3, 4)]
        # the cutoff measured for an RMS error of the total force (the forces after the calibration)
        cases += [("converged", f"tol={t:g} cutoff=rms {e:g}", f"method converged tol {t:g} cutoff rms {e:g}")
                  for t, e in ((1e-6, 1e-6), (1e-3, 2.5e-3))]
        # with the modes of each pair cut in the same calibration
        cases += [("converged", "tol=1e-06 cutoff=rms 1e-06 modes=rms",
                   "method converged tol 1e-6 cutoff rms 1e-6 modes rms")]
        cases += MESH_CASES
        if a.only == "mesh":   # the mesh rows beside the paper method's, merged into the CSV
            cases = [c for c in cases if c[1] in ("N_im=2", "tol=0.001 cutoff=rms 0.0025")] + MESH_CASES
        for method, knob, args in cases:
            tag = re.sub(r"[^A-Za-z0-9]", "_", knob)
            run_fix(work, base, f"{plates} {args}" + ("\nrun 0" if "rms" in args else ""), 0, tag, 1)
            f = electro_run.read_forces(work / f"f_{tag}.txt")[0]
            t, rc = run_fix(work, base, f"{plates} {args}", a.timing_steps, tag + "_t")
            rms, mx = errors(f, ref)
            rows.append((method, knob, rc / L, rms, mx, t * 1e3))
            print(f"{method:9s} {knob:22s} cutoff {rc / L:5.2f} L  rms {rms:9.3e}  max {mx:9.3e}  "
                  f"{t * 1e3:8.3f} ms/evaluation", flush=True)
        if a.only == "mesh":
            merge_mesh_rows(out / "electro-accuracy.csv", rows, a.n)
            return
        retime_goals(work, base, plates, cases, rows, a.timing_steps, a.goal_repeats)
        # update interval: along one moving trajectory (axial 10 m/s, transverse
        # 1 m/s), the force held since the last evaluation against the fresh one
        mov = head(x, q, vel=True)
        nsteps = 100
        run_fix(work, mov, f"{plates} method converged tol 1e-6", nsteps, "mv1", 1)
        f1 = electro_run.read_forces(work / "f_mv1.txt")
        t1, _ = run_fix(work, mov, f"{plates} method converged tol 1e-6", a.timing_steps, "mv1t")
        for every in (1, 5, 20, 100):
            errs = [errors(f1[s - s % every], f1[s]) for s in sorted(f1) if s > 0]
            rms = float(np.sqrt(np.mean([e[0] ** 2 for e in errs])))
            mx = max(e[1] for e in errs)
            per_step = t1 * 1e3 / every
            rows.append(("converged", f"every={every}", float("nan"), rms, mx, per_step))
            print(f"converged every {every:3d} (tol 1e-6, moving): rms {rms:9.3e} max {mx:9.3e} "
                  f"{per_step:8.3f} ms/step", flush=True)
        # the paper's accuracy at half the evaluations: cutoff rms and every 2 along the same
        # trajectory (the error of each step against the fresh tol-1e-6 force of that step)
        hold = "method converged tol 1e-3 cutoff rms 2.5e-3 every 2"
        run_fix(work, mov, f"{plates} {hold}", nsteps, "mvh", 1)
        fh = electro_run.read_forces(work / "f_mvh.txt")
        th, rch = run_fix(work, mov, f"{plates} {hold}", a.timing_steps, "mvht")
        errs = [errors(fh[s], f1[s]) for s in sorted(f1) if s > 0]
        rms = float(np.sqrt(np.mean([e[0] ** 2 for e in errs])))
        mx = max(e[1] for e in errs)
        rows.append(("converged", "tol=0.001 cutoff=rms 0.0025 every=2", rch / L, rms, mx, th * 1e3 / 2))
        print(f"converged {hold} (moving): cutoff {rch / L:5.2f} L rms {rms:9.3e} max {mx:9.3e} "
              f"{th * 1e3 / 2:8.3f} ms/step", flush=True)
        rows.append(peer(a, work, base, x, q))
    out.mkdir(parents=True, exist_ok=True)
    benchutil.write_csv(out / "electro-accuracy.csv", rows,
                        ["method", "knob", "cutoff_over_L", "rms_rel_error", "max_rel_error", "ms_per_step"])
    plot(rows, out, a.n)
    pap = next(r for r in rows if r[1] == "N_im=2")
    print(f"issue 14 item 2, best CPU time per evaluation of {1 + a.goal_repeats} alternating timings, "
          f"against the paper method N_im 2 ({pap[5]:.1f} ms, RMS {pap[3]:.2e}):")
    for knob in GOAL_KNOBS[1:] + ("tol=0.001 cutoff=rms 0.0025 every=2",):
        r = next(r for r in rows if r[1] == knob)
        print(f"  converged {knob} / paper N_im 2 time per step: {r[5] / pap[5]:.3f} (errors {r[3]:.2e} vs {pap[3]:.2e})")

if __name__ == "__main__":
    main()
