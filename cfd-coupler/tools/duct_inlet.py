#!/usr/bin/env python3
"""The developed laminar profile of a rectangular duct as the inlet of an
OpenFOAM case (duct paper, Table I):

  v_z(x, y) = (16 beta^2 / pi^4) sum_{n, m odd} sin(n pi x/a) sin(m pi y/b) / (n m (beta^2 n^2 + m^2)),
  beta = b / a, 0 <= x <= a, 0 <= y <= b,

scaled to a given mean velocity.  The mean of one term over the section is
(2/(n pi)) (2/(m pi)), so the mean of the series is
(64 beta^2 / pi^6) sum 1 / (n^2 m^2 (beta^2 n^2 + m^2)).

Library: duct_profile(x, y, a, b, u_mean) at points, face_average(...) over
axis-aligned rectangles (exact: the mean of sin(k x) over an interval is
analytic), so the inlet carries exactly u_mean times the section area on any
mesh resolution.  Command line:
  duct_inlet.py CASE --umean 10 [--patch inlet] [--axis z]
reads the inlet faces from CASE/constant/polyMesh (after blockMesh) and writes
their face-averaged values into CASE/0/U.
"""
import argparse
import math
import re
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from tribocoupler import foamfield  # noqa: E402
from tribocoupler.argtypes import finite  # noqa: E402

NTERMS = 101  # odd indices 1..201: the series converges as 1/(n m (n^2 + m^2))


def _terms(a, b, nterms):
    beta = b / a
    k = np.arange(1, 2 * nterms, 2, dtype=float)
    n, m = np.meshgrid(k, k, indexing="ij")
    return beta, n, m, 1.0 / (n * m * (beta ** 2 * n ** 2 + m ** 2))


def series_mean(a, b, nterms=NTERMS):
    beta, n, m, c = _terms(a, b, nterms)
    return 64 * beta ** 2 / math.pi ** 6 * float(np.sum(c / (n * m)))


def duct_profile(x, y, a, b, u_mean, nterms=NTERMS):
    """Axial velocity at (x, y) (arrays; 0..a, 0..b) for mean velocity u_mean."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    beta, n, m, c = _terms(a, b, nterms)
    sx = np.sin(np.multiply.outer(x, n[:, 0]) * math.pi / a)      # (..., N)
    sy = np.sin(np.multiply.outer(y, m[0, :]) * math.pi / b)      # (..., M)
    v = 16 * beta ** 2 / math.pi ** 4 * np.einsum("...i,ij,...j->...", sx, c, sy)
    return u_mean * v / series_mean(a, b, nterms)


def face_average(x1, x2, y1, y2, a, b, u_mean, nterms=NTERMS):
    """Mean axial velocity over the rectangles [x1, x2] x [y1, y2] (arrays)."""
    x1, x2, y1, y2 = (np.asarray(v, float) for v in (x1, x2, y1, y2))
    beta, n, m, c = _terms(a, b, nterms)
    kn, km = n[:, 0] * math.pi / a, m[0, :] * math.pi / b
    mx = (np.cos(np.multiply.outer(x1, kn)) - np.cos(np.multiply.outer(x2, kn))) / \
        (np.multiply.outer(x2 - x1, kn))
    my = (np.cos(np.multiply.outer(y1, km)) - np.cos(np.multiply.outer(y2, km))) / \
        (np.multiply.outer(y2 - y1, km))
    v = 16 * beta ** 2 / math.pi ** 4 * np.einsum("...i,ij,...j->...", mx, c, my)
    return u_mean * v / series_mean(a, b, nterms)


def _patch_faces(case, patch):
    """The mesh's points and the point labels of each face of `patch` (the project's polyMesh
    reader, tribocoupler/foamfield.py)."""
    mesh = Path(case) / "constant" / "polyMesh"
    try:
        patches = foamfield.patches(mesh / "boundary")
        if patch not in patches:
            raise SystemExit(f"duct_inlet: patch '{patch}' not in {mesh / 'boundary'}")
        start, nfaces = patches[patch]["startFace"], patches[patch]["nFaces"]
        return foamfield.points(mesh / "points"), foamfield.faces(mesh / "faces")[start:start + nfaces]
    except foamfield.FieldError as e:
        raise SystemExit(f"duct_inlet: {e}") from None


def set_inlet(case, u_mean, patch="inlet", axis=2):
    case = Path(case)
    pts, faces = _patch_faces(case, patch)
    ax = [d for d in range(3) if d != axis]
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    a, b = hi[ax[0]] - lo[ax[0]], hi[ax[1]] - lo[ax[1]]
    box = np.array([[pts[f, ax[0]].min(), pts[f, ax[0]].max(), pts[f, ax[1]].min(), pts[f, ax[1]].max()]
                    for f in (np.array(f) for f in faces)])
    v = face_average(box[:, 0] - lo[ax[0]], box[:, 1] - lo[ax[0]], box[:, 2] - lo[ax[1]],
                     box[:, 3] - lo[ax[1]], a, b, u_mean)
    vec = np.zeros((len(v), 3))
    vec[:, axis] = v
    lst = "\n".join(f"({p[0]!r} {p[1]!r} {p[2]!r})" for p in vec)
    entry = (f"{patch}\n    {{\n        type fixedValue;\n        value nonuniform List<vector> {len(v)}\n(\n"
             f"{lst}\n)\n;\n    }}")
    ufile = case / "0" / "U"
    text = ufile.read_text()
    new, n = re.subn(r"\b" + re.escape(patch) + r"\s*\{[^{}]*\}", lambda _: entry, text, count=1)
    if n != 1:
        raise SystemExit(f"duct_inlet: patch '{patch}' not found in {ufile}")
    ufile.write_text(new)
    area = (box[:, 1] - box[:, 0]) * (box[:, 3] - box[:, 2])
    return vec, area


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("case")
    ap.add_argument("--umean", type=finite, required=True, help="mean axial velocity, m/s")
    ap.add_argument("--patch", default="inlet")
    ap.add_argument("--axis", choices="xyz", default="z")
    a = ap.parse_args(argv)
    if not (a.umean > 0 and math.isfinite(a.umean)):
        ap.error(f"--umean expects a positive finite velocity, got {a.umean}")
    vec, area = set_inlet(a.case, a.umean, a.patch, "xyz".index(a.axis))
    v = vec[:, "xyz".index(a.axis)]
    print(f"duct_inlet: {len(v)} faces of '{a.patch}', max {v.max():.6g} m/s, "
          f"area-weighted mean {np.sum(v * area) / np.sum(area):.10g} m/s")


if __name__ == "__main__":
    sys.exit(main())
