#!/usr/bin/env python3
"""Result checks for the triboGasFoam and triboRhoGasFoam test cases (used by
run_solver_checks.sh).

    check_results.py compare DIR_A DIR_B [--fields U p phi] [--tol REL]
                             [--scale FIELD=FACTOR ...]
        Compare the fields in every time directory (except 0) that both cases
        wrote.  Passes if max|FACTOR*a-b| <= REL * max|FACTOR*a| for every
        field (FACTOR 1 unless given by --scale).

    check_results.py sod CASE... --cp CP [--max-l1 RHO U P] [--conv F]
        Sod shock tube (rho-shocktube): L1 errors of rho, u, p at the latest
        time against the exact Riemann solution (gasdynamics.py), relative
        to rho_L, the exact star velocity and p_L.  Passes if each is below
        --max-l1 for every CASE and, with several CASEs (coarse to fine),
        each L1 error is below F times that of the previous CASE.

    check_results.py decay CASE --Ksl K --eps EPS --model A|B --U0 U0 --T0 T0
                           --dt DT [--tol REL] [--dT DT]
        Gas moving through fixed particles in a periodic box (rho-drag-decay):
        U(t) = U0 exp(-t/tau), tau = eps rho/Ksl (A) or eps^2 rho/Ksl (B), at
        every written time (within REL; and the implicit-Euler value
        U0 (1 + dt/tau)^-n within --tol-discrete), and T = T0 within DT [K]: the drag's work on the
        particles leaves the gas' thermal energy unchanged (were it turned
        into heat, T would rise by (U0^2 - U^2)/(2 cv)).

    check_results.py nozzle CASE --cp CP --p0 P0 --T0 T0 --pe PE
                            --area A [--eps EPS] [--time T] [--tol REL]
        Converging nozzle (rho-nozzle) from its surfaceFieldValue outputs
        (outletMass, outletU, inletMass) at TIME (default: latest): mass flow through the exit and the exit velocity against the
        isentropic expansion P0, T0 -> PE (gasdynamics.py); the mass flow
        expected is EPS*rho_e*u_e*A (superficial flux).  Also the mass
        balance inlet + outlet.  Passes if each is within REL.

    check_results.py drag CASE --G G [--U 1] [--tol REL]
        Plug flow through a uniform packed bed (channel-drag): expects
        U = (U,0,0) in every cell and p = G*(L - x) at the cell centres
        (outlet at x = L, p = 0 there, or --pout), at the latest time.

    check_results.py ramp CASE --dp DP --Uin 1 --Uout 2 [--tol REL]
        Channel with a void-fraction ramp (channel-eps-ramp): expects a
        constant superficial flux, U = Uin upstream (x < 0.25),
        U = Uout downstream (x > 0.8) and p(first cell) - p(last cell) = DP.

    check_results.py ddt CASE --rate R --area A [--tol REL]
        Closed channel with voidfraction(t) = eps0 - R t (channel-ddt-eps):
        expects the superficial face flux phi(x) = R*A*x on the internal
        faces (R = 0: no flux), at the latest time.

Cell centres are read from CASE/0/C (postProcess -func writeCellCentres).
Each command prints one line of measurements and exits 0 (pass) or 1.
"""
import argparse
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from tribocoupler import foamfield as ff  # noqa: E402
from tribocoupler.argtypes import finite  # noqa: E402
import gasdynamics as gd  # noqa: E402


def time_dirs(case):
    out = []
    for name in os.listdir(case):
        try:
            t = float(name)
        except ValueError:
            continue
        if os.path.isdir(os.path.join(case, name)):
            out.append((t, name))
    return [n for _, n in sorted(out)]


def latest_time(case):
    times = time_dirs(case)
    if not times:
        raise SystemExit("no time directories in %s" % case)
    return times[-1]


