"""fix cfd/coupling + tribocoupler with an analytic gas (no OpenFOAM): drag
laws and their eps factors (models A and B), relaxation time, terminal
velocity, stiff drag, ranks, handshake and token checks, liveness."""
import math
import os
import signal
import subprocess
import time

import numpy as np
import pytest
import zmq

from coupling_util import (COUPLER, LAWS, MU, PY, RHO_G, bisect, dem_script, k_bvk, k_bvk_poly, pids_with,
                           run_coupled)
from harness import DRIVER, rel, run

G = 9.81


def one_particle(d, rho, run_time, v0=(0, 0, 0), gravity=False, extra_fix="", thermo=20):
    grav = "fix grav all gravity 9.81 vector 0 0 -1" if gravity else ""
    return f"""create_atoms 1 single 0 0 0
set atom 1 diameter {d} density {rho}
velocity all set {v0[0]} {v0[1]} {v0[2]}
fix integr all nve/sphere
{grav}
FIXCPL {extra_fix}
variable vx equal vx[1]
variable vz equal vz[1]
thermo_style custom step time v_vx v_vz f_cpl[1]
thermo_modify format float %.15g
thermo {thermo}
run {run_time}
"""


BIG = ["--grid", -0.05, -0.05, -1.0, 0.05, 0.05, 0.1, 1, 1, 1, "--rho-g", RHO_G, "--mu-g", MU]


@pytest.mark.parametrize("force,per_tau", [("implicit", 10), ("explicit", 200)])
def test_relaxation_time_constant(tmp_path, force, per_tau):
    """v(t) = u (1 - exp(-t/tau)), tau = m/(3 pi mu d) (Stokes; eps = 1), 1 %."""
    d, rho, u = 50e-6, 1000.0, 0.01
    tau = rho * d ** 2 / (18 * MU)
    T = tau / per_tau
    dt = T / 10
    steps = int(2.5 * tau / dt)
    out = run_coupled(dem_script(one_particle(d, rho, steps, thermo=10), dt=dt,
                                 fix=f"fix cpl all cfd/coupling force {force} timeout 10"),
                      tmp_path, ["--mode", "analytic", "--interval", T, "--drag", "difelice",
                                 "--gas-u", u, 0, 0, *BIG])
    assert out.returncode == 0, out.runner + out.coupler[-2000:] + out.stdout[-2000:]
    rows = out.thermo()
    assert len(rows) > 20
    worst = 0.0
    for r in rows:
        t = r["Time"]
        if t < 0.2 * tau:
            continue
        expect = math.exp(-t / tau)
        worst = max(worst, abs((u - r["vx"]) / u - expect) / expect)
    assert worst < 0.01, worst


def terminal_velocity(law, d, rho_p):
    vp = math.pi * d ** 3 / 6
    weight = (rho_p - RHO_G) * vp * G
    eps = 1 - vp / (0.1 * 0.1 * 1.1)
    return bisect(lambda w: LAWS[law](eps, d, w) * w - weight, 1e-6, 10.0)


@pytest.mark.parametrize("law", ["gidaspow", "syamlal", "bvk", "difelice"])
def test_settling_terminal_velocity(tmp_path, law):
    """Settling in still gas: the terminal velocity of the drag law (Re ~ 4), 1 %."""
    d, rho_p = 100e-6, 2500.0
    vt = terminal_velocity(law, d, rho_p)
    tau = rho_p * d ** 2 / (18 * MU)
    T, dt = 1e-3, 1e-4
    steps = int(round(8 * tau / T)) * 10
    out = run_coupled(dem_script(one_particle(d, rho_p, steps, gravity=True, thermo=100), dt=dt,
                                 L=0.05, zlo=-1.0),
                      tmp_path, ["--mode", "analytic", "--interval", T, "--drag", law,
                                 "--gravity", 0, 0, -G, *BIG])
    assert out.returncode == 0, out.runner + out.coupler[-2000:] + out.stdout[-2000:]
    v_end = -out.thermo()[-1]["vz"]
    assert rel(v_end, vt) < 0.01, (v_end, vt)
    # and the wrong law is more than 1 % off (the test can fail)
    others = [terminal_velocity(o, d, rho_p) for o in LAWS if o != law]
    assert min(rel(v_end, o) for o in others) > 0.01 or law == "difelice"


def lattice_bed(n, spacing, d, rho):
    """n^3 particles of diameter d on a cubic lattice, no integrator (a fixed bed)."""
    lines = []
    k = 1
    off = -(n - 1) * spacing / 2
    for i in range(n):
        for j in range(n):
            for m in range(n):
                lines.append(f"create_atoms 1 single {off + i * spacing} {off + j * spacing} "
                             f"{off + m * spacing}")
    return "\n".join(lines) + f"\nset group all diameter {d} density {rho}\n"


