#!/usr/bin/python3
"""run-coupled: starts the coupler, the DEM (liggghts-tribo, N ranks) and the
CFD (triboGasFoam, M ranks; none in analytic mode), shows the coupler's
progress, and makes sure that all parts end together: if any part exits with
an error or dies, the others are stopped within seconds and the script exits
non-zero.  See docs/run-coupled.md.

  run-coupled.py SCENE.toml --dir RUN [--set KEY=VALUE ...] [--force] [--keep-case]
                 [--quiet] [--preflight-only] [--gas-only]
      a scene file (docs/scene-file.md): the preflight table, the gas case written
      from the scene into RUN/case, every value passed to the DEM script as a variable,
      the coupler reading the same file.

  run-coupled.py --dir RUN --dem-input in.dem [--dem-np N] [--dem-var NAME VALUE]
                 [--cfd-case CASE --cfd-np M] [--transport ipc|tcp] [--max-time S]
                 -- COUPLER OPTIONS (--mode, --interval, --grid, --drag, ...)
      the parts by hand (the tests of the coupling use this form).
"""
import argparse
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
from tribocoupler.argtypes import finite, integer  # noqa: E402
from tribocoupler import foamenv  # noqa: E402
PY = "/usr/bin/python3"
DRIVER = os.environ.get("TRIBO_LIGGGHTS", str(ROOT / "build" / "bin" / "liggghts-tribo"))
MPIRUN = ["mpirun", "--allow-run-as-root", "--oversubscribe", "--bind-to", "none"]


def say(msg):
    print(f"run-coupled: {msg}", flush=True)


def foam_env():
    try:
        return foamenv.foam_env()
    except foamenv.FoamEnvError as e:
        raise SystemExit(f"run-coupled: {e}") from None


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Part:
    """A part (coupler, DEM, CFD) in its own process group, its output in the file `log`. With
    `echo` a thread copies the output there line by line and shows it; otherwise the part writes
    the file itself (no pipe and no copy: the gas solver writes ~15 lines per time step) and
    `finish` shows its ERROR / FOAM FATAL lines, the lines the copy would have shown."""

    def __init__(self, name, cmd, cwd, env, log, echo=False):
        self.name = name
        self.path = Path(log)
        self.log = open(log, "w")
        env = dict(env, PWD=str(cwd))
        self.proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE if echo else self.log,
                                     stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                     start_new_session=True)
        self.thread = None
        if echo:
            self.thread = threading.Thread(target=self.pump, args=(echo,), daemon=True)
            self.thread.start()

    def pump(self, echo):
        for raw in self.proc.stdout:
            line = raw.decode(errors="replace")
            self.log.write(line)
            self.log.flush()
            if echo or "ERROR" in line or "FOAM FATAL" in line:
                sys.stdout.write(f"[{self.name}] {line}" if not line.startswith("coupler:") else line)
                sys.stdout.flush()

    def finish(self):
        """After the part ended (or was stopped): the copy thread joined, the log closed, the
        ERROR / FOAM FATAL lines of a log the part wrote itself shown (once)."""
        if self.log.closed:
            return
        if self.thread is not None:
            self.thread.join(2)
        self.log.close()
        if self.thread is None:
            try:
                with open(self.path, "rb") as f:
                    for raw in f:
                        if b"ERROR" in raw or b"FOAM FATAL" in raw:
                            line = raw.decode(errors="replace")
                            sys.stdout.write(f"[{self.name}] {line}" if not line.startswith("coupler:") else line)
            except OSError:
                pass
            sys.stdout.flush()

    def stop(self):
        if self.proc.poll() is not None:
            return
        for sig, wait in ((signal.SIGTERM, 3.0), (signal.SIGKILL, 2.0)):
            try:
                os.killpg(self.proc.pid, sig)
            except ProcessLookupError:
                return
            try:
                self.proc.wait(wait)
                return
            except subprocess.TimeoutExpired:
                pass


SOLVERS = ("triboGasFoam", "triboRhoGasFoam")


def case_solver(case):
    """The gas solver of a case: its controlDict's application (triboGasFoam or the compressible
    triboRhoGasFoam), triboGasFoam if it names none."""
    import re
    m = re.search(r"^\s*application\s+(\w+)\s*;", (Path(case) / "system" / "controlDict").read_text(), re.M)
    app = m.group(1) if m else "triboGasFoam"
    if app not in SOLVERS:
        raise SystemExit(f"run-coupled: {case}/system/controlDict: application {app} is not a coupled gas "
                         f"solver ({', '.join(SOLVERS)})")
    return app