def cmd_compare(args):
    times_a = [t for t in time_dirs(args.a) if float(t) != 0.0]
    times_b = set(time_dirs(args.b))
    common = [t for t in times_a if t in times_b]
    if not common:
        print("no common time directories")
        return 1
    scale = {}
    for item in args.scale:
        name, _, factor = item.partition("=")
        try:
            scale[name] = float(factor)
        except ValueError:
            print("--scale %s: expected FIELD=FACTOR with a number" % item)
            return 2
    ok = True
    parts = []
    for field in args.fields:
        worst_abs = 0.0
        worst_rel = 0.0
        f = scale.get(field, 1.0)
        for t in common:
            fa = os.path.join(args.a, t, field)
            fb = os.path.join(args.b, t, field)
            if f == 1.0:
                d, m = ff.max_diff(fa, fb)
            else:
                d, m = scaled_diff(fa, fb, f)
            worst_abs = max(worst_abs, d)
            worst_rel = max(worst_rel, d / m if m > 0 else d)
        parts.append("%s%s: max|diff| %.3e (rel %.3e)"
                     % (field, "" if f == 1.0 else " (x%g)" % f, worst_abs, worst_rel))
        if worst_rel > args.tol:
            ok = False
    print("times %s..%s (%d); %s" % (common[0], common[-1], len(common),
                                     "; ".join(parts)))
    return 0 if ok else 1


def scaled_diff(path_a, path_b, factor):
    a = ff.values(path_a)
    b = ff.values(path_b)
    if len(a) != len(b):
        raise ValueError("size mismatch %d vs %d" % (len(a), len(b)))
    d = max(abs(factor * x - y) for va, vb in zip(a, b) for x, y in zip(va, vb))
    m = max(abs(factor * x) for va in a for x in va)
    return d, m


def cell_x(case):
    return [c[0] for c in ff.values(os.path.join(case, "0", "C"))]


def cmd_drag(args):
    t = latest_time(args.case)
    x = cell_x(args.case)
    p = [v[0] for v in ff.values(os.path.join(args.case, t, "p"), len(x))]
    U = ff.values(os.path.join(args.case, t, "U"), len(x))
    L = args.length
    p_exact = [args.pout + args.G * (L - xi) for xi in x]
    scale = abs(args.G) * L
    dp = max(abs(a - b) for a, b in zip(p, p_exact)) / scale
    du = max(max(abs(u[0] - args.U), abs(u[1]), abs(u[2])) for u in U) / args.U
    print("t=%s: p(x=0)-p_out=%.6g (exact %.6g), max|p-p_exact|/(G L)=%.2e, "
          "max|U-U0|/U0=%.2e" % (t, p[0] - args.pout, p_exact[0] - args.pout, dp, du))
    return 0 if (dp <= args.tol and du <= args.tol) else 1


def cmd_ramp(args):
    t = latest_time(args.case)
    x = cell_x(args.case)
    p = [v[0] for v in ff.values(os.path.join(args.case, t, "p"), len(x))]
    U = [v[0] for v in ff.values(os.path.join(args.case, t, "U"), len(x))]
    phi = [v[0] for v in ff.values(os.path.join(args.case, t, "phi"))]
    dp = p[0] - p[-1]
    err_dp = abs(dp - args.dp) / abs(args.dp)
    up = max(abs(u - args.Uin) for xi, u in zip(x, U) if xi < 0.25) / args.Uin
    down = max(abs(u - args.Uout) for xi, u in zip(x, U) if xi > 0.8) / args.Uout
    mphi = sum(phi) / len(phi)
    err_phi = max(abs(f - mphi) for f in phi) / abs(mphi)
    print("t=%s: dp=%.5g (expected %.5g, rel err %.2e), U upstream err %.2e, "
          "downstream err %.2e, flux spread %.2e"
          % (t, dp, args.dp, err_dp, up, down, err_phi))
    ok = (err_dp <= args.tol and up <= args.utol and down <= args.utol
          and err_phi <= 1e-9)
    return 0 if ok else 1


