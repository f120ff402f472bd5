"""The OpenFOAM dictionaries that follow from a scene file: a run's gas case is the scene's
template case (0/, system/fvSchemes, system/fvSolution) plus what is written here from the
scene, so that each fact of the run is written once, in the scene file:

  system/blockMeshDict          [mesh] lo, hi, cells, patches (cfd.mesh = 'blockMesh'; with 'case'
                                the template's own constant/polyMesh, any mesh)
  system/controlDict            run.end_time, cfd.dt, cfd.write_interval, run.restart_interval (and
                                the template's own function objects, system/functions, if it has them)
  scene-values.json             every value of the scene, for a resume (resume_case) to compare
  system/decomposeParDict       cfd.ranks (> 1)
  constant/transportProperties  gas.density, gas.viscosity (nu = mu / rho)
  constant/couplingProperties   coupling.model, cfd.ddt_voidfraction, cfd.viscous_stress, cfd.timeout,
                                cfd.mean_flux_direction, cfd.mean_flux (meanFlux), cfd.replay
"""
import json
import math
import shutil
import subprocess
from pathlib import Path

HEAD = 'FoamFile {{ version 2.0; format ascii; class dictionary; location "{loc}"; object {obj}; }}\n'
GENERATED = "// written by cfd-coupler/tribocoupler/foamcase.py from the scene file {src}: edit that file\n"
WRITTEN = ("system/blockMeshDict", "system/controlDict", "system/decomposeParDict",
           "constant/transportProperties", "constant/couplingProperties")
# box vertices 0-7 (blockMesh order) and the faces of the box, outward normals
FACE_VERTICES = {"xmin": (0, 4, 7, 3), "xmax": (1, 2, 6, 5), "ymin": (0, 1, 5, 4),
                 "ymax": (3, 7, 6, 2), "zmin": (0, 3, 2, 1), "zmax": (4, 5, 6, 7)}


def _num(x):
    return repr(float(x))


def dictionaries(s, gas_only=False):
    """{relative path: text} of the dictionaries the scene gives (gas_only: the case of a gas-only
    run, coupler off, the store of a replay)."""
    out = {}
    if s["cfd"]["mesh"] == "blockMesh":
        out["system/blockMeshDict"] = block_mesh_dict(s)
    _rest(s, out, gas_only)
    return out


def block_mesh_dict(s):
    """system/blockMeshDict of the scene's [mesh] (cfd.mesh = 'blockMesh')."""
    m = s["mesh"]
    lo, hi, n = m["lo"], m["hi"], m["cells"]
    corners = [(lo[0], lo[1], lo[2]), (hi[0], lo[1], lo[2]), (hi[0], hi[1], lo[2]), (lo[0], hi[1], lo[2]),
               (lo[0], lo[1], hi[2]), (hi[0], lo[1], hi[2]), (hi[0], hi[1], hi[2]), (lo[0], hi[1], hi[2])]
    patches = m["patches"] or {"walls": {"type": "wall", "faces": list(FACE_VERTICES)}}
    bnd = ""
    for name, p in patches.items():
        if p.get("type") == "cyclic":   # the two faces as a pair of patches NAME_FACE
            f0, f1 = p["faces"]
            for f, o in ((f0, f1), (f1, f0)):
                bnd += (f"    {name}_{f} {{ type cyclic; neighbourPatch {name}_{o}; faces (("
                        + " ".join(map(str, FACE_VERTICES[f])) + ")); }\n")
        else:
            bnd += (f"    {name} {{ type {p.get('type', 'patch')}; faces ("
                    + " ".join("(" + " ".join(map(str, FACE_VERTICES[f])) + ")" for f in p["faces"])
                    + "); }\n")
    return (
        HEAD.format(loc="system", obj="blockMeshDict") + GENERATED.format(src=s.path) + "scale 1;\nvertices\n(\n"
        + "".join("    (" + " ".join(_num(x) for x in v) + ")\n" for v in corners) + ");\n"
        + f"blocks ( hex (0 1 2 3 4 5 6 7) ({n[0]} {n[1]} {n[2]}) simpleGrading (1 1 1) );\n"
        + "edges ();\nboundary\n(\n" + bnd + ");\nmergePatchPairs ();\n")