def prepare_case(case, np_cfd, env, logdir):
    def run(cmd, name):
        with open(logdir / f"{name}.log", "w") as f:
            r = subprocess.run(cmd, cwd=case, env=env, stdout=f, stderr=subprocess.STDOUT,
                               timeout=300)
        if r.returncode != 0:
            raise SystemExit(f"run-coupled: {' '.join(cmd)} failed in {case} "
                             f"(log {logdir / (name + '.log')})")
    if not (case / "constant" / "polyMesh" / "owner").exists():
        run(["blockMesh"], "blockMesh")
    if np_cfd > 1:
        if not (case / "system" / "decomposeParDict").exists():
            n = np_cfd
            (case / "system" / "decomposeParDict").write_text(
                "FoamFile { version 2.0; format ascii; class dictionary; object decomposeParDict; }\n"
                f"numberOfSubdomains {n};\nmethod simple;\n"
                f"coeffs {{ n ({n} 1 1); }}\n")
        run(["decomposePar", "-force"], "decomposePar")


def scene_main(argv):
    """run-coupled SCENE.toml ...: everything from the scene file."""
    sys.path.insert(0, str(HERE))
    from tribocoupler import foamcase, preflight, scene as scenes
    ap = argparse.ArgumentParser(prog="run-coupled", description="one coupled run from a scene file")
    ap.add_argument("scene")
    ap.add_argument("--dir", required=True, help="run directory (logs, socket, case/)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override a value of the scene (SECTION.KEY or a name of [dem.vars])")
    ap.add_argument("--force", action="store_true", help="run although the preflight refuses")
    ap.add_argument("--preflight-only", action="store_true", help="print the preflight table and stop")
    ap.add_argument("--keep-case", action="store_true",
                    help="use RUN/case as it is (a resumed run) instead of writing it anew")
    ap.add_argument("--quiet", action="store_true", help="no progress lines")
    ap.add_argument("--get", metavar="SECTION.KEY", help="print one value of the checked scene and stop")
    ap.add_argument("--gas-only", action="store_true",
                    help="only the gas (coupler off, no DEM): the stored history RUN/case of a replay "
                         "(cfd.replay, docs/replay.md)")
    a = ap.parse_args(argv)
    try:
        s = scenes.load(a.scene, a.set)
    except scenes.SceneError as e:
        print(f"run-coupled: {e}", file=sys.stderr)
        return 2
    if a.get:
        sec, _, key = a.get.partition(".")
        if sec not in s or key not in s[sec]:
            print(f"run-coupled: --get: unknown key '{a.get}'", file=sys.stderr)
            return 2
        print(s[sec][key])
        return 0
    if a.gas_only:
        return gas_only(s, Path(a.dir).resolve(), foamcase)
    rows = preflight.check(s)
    print(preflight.table(rows, s["scene"]["name"]), flush=True)
    bad = preflight.refused(rows)
    if a.preflight_only:
        return 3 if bad else 0
    if bad and not a.force:
        print("run-coupled: the preflight refuses this set-up (" + "; ".join(r.name for r in bad)
              + "): change the scene, or --force to run it anyway", file=sys.stderr)
        return 3
    run = Path(a.dir).resolve()
    run.mkdir(parents=True, exist_ok=True)
    analytic = s["effects"]["coupling"] == "analytic"
    ncfd = 0 if analytic else s["cfd"]["ranks"]
    cfd_env = None
    case = run / "case"
    if ncfd:
        cfd_env = foam_cfd_env()
        if a.keep_case:
            if not case.is_dir():
                print(f"run-coupled: --keep-case: {case} does not exist", file=sys.stderr)
                return 2
            foamcase.resume_case(s, case)
        else:
            foamcase.write_case(s, case, cfd_env, run)
    coupler_args = ["--scene", str(s.path)] + [x for item in a.set for x in ("--set", item)] + \
        ["--log", "checks.h5"]
    if ncfd and a.keep_case:    # a resumed run: its progress and ETA count from the resume point
        coupler_args += ["--start-time", repr(case_times(case)[0])]
    return supervise(run, s.resolve(s["dem"]["input"]), s["dem"]["ranks"], scenes.liggghts_vars(s),
                     case if ncfd else None, ncfd, cfd_env, coupler_args, s["coupling"]["transport"],
                     s["run"]["max_wall_time"], a.quiet, s["coupling"]["timeout"])