def cmd_ddt(args):
    t = latest_time(args.case)
    x = cell_x(args.case)
    phi = [v[0] for v in ff.values(os.path.join(args.case, t, "phi"), len(x) - 1)]
    if len(phi) != len(x) - 1:
        print("expected a 1-D mesh: %d cells, %d internal faces" % (len(x), len(phi)))
        return 1
    xf = [0.5 * (a + b) for a, b in zip(x[:-1], x[1:])]
    exact = [args.rate * args.area * xi for xi in xf]
    err = max(abs(a - b) for a, b in zip(phi, exact))
    scale = abs(args.rate) * args.area * max(xf)
    if scale > 0:
        rel = err / scale
        ok = rel <= args.tol
        print("t=%s: phi(last face)=%.6g (exact %.6g), max|phi-exact|/phi_max=%.2e"
              % (t, phi[-1], exact[-1], rel))
    else:
        ok = err <= 1e-12
        print("t=%s: max|phi|=%.2e (expected 0)" % (t, err))
    return 0 if ok else 1


def sod_errors(case, cp):
    """L1 errors (rho, u, p) of a shock-tube run against the exact solution."""
    t = latest_time(case)
    x = cell_x(case)
    n = len(x)
    p = [v[0] for v in ff.values(os.path.join(case, t, "p"), n)]
    u = [v[0] for v in ff.values(os.path.join(case, t, "U"), n)]
    rho = [v[0] for v in ff.values(os.path.join(case, t, "rho"), n)]
    T = [v[0] for v in ff.values(os.path.join(case, t, "T"), n)]
    p0 = [v[0] for v in ff.values(os.path.join(case, "0", "p"), n)]
    T0 = [v[0] for v in ff.values(os.path.join(case, "0", "T"), n)]
    R = p[0] / (rho[0] * T[0])          # undisturbed end cell: the gas constant
    gamma = cp / (cp - R)
    left = (p0[0] / (R * T0[0]), 0.0, p0[0])
    right = (p0[-1] / (R * T0[-1]), 0.0, p0[-1])
    ps, us = gd.star_state(left, right, gamma)
    re, ue, pe = gd.riemann(left, right, gamma, x, float(t))
    l1 = [sum(abs(a - b) for a, b in zip(num, ex)) / n / sc
          for num, ex, sc in ((rho, re, left[0]), (u, ue, us), (p, pe, left[2]))]
    return t, n, gamma, ps, us, l1


def cmd_sod(args):
    ok = True
    prev = None
    parts = []
    for case in args.cases:
        t, n, gamma, ps, us, l1 = sod_errors(case, args.cp)
        parts.append("%d cells: L1 rho %.4f, u %.4f, p %.4f" % (n, l1[0], l1[1], l1[2]))
        if any(e > m for e, m in zip(l1, args.max_l1)):
            ok = False
        if prev is not None and any(e > args.conv * q for e, q in zip(l1, prev)):
            ok = False
        prev = l1
    print("t=%s, gamma %.4f, exact p* %.1f Pa, u* %.2f m/s; %s (bounds %s%s)"
          % (t, gamma, ps, us, "; ".join(parts),
             " ".join("%g" % m for m in args.max_l1),
             ", each <= %g x the coarser" % args.conv if len(args.cases) > 1 else ""))
    return 0 if ok else 1


def cmd_decay(args):
    times = [t for t in time_dirs(args.case) if float(t) > 0]
    if not times:
        print("no time directories after 0")
        return 1
    worst_u = worst_t = worst_d = 0.0
    heat = 0.0
    cp = args.cp
    for t in times:
        U = [v[0] for v in ff.values(os.path.join(args.case, t, "U"))]
        T = [v[0] for v in ff.values(os.path.join(args.case, t, "T"))]
        rho = [v[0] for v in ff.values(os.path.join(args.case, t, "rho"))]
        p = [v[0] for v in ff.values(os.path.join(args.case, t, "p"))]
        r = sum(rho) / len(rho)
        tau = (args.eps if args.model == "A" else args.eps ** 2) * r / args.Ksl
        exact = args.U0 * math.exp(-float(t) / tau)
        nstep = round(float(t) / args.dt)
        discrete = args.U0 * (1.0 + args.dt / tau) ** (-nstep)   # implicit Euler
        u = sum(U) / len(U)
        worst_u = max(worst_u, abs(u - exact) / exact)
        worst_d = max(worst_d, max(abs(x - discrete) for x in U) / discrete)
        worst_t = max(worst_t, max(abs(x - args.T0) for x in T))
        R = p[0] / (rho[0] * T[0])
        heat = (args.U0 ** 2 - u ** 2) / (2 * (cp - R))
    print("t=%s..%s: tau %.5f s (model %s), max|U - U0 exp(-t/tau)|/exact %.2e, "
          "max|U - U0 (1 + dt/tau)^-n|/exact %.2e, "
          "max|T - T0| %.2e K (drag work turned into heat would give %.3f K)"
          % (times[0], times[-1], tau, args.model, worst_u, worst_d, worst_t, heat))
    ok = worst_u <= args.tol and worst_d <= args.tol_discrete and worst_t <= args.dT
    return 0 if ok else 1