def _rest(s, out, gas_only=False):
    """The dictionaries of the time, the decomposition, the gas and the coupling."""
    src = s.path
    cfd, g, c = s["cfd"], s["gas"], s["coupling"]
    dt = cfd["dt"]
    # gas time directories every cfd.write_interval, or at the restart points only
    every = cfd["write_interval"] or s["run"]["restart_interval"]
    wint = round(every / dt) if every > 0 else 100000000
    out["system/controlDict"] = (
        HEAD.format(loc="system", obj="controlDict") + GENERATED.format(src=src)
        + f"application {cfd['solver']};\nstartFrom startTime; startTime 0; stopAt endTime; "
        + f"endTime {_num(s['run']['end_time'])}; deltaT {_num(dt)};\n"
        + f"writeControl timeStep; writeInterval {wint}; purgeWrite 0; writeFormat ascii;\n"
        + "writePrecision 17; writeCompression off; timeFormat general; timePrecision 8;\n"
        + "runTimeModifiable false;\n"
        # function objects of the template's own (system/functions), e.g. the patch fluxes
        + ('functions\n{\n    #include "functions"\n}\n' if _template_has(s, "system/functions") else ""))
    if cfd["ranks"] > 1:
        out["system/decomposeParDict"] = (
            HEAD.format(loc="system", obj="decomposeParDict") + GENERATED.format(src=src)
            + f"numberOfSubdomains {cfd['ranks']};\nmethod simple;\n"
            + f"coeffs {{ n ({cfd['ranks']} 1 1); }}\n")
    out["constant/transportProperties"] = (
        HEAD.format(loc="constant", obj="transportProperties") + GENERATED.format(src=src)
        + f"nu [0 2 -1 0 0 0 0] {_num(g['viscosity'] / g['density'])};\n"
        + f"rho [1 -3 0 0 0 0 0] {_num(g['density'])};\n")
    out["constant/couplingProperties"] = (
        HEAD.format(loc="constant", obj="couplingProperties") + GENERATED.format(src=src)
        + f"modelType {c['model']};\nddtVoidfraction {'on' if cfd['ddt_voidfraction'] else 'off'};\n"
        + f"viscousStress {cfd['viscous_stress']};\ncoupler {'off' if gas_only else 'on'};\n"
        + f"couplerTimeout {_num(cfd['timeout'])};\n"
        + (f'replay "{s.resolve(cfd["replay"])}";\n' if cfd["replay"] and not gas_only else "")
        + (f"meanFlux {{ direction ({' '.join(_num(x) for x in cfd['mean_flux_direction'])}); "
           f"flux {_num(cfd['mean_flux'])}; }}\n" if any(cfd["mean_flux_direction"]) else ""))
    return out


def _template_has(s, rel):
    case = s.resolve(s["cfd"]["case"]) if s.dir is not None else None
    return bool(case) and (case / rel).exists()


def stored_times(case):
    """[(t, name)] of the time directories of an OpenFOAM case, ascending."""
    out = []
    for d in Path(case).iterdir():
        try:
            t = float(d.name)
        except ValueError:
            continue
        if d.is_dir() and math.isfinite(t):
            out.append((t, d.name))
    return sorted(out)


def replay_check(store, end_time, ranks=1):
    """Why the gas-only run `store` cannot be replayed over 0..end_time on `ranks` CFD ranks
    (None: it can): its time directories must be evenly spaced, cover the run and hold U, p and
    rho (the start time may lack rho: the replay takes the run's own start state there).  The
    solver checks the same (cfd-coupler/solver/common/triboGasReplay.H)."""
    store = Path(store)
    root = store / "processor0" if ranks > 1 else store
    if ranks > 1 and not root.is_dir():
        return f"cfd.ranks = {ranks} needs the stored history decomposed the same way ({root} missing)"
    times = stored_times(root)
    if len(times) < 2:
        return f"fewer than two stored time directories in {root}"
    step = times[1][0] - times[0][0]
    for (ta, na), (tb, nb) in zip(times, times[1:]):
        if abs(tb - ta - step) > 1e-6 * step:
            return (f"the stored times are not evenly spaced: {na} to {nb} s is {(tb - ta) / step:.6g} "
                    f"intervals of {step:g} s (a missing time?)")
    tol = 1e-6 * step
    if times[0][0] > tol or times[-1][0] < end_time - tol:
        return (f"the stored history covers {times[0][1]} to {times[-1][1]} s, the run needs 0 to "
                f"{end_time:g} s (run.end_time)")
    for i, (t, name) in enumerate(times):
        for field in ("U", "p", "rho"):
            if field == "rho" and i == 0 and abs(t) <= tol:
                continue
            if not (root / name / field).is_file():
                return f"the stored time {name} has no field {field} ({root / name / field})"
    return None