def gas_only(s, run, foamcase):
    """run-coupled SCENE --gas-only: the scene's gas case in RUN/case with the coupler off, the
    solver alone (its deadline run.max_wall_time); its time directories every cfd.write_interval
    are the stored history a replay reads (cfd.replay = RUN/case)."""
    if s["effects"]["coupling"] == "analytic" or not s["cfd"]["case"]:
        print("run-coupled: --gas-only needs a CFD gas (cfd.case, effects.coupling not 'analytic')",
              file=sys.stderr)
        return 2
    if s["cfd"]["write_interval"] <= 0:
        print("run-coupled: --gas-only needs cfd.write_interval > 0 (the interval of the stored history)",
              file=sys.stderr)
        return 2
    run.mkdir(parents=True, exist_ok=True)
    env = foam_cfd_env()
    case = run / "case"
    foamcase.write_case(s, case, env, run, gas_only=True)
    cmd = [case_solver(case), "-case", str(case)]
    if s["cfd"]["ranks"] > 1:
        cmd = MPIRUN + ["-np", str(s["cfd"]["ranks"])] + cmd + ["-parallel"]
    t0 = time.time()
    say(f"gas only: {' '.join(cmd)} (log {run / 'cfd.log'})")
    part = Part("cfd", cmd, case, env, run / "cfd.log")     # its own process group: stopped with us
    try:
        rc = part.proc.wait(s["run"]["max_wall_time"] or None)
    except subprocess.TimeoutExpired:
        say(f"ERROR: the gas solver exceeded run.max_wall_time {s['run']['max_wall_time']:g} s")
        return 124
    finally:
        part.stop()
        part.finish()
    if rc != 0:
        say(f"ERROR: the gas solver exited with code {rc} (log {run / 'cfd.log'})")
        return 1
    say(f"gas only finished in {time.time() - t0:.1f} s: the stored history is {case}")
    return 0


