#!/usr/bin/env python3
"""Result checks for the triboGasFoam test cases (used by run_solver_checks.sh).

    check_results.py compare DIR_A DIR_B [--fields U p phi] [--tol REL]
        Compare the fields in every time directory (except 0) that both cases
        wrote.  Passes if max|a-b| <= REL * max|a| for every field.

    check_results.py drag CASE --G G [--U 1] [--tol REL]
        Plug flow through a uniform packed bed (channel-drag): expects
        U = (U,0,0) in every cell and p = G*(L - x) at the cell centres
        (outlet at x = L, p = 0 there), at the latest time.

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
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import foamfield as ff  # noqa: E402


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
    ok = True
    parts = []
    for field in args.fields:
        worst_abs = 0.0
        worst_rel = 0.0
        for t in common:
            fa = os.path.join(args.a, t, field)
            fb = os.path.join(args.b, t, field)
            d, m = ff.max_diff(fa, fb)
            worst_abs = max(worst_abs, d)
            worst_rel = max(worst_rel, d / m if m > 0 else d)
        parts.append("%s: max|diff| %.3e (rel %.3e)" % (field, worst_abs, worst_rel))
        if worst_rel > args.tol:
            ok = False
    print("times %s..%s (%d); %s" % (common[0], common[-1], len(common),
                                     "; ".join(parts)))
    return 0 if ok else 1


def cell_x(case):
    return [c[0] for c in ff.values(os.path.join(case, "0", "C"))]


def cmd_drag(args):
    t = latest_time(args.case)
    x = cell_x(args.case)
    p = [v[0] for v in ff.values(os.path.join(args.case, t, "p"), len(x))]
    U = ff.values(os.path.join(args.case, t, "U"), len(x))
    L = args.length
    p_exact = [args.G * (L - xi) for xi in x]
    scale = abs(args.G) * L
    dp = max(abs(a - b) for a, b in zip(p, p_exact)) / scale
    du = max(max(abs(u[0] - args.U), abs(u[1]), abs(u[2])) for u in U) / args.U
    print("t=%s: p(x=0)=%.6g (exact %.6g), max|p-p_exact|/(G L)=%.2e, "
          "max|U-U0|/U0=%.2e" % (t, p[0], p_exact[0], dp, du))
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


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)

    c = sub.add_parser("compare")
    c.add_argument("a")
    c.add_argument("b")
    c.add_argument("--fields", nargs="+", default=["U", "p", "phi"])
    c.add_argument("--tol", type=float, default=1e-12)

    d = sub.add_parser("drag")
    d.add_argument("case")
    d.add_argument("--G", type=float, required=True,
                   help="expected -dp/dx, kinematic [m/s^2]")
    d.add_argument("--U", type=float, default=1.0)
    d.add_argument("--length", type=float, default=1.0)
    d.add_argument("--tol", type=float, default=1e-4)

    r = sub.add_parser("ramp")
    r.add_argument("case")
    r.add_argument("--dp", type=float, required=True)
    r.add_argument("--Uin", type=float, default=1.0)
    r.add_argument("--Uout", type=float, default=2.0)
    r.add_argument("--tol", type=float, default=0.02)
    r.add_argument("--utol", type=float, default=2e-3)

    q = sub.add_parser("ddt")
    q.add_argument("case")
    q.add_argument("--rate", type=float, required=True,
                   help="-d(voidfraction)/dt [1/s]")
    q.add_argument("--area", type=float, required=True,
                   help="channel cross-section [m^2]")
    q.add_argument("--tol", type=float, default=1e-6)

    args = ap.parse_args(argv[1:])
    return {"compare": cmd_compare, "drag": cmd_drag, "ramp": cmd_ramp,
            "ddt": cmd_ddt}[args.cmd](args)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