def read_dat(path):
    """Rows of numbers of a functionObject .dat file (comment lines skipped)."""
    rows = []
    with open(path) as fh:
        for line in fh:
            if line.startswith("#") or not line.strip():
                continue
            rows.append([float(v) for v in line.replace("(", " ").replace(")", " ").split()])
    return rows


def fo_value(case, name, time):
    """Row of functionObject NAME at the time closest to TIME."""
    base = os.path.join(case, "postProcessing", name)
    if not os.path.isdir(base):
        raise SystemExit("no postProcessing/%s in %s" % (name, case))
    rows = []
    for sub in sorted(os.listdir(base), key=float):
        d = os.path.join(base, sub)
        for f in sorted(os.listdir(d)):
            if f.endswith(".dat"):
                rows += read_dat(os.path.join(d, f))
    if not rows:
        raise SystemExit("postProcessing/%s in %s is empty" % (name, case))
    return min(rows, key=lambda r: abs(r[0] - time))


def nozzle_result(case, cp, p0, T0, pe, area, eps=1.0, time=None):
    """Exit speed, mass flow and mass balance of a rho-nozzle run against the
    isentropic expansion p0, T0 -> pe."""
    tl = float(latest_time(case)) if time is None else time
    out = fo_value(case, "outletMass", tl)   # time, sum(phi)
    outU = fo_value(case, "outletU", tl)     # time, areaAverage(U)
    inl = fo_value(case, "inletMass", tl)    # time, sum(phi)
    t = latest_time(case)
    n = len(ff.values(os.path.join(case, t, "p")))
    p = ff.values(os.path.join(case, t, "p"), n)
    rho = ff.values(os.path.join(case, t, "rho"), n)
    T = ff.values(os.path.join(case, t, "T"), n)
    R = p[0][0] / (rho[0][0] * T[0][0])
    gamma = cp / (cp - R)
    ex = gd.isentropic_exit(p0, T0, pe, gamma, R)
    r = {"time": out[0], "mdot": out[1], "u": outU[1], "exact": ex,
         "mdot_exact": eps * ex["G"] * area}
    r["err_m"] = abs(r["mdot"] - r["mdot_exact"]) / r["mdot_exact"]
    r["err_u"] = abs(r["u"] - ex["u"]) / ex["u"]
    r["balance"] = abs(r["mdot"] + inl[1]) / r["mdot_exact"]
    r["mach"] = r["u"] / (gamma * R * ex["T"]) ** 0.5
    return r


