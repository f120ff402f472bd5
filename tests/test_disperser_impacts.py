"""Where the disperser's wall impacts are (inputs/disperser/impacts.py, docs/disperser-scene.md
"Where the fastest impacts are"): the wall classifier on hand-placed points one radius off each
closed-form wall, the fall speed in a uniform jet against the closed form of a constant drag
coefficient, and the placement of impacts on a hand-made run (dumps and a real event log) whose
impact points are known."""
import json
import math
import sys

import numpy as np
import pytest

from harness import ROOT

sys.path.insert(0, str(ROOT / "inputs" / "disperser"))
sys.path.insert(0, str(ROOT / "postproc"))
import disperser_geometry as G  # noqa: E402
import impacts as I  # noqa: E402

R = 0.0545      # mm, a 109 um bead


def _points(p):
    """(name, (x, y, z) mm, expected normal) one radius R off each wall, in the gas."""
    z1 = -p.t_base
    z2 = z1 - p.l_duct
    z3 = z2 - p.l_funnel
    lip_c = p.r_well + p.r_lip
    s = (p.h_centre - p.h_rim) / (p.r_capsule - p.r_inlet)          # slope of the top
    nt = -np.array([s, 1.0]) / math.hypot(s, 1.0)                  # the top's normal (r, z) into the gas: down
    r_top = 6.0
    pt = np.array([r_top, p.top_height(r_top)]) + R * nt
    a = math.radians(45)
    rf = math.hypot(p.r_duct - p.r_outlet, p.l_funnel)
    nf = np.array([-p.l_funnel, p.r_duct - p.r_outlet]) / rf        # the funnel's normal (r, z) into the gas
    mid = np.array([0.5 * (p.r_duct + p.r_outlet), 0.5 * (z2 + z3)])
    pf = mid + R * nf
    hx, hy = p.hole_centres()[3]                                     # hole 3, on the +y axis
    rt, rb = p.d_hole_top / 2, p.d_hole_bottom / 2
    nh = np.array([-p.t_base, rt - rb]) / math.hypot(p.t_base, rt - rb)   # the hole's wall normal (rho, z), inwards
    ph = np.array([0.5 * (rt + rb), -0.5 * p.t_base]) + R * nh
    return [("well", (1.0, 0.0, R), (0, 0, 1)),
            ("lip", (0.0, lip_c, p.r_lip + R), (0, 0, 1)),
            ("lip", (lip_c + (p.r_lip + R) * math.cos(a), 0.0, (p.r_lip + R) * math.sin(a)),
             (math.cos(a), 0, math.sin(a))),
            ("floor", (7.0 / math.sqrt(2), 7.0 / math.sqrt(2), R), (0, 0, 1)),
            ("top", (pt[0], 0.0, pt[1]), (nt[0], 0, nt[1])),
            ("outer wall", (0.0, -(p.r_capsule - R), 0.5 * p.h_rim), (0, 1, 0)),
            ("inlet pipe", (p.r_inlet - R, 0.0, p.h_centre + 1.0), (-1, 0, 0)),
            ("holes", (hx, hy + ph[0], ph[1]), (0, nh[0], nh[1])),
            ("duct ceiling", (5.0, 0.0, z1 - R), (0, 0, -1)),
            ("duct wall", (p.r_duct - R, 0.0, z1 - 5.0), (-1, 0, 0)),
            ("funnel", (pf[0], 0.0, pf[1]), (nf[0], 0, nf[1])),
            ("outlet pipe", (0.0, p.r_outlet - R, z3 - 1.0), (0, -1, 0)),
            ("inlet disc", (0.3, 0.0, p.z_inlet - R), (0, 0, -1))]


@pytest.mark.parametrize("duct", [{}, G.FUNNEL], ids=["straight", "funnel"])
def test_wall_of_hand_placed_points(duct):
    # the top inclined down to the outer wall (l_annulus 0; the flat annulus of the defaults: below)
    p = G.Params(l_annulus=0, **duct)
    pts = _points(p)
    if p.straight_duct:
        # the straight duct's last l_funnel + l_outlet are duct wall: the points R off the
        # contraction's walls are R off it
        pts = [("duct wall" if w in ("funnel", "outlet pipe") else w, q, ne) for w, q, ne in pts]
        assert I.walls(p) == tuple(w for w in I.WALLS if w not in ("funnel", "outlet pipe", "annulus top"))
        # and a point R inside the duct wall 0.1 mm above the outlet disc is one radius off it
        names, dist, n = I.wall_of(p, 0.0, p.r_duct - R, p.z_outlet + 0.1)
        assert names[0] == "duct wall" and dist[0] == pytest.approx(R) and n[0] == pytest.approx([0, -1, 0])
    else:
        assert I.walls(p) == tuple(w for w in I.WALLS if w != "annulus top")
    names, dist, n = I.wall_of(p, *np.array([q for _, q, _ in pts]).T)
    assert list(names) == [w for w, _, _ in pts]
    assert dist == pytest.approx(np.full(len(pts), R), abs=1e-9)
    for (w, _, ne), nn in zip(pts, n):
        assert nn == pytest.approx(np.array(ne, float) / np.linalg.norm(ne), abs=1e-9), w
    # over a hole's mouth there is no floor: a centre R above the mouth's middle is nearest the hole's
    # tapered wall (its distance to the wall's line, the nearest point just below the edge), not the
    # floor R below it
    hx, hy = p.hole_centres()[0]
    names, dist, _ = I.wall_of(p, hx, hy, R)
    rt, rb, t = p.d_hole_top / 2, p.d_hole_bottom / 2, p.t_base
    assert names[0] == "holes" and dist[0] == pytest.approx((rt * t + R * (rt - rb)) / math.hypot(t, rt - rb))
    # the classifier follows the parameters: the top of a lower annulus
    q = G.Params(h_rim=1.2, l_annulus=0)
    names, dist, _ = I.wall_of(q, 11.9, 0.0, q.top_height(11.9) - R)
    assert names[0] == "top"


