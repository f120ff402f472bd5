"""The turbulence scene end to end, tiny (inputs/turbulence/run.py --profile tiny: a 16^3 HIT gas
in the coupler daemon, two-way, lift, Magnus and torque on; JKR particles, one population charged
with fix electro/ewald; ghost tracers), with checks that fail for wrong physics:

* gas + particles conserve momentum in two-way mode (to 1e-5 of the exchanged momentum: the
  P3M mesh forces of fix electro/ewald are not exactly momentum-conserving);
* every particle is in exactly one agglomerate (two independent cluster searches agree, the
  sizes add up to the population, no particle in two);
* the ghost-collision kernel of the nearly inertia-free neutral tracers is the Saffman-Turner
  value (8 pi eps / (15 nu))^(1/2) R^3 within its statistical error (+ 5 % for the
  non-Gaussian velocity gradient of real turbulence)."""
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from harness import ROOT

sys.path.insert(0, str(ROOT / "postproc"))
from tribopost import agglomeration as ag  # noqa: E402

RUN = ROOT / "inputs" / "turbulence" / "run.py"


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("turb")
    p = subprocess.run(["/usr/bin/python3", str(RUN), "--profile", "tiny", "--out", str(out)],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=900)
    assert p.returncode == 0, p.stdout[-4000:]
    return out, json.loads((out / "results.json").read_text()), p.stdout


def test_momentum_balance_two_way(tiny):
    out, res, _ = tiny
    m = res["momentum"]
    assert m["rows"] > 100
    assert m["gas_change_max"] > 1e-14            # the particles did push the gas
    # P3M mesh forces do not sum to zero exactly: measured 1.5e-7 of the exchanged momentum
    assert m["drift_max"] < 1e-5 * m["gas_change_max"], m


def test_no_agglomerate_counted_twice(tiny):
    """The last contact frame's bonds: union-find (tribopost) and scipy's connected components
    give the same partition; each particle of a population is in one agglomerate; some
    agglomerates did form (the check is not trivial)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from tribopost.dump import read_snapshot
    out, res, _ = tiny
    frames = ag.read_local_dump(out / "contacts.txt")
    L = res["info"]["L"]
    ev = ag.contact_events(frames, L, 10, 1.0)
    snap = read_snapshot(out / "particles.txt")
    ids, types = snap["id"].astype(int), snap["type"].astype(int)
    formed = 0
    for t, p in enumerate(res["info"]["populations"], start=1):
        if t == 1:
            continue
        mine = ids[types == t]
        idx = {i: k for k, i in enumerate(mine)}
        bonds = np.array([(idx[a], idx[b]) for a, b in ev["bonds"] if a in idx and b in idx], int).reshape(-1, 2)
        # no bond joins two populations (they are excluded from each other)
        assert all((a in idx) == (b in idx) for a, b in ev["bonds"] if a in idx or b in idx)
        lab = ag.agglomerates(len(mine), bonds)
        g = coo_matrix((np.ones(len(bonds)), (bonds[:, 0], bonds[:, 1])), shape=(len(mine),) * 2)
        nc, lab2 = connected_components(g, directed=False)
        assert lab.max() + 1 == nc
        # the same partition: labels map one to one
        pairs = set(zip(lab.tolist(), lab2.tolist()))
        assert len(pairs) == nc
        sizes = np.bincount(lab)
        assert sizes.sum() == len(mine) == p["n"]
        formed += int((sizes > 1).sum())
        e = next(e for e in res["pops"] if e["name"] == p["name"])
        assert e["agglomerates"] == nc
    assert formed > 0


def test_tracer_kernel_saffman_turner(tiny):
    out, res, _ = tiny
    tr = res["tracers"]
    assert tr["collisions"] > 100
    tol = 3 * tr["rel_error_stat"] + 0.05
    assert abs(tr["ratio"] - 1) < tol, tr
