"""CSV files written next to the figures.

Table CSVs have a header row ``name [unit],...``; summary CSVs have the rows
``quantity,value,units``.  `read_csv` reads either kind back.
"""
import csv
import os

import numpy as np


def sibling(path, suffix, tag=""):
    """`path` with its extension replaced: sibling("a/fig.png", ".csv", "_x") -> "a/fig_x.csv"."""
    stem, _ = os.path.splitext(str(path))
    return f"{stem}{tag}{suffix}"


def write_table(path, columns, units):
    """Write equal-length columns (dict name -> array) with a 'name [unit]' header."""
    names = list(columns)
    arrays = [np.asarray(columns[n]) for n in names]
    lengths = {len(a) for a in arrays}
    if len(lengths) > 1:
        raise ValueError(f"columns of different lengths: { {n: len(a) for n, a in zip(names, arrays)} }")
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow([f"{n} [{units.get(n, 'unknown')}]" for n in names])
        for row in zip(*arrays):
            w.writerow([_fmt(v) for v in row])
    return path


def write_summary(path, rows):
    """Write (quantity, value, units) rows."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["quantity", "value", "units"])
        for q, v, u in rows:
            w.writerow([q, _fmt(v), u])
    return path


def _fmt(v):
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    if isinstance(v, (np.integer,)):
        return str(int(v))
    if isinstance(v, bytes):
        return v.decode()
    return str(v)


def read_csv(path):
    """Read a tribopost CSV.

    Table: returns (dict name -> numpy array, dict name -> unit).
    Summary: returns (dict quantity -> value, dict quantity -> unit).
    """
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    if header == ["quantity", "value", "units"]:
        vals, units = {}, {}
        for q, v, u in rows[1:]:
            vals[q] = _num(v)
            units[q] = u
        return vals, units
    names, units = [], {}
    for h in header:
        if h.endswith("]") and " [" in h:
            n, u = h[:-1].split(" [", 1)
        else:
            n, u = h, "unknown"
        names.append(n)
        units[n] = u
    cols = list(zip(*rows[1:])) if len(rows) > 1 else [()] * len(names)
    data = {}
    for n, c in zip(names, cols):
        vals = [_num(v) for v in c]
        data[n] = np.array(vals) if all(isinstance(v, (int, float)) for v in vals) else np.array(c)
    return data, units


def _num(s):
    try:
        return int(s)
    except ValueError:
        try:
            return float(s)
        except ValueError:
            return s


def write_vtk_polydata(path, points, scalars=None, vectors=None, title="tribopost particles"):
    """Write particles as a legacy-VTK ASCII POLYDATA file (ParaView, VisIt open it).

    points: (N, 3) positions; scalars: dict name -> (N,) array; vectors: dict
    name -> (N, 3) array.  Every point is also a VERTICES cell, so the
    particles show without a Glyph filter.  Integer arrays are written as int,
    all others as double.
    """
    pts = np.asarray(points, float).reshape(-1, 3)
    n = len(pts)
    title = " ".join(str(title).split())[:255] or "tribopost particles"

    def fmt(a):
        return "\n".join(" ".join(repr(float(x)) for x in row) for row in np.atleast_2d(a))

    with open(path, "w") as f:
        f.write(f"# vtk DataFile Version 3.0\n{title}\nASCII\nDATASET POLYDATA\n")
        f.write(f"POINTS {n} double\n")
        if n:
            f.write(fmt(pts) + "\n")
        f.write(f"VERTICES {n} {2 * n}\n")
        f.write("".join(f"1 {k}\n" for k in range(n)))
        if n and (scalars or vectors):
            f.write(f"POINT_DATA {n}\n")
            for name, a in (scalars or {}).items():
                a = np.asarray(a).reshape(-1)
                if len(a) != n:
                    raise ValueError(f"scalar '{name}' has {len(a)} values for {n} points")
                if np.issubdtype(a.dtype, np.integer):
                    body = "\n".join(str(int(x)) for x in a)
                    kind = "int"
                else:
                    body = "\n".join(repr(float(x)) for x in a)
                    kind = "double"
                f.write(f"SCALARS {name} {kind} 1\nLOOKUP_TABLE default\n{body}\n")
            for name, a in (vectors or {}).items():
                a = np.asarray(a, float).reshape(-1, 3)
                if len(a) != n:
                    raise ValueError(f"vector '{name}' has {len(a)} values for {n} points")
                f.write(f"VECTORS {name} double\n{fmt(a)}\n")
    return path
