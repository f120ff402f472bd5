"""Runs the real liggghts-tribo driver on small input scripts (no mocks)."""
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
DRIVER = os.environ.get("TRIBO_LIGGGHTS", str(ROOT / "build" / "bin" / "liggghts-tribo"))

EPS0 = 8.8541878128e-12


def thermo_rows(text):
    """Rows of every thermo block of a LIGGGHTS output or log text as dicts (column -> float)."""
    rows, header = [], None
    for line in text.splitlines():
        tok = line.split()
        if tok and tok[0] == "Step":
            header = tok
            continue
        if header and len(tok) == len(header):
            try:
                vals = [float(t) for t in tok]
            except ValueError:
                header = None
                continue
            rows.append(dict(zip(header, vals)))
        elif header and tok and tok[0] == "Loop":
            header = None
    return rows


class Run:
    def __init__(self, proc, workdir):
        self.returncode = proc.returncode
        self.stdout = proc.stdout
        self.workdir = Path(workdir)

    def thermo(self):
        """Rows of every thermo block as dicts (column name -> float)."""
        return thermo_rows(self.stdout)

    def dump(self, name):
        """Last snapshot of a LIGGGHTS custom dump: dict column -> list, sorted by id."""
        lines = (self.workdir / name).read_text().splitlines()
        starts = [k for k, l in enumerate(lines) if l.startswith("ITEM: ATOMS")]
        k = starts[-1]
        cols = lines[k].split()[2:]
        data = [l.split() for l in lines[k + 1:] if l and not l.startswith("ITEM")]
        stop = next((n for n, l in enumerate(lines[k + 1:]) if l.startswith("ITEM")), None)
        if stop is not None:
            data = [l.split() for l in lines[k + 1:k + 1 + stop]]
        data.sort(key=lambda r: int(float(r[cols.index("id")])))
        return {c: [float(r[n]) for r in data] for n, c in enumerate(cols)}


# The electrostatic force of every atom (fix ID el), every step, full precision; read with
# electro_forces().
ELECTRO_DUMP = """dump d all custom 1 dump.el id x y z f_el[1] f_el[2] f_el[3]
dump_modify d format "%d %.17g %.17g %.17g %.17g %.17g %.17g"
"""


def electro_forces(out):
    """(N, 3) electrostatic forces of the last snapshot of ELECTRO_DUMP, sorted by id."""
    d = out.dump("dump.el")
    return np.array([d["f_el[1]"], d["f_el[2]"], d["f_el[3]"]]).T


def dump_tables(path):
    """{step: array (N, columns)} of every snapshot of a LIGGGHTS custom dump (all columns
    numbers), the rows sorted by the first column (the id)."""
    lines, snaps, k = Path(path).read_text().splitlines(), {}, 0
    while k < len(lines):
        if lines[k].startswith("ITEM: TIMESTEP"):
            step, n = int(lines[k + 1]), int(lines[k + 3])
            ncol = len(lines[k + 8].split()) - 2          # ITEM: ATOMS col1 col2 ...
            rows = np.array([[float(v) for v in l.split()] for l in lines[k + 9:k + 9 + n]]).reshape(-1, ncol)
            snaps[step] = rows[np.argsort(rows[:, 0], kind="stable")]
            k += 9 + n
        else:
            k += 1
    return snaps


def electro_snapshots(path):
    """{step: (ids, array (N, 6) of x y z fx fy fz)} of every snapshot of ELECTRO_DUMP, sorted by id."""
    return {s: (r[:, 0].astype(int), r[:, 1:]) for s, r in dump_tables(path).items()}


def electro_pair_list_builds(out):
    """The number of pair-list builds an electro fix printed at the end of its run."""
    return int(re.search(r"(\d+) pair-list builds", out.stdout).group(1))