def write_case(s, dest, env, logdir, timeout=300, gas_only=False):
    """A fresh gas case for the scene in `dest`: the template's files without the ones
    written from the scene, those dictionaries, the mesh (blockMesh), the inlet profile, and
    the decomposition for cfd.ranks > 1.  `env`: the OpenFOAM environment."""
    dest = Path(dest)
    tmpl = s.resolve(s["cfd"]["case"])
    if dest.exists():
        shutil.rmtree(dest)
    own_mesh = s["cfd"]["mesh"] == "case"
    if own_mesh and not (tmpl / "constant" / "polyMesh" / "owner").exists():
        raise SystemExit(f"run-coupled: cfd.mesh = 'case' but the template case {tmpl} has no "
                         "constant/polyMesh (make it first, e.g. with blockMesh or snappyHexMesh)")
    shutil.copytree(tmpl, dest, ignore=shutil.ignore_patterns(
        "processor*", *(() if own_mesh else ("polyMesh",)), "*.in"))
    for rel in WRITTEN:
        if (tmpl / rel).exists():
            raise SystemExit(f"run-coupled: the template case {tmpl} has {rel}, which the scene file "
                             f"{s.path} gives: remove it from the template")
    for rel, text in dictionaries(s, gas_only).items():
        (dest / rel).parent.mkdir(parents=True, exist_ok=True)
        (dest / rel).write_text(text)

    def run(cmd, name):
        with open(Path(logdir) / f"{name}.log", "w") as f:
            r = subprocess.run(cmd, cwd=dest, env=env, stdout=f, stderr=subprocess.STDOUT, timeout=timeout)
        if r.returncode != 0:
            raise SystemExit(f"run-coupled: {' '.join(map(str, cmd))} failed in {dest} "
                             f"(log {Path(logdir) / (name + '.log')})")
    if not own_mesh:
        run(["blockMesh"], "blockMesh")
    if s["cfd"]["inlet_profile"] == "duct":
        tool = Path(__file__).resolve().parent.parent / "tools" / "duct_inlet.py"
        run(["/usr/bin/python3", str(tool), str(dest), "--umean", repr(s["flow"]["u_mean"])], "inlet")
    if s["cfd"]["ranks"] > 1:
        run(["decomposePar", "-force"], "decomposePar")
    write_snapshot(s, dest)


# The scene's values a case was written from (compared on a resume), in the case directory.
SNAPSHOT = "scene-values.json"
# The keys a resume applies although they differ from the ones the case was written with: when
# and how long to run, what to write and how long to wait.  Every other key shapes the physics
# or the case's layout (the mesh, the decomposition): a resume refuses a change of it.  dem.vars
# are the DEM script's own (resume, restartfile, the dump interval) and are not compared.
RESUME_APPLIES = ("scene.name", "scene.description", "run.end_time", "run.max_wall_time",
                  "run.restart_interval", "cfd.write_interval", "cfd.timeout", "coupling.timeout",
                  "coupling.progress", "dem.vars")


def _values(s):
    """The scene's values as JSON-like data (lists, not tuples), for the snapshot."""
    return json.loads(json.dumps({sec: dict(keys) for sec, keys in s.items()}))


def write_snapshot(s, case):
    (Path(case) / SNAPSHOT).write_text(json.dumps(_values(s), indent=1, sort_keys=True) + "\n")


def resume_case(s, case):
    """A kept case (a resumed run) takes the scene's current run-time keys (RESUME_APPLIES: the
    end time, the write and restart intervals, cfd.timeout): its controlDict (keeping the start
    time the resume point set) and couplingProperties are written again.  A change of any other
    key since the case was written is refused: SystemExit naming the key and both values."""
    import re
    case = Path(case)
    snap = case / SNAPSHOT
    if snap.is_file():
        was, now = json.loads(snap.read_text()), _values(s)
        for sec in sorted(set(was) | set(now)):
            for key in sorted(set(was.get(sec, {})) | set(now.get(sec, {}))):
                a, b = was.get(sec, {}).get(key), now.get(sec, {}).get(key)
                if a != b and f"{sec}.{key}" not in RESUME_APPLIES:
                    raise SystemExit(
                        f"run-coupled: --keep-case: key '{sec}.{key}' is {json.dumps(b)} but the run in "
                        f"{case} was written with {json.dumps(a)}: a resume continues the same physics "
                        f"(only {', '.join(RESUME_APPLIES)} may change); start a new run instead")
    cd = case / "system" / "controlDict"
    old = cd.read_text()
    fresh = _rest(s, {})
    start = re.search(r"\bstartTime\s+[^;]+;", old)
    text = fresh["system/controlDict"]
    if start:
        text = re.sub(r"\bstartTime\s+[^;]+;", lambda _: start.group(0), text)
    cd.write_text(text)
    (case / "constant" / "couplingProperties").write_text(fresh["constant/couplingProperties"])
    write_snapshot(s, case)
