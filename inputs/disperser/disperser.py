#!/usr/bin/python3
"""disperser.py: the disperser paper's capsule, parametric (command line of disperser_geometry and
disperser_gasmesh; see docs/disperser-scene.md).

    disperser.py stl DIR        [--set NAME=VALUE ...] [--params FILE.toml]
    disperser.py gas-mesh DIR   [--stl STLDIR] [--set ...] [--allow-missing-holes]   (STL set, snappyHexMesh case, checkMesh, cells in every hole)
    disperser.py info           [--set ...]                  (volumes and design estimates, JSON)
    disperser.py table          [--set ...]                  (the dimensions table, Markdown)
    disperser.py figure PNG     [--stl STLDIR] [--set ...]   (a cut and a view of the STL set)
    disperser.py mesh-figure PNG --case CASE [--set ...]     (a cut of the gas mesh)
"""
import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import disperser_geometry as geo  # noqa: E402
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "cfd-coupler"))
from tribocoupler.argtypes import finite  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(prog="disperser.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("command", choices=["stl", "gas-mesh", "info", "table", "figure", "mesh-figure"])
    ap.add_argument("path", nargs="?", help="output folder (stl, gas-mesh) or PNG file (figure)")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="override one parameter (repeatable)")
    ap.add_argument("--params", help="TOML file of parameter overrides (NAME = VALUE)")
    ap.add_argument("--stl", help="folder of an existing STL set (default: make it)")
    ap.add_argument("--case", help="an OpenFOAM case made by gas-mesh (mesh-figure)")
    ap.add_argument("--timeout", type=finite, default=1800, help="deadline per OpenFOAM tool (s)")
    ap.add_argument("--allow-missing-holes", action="store_true",
                    help="gas-mesh: a mesh without cells in some of the holes is a warning, not an error (exit 3)")
    a = ap.parse_args(argv)
    try:
        p = geo.params(geo.parse_sets(a.set), a.params)
    except (geo.ParamError, OSError, ValueError) as e:
        print(e, file=sys.stderr)
        return 2
    if a.command in ("stl", "gas-mesh", "figure", "mesh-figure") and not a.path:
        print(f"disperser.py {a.command}: a path is required", file=sys.stderr)
        return 2
    if a.command == "table":
        print(geo.table_markdown(p))
        return 0
    if a.command == "info":
        print(json.dumps({"analytic_volume_mm3": geo.analytic_volume(p),
                          "estimates": geo.design_estimates(p)}, indent=1))
        return 0
    out = Path(a.path)
    if a.command == "stl":
        s = geo.write_stl_set(p, out)
        print(json.dumps(s, indent=1))
        return 0
    if a.command == "gas-mesh":
        import disperser_gasmesh as gm
        stl = Path(a.stl) if a.stl else out / "stl"
        if not a.stl:
            geo.write_stl_set(p, stl)
        try:
            r = gm.mesh(gm.write_case(p, stl, out / "case"), p, timeout=a.timeout)
        except gm.ToolError as e:
            print(e, file=sys.stderr)
            return 1
        print(json.dumps(r, indent=1))
        msg = gm.holes_message(r["holes"], "open", "have cells in the gas mesh")
        if msg:
            print(msg, file=sys.stderr)
            return 0 if a.allow_missing_holes else 3
        return 0
    if a.command == "figure":
        import disperser_figure
        stl = Path(a.stl) if a.stl else None
        if stl is None:
            stl = out.with_suffix("")
            geo.write_stl_set(p, stl)
        disperser_figure.figure(p, stl, out)
        print(out)
        return 0
    if a.command == "mesh-figure":
        import disperser_figure
        if not a.case:
            print("disperser.py mesh-figure: --case CASE is required", file=sys.stderr)
            return 2
        disperser_figure.mesh_figure(p, a.case, out)
        print(out)
        return 0
    return 2


if __name__ == "__main__":
    sys.exit(main())