@pytest.mark.parametrize("model", ["A", "B"])
@pytest.mark.parametrize("law", ["gidaspow", "syamlal", "bvk", "difelice"])
def test_drag_eps_factors(tmp_path, law, model):
    """A bed of 64 fixed particles in one cell (eps = 1 - N V_p / V_cell = 0.665):
    model A: F = K_A (u - v) - V_p grad p;  model B: F = K_A/eps (u - v), no grad p."""
    d, rho, n, s = 1e-3, 2500.0, 4, 1.1e-3
    L = n * s / 2
    vcell = (2 * L) ** 3
    vp = math.pi * d ** 3 / 6
    eps = 1 - n ** 3 * vp / vcell
    u, gpx = 0.3, -500.0
    body = lattice_bed(n, s, d, rho) + """FIXCPL
compute fx all reduce sum fx
thermo_style custom step f_cpl[2] c_fx
thermo_modify format float %.15g
dump d all custom 1 forces.dump id fx f_cpl[1]
dump_modify d format "%d %.17g %.17g"
run 0
"""
    out = run_coupled(dem_script(body, L=L, dt=1e-5, neighbor="neighbor 1e-4 bin",
                                 fix="fix cpl all cfd/coupling force explicit"), tmp_path,
                      ["--mode", "analytic", "--interval", 1e-5, "--drag", law, "--model", model,
                       "--gas-u", u, 0, 0, "--gas-gradp", gpx, 0, 0,
                       "--grid", -L, -L, -L, L, L, L, 1, 1, 1, "--rho-g", RHO_G, "--mu-g", MU])
    assert out.returncode == 0, out.runner + out.coupler[-2000:] + out.stdout[-2000:]
    dump = out.dump("forces.dump")
    KA = LAWS[law](eps, d, u)
    if model == "A":
        k_expect, f_expect = KA, KA * u - vp * gpx
    else:
        k_expect, f_expect = KA / eps, KA / eps * u
    assert len(dump["id"]) == n ** 3
    for K, fx in zip(dump["f_cpl[1]"], dump["fx"]):
        assert rel(K, k_expect) < 1e-9, (K, k_expect)
        assert rel(fx, f_expect) < 1e-9, (fx, f_expect)
    chk = out.checks()
    assert rel(chk["v_solid_cells"][0], n ** 3 * vp) < 1e-12
    assert chk["n_lost"][0] == 0 and chk["v_dropped"][0] == 0


@pytest.mark.parametrize("model", ["A", "B"])
def test_drag_bvk_poly_bidisperse_bed(tmp_path, model):
    """bvk-poly on a fixed bed of two sizes in one cell (d = 0.6 and 1 mm alternating, eps = 0.76):
    every particle's K = the closed form of Beetstra et al. (2007) with the polydisperse factor
    (y = d/<d>_32, Re on <d>_32), to 1e-9; the small and large particles' K differ from the
    monodisperse law's (so the test sees the factor), and a missing --dmean is refused."""
    ds, dl, rho, n, s = 0.6e-3, 1e-3, 2500.0, 4, 1.1e-3
    L = n * s / 2
    lines, diam = [], []
    off = -(n - 1) * s / 2
    for i in range(n):
        for j in range(n):
            for m in range(n):
                lines.append(f"create_atoms 1 single {off + i * s} {off + j * s} {off + m * s}")
                diam.append(ds if (i + j + m) % 2 else dl)
    lines += [f"set atom {k + 1} diameter {dk} density {rho}" for k, dk in enumerate(diam)]
    diam = np.array(diam)
    dmean = (diam ** 3).sum() / (diam ** 2).sum()
    eps = 1 - (math.pi / 6 * diam ** 3).sum() / (2 * L) ** 3
    u, gpx = 0.4, -300.0
    body = "\n".join(lines) + """
FIXCPL
thermo_style custom step f_cpl[2]
thermo_modify format float %.15g
dump d all custom 1 forces.dump id radius fx f_cpl[1]
dump_modify d format "%d %.17g %.17g %.17g"
run 0
"""
    args = ["--mode", "analytic", "--interval", 1e-5, "--drag", "bvk-poly", "--model", model,
            "--gas-u", u, 0, 0, "--gas-gradp", gpx, 0, 0,
            "--grid", -L, -L, -L, L, L, L, 1, 1, 1, "--rho-g", RHO_G, "--mu-g", MU]
    script = dem_script(body, L=L, dt=1e-5, neighbor="neighbor 1e-4 bin", fix="fix cpl all cfd/coupling force explicit")
    out = run_coupled(script, tmp_path / "run", args + ["--dmean", dmean])
    assert out.returncode == 0, out.runner + out.coupler[-2000:] + out.stdout[-2000:]
    dump = out.dump("forces.dump")
    assert len(dump["id"]) == n ** 3
    for r, K, fx in zip(dump["radius"], dump["f_cpl[1]"], dump["fx"]):
        d = 2 * r
        KA = k_bvk_poly(eps, d, u, dmean)
        k_expect = KA if model == "A" else KA / eps
        f_expect = k_expect * u - (math.pi / 6 * d ** 3 * gpx if model == "A" else 0.0)
        assert rel(K, k_expect) < 1e-9, (d, K, k_expect)
        assert rel(fx, f_expect) < 1e-9, (d, fx, f_expect)
        mono = k_bvk(eps, d, u) / (1 if model == "A" else eps)
        assert rel(K, mono) > 0.05, (d, K, mono)
    bad = run_coupled(script, tmp_path / "bad", args, timeout=60)
    assert bad.returncode != 0 and "--dmean" in bad.runner + bad.coupler, bad.runner[-1500:]