def test_wall_of_the_flat_annulus():
    """With a flat annulus (l_annulus > 0) a centre R under its top is at the 'annulus top' (normal
    down), one under the incline still at the 'top' (its normal from the incline's own slope), and
    the inclined top (l_annulus 0, no flat part) has no annulus top."""
    q = G.Params(l_annulus=5.5)
    b = q.r_capsule - q.l_annulus
    names, dist, n = I.wall_of(q, np.array([9.0, 0.0]), np.array([0.0, 8.0]), np.array([q.h_rim - R] * 2))
    assert list(names) == ["annulus top"] * 2 and dist == pytest.approx([R, R], abs=1e-9)
    assert n[0] == pytest.approx([0, 0, -1], abs=1e-12) and n[1] == pytest.approx([0, 0, -1], abs=1e-12)
    s = (q.h_centre - q.h_rim) / (b - q.r_inlet)
    nt = -np.array([s, 1.0]) / math.hypot(s, 1.0)
    pt = np.array([4.0, q.top_height(4.0)]) + R * nt
    names, dist, n = I.wall_of(q, pt[0], 0.0, pt[1])
    assert names[0] == "top" and dist[0] == pytest.approx(R, abs=1e-9)
    assert n[0] == pytest.approx([nt[0], 0, nt[1]], abs=1e-9)
    assert "annulus top" in I.walls(q) and q == G.Params()       # the defaults' flat annulus
    p = G.Params(l_annulus=0)
    assert "annulus top" not in I.walls(p)
    r = np.linspace(q.r_inlet + 0.1, p.r_capsule - 0.1, 50)
    names, _, _ = I.wall_of(p, r, 0 * r, p.top_height(r) - R)
    assert "annulus top" not in set(names)


def test_jet_fall_speed_against_constant_drag():
    """K constant: v = u (1 - exp(-t / tau)), z = u t - u tau (1 - exp(-t / tau)), tau = m / K,
    so z(v) = -tau v - tau u ln(1 - v / u)."""
    d, rho_p, u = 109e-6, 2500.0, 240.0
    m = rho_p * math.pi / 6 * d ** 3
    tau = 3e-3
    for v in (5.0, 25.0, 120.0):
        L = -tau * v - tau * u * math.log(1 - v / u)
        assert I.jet_fall_speed(d, rho_p, 1.2, 1.8e-5, u, L, drag=lambda w: np.full_like(w, m / tau)) \
            == pytest.approx(v, rel=1e-4)
    # the scene's drag: the speed grows with the fall and stays below the jet's
    v4 = I.jet_fall_speed(d, rho_p, 1.24, 1.827e-5, u, 4e-3)
    v16 = I.jet_fall_speed(d, rho_p, 1.24, 1.827e-5, u, 16e-3)
    assert 0 < v4 < v16 < u


