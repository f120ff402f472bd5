"""The regions of the disperser's gas mesh convergence (inputs/disperser/mesh_convergence.py,
docs/disperser-scene.md "Mesh convergence of the gas"): the capsule-pressure region is the capsule
outside the lip whatever the inlet's radius, so a stagnation bump under the jet (on the well and
the lip) does not reach its mean."""
import sys

import numpy as np
import pytest

from harness import ROOT

sys.path.insert(0, str(ROOT / "inputs" / "disperser"))
import disperser_geometry as G  # noqa: E402
import mesh_convergence as MC  # noqa: E402


@pytest.mark.parametrize("over", [{"r_inlet": 1.0}, {}, {"r_inlet": 2.4, "jet_radius": 2.4}])
def test_capsule_region_is_outside_the_jet_for_any_inlet(over):
    p = G.params(over)
    # cell centres on a grid in the capsule's gas (0 < z < the top) and in the nozzle
    h = 0.1
    g = np.arange(-p.r_capsule + h / 2, p.r_capsule, h)
    x, y = (a.ravel() for a in np.meshgrid(g, g))
    r = np.hypot(x, y)
    pts = [np.column_stack([x, y, np.full_like(x, z)]) for z in (0.05, 0.5, 1.2)]
    C = np.vstack(pts)
    C = C[(np.hypot(C[:, 0], C[:, 1]) < p.r_capsule) & (C[:, 2] < p.top_height(np.hypot(C[:, 0], C[:, 1])))]
    noz = np.column_stack([x, y, np.full_like(x, 0.5 * (p.h_centre + p.z_inlet))])[r < p.r_inlet]
    C = np.vstack([C, noz]) * 1e-3
    cap, nozzle, _ = MC.regions(C, p)
    rc = np.hypot(C[:, 0], C[:, 1]) * 1e3
    # a pressure of 1 bar plus a stagnation bump of 0.5 bar wherever the jet turns (r < r_well + 2
    # r_lip, the well and the lip): the capsule's mean is the 1 bar of the capsule
    pr = 1.0 + 0.5 * (rc < p.r_well + 2 * p.r_lip)
    assert cap.sum() > 1000 and not (cap & nozzle).any() and nozzle.sum() == len(noz)
    assert float(pr[cap].mean()) == 1.0
    # the whole capsule outside the lip is in it: the cells in r_well + 2 r_lip < r < r_capsule
    assert cap.sum() == int(np.sum((rc > p.r_well + 2 * p.r_lip) & (C[:, 2] > 0) & (C[:, 2] * 1e3 < p.h_centre)))
    # the rule before, r > 2 r_inlet, took the bump in at r_inlet = 1 mm
    if p.r_inlet == 1.0:
        old = (rc > 2 * p.r_inlet) & (C[:, 2] > 0) & (C[:, 2] * 1e3 < p.h_centre)
        assert float(pr[old].mean()) > 1.01
