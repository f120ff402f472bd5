#!/usr/bin/env python3
"""Minimal reader for ASCII OpenFOAM field files (internalField only).

Used by run_solver_checks.sh.  Command-line use:

    foamfield.py diff FILE_A FILE_B      max |a-b| and max |a|
    foamfield.py stats FILE              min/max/mean of each component
"""
import re
import sys


def _strip_comments(text):
    text = re.sub(r"/\*.*?\*/", " ", text, flags=re.S)
    return re.sub(r"//[^\n]*", " ", text)


def read_internal_field(path):
    """Return the internalField as a list of tuples (one per cell/face)."""
    with open(path) as fh:
        text = _strip_comments(fh.read())
    m = re.search(r"\binternalField\s+(uniform|nonuniform)\s*", text)
    if not m:
        raise ValueError("%s: no internalField" % path)
    rest = text[m.end():]
    if m.group(1) == "uniform":
        val = re.match(r"\s*(\([^)]*\)|[^\s;]+)", rest).group(1)
        return "uniform", [_parse_value(val)]
    # nonuniform List<type> N ( ... )
    lm = re.match(r"\s*List<\w+>\s*(\d+)\s*\(", rest)
    if not lm:
        # zero-size lists may be written as 'List<scalar> 0()'
        raise ValueError("%s: cannot parse nonuniform list" % path)
    n = int(lm.group(1))
    body = rest[lm.end():]
    values = []
    if body.lstrip().startswith("("):           # vectors/tensors
        for vm in re.finditer(r"\(([^()]*)\)", body):
            values.append(tuple(float(x) for x in vm.group(1).split()))
            if len(values) == n:
                break
    else:
        toks = body.split(")", 1)[0].split()
        values = [(float(x),) for x in toks[:n]]
    if len(values) != n:
        raise ValueError("%s: expected %d values, got %d"
                         % (path, n, len(values)))
    return "nonuniform", values


def _parse_value(s):
    s = s.strip()
    if s.startswith("("):
        return tuple(float(x) for x in s.strip("()").split())
    return (float(s),)


def values(path, ncells=None):
    kind, vals = read_internal_field(path)
    if kind == "uniform" and ncells:
        vals = vals * ncells
    return vals


def max_diff(path_a, path_b):
    a = values(path_a)
    b = values(path_b)
    if len(a) == 1 and len(b) > 1:
        a = a * len(b)
    if len(b) == 1 and len(a) > 1:
        b = b * len(a)
    if len(a) != len(b):
        raise ValueError("size mismatch %d vs %d" % (len(a), len(b)))
    dmax = max(abs(x - y) for va, vb in zip(a, b) for x, y in zip(va, vb))
    amax = max(abs(x) for va in a for x in va)
    return dmax, amax


def main(argv):
    if len(argv) == 4 and argv[1] == "diff":
        d, m = max_diff(argv[2], argv[3])
        print("%.6e %.6e" % (d, m))
        return 0
    if len(argv) == 3 and argv[1] == "stats":
        vals = values(argv[2])
        for c in range(len(vals[0])):
            col = [v[c] for v in vals]
            print("%d %.10g %.10g %.10g"
                  % (c, min(col), max(col), sum(col) / len(col)))
        return 0
    sys.stderr.write(__doc__)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
