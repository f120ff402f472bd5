"""build-lock.sh, the lock around the build steps that write shared state (a checkout's build/, the
OpenFOAM source cache): two processes never hold it exclusively at once, shared holders overlap, a
held lock ends in a clear error after the deadline, and two concurrent setup-openfoam.sh runs on one
build dir both succeed with a solver that runs."""
import fcntl
import os
import subprocess
import time

from harness import ROOT

LOCK = ROOT / "build-lock.sh"


def locked(file, mode, body, wait=30):
    """A bash process that takes the lock on `file` in `mode` (-x / -s), then runs `body`."""
    env = dict(os.environ, TRIBO_BUILD_LOCK_WAIT=str(wait))
    return subprocess.Popen(["bash", "-c", f'set -eu; . "{LOCK}"; build_lock 9 "{file}" {mode} tester; {body}'],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def intervals(log):
    """[(start, end)] of each holder from lines 'start T' / 'end T' of a log, by holder."""
    t = {}
    for line in log.read_text().split("\n"):
        if line:
            who, what, when = line.split()
            t.setdefault(who, {})[what] = float(when)
    return sorted((v["start"], v["end"]) for v in t.values())


BODY = 'echo "$$ start $(date +%s.%N)" >> {log}; sleep 0.6; echo "$$ end $(date +%s.%N)" >> {log}'


def test_exclusive_holders_take_turns_shared_ones_overlap(tmp_path):
    lock, log = tmp_path / "a.lock", tmp_path / "x.log"
    ps = [locked(lock, "-x", BODY.format(log=log)) for _ in range(3)]
    for p in ps:
        assert p.wait(timeout=60) == 0, p.stderr.read()
    iv = intervals(log)
    assert len(iv) == 3 and all(iv[k][1] <= iv[k + 1][0] for k in range(2)), iv   # never two at once
    assert lock.read_text().startswith("pid ") and "tester" in lock.read_text()   # the last holder
    log2 = tmp_path / "s.log"
    ps = [locked(lock, "-s", BODY.format(log=log2)) for _ in range(2)]
    for p in ps:
        assert p.wait(timeout=60) == 0, p.stderr.read()
    (s0, e0), (s1, e1) = intervals(log2)
    assert s1 < e0, (s0, e0, s1, e1)          # both read at once


def test_a_held_lock_ends_in_an_error_naming_the_file(tmp_path):
    lock = tmp_path / "held.lock"
    with open(lock, "w") as fh:
        fh.write("pid 4242 a-test-holder since now\n")
        fh.flush()
        fcntl.flock(fh, fcntl.LOCK_EX)
        for mode in ("-x", "-s"):
            t0 = time.monotonic()
            p = locked(lock, mode, "echo got it", wait=1)
            out, err = p.communicate(timeout=30)
            assert p.returncode == 1 and "got it" not in out
            assert time.monotonic() - t0 < 15
            assert f"waited 1 s for the lock {lock}" in err and "a-test-holder" in err, err
        fcntl.flock(fh, fcntl.LOCK_UN)
    p = locked(lock, "-x", "echo got it", wait=1)
    out, err = p.communicate(timeout=30)
    assert p.returncode == 0 and out == "got it\n", err
    for bad, word in (("-q", "MODE must be -x or -s"), ("-x", "whole seconds")):
        env = dict(os.environ, TRIBO_BUILD_LOCK_WAIT="1.5" if word == "whole seconds" else "1")
        r = subprocess.run(["bash", "-c", f'. "{LOCK}"; build_lock 9 "{lock}" {bad} tester; echo no'],
                           env=env, capture_output=True, text=True, timeout=30)
        assert r.returncode == 1 and word in r.stderr and "no" not in r.stdout, r.stderr


def test_two_concurrent_solver_setups_both_succeed(tmp_path):
    """The real script twice at once on the checkout's build dir (built already: each run checks its
    stamps under the lock); both succeed, then the solvers run."""
    script = ROOT / "cfd-coupler" / "setup-openfoam.sh"
    ps = [subprocess.Popen([str(script)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
          for _ in range(2)]
    outs = [p.communicate(timeout=1800)[0] for p in ps]
    assert [p.returncode for p in ps] == [0, 0], outs
    for solver in ("triboGasFoam", "triboRhoGasFoam"):
        r = subprocess.run(["bash", "-c", f". {ROOT}/cfd-coupler/openfoam-env.sh && {solver} -help"],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 0 and "Usage:" in r.stdout, r.stdout[-1000:] + r.stderr[-1000:]
