"""Hard case: fast impacts with the duct scene's own contact settings stay bounded.

Powder at 10-20 m/s in a duct meets slower powder near the walls: head-on impacts reach 20-40 m/s.
The contact lines (materials, pair style) are inputs/contacts.in, which in.duct includes, and the
wall is in.duct's, with the values of its scene file; the time step is the scene's. Closed form: with the Hertz model and its restitution damping, the
rebound speed is e times the impact speed (e = 0.97 particle-particle, 0.85 particle-wall) for
every impact speed; a resolved collision gives it (checked at dt / 10). At the paper's 1e-7 s the
collision lasts about two steps and impacts above 15 m/s come out faster than they went in
(docs/duct-scene.md), which this test also pins."""
import re
import sys

import pytest

from harness import ROOT, run

sys.path.insert(0, str(ROOT / "cfd-coupler"))
from tribocoupler import scene as scenes  # noqa: E402

# the scene's own contact lines: in.duct with the values of its scene file
VARS = dict(scenes.liggghts_vars(scenes.load(ROOT / "inputs/duct/scene.toml")))
SCENE = re.sub(r"\$\{(\w+)\}", lambda m: VARS.get(m.group(1), m.group(0)),
               (ROOT / "inputs/duct/in.duct").read_text())
R = 30e-6


def scene_value(name):
    return float(VARS[name])


def contact_lines():
    """The contact block that in.duct includes (inputs/contacts.in: materials, the model chosen by
    particles.contact, pair style) as it stands, and in.duct's wall at y = -1 mm."""
    assert "include ${inputs_dir}/contacts.in" in (ROOT / "inputs/duct/in.duct").read_text()
    block = re.sub(r"\$\{(\w+)\}", lambda m: VARS.get(m.group(1), m.group(0)),
                   (ROOT / "inputs/contacts.in").read_text())
    wall = next(l for l in SCENE.splitlines() if l.startswith("fix ylo all wall/gran"))
    return "hard_particles yes\n" + block, wall


def restitution(tmp_path, kind, v, dt, phase):
    """Rebound / impact speed of one impact at speed v (pair: relative speed)."""
    contacts, wall = contact_lines()
    gap = 2e-6 + v * dt * phase  # where the first overlapping step falls in the contact
    if kind == "pair":
        atoms = f"""create_atoms 1 single 0 0 {-R - gap / 2!r}
create_atoms 1 single 0 0 {R + gap / 2!r}
set atom * diameter 60e-6 density 1050
velocity all set 0 0 0
set atom 1 vz {v / 2!r}
set atom 2 vz {-v / 2!r}
variable vout equal vz[2]-vz[1]"""
    else:
        atoms = f"""{wall}
create_atoms 1 single 0 {-1e-3 + R + gap!r} 0
set atom * diameter 60e-6 density 1050
velocity all set 0 0 0
set atom 1 vy {-v!r}
variable vout equal vy[1]"""
    nsteps = int(round((gap + 4e-6) / v / dt + 2e-6 / dt))  # well past the contact
    script = f"""atom_style hybrid granular charge
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
region reg block -1e-3 1e-3 -1e-3 1e-3 -1e-3 1e-3 units box
create_box 2 reg
neighbor 6e-5 bin
neigh_modify delay 0
{contacts}
timestep {dt!r}
{atoms}
fix integr all nve/sphere
thermo_style custom step v_vout
thermo_modify format float %.10g
thermo {nsteps}
run {nsteps}
"""
    r = run(script, tmp_path / f"{kind}_{v}_{dt}_{phase}")
    assert r.returncode == 0, r.stdout[-2000:]
    return r.thermo()[-1]["vout"] / v


PHASES = (0.0, 0.25, 0.5, 0.75)


@pytest.mark.parametrize("kind,e", [("pair", 0.97), ("wall", 0.85)])
def test_fast_impacts_bounded_at_the_scene_step(tmp_path, kind, e):
    dt = scene_value("dem_dt")
    for v in (2.0, 10.0, 20.0, 40.0):
        es = [restitution(tmp_path, kind, v, dt, p) for p in PHASES]
        # bounded: never more energy out than in, and close to the closed form
        assert max(es) < 1.0, (kind, v, es)
        assert all(abs(x - e) < 0.07 * e for x in es), (kind, v, es)  # measured: 4 % (pair), 6 % (wall, 40 m/s)
        # resolved (dt / 10): the closed form itself
        assert abs(restitution(tmp_path, kind, v, dt / 10, 0.0) - e) < 0.005, (kind, v)


def test_paper_step_gains_energy_in_fast_impacts(tmp_path):
    """Why the scene does not use the paper's 1e-7 s (docs/duct-scene.md)."""
    es = [restitution(tmp_path, "pair", 40.0, 1e-7, p) for p in PHASES + (0.125, 0.375)]
    assert max(es) > 1.2, es
