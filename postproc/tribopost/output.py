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