def cmd_nozzle(args):
    r = nozzle_result(args.case, args.cp, args.p0, args.T0, args.pe, args.area,
                      args.eps, args.time)
    ex = r["exact"]
    print("t=%g: exit speed %.1f m/s (isentropic %.1f, M %.3f; rel err %.2e), "
          "exit Mach ~%.3f, mass flow %.5g kg/s (isentropic eps rho u A = %.5g; "
          "rel err %.2e), inlet+outlet %.1e of it"
          % (r["time"], r["u"], ex["u"], ex["mach"], r["err_u"], r["mach"], r["mdot"],
             r["mdot_exact"], r["err_m"], r["balance"]))
    ok = r["err_m"] <= args.tol and r["err_u"] <= args.tol and r["balance"] <= args.tol_balance
    if args.min_speed is not None and r["u"] < args.min_speed:
        ok = False
    return 0 if ok else 1


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)

    c = sub.add_parser("compare")
    c.add_argument("a")
    c.add_argument("b")
    c.add_argument("--fields", nargs="+", default=["U", "p", "phi"])
    c.add_argument("--tol", type=finite, default=1e-12)
    c.add_argument("--scale", nargs="+", default=[], metavar="FIELD=FACTOR")

    d = sub.add_parser("drag")
    d.add_argument("case")
    d.add_argument("--G", type=finite, required=True,
                   help="expected -dp/dx, kinematic [m/s^2]")
    d.add_argument("--U", type=finite, default=1.0)
    d.add_argument("--length", type=finite, default=1.0)
    d.add_argument("--pout", type=finite, default=0.0,
                   help="outlet pressure (triboRhoGasFoam: Pa; G then in Pa/m)")
    d.add_argument("--tol", type=finite, default=1e-4)

    r = sub.add_parser("ramp")
    r.add_argument("case")
    r.add_argument("--dp", type=finite, required=True)
    r.add_argument("--Uin", type=finite, default=1.0)
    r.add_argument("--Uout", type=finite, default=2.0)
    r.add_argument("--tol", type=finite, default=0.02)
    r.add_argument("--utol", type=finite, default=2e-3)

    q = sub.add_parser("ddt")
    q.add_argument("case")
    q.add_argument("--rate", type=finite, required=True,
                   help="-d(voidfraction)/dt [1/s]")
    q.add_argument("--area", type=finite, required=True,
                   help="channel cross-section [m^2]")
    q.add_argument("--tol", type=finite, default=1e-6)

    s = sub.add_parser("sod")
    s.add_argument("cases", nargs="+")
    s.add_argument("--cp", type=finite, required=True, help="Cp [J/(kg K)]")
    s.add_argument("--max-l1", type=finite, nargs=3, default=[0.05, 0.05, 0.05],
                   metavar=("RHO", "U", "P"))
    s.add_argument("--conv", type=finite, default=0.8,
                   help="each finer case's L1 errors <= CONV x the coarser")

    y = sub.add_parser("decay")
    y.add_argument("case")
    y.add_argument("--Ksl", type=finite, required=True)
    y.add_argument("--eps", type=finite, required=True)
    y.add_argument("--model", choices=["A", "B"], required=True)
    y.add_argument("--U0", type=finite, required=True)
    y.add_argument("--T0", type=finite, required=True)
    y.add_argument("--cp", type=finite, default=1005.0)
    y.add_argument("--dt", type=finite, required=True, help="time step [s]")
    y.add_argument("--tol", type=finite, default=1e-2,
                   help="against the exponential (the time-step error)")
    y.add_argument("--tol-discrete", type=finite, default=1e-8,
                   help="against the implicit-Euler solution (1 + dt/tau)^-n")
    y.add_argument("--dT", type=finite, default=5e-3)

    z = sub.add_parser("nozzle")
    z.add_argument("case")
    z.add_argument("--cp", type=finite, required=True)
    z.add_argument("--p0", type=finite, required=True, help="inlet total pressure [Pa]")
    z.add_argument("--T0", type=finite, required=True, help="inlet total temperature [K]")
    z.add_argument("--pe", type=finite, required=True, help="exit pressure [Pa]")
    z.add_argument("--area", type=finite, required=True, help="exit area [m^2]")
    z.add_argument("--eps", type=finite, default=1.0, help="voidfraction")
    z.add_argument("--time", type=finite, default=None)
    z.add_argument("--tol", type=finite, default=0.03)
    z.add_argument("--tol-balance", type=finite, default=1e-3)
    z.add_argument("--min-speed", type=finite, default=None, help="[m/s]")

    args = ap.parse_args(argv[1:])
    return {"compare": cmd_compare, "drag": cmd_drag, "ramp": cmd_ramp,
            "ddt": cmd_ddt, "sod": cmd_sod, "nozzle": cmd_nozzle,
            "decay": cmd_decay}[args.cmd](args)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