def test_voidfraction_divided_conserves_volume(tmp_path):
    """Divided model on cells of ~3 d: particle volume = sum (1 - eps) V_cell
    (+ dropped), every particle located; centre model too."""
    d, rho, n, s = 1e-3, 2500.0, 6, 1.3e-3
    L = n * s / 2
    body = lattice_bed(n, s, d, rho).replace("create_atoms 1 single", "create_atoms 1 single") + \
        "FIXCPL\nrun 0\n"
    for model in ("divided", "centre"):
        out = run_coupled(dem_script(body, L=L, neighbor="neighbor 1e-4 bin"), tmp_path / model,
                          ["--mode", "analytic", "--interval", 1e-5, "--voidfraction", model,
                           "--gas-u", 0.1, 0, 0,
                           "--grid", -L, -L, -L, L, L, L, 3, 3, 3, "--rho-g", RHO_G, "--mu-g", MU])
        assert out.returncode == 0, out.runner + out.coupler[-2000:]
        c = out.checks()
        vp = n ** 3 * math.pi * d ** 3 / 6
        assert c["n_located"][0] == n ** 3
        assert rel(c["v_solid_cells"][0] + c["v_dropped"][0], vp) < 1e-12
        assert rel(c["v_particles"][0], vp) < 1e-12
        assert c["p_residual"][0] < 1e-12


@pytest.mark.parametrize("force", ["implicit", "explicit"])
def test_stiff_drag(tmp_path, force):
    """tau = T/100: the implicit form relaxes to u (stable); the explicit form
    with the same interval diverges (so the test can tell them apart)."""
    d, rho, u = 10e-6, 1000.0, 0.1
    tau = rho * d ** 2 / (18 * MU)
    T = 100 * tau
    dt = T / 50
    out = run_coupled(dem_script(one_particle(d, rho, 500, thermo=50), dt=dt,
                                 fix=f"fix cpl all cfd/coupling force {force} timeout 10"),
                      tmp_path, ["--mode", "analytic", "--interval", T, "--drag", "difelice",
                                 "--gas-u", u, 0, 0, *BIG])
    rows = out.thermo()
    if force == "implicit":
        assert out.returncode == 0, out.runner + out.coupler[-2000:] + out.stdout[-2000:]
        assert max(abs(r["vx"] - u) for r in rows[1:]) < 1e-6 * u
    else:
        last = rows[-1]["vx"] if rows else float("nan")
        # it overshoots by K T/m = 100 per interval: the particle leaves the box
        assert (out.returncode != 0 or "with 0 atoms" in out.stdout
                or not abs(last - u) < 10 * u), out.stdout[-1500:]


def many(n_side, spacing, d, rho, seed=1):
    rng = np.random.default_rng(seed)
    lines = []
    off = -(n_side - 1) * spacing / 2
    for i in range(n_side):
        for j in range(n_side):
            for m in range(n_side):
                jit = rng.uniform(-0.1, 0.1, 3) * spacing
                lines.append(f"create_atoms 1 single {off + i * spacing + jit[0]:.9e} "
                             f"{off + j * spacing + jit[1]:.9e} {off + m * spacing + jit[2]:.9e}")
    return "\n".join(lines) + f"\nset group all diameter {d} density {rho}\n"


