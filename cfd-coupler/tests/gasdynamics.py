#!/usr/bin/env python3
"""Closed forms of ideal-gas dynamics for the triboRhoGasFoam checks.

    riemann(left, right, gamma, x, t, x0=0)   exact Riemann problem (Sod)
    isentropic_exit(p0, T0, pe, gamma, R)     isentropic expansion p0 -> pe
    open_end_filling(p1, T1, p0, Tin, gamma, R, face)   a tube at rest filled through an open end

left/right are (rho, u, p).  riemann returns lists rho(x), u(x), p(x) at
time t for a diaphragm at x0 (Toro, Riemann Solvers and Numerical Methods
for Fluid Dynamics, ch. 4: Newton iteration on the star pressure, then the
wave pattern sampled at x/t).

    gasdynamics.py sod [--gamma G]   prints the star state of Sod's problem
"""
import math
import sys

# Universal gas constant as OpenFOAM v1912 uses it (N_A k, in J/(kmol K))
RR = 8314.47215


def gas_constant(mol_weight):
    """Specific gas constant [J/(kg K)] for a molar mass [kg/kmol]."""
    return RR / mol_weight


def _f_and_df(p, rho_k, p_k, c_k, gamma):
    if p > p_k:  # shock
        a = 2.0 / ((gamma + 1.0) * rho_k)
        b = (gamma - 1.0) / (gamma + 1.0) * p_k
        q = math.sqrt(a / (p + b))
        return (p - p_k) * q, q * (1.0 - 0.5 * (p - p_k) / (p + b))
    # rarefaction
    e = (gamma - 1.0) / (2.0 * gamma)
    f = 2.0 * c_k / (gamma - 1.0) * ((p / p_k) ** e - 1.0)
    df = 1.0 / (rho_k * c_k) * (p / p_k) ** (-(gamma + 1.0) / (2.0 * gamma))
    return f, df


def star_state(left, right, gamma):
    """Pressure and velocity between the waves."""
    rl, ul, pl = left
    rr, ur, pr = right
    cl = math.sqrt(gamma * pl / rl)
    cr = math.sqrt(gamma * pr / rr)
    p = max(1e-12, 0.5 * (pl + pr))
    for _ in range(100):
        fl, dfl = _f_and_df(p, rl, pl, cl, gamma)
        fr, dfr = _f_and_df(p, rr, pr, cr, gamma)
        dp = (fl + fr + ur - ul) / (dfl + dfr)
        p = max(1e-12, p - dp)
        if abs(dp) < 1e-14 * p:
            break
    fl, _ = _f_and_df(p, rl, pl, cl, gamma)
    fr, _ = _f_and_df(p, rr, pr, cr, gamma)
    u = 0.5 * (ul + ur) + 0.5 * (fr - fl)
    return p, u


def sample(left, right, gamma, s):
    """(rho, u, p) at x/t = s."""
    rl, ul, pl = left
    rr, ur, pr = right
    cl = math.sqrt(gamma * pl / rl)
    cr = math.sqrt(gamma * pr / rr)
    ps, us = star_state(left, right, gamma)
    g1 = (gamma - 1.0) / (gamma + 1.0)
    if s <= us:  # left of the contact
        if ps > pl:
            sl = ul - cl * math.sqrt((gamma + 1) / (2 * gamma) * ps / pl
                                     + (gamma - 1) / (2 * gamma))
            if s <= sl:
                return rl, ul, pl
            return rl * (ps / pl + g1) / (g1 * ps / pl + 1.0), us, ps
        cs = cl * (ps / pl) ** ((gamma - 1) / (2 * gamma))
        head, tail = ul - cl, us - cs
        if s <= head:
            return rl, ul, pl
        if s >= tail:
            return rl * (ps / pl) ** (1.0 / gamma), us, ps
        u = 2.0 / (gamma + 1) * (cl + 0.5 * (gamma - 1) * ul + s)
        c = 2.0 / (gamma + 1) * (cl + 0.5 * (gamma - 1) * (ul - s))
        rho = rl * (c / cl) ** (2.0 / (gamma - 1))
        return rho, u, pl * (c / cl) ** (2 * gamma / (gamma - 1))
    if ps > pr:
        sr = ur + cr * math.sqrt((gamma + 1) / (2 * gamma) * ps / pr
                                 + (gamma - 1) / (2 * gamma))
        if s >= sr:
            return rr, ur, pr
        return rr * (ps / pr + g1) / (g1 * ps / pr + 1.0), us, ps
    cs = cr * (ps / pr) ** ((gamma - 1) / (2 * gamma))
    head, tail = ur + cr, us + cs
    if s >= head:
        return rr, ur, pr
    if s <= tail:
        return rr * (ps / pr) ** (1.0 / gamma), us, ps
    u = 2.0 / (gamma + 1) * (-cr + 0.5 * (gamma - 1) * ur + s)
    c = 2.0 / (gamma + 1) * (cr - 0.5 * (gamma - 1) * (ur - s))
    rho = rr * (c / cr) ** (2.0 / (gamma - 1))
    return rho, u, pr * (c / cr) ** (2 * gamma / (gamma - 1))