PY = "/usr/bin/python3" if os.path.exists("/usr/bin/python3") else sys.executable
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def tribopost_cli(*args, cwd=None, check=True):
    """Runs `python3 -m tribopost ARGS` (the command line, in its own process)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT / "postproc"), MPLBACKEND="Agg")
    p = subprocess.run([PY, "-m", "tribopost", *map(str, args)], cwd=cwd, env=env, capture_output=True,
                       text=True, timeout=300)
    if check:
        assert p.returncode == 0, f"{args}\nstdout:\n{p.stdout}\nstderr:\n{p.stderr}"
    return p


def foam_field_file(path, cls, values):
    """Writes an OpenFOAM field file of a nonuniform internalField: values (N, 3) or (N, 1)."""
    vals = np.atleast_2d(values)
    body = "\n".join("(" + " ".join(repr(float(v)) for v in row) + ")" if vals.shape[1] == 3
                     else repr(float(row[0])) for row in vals)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(f"FoamFile\n{{\n    class {cls};\n}}\ninternalField   nonuniform List<x> \n"
                    f"{len(vals)}\n(\n{body}\n)\n;\n")


def run(script, workdir, nprocs=1, timeout=300, args=()):
    """Writes `script` to workdir/in.test and runs it; returns a Run."""
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    (workdir / "in.test").write_text(script)
    cmd = [DRIVER, "-in", "in.test", "-log", "none", "-echo", "none", *args]
    if nprocs > 1:
        cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(nprocs), *cmd]
    env = dict(os.environ, OMPI_MCA_rmaps_base_oversubscribe="1")
    proc = subprocess.run(cmd, cwd=workdir, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          text=True, errors="replace", timeout=timeout, env=env)
    return Run(proc, workdir)


def e_eq(E1, nu1, E2, nu2):
    return 1.0 / ((1 - nu1 ** 2) / E1 + (1 - nu2 ** 2) / E2)


def hertz_area(r_eq, m_eq, E_eq, vn):
    """Maximum Hertz contact area (disperser paper Eq. 20)."""
    return math.pi * r_eq ** 2 * (15 * m_eq * vn ** 2 / (16 * E_eq * r_eq ** 3)) ** 0.4


def box_head(region, ntypes, neighbor, boundary="f f f", charge=True, procs="", delay0=True):
    """The start of a test scene in SI units: granular atoms (with charge: hybrid granular
    charge), `boundary`, `procs` (a processors line or ""), the box `region reg block REGION`
    of ntypes atom types, `neighbor NEIGHBOR` and (delay0) `neigh_modify delay 0`.  The
    arguments may be {placeholders} of a template that is .format()ed later."""
    lines = [f"atom_style {'hybrid granular charge' if charge else 'granular'}", "atom_modify map array",
             f"boundary {boundary}", "newton off", "communicate single vel yes", "units si", procs,
             f"region reg block {region} units box", f"create_box {ntypes} reg", f"neighbor {neighbor}"]
    if delay0:
        lines.append("neigh_modify delay 0")
    return "\n".join(l for l in lines if l) + "\n"


def rel(a, b):
    return abs(a - b) / max(abs(b), 1e-300)


MATERIALS = """
hard_particles yes
fix m1 all property/global youngsModulus peratomtype {E}
fix m2 all property/global poissonsRatio peratomtype {nu}
fix m3 all property/global coefficientRestitution peratomtypepair {n} {e}
fix m4 all property/global coefficientFriction peratomtypepair {n} {mu}
"""


def materials(E, nu, e=1.0, mu=0.0):
    n = len(E)
    return MATERIALS.format(E=" ".join(map(str, E)), nu=" ".join(map(str, nu)), n=n,
                            e=" ".join([str(e)] * n * n), mu=" ".join([str(mu)] * n * n))


def run_page_examples(page, prefix, cwd, timeout=120):
    """Run the `sh` lines of a tool page's Examples section (docs/PAGE) in cwd with the project's
    Python (postproc on PYTHONPATH); each line must start with prefix (the tool's path). Returns
    the CompletedProcess of each line; a line that fails is an assertion error with its stderr."""
    import shlex
    text = (ROOT / "docs" / page).read_text()
    ex = re.search(r"^## Examples\n(.*?)^## ", text, re.S | re.M).group(1)
    lines = [ln for b in re.findall(r"```sh\n(.*?)```", ex, re.S) for ln in b.splitlines() if ln.strip()]
    assert lines and all(ln.startswith(prefix) for ln in lines), lines
    env = dict(os.environ, PYTHONPATH=str(ROOT / "postproc"))
    out = []
    for line in lines:
        args = shlex.split(line.split("#")[0])
        r = subprocess.run([PY, str(ROOT / args[0])] + args[1:], cwd=cwd, env=env, capture_output=True,
                           text=True, timeout=timeout)
        assert r.returncode == 0, (line, r.stderr)
        out.append(r)
    return out