def test_dem_ranks_agree(tmp_path):
    """1 and 2 DEM ranks give the same particle velocities (settling bed with
    contacts in a uniform upflow, divided void fraction)."""
    d, rho, n, s = 1e-3, 2500.0, 5, 1.05e-3
    L = 4e-3
    body = many(n, s, d, rho) + """fix integr all nve/sphere
fix grav all gravity 9.81 vector 0 0 -1
fix wall all wall/gran model hertz tangential history primitive type 1 zplane -0.004
FIXCPL
compute vz all reduce sum vz
compute ke all ke
thermo_style custom step c_vz c_ke f_cpl[3]
thermo_modify format float %.15g
thermo 100
dump d all custom 400 final.dump id vx vy vz
dump_modify d format "%d %.17g %.17g %.17g"
run 400
"""
    res = []
    for np_ in (1, 2):
        out = run_coupled(dem_script(body, L=L, dt=1e-6, neighbor="neighbor 1e-4 bin"),
                          tmp_path / f"np{np_}",
                          ["--mode", "analytic", "--interval", 2e-5, "--voidfraction", "divided",
                           "--drag", "gidaspow", "--gas-u", 0, 0, 0.5, "--gravity", 0, 0, -G,
                           "--grid", -L, -L, -L, L, L, L, 3, 3, 3, "--rho-g", RHO_G, "--mu-g", MU],
                          dem_np=np_)
        assert out.returncode == 0, out.runner + out.coupler[-2000:] + out.stdout[-3000:]
        res.append(out.dump("final.dump"))
    for c in ("vx", "vy", "vz"):
        a, b = np.array(res[0][c]), np.array(res[1][c])
        assert np.max(np.abs(a - b)) <= 1e-9 * np.max(np.abs(a)) + 1e-15, c


def test_handshake_rejects_interval(tmp_path):
    """A coupling interval that is not a whole multiple of the DEM step is
    rejected with a message naming both; everything exits non-zero."""
    out = run_coupled(dem_script(one_particle(1e-4, 2500, 100), dt=3e-6), tmp_path,
                      ["--mode", "analytic", "--interval", 1e-5, *BIG], timeout=60)
    assert out.returncode != 0
    text = out.stdout + out.coupler
    assert "not a whole multiple of the dem time step" in text, text[-2000:]


def test_part_error_lines_shown_from_its_own_log(tmp_path):
    """The parts write their log files themselves (no copy through run-coupled.py): a DEM error
    still ends the run non-zero, is in dem.log, and its ERROR line is shown by run-coupled."""
    script = dem_script(one_particle(1e-4, 2500, 100), dt=1e-5).replace("run ", "no_such_command 1\nrun ", 1)
    out = run_coupled(script, tmp_path, ["--mode", "analytic", "--interval", 1e-4, "--timeout", 5, *BIG],
                      timeout=60)
    assert out.returncode != 0
    err = [l for l in out.stdout.splitlines() if "ERROR" in l and "no_such_command" in l]   # dem.log
    assert err, out.stdout[-2000:]
    assert f"[dem] {err[0]}" in out.runner.splitlines(), out.runner[-2000:]


def coupler_proc(tmp_path, endpoint, token, extra=()):
    return subprocess.Popen([PY, str(COUPLER), "--endpoint", endpoint, "--token", token,
                             "--mode", "analytic", "--interval", "1e-4", *map(str, BIG),
                             "--timeout", "5", *extra],
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)


def free_port():
    import socket
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_tcp_token_and_garbage(tmp_path):
    """Over TCP: a wrong token and garbage messages are refused and logged;
    the coupler keeps serving and the real run completes."""
    port = free_port()
    ep = f"tcp://127.0.0.1:{port}"
    c = coupler_proc(tmp_path, ep, "s3cret")
    ctx = zmq.Context()
    s = ctx.socket(zmq.DEALER)
    s.setsockopt(zmq.LINGER, 0)
    s.connect(ep)
    s.send_multipart([b'{"type":"hello","role":"dem","protocol":1,"units":"si","rank":0,'
                      b'"nranks":1,"dt":1e-5,"token":"wrong"}'])
    assert s.poll(5000), "no answer to a wrong token"
    ans = s.recv_multipart()
    assert b"wrong token" in ans[0]
    s.send_multipart([b"\x00\xff garbage", b"more"])
    s.send_multipart([b'{"no":"type"}'])
    s.send_multipart([b'[1,2,3]'])
    s.close()
    env = dict(os.environ, TRIBO_COUPLER_ENDPOINT=ep, TRIBO_COUPLER_TOKEN="s3cret")
    (tmp_path / "in.dem").write_text(dem_script(one_particle(1e-4, 2500, 100), dt=1e-5))
    dem = subprocess.run([DRIVER, "-in", "in.dem", "-log", "none", "-echo", "none"], cwd=tmp_path,
                         env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                         timeout=60)
    out, _ = c.communicate(timeout=30)
    ctx.term()
    assert dem.returncode == 0, dem.stdout[-2000:] + out
    assert c.returncode == 0, out
    assert "refused a message: hello with a wrong token" in out
    assert out.count("refused a message") >= 4, out
    assert "done: 11 exchanges" in out, out


