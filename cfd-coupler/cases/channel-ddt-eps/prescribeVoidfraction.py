#!/usr/bin/env python3
"""Write voidfraction(t) = EPS0 - RATE*t (uniform) into the time directories
t = k*DT, k = 1..N, of this case, for triboGasFoam's readCouplingFields.

Usage: cfd-coupler/cases/channel-ddt-eps/prescribeVoidfraction.py [CASE_DIR]
           [--eps0 0.8] [--rate 0.5] [--dt 0.01] [--steps 20]
CASE_DIR defaults to the script's own folder; run the repository's script (it
imports tribocoupler's strict number parsing) on a copy of the case by naming
the copy.  Numbers are parsed strictly (nan, inf, 1e are errors naming the
option and the value, exit status 2); DT > 0, STEPS >= 1, and the voidfraction
must stay in (0, 1] at every written time.
The gas must leave through the outlet at the superficial velocity
RATE*x (continuity: d(eps)/dt + d(eps U)/dx = 0).
"""
import argparse
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from tribocoupler.argtypes import finite, number  # noqa: E402

HEADER = """FoamFile
{
    version     2.0;
    format      ascii;
    class       volScalarField;
    location    "%s";
    object      voidfraction;
}

dimensions      [0 0 0 0 0 0 0];

internalField   uniform %.17g;

boundaryField
{
    inlet        { type zeroGradient; }
    outlet       { type zeroGradient; }
    walls        { type zeroGradient; }
    frontAndBack { type empty; }
}
"""

ap = argparse.ArgumentParser(description=__doc__,
                             formatter_class=argparse.RawDescriptionHelpFormatter)
ap.add_argument("case", nargs="?", default=os.path.dirname(os.path.abspath(__file__)))
ap.add_argument("--eps0", type=finite, default=0.8)
ap.add_argument("--rate", type=finite, default=0.5)
ap.add_argument("--dt", type=number(float, 0, True), default=0.01)
ap.add_argument("--steps", type=number(int, 1), default=20)
a = ap.parse_args()
for k in (0, a.steps):
    eps = a.eps0 - a.rate * k * a.dt
    if not 0 < eps <= 1:
        ap.error(f"--eps0 {a.eps0!r} --rate {a.rate!r}: the voidfraction {eps!r} at t = {k * a.dt!r} "
                 f"is not in (0, 1]")

for k in range(1, a.steps + 1):
    t = k * a.dt
    name = "%g" % t            # matches OpenFOAM's 'general' time names
    os.makedirs(os.path.join(a.case, name), exist_ok=True)
    with open(os.path.join(a.case, name, "voidfraction"), "w") as fh:
        fh.write(HEADER % (name, a.eps0 - a.rate * t))