def hand_made_run(run):
    """The folder `run` of a hand-made run: bead 1 falls at 20 m/s onto the well from z = 2 mm;
    bead 2 flies at 10 m/s radially into the outer wall after a p-p collision with bead 3, so its
    impact is placed back from the dump after; the events in a real event log (tribopost's writer)."""
    from tribopost.events import write_event_log
    p = G.Params()
    run.mkdir()
    dt, d = 4e-7, 109e-6
    meta = {"geometry": {}, "n_particles": 3,
            "vars": {"rho_p": "2500", "kn_pw": "358261", "kscale_pulse": "0.01", "e_pw": "0.7"},
            "scene": {"diameter": d, "dt": dt, "gas_store": ""}}
    (run / "scene.json").write_text(json.dumps(meta))
    tc = I.contact_time(meta)
    Rm = d / 2
    # bead 1: z = 2 mm - 20 m/s t; touches the well (z = R) at t1 = (2e-3 - R) / 20, leaves tc later
    t1 = (2e-3 - Rm) / 20.0
    # bead 2: r = 11 mm + 10 m/s t along +x at z = 0.7 mm; touches the outer wall at t2, leaves at
    # t2 + tc and comes back at 7 m/s; a p-p event at 0.05 ms (with bead 3) makes the straight line from
    # the dump before unusable, so its impact is placed back from the dump after
    t2 = (p.r_capsule * 1e-3 - Rm - 11e-3) / 10.0
    snaps = {0.0: {1: ((0, 1e-3, 2e-3), (0, 0, -20)), 2: ((11e-3, 0, 0.7e-3), (10, 0, 0)),
                   3: ((-5e-3, 0, 1e-3), (0, 0, 0))},
             1e-4: {1: ((0, 1e-3, Rm + 0.7 * 20 * (1e-4 - t1 - tc)), (0, 0, 14)),
                    2: ((p.r_capsule * 1e-3 - Rm - 7.0 * (1e-4 - t2 - tc), 0, 0.7e-3), (-7, 0, 0)),
                    3: ((-5e-3, 0, 1e-3), (0, 0, 0))}}
    lines = []
    for t, snap in snaps.items():
        lines += ["ITEM: TIMESTEP", str(int(round(t / dt))), "ITEM: NUMBER OF ATOMS", str(len(snap)),
                  "ITEM: BOX BOUNDS ff ff ff", "-0.02 0.02", "-0.02 0.02", "-0.03 0.01",
                  "ITEM: ATOMS id type x y z vx vy vz radius q"]
        lines += [f"{i} 1 {x!r} {y!r} {z!r} {vx!r} {vy!r} {vz!r} {Rm!r} 0" for i, ((x, y, z), (vx, vy, vz)) in snap.items()]
    (run / "dump.disperser").write_text("\n".join(lines) + "\n")
    ev = {"time": [5e-5, t2 + tc, t1 + tc], "step": [125, int((t2 + tc) / dt), int((t1 + tc) / dt)],
          "id": [2, 2, 1], "partner": [3, -1, -1], "wall": [-1, 0, 0], "vn": [0.1, 10.0, 20.0],
          "vt": [0.0, 0.0, 0.0], "delta_max": [0.0] * 3, "area": [0.0] * 3, "dq": [0.0] * 3,
          "q_before": [0.0] * 3, "q_partner_before": [0.0] * 3}
    write_event_log(run / "events.h5", {k: np.array(v) for k, v in ev.items()}, walls=("walls", "inlet"))
    return p, d / 2


def test_impacts_of_a_hand_made_run(tmp_path):
    """The impacts of hand_made_run() where they were made."""
    run = tmp_path / "run"
    p, Rm = hand_made_run(run)
    res = I.analyse(run, top=2, log=lambda *a: None)
    assert res["pw_events"] == 2
    assert set(res["by_wall"]) == {"well", "outer wall"}
    top = {e["wall"]: e for e in res["top"]}
    w, o = top["well"], top["outer wall"]
    assert w["vn"] == 20.0 and w["placed"] == "fwd" and w["id"] == 1
    assert w["distance_um"] == pytest.approx(Rm * 1e6, abs=1e-3)
    assert w["r_mm"] == pytest.approx(1.0) and w["vn_from_dump"] == pytest.approx(20.0)
    assert o["placed"] == "back" and o["distance_um"] == pytest.approx(Rm * 1e6, abs=0.5)
    assert o["z_mm"] == pytest.approx(0.7)
    assert res["by_wall"]["well"]["max"] == 20.0 and res["by_wall"]["outer wall"]["above_10"] == 0


def test_fall_through_a_uniform_profile_is_the_jet_fall():
    d, rho_p, mu, rho, u = 109e-6, 2500.0, 1.827e-5, 1.3, 237.0
    zp = np.array([0.0, 5e-3])
    v = I.fall_through_profile(d, rho_p, mu, 3.9e-3, 0.05e-3, zp, np.full(2, u), np.full(2, rho))
    assert v == pytest.approx(I.jet_fall_speed(d, rho_p, rho, mu, u, 3.85e-3), rel=1e-4)
    # a stream that slows towards the floor (a stagnation zone) gives less
    slow = I.fall_through_profile(d, rho_p, mu, 3.9e-3, 0.05e-3, np.array([0.0, 1e-3, 5e-3]),
                                  np.array([0.0, u, u]), np.full(3, rho))
    assert slow < v


def test_the_pages_examples_run(tmp_path):
    """The Examples of docs/disperser-impacts.md on hand_made_run() in the folder `run`."""
    from harness import run_page_examples
    hand_made_run(tmp_path / "run")
    for r in run_page_examples("disperser-impacts.md", "inputs/disperser/impacts.py run ", tmp_path):
        assert "well" in r.stdout and "outer wall" in r.stdout
    (res,) = json.loads((tmp_path / "impacts.json").read_text())
    assert res["pw_events"] == 2 and len(res["top"]) == 2