def foam_cfd_env():
    env = dict(os.environ, OMPI_MCA_rmaps_base_oversubscribe="1")
    return dict(env, **{k: v for k, v in foam_env().items()
                        if k.startswith(("WM_", "FOAM_", "TRIBO_OPENFOAM")) or k == "PATH"})


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and not argv[0].startswith("-"):
        return scene_main(argv)
    if "--" in argv:
        i = argv.index("--")
        argv, coupler_args = argv[:i], argv[i + 1:]
    else:
        coupler_args = []
    ap = argparse.ArgumentParser(prog="run-coupled", description=__doc__.split("\n\n")[0])
    ap.add_argument("--dir", required=True, help="run directory (logs, socket)")
    ap.add_argument("--dem-input", required=True)
    ap.add_argument("--dem-np", type=integer, default=1)
    ap.add_argument("--dem-var", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"))
    ap.add_argument("--cfd-case", default=None)
    ap.add_argument("--cfd-np", type=integer, default=1)
    ap.add_argument("--transport", choices=("ipc", "tcp"), default="ipc")
    ap.add_argument("--max-time", type=finite, default=0, help="stop everything after S s (0: none)")
    ap.add_argument("--quiet", action="store_true", help="no progress lines")
    a = ap.parse_args(argv)

    run = Path(a.dir).resolve()
    run.mkdir(parents=True, exist_ok=True)

    mode = "two-way"
    if "--mode" in coupler_args:
        mode = coupler_args[coupler_args.index("--mode") + 1]
    ncfd = 0 if mode in ("analytic", "hit") else a.cfd_np
    if ncfd and not a.cfd_case:
        raise SystemExit(f"run-coupled: mode {mode} needs --cfd-case")

    if ncfd and "--intervals" not in coupler_args and "--interval" in coupler_args:
        # the number of exchanges from the CFD case, for the ETA (counted from t = 0, as a resumed
        # run's progress is: --start-time)
        start, end = case_times(Path(a.cfd_case))
        try:
            T = float(coupler_args[coupler_args.index("--interval") + 1])
            if end is not None:
                coupler_args += ["--intervals", str(int(round(end / T)))]
                if start and "--start-time" not in coupler_args:
                    coupler_args += ["--start-time", repr(start)]
        except ValueError:
            pass

    cfd_env = None
    if ncfd:
        cfd_env = foam_cfd_env()
        prepare_case(Path(a.cfd_case).resolve(), ncfd, cfd_env, run)
    return supervise(run, Path(a.dem_input).resolve(), a.dem_np, a.dem_var,
                     Path(a.cfd_case).resolve() if ncfd else None, ncfd, cfd_env, coupler_args,
                     a.transport, a.max_time, a.quiet, _start_timeout(coupler_args))


def _start_timeout(coupler_args):
    """The coupler's --timeout among coupler_args (the legacy mode's), else the scene's default
    coupling.timeout: the deadline for the coupler to start listening."""
    if "--timeout" in coupler_args:
        return finite(coupler_args[coupler_args.index("--timeout") + 1])
    from tribocoupler import scene as scenes
    return scenes.SCHEMA["coupling"]["timeout"].default


def case_times(case):
    """(startTime, endTime or None) of a CFD case's system/controlDict (startTime 0 if absent)."""
    import re
    cd = (Path(case) / "system" / "controlDict").read_text()
    m0 = re.search(r"\bstartTime\s+([0-9.eE+-]+)\s*;", cd)
    m1 = re.search(r"\bendTime\s+([0-9.eE+-]+)\s*;", cd)
    return float(m0.group(1)) if m0 else 0.0, float(m1.group(1)) if m1 else None


def supervise(run, dem_input, dem_np, dem_vars, cfd_case, ncfd, cfd_env, coupler_args, transport,
              max_time, quiet, start_timeout):
    """Starts the coupler, the DEM and the CFD and waits until all end (or one fails); the coupler
    must listen within start_timeout s (the scene's coupling.timeout)."""
    env = dict(os.environ, OMPI_MCA_rmaps_base_oversubscribe="1")
    token = secrets.token_hex(16)
    if transport == "ipc":
        endpoint = f"ipc://{run}/coupler.sock"
        if len(endpoint) > 100:   # sun_path limit
            endpoint = f"ipc:///tmp/tribo-coupler-{os.getpid()}.sock"
    else:
        endpoint = f"tcp://127.0.0.1:{free_port()}"
    env["TRIBO_COUPLER_ENDPOINT"] = endpoint
    env["TRIBO_COUPLER_TOKEN"] = token
    if cfd_env is not None:
        cfd_env = dict(cfd_env, TRIBO_COUPLER_ENDPOINT=endpoint, TRIBO_COUPLER_TOKEN=token)

    parts = []
    stopping = {"why": None}

    def on_signal(sig, _):
        stopping["why"] = f"signal {sig}"
    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)

    t0 = time.time()
    code = 0
    try:
        ccmd = [PY, str(HERE / "coupler" / "tribocoupler.py"), "--endpoint", endpoint,
                "--dem-ranks", str(dem_np), "--cfd-ranks", str(ncfd),
                "--parent-pid", str(os.getpid()), *coupler_args]
        if quiet:
            ccmd += ["--progress", "1e9"]
        parts.append(Part("coupler", ccmd, run, env, run / "coupler.log", echo=not quiet))
        # wait until the coupler listens (deadline: coupling.timeout, as for every exchange; a
        # loaded machine takes more than 10 s to start the coupler's Python)
        deadline = time.time() + start_timeout
        while True:
            if parts[0].proc.poll() is not None:
                parts[0].finish()
                raise SystemExit(f"run-coupled: the coupler exited with code {parts[0].proc.returncode} "
                                 f"before listening (log {run / 'coupler.log'})")
            if transport == "ipc" and os.path.exists(endpoint[6:]):
                break
            if transport == "tcp":
                try:
                    with socket.create_connection(("127.0.0.1", int(endpoint.rsplit(":", 1)[1])), 0.2):
                        break
                except OSError:
                    pass
            if time.time() > deadline:
                raise SystemExit(f"run-coupled: the coupler did not start listening within {start_timeout:g} s "
                                 "(coupling.timeout)")
            time.sleep(0.05)
        dem = [DRIVER, "-in", str(dem_input), "-log", "none", "-echo", "none"]
        for n, v in dem_vars:
            dem += ["-var", n, v]
        if dem_np > 1:
            dem = MPIRUN + ["-np", str(dem_np)] + dem
        parts.append(Part("dem", dem, run, env, run / "dem.log"))
        if ncfd:
            cfd = [case_solver(cfd_case), "-case", str(cfd_case)]
            if ncfd > 1:
                cfd = MPIRUN + ["-np", str(ncfd)] + cfd + ["-parallel"]
            parts.append(Part("cfd", cfd, run, cfd_env, run / "cfd.log"))
        say(f"started coupler, {dem_np} DEM rank(s)"
            + (f", {ncfd} CFD rank(s)" if ncfd else ", no CFD (analytic gas)")
            + f" over {endpoint.split(':')[0]}; logs in {run}")
        while True:
            if stopping["why"]:
                say(f"stopping all parts ({stopping['why']})")
                code = 130
                break
            if max_time and time.time() - t0 > max_time:
                say(f"stopping all parts: --max-time {max_time:g} s reached")
                code = 124
                break
            failed = [p for p in parts if p.proc.poll() not in (None, 0)]
            if failed:
                p = failed[0]
                rc = p.proc.returncode
                how = f"was killed by signal {-rc}" if rc < 0 else f"exited with code {rc}"
                say(f"ERROR: {p.name} {how}; stopping the others (logs in {run})")
                code = 1
                break
            if all(p.proc.poll() == 0 for p in parts):
                say(f"all parts finished in {time.time() - t0:.1f} s")
                break
            time.sleep(0.1)
    finally:
        for p in reversed(parts):
            p.stop()
        for p in parts:
            p.finish()
        # the transport's socket files (coupler.sock, coupler.sock.cfdN: ZeroMQ leaves them) would
        # break a copy of the run directory (shutil.copytree)
        from tribocoupler import rundir
        rundir.remove_sockets(run, endpoint if transport == "ipc" else None)
    return code


if __name__ == "__main__":
    sys.exit(main())
