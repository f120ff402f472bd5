#!/usr/bin/env python3
"""Write voidfraction(t) = EPS0 - RATE*t (uniform) into the time directories
t = k*DT, k = 1..N, of this case, for triboGasFoam's readCouplingFields.

Usage: ./prescribeVoidfraction.py [CASE_DIR] [--eps0 0.8] [--rate 0.5]
                                  [--dt 0.01] [--steps 20]
The gas must leave through the outlet at the superficial velocity
RATE*x (continuity: d(eps)/dt + d(eps U)/dx = 0).
"""
import argparse
import os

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
ap.add_argument("--eps0", type=float, default=0.8)
ap.add_argument("--rate", type=float, default=0.5)
ap.add_argument("--dt", type=float, default=0.01)
ap.add_argument("--steps", type=int, default=20)
a = ap.parse_args()

for k in range(1, a.steps + 1):
    t = k * a.dt
    name = "%g" % t            # matches OpenFOAM's 'general' time names
    os.makedirs(os.path.join(a.case, name), exist_ok=True)
    with open(os.path.join(a.case, name, "voidfraction"), "w") as fh:
        fh.write(HEADER % (name, a.eps0 - a.rate * t))