def test_tcp_needs_token(tmp_path):
    r = subprocess.run([PY, str(COUPLER), "--endpoint", f"tcp://127.0.0.1:{free_port()}",
                        "--token", "", "--interval", "1e-4", *map(str, BIG), "--mode", "analytic"],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=30,
                       env={k: v for k, v in os.environ.items() if k != "TRIBO_COUPLER_TOKEN"})
    assert r.returncode != 0 and "needs a per-run token" in r.stdout


@pytest.mark.parametrize("victim", ["coupler", "dem", "dem-stall"])
def test_kill_peer_ends_everything(tmp_path, victim):
    """Killing the coupler or a DEM rank mid-run, or stopping a DEM rank
    (SIGSTOP: a stalled peer, caught by the coupler's 3 s deadline), ends the
    run script within 10 s with a non-zero exit and no process left behind."""
    from coupling_util import RUNNER
    (tmp_path / "in.dem").write_text(dem_script(one_particle(1e-4, 2500, 10 ** 7, thermo=100000),
                                                dt=1e-5))
    runner = subprocess.Popen([PY, str(RUNNER), "--dir", str(tmp_path), "--dem-input",
                               str(tmp_path / "in.dem"), "--dem-np", "2", "--quiet", "--",
                               "--mode", "analytic", "--interval", "1e-4", "--timeout", "3",
                               *map(str, BIG)],
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    tag = str(tmp_path)
    deadline = time.time() + 60
    while time.time() < deadline and "exchange" not in (tmp_path / "coupler.log").read_text() \
            if (tmp_path / "coupler.log").exists() else True:
        time.sleep(0.2)
        if runner.poll() is not None:
            break
    time.sleep(1.0)
    assert runner.poll() is None, runner.communicate()[0]
    pat = "tribocoupler.py" if victim == "coupler" else "liggghts-tribo -in"
    victims = [l for l in pids_with(tag) if pat in l and "mpirun" not in l]
    assert victims, pids_with(tag)
    t0 = time.time()
    os.kill(int(victims[0].split()[0]), signal.SIGSTOP if victim == "dem-stall" else signal.SIGKILL)
    out, _ = runner.communicate(timeout=30)
    took = time.time() - t0
    if victim == "dem-stall":
        assert "peer stalled or died" in (tmp_path / "coupler.log").read_text()
    assert runner.returncode != 0, out
    assert took < 10, took
    time.sleep(0.5)
    assert not pids_with(tag), pids_with(tag)


@pytest.mark.parametrize("fix,msg", [
    ("timeout 10 colour red", "unknown keyword 'colour' (followed by 'red')"),
    ("timeout 10x", "keyword 'timeout' expects a finite number, got '10x'"),
    ("timeout 0", "keyword 'timeout' expects a positive time in s, got '0'"),
    ("force sideways", "keyword 'force' expects 'implicit' or 'explicit', got 'sideways'"),
    ("endpoint http://h:1", "keyword 'endpoint' expects ipc://PATH or tcp://HOST:PORT, got 'http://h:1'"),
    ("endpoint ipc://x token", "keyword 'token' expects 1 value(s), got 0"),
    ("endpoint tcp://127.0.0.1:1", "a tcp:// endpoint needs a token"),
    ("force implicit", "no coupler endpoint"),
])
def test_bad_input_is_named_and_exits(tmp_path, monkeypatch, fix, msg):
    """Refused by the constructor, before any connection (no coupler runs): one message names
    the command, the keyword and the value; the run exits non-zero."""
    monkeypatch.delenv("TRIBO_COUPLER_ENDPOINT", raising=False)
    monkeypatch.delenv("TRIBO_COUPLER_TOKEN", raising=False)
    out = run(dem_script(one_particle(1e-4, 2500, 10), fix="fix cpl all cfd/coupling " + fix), tmp_path,
              timeout=60)
    assert out.returncode != 0
    assert any("fix cpl cfd/coupling: " + msg in line for line in out.stdout.splitlines()), out.stdout[-2000:]