def riemann(left, right, gamma, x, t, x0=0.0):
    out = [sample(left, right, gamma, (xi - x0) / t) for xi in x]
    return [o[0] for o in out], [o[1] for o in out], [o[2] for o in out]


def isentropic_exit(p0, T0, pe, gamma, R):
    """Exit state of an isentropic expansion from rest (p0, T0) to pe
    (subsonic: pe above the critical pressure).  Returns a dict with the
    Mach number, T, rho, speed and mass flux density rho*u [kg/(m^2 s)]."""
    pcrit = p0 * (2.0 / (gamma + 1.0)) ** (gamma / (gamma - 1.0))
    if pe < pcrit:
        raise ValueError("choked: pe %g below the critical pressure %g" % (pe, pcrit))
    ratio = (p0 / pe) ** ((gamma - 1.0) / gamma)
    mach = math.sqrt(2.0 / (gamma - 1.0) * (ratio - 1.0))
    T = T0 / ratio
    u = mach * math.sqrt(gamma * R * T)
    rho = pe / (R * T)
    return {"mach": mach, "T": T, "rho": rho, "u": u, "G": rho * u,
            "pcrit": pcrit}


def open_end_filling(p1, T1, p0, Tin, gamma, R, face="total"):
    """A tube of gas at rest (p1 < p0, T1) filled through its open end from a pressure p0, the
    inflow entering at the static temperature Tin (`inletOutlet` T = Tin).  The end's relation
    between its pressure p and the inflow's speed u:

      face = "total":      OpenFOAM's `totalPressure` with psi = 1/(R Tin): the gas comes in from
                           rest at total pressure p0, p = p0 / (1 + (gamma - 1) / (2 gamma) psi
                           u^2)^(gamma / (gamma - 1)) (about p0 - rho u^2 / 2);
      face = "momentless": the static pressure p0 held on the face and the inflow brought in
                           without momentum (`inletOutlet` U = 0, the mass through the pressure
                           equation's fluxes): the momentum rho u^2 of the gas entering the tube
                           comes from the pressure drop, p = p0 - rho_in u^2 (a Borda-Carnot loss
                           of the whole dynamic head, twice the total pressure's).

    A shock runs into the tube; behind it, up to the open end, p and u are uniform (p2, u2: the
    shock's Hugoniot with the gas at rest and the face's relation), the temperature T2 of the
    shocked gas up to the contact, Tin beyond it.  Returns a dict of p2, the speed |u2| (into the
    tube), T2, the inflow's density p2/(R Tin) and mass flux density, and the shock's speed."""
    if face not in ("total", "momentless"):
        raise ValueError(f"open_end_filling: face {face!r}: expected total or momentless")
    rho1 = p1 / (R * T1)
    c1 = math.sqrt(gamma * p1 / rho1)
    e = gamma / (gamma - 1.0)

    def face_rel(p):   # the face's p0 at the pressure p and the shock's speed behind it, minus p0
        u, _ = _f_and_df(p, rho1, p1, c1, gamma)
        if face == "momentless":
            return p + p / (R * Tin) * u * u - p0
        return p * (1.0 + 0.5 / e * u * u / (R * Tin)) ** e - p0

    lo, hi = p1, p0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if face_rel(mid) < 0 else (lo, mid)
    p2 = 0.5 * (lo + hi)
    u2, _ = _f_and_df(p2, rho1, p1, c1, gamma)
    g1 = (gamma - 1.0) / (gamma + 1.0)
    rho2 = rho1 * (p2 / p1 + g1) / (g1 * p2 / p1 + 1.0)
    rho_in = p2 / (R * Tin)
    return {"p2": p2, "u2": u2, "T2": p2 / (R * rho2), "rho_in": rho_in, "G": rho_in * u2,
            "shock": c1 * math.sqrt((gamma + 1) / (2 * gamma) * p2 / p1 + (gamma - 1) / (2 * gamma))}


def main(argv):
    gamma = 1.4
    if len(argv) >= 3 and argv[2] == "--gamma":
        gamma = float(argv[3])
    if len(argv) >= 2 and argv[1] == "sod":
        p, u = star_state((1.0, 0.0, 1.0), (0.125, 0.0, 0.1), gamma)
        print("p* = %.6f, u* = %.6f (Toro: 0.30313, 0.92745 for gamma 1.4)" % (p, u))
        return 0
    sys.stderr.write(__doc__)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
