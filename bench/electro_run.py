"""One electrostatics run for the accuracy benches (bench/electro_accuracy.py,
bench/ewald_accuracy.py): a head script plus one electro fix, optionally a force dump
(f_<tag>.txt, full precision) and integration, run by liggghts-tribo in `work`; and the
instructions of a run's functions under valgrind (for the peers on a loaded machine)."""
import re
import subprocess
from pathlib import Path

import benchutil  # noqa: E402  (paths, driver, CSV, figures of the benches)

ROOT = Path(__file__).resolve().parent.parent
DRIVER = benchutil.DRIVER


def granular_head(boundary, box, E, nu, e, mu, skin):
    """The head of the electro benches' scripts: charged granular atoms (SI, hard particles),
    `boundary` and the `box` lines (region + create_box, or read_data), one material per
    atom type (harness.materials: Young's moduli E, Poisson ratios nu, restitution e, friction
    mu), a binned neighbour list of `skin`, Hertz contacts and a time step of 1e-7 s."""
    from harness import materials
    return f"""atom_style hybrid granular charge
atom_modify map array
boundary {boundary}
newton off
communicate single vel yes
units si
{box}
neighbor {skin} bin
neigh_modify delay 0
{materials(E, nu, e, mu).strip()}
pair_style gran model hertz tangential history
pair_coeff * *
timestep 1e-7
"""


def charged_atoms(x, q, diameter, density, vz=None):
    """The lines that create spheres of `diameter` and `density` at x (n, 3) with charges q; with
    vz, velocities of about 1 m/s per axis (deterministic in the atom id) plus vz along z."""
    lines = [f"create_atoms 1 single {p[0]!r} {p[1]!r} {p[2]!r}" for p in x]
    lines.append(f"set group all diameter {diameter!r} density {density!r}")
    lines += [f"set atom {k} charge {qk!r}" for k, qk in enumerate(q, 1)]
    if vz is not None:
        lines.append("variable vx atom 1.0*sin(12.9898*id)\nvariable vy atom 1.0*sin(78.233*id)\n"
                     f"variable vz atom {vz!r}+1.0*sin(37.719*id)\nvelocity all set v_vx v_vy v_vz")
    return lines


def read_forces(path):
    """{step: array (N, 3)} of a force dump of run_fix (f_<tag>.txt), sorted by id."""
    from harness import dump_tables
    return {s: r[:, 1:] for s, r in dump_tables(path).items()}


def run_fix(work, base, fix, steps, tag, dump_every=None):
    """The run's output and its electrostatics time per evaluation, s (nan if none)."""
    script = base + fix + "\n"
    if dump_every:
        script += (f"dump d all custom {dump_every} f_{tag}.txt id f_el[1] f_el[2] f_el[3]\n"
                   'dump_modify d format "%d %.17g %.17g %.17g"\n')
    if steps:
        script += "fix integr all nve/sphere\n"
    script += f"run {steps}\n"
    (work / f"in.{tag}").write_text(script)
    out = subprocess.run(benchutil.driver_cmd(f"in.{tag}", DRIVER), cwd=work,
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, errors="replace",
                         timeout=3600).stdout
    if "ERROR" in out:
        raise RuntimeError(out[-3000:])
    m = re.search(r"electro/\w+: (\S+) s in (\d+) evaluations", out)
    t = float(m.group(1)) / max(1, int(m.group(2))) if m and int(m.group(2)) > 0 else float("nan")
    return out, t


def callgrind(cmd, work, toggles):
    """Instructions executed inside the functions matching any of `toggles` (valgrind callgrind)."""
    out = Path(work) / "callgrind.out"
    p = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}"] +
                       [f"--toggle-collect={t}" for t in toggles] + cmd, cwd=work, stdout=subprocess.PIPE,
                       stderr=subprocess.STDOUT, text=True, errors="replace", timeout=3600)
    if p.returncode != 0 or "ERROR" in p.stdout:
        raise SystemExit(f"valgrind run failed ({' '.join(cmd)}):\n{p.stdout[-2000:]}")
    m = re.search(r"^summary:\s*(\d+)", out.read_text(), re.M)
    return int(m.group(1))
