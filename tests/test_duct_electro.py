"""The duct scene's electrostatics keys (inputs/duct/scene.toml [electrostatics]: method, nim,
zff, tol, cutoff_rms, refresh; docs/duct-scene.md, docs/scene-file.md) reach fix electro/plates in inputs/duct/in.duct:
the real in.duct runs DEM-only with two charges (tests/test_duct_literal.py's probe), and the force
is the closed form of the method chosen, not of the other:
- method paper (the scene's default): Eq. 17 with N_im image pairs (an independent quadrature of
  the printed sum), for nim 2 and nim 4, at a pair where that truncation's pair force is 0.8 % off
  the exact Green's function; with zff below the pair's distance, the far-field form;
- method converged: the exact force (Fourier-Bessel series with scipy's K0/K1, trigamma for the
  own images) within its tolerance; its cutoff follows tol: a pair 3.2 L apart is summed at
  tol 1e-6 (cutoff 4.95 L) and left out at tol 1e-3 (2.84 L), its own images kept;
- cutoff_rms E: the RMS error of a powder's total forces is at most E (measured 4.2 % at E = 5 %),
  far above the 3e-5 of the cutoff from tol alone;
- refresh charge: a charge changed between two updates is in the force at once.
A few seconds of CPU."""
import numpy as np
import pytest

from test_duct_literal import (L, Q, R, Y0, exact_force, exact_self, farfield_force, plate_forces,
                               printed_force)

# near the lower plate (y = 0.05 L and 0.08 L), in-plane 1.3 L: the paper's image sum is 0.8 per
# cent off there (docs/fix_electro_plates.md: 1 - 1.5 L, centres near a plate)
P = (0.2e-3, Y0 + 0.05 * L, 0.0, Q)
S = (0.2e-3 + 0.6e-3, Y0 + 0.08 * L, 1.3 * L * np.sqrt(1 - (0.6e-3 / (1.3 * L)) ** 2), -0.7 * Q)


def rel(f, ref):
    return np.max(np.abs(f - ref)) / np.max(np.abs(ref))


def pair(f, p, q):
    """The pair part: the force less each particle's own images (exact, trigamma)."""
    return f - exact_self(p, q)


def test_method_paper_is_the_default_and_nim_reaches_the_fix(tmp_path):
    exact = exact_force(P, S)
    for nim, sets in ((2, []), (4, ["electrostatics.nim=4"])):
        f, _ = plate_forces(tmp_path, sets, P, S, f"paper{nim}")
        ref = printed_force(P, S, N=nim)
        assert rel(f, ref) < 1e-6, (nim, f, ref)
        if nim == 2:
            # the truncation's error at this pair: what tells the methods apart below
            err2 = rel(pair(f, P, S), pair(exact, P, S))
            assert err2 > 5e-3, err2
    # more images: nearer the exact force
    assert rel(pair(f, P, S), pair(exact, P, S)) < 0.5 * err2


def test_zff_reaches_the_fix(tmp_path):
    f, _ = plate_forces(tmp_path, ["electrostatics.zff=1.2"], P, S, "zff")
    ref = farfield_force(P, S)        # the pair (1.3 L) beyond z_ff = 1.2 L: the far-field form
    assert rel(f, ref) < 1e-6, (f, ref)


def test_method_converged_gives_the_exact_force_within_tol(tmp_path):
    exact = exact_force(P, S)
    f, _ = plate_forces(tmp_path, ["electrostatics.method=converged", "electrostatics.tol=1e-6"], P, S, "conv")
    assert rel(pair(f, P, S), pair(exact, P, S)) < 1e-5, (f, exact)
    assert rel(pair(f, P, S), pair(printed_force(P, S), P, S)) > 5e-3   # not the paper's sum


def test_tol_reaches_the_fix_through_the_cutoff(tmp_path):
    # in-plane 3.2 L: inside the automatic cutoff at tol 1e-6 (4.95 L), outside at tol 1e-3 (2.84 L)
    p = (0.0, Y0 + 0.5 * L, 0.0, Q)
    q = (0.3e-3, Y0 + 0.4 * L, float(np.sqrt((3.2 * L) ** 2 - 0.3e-3 ** 2)), Q)
    exact = exact_force(p, q)
    own = exact_self(p, q)
    conv = ["electrostatics.method=converged"]
    fine, _ = plate_forces(tmp_path, conv + ["electrostatics.tol=1e-6"], p, q, "tol6")
    coarse, _ = plate_forces(tmp_path, conv + ["electrostatics.tol=1e-3"], p, q, "tol3")
    assert rel(fine - own, exact - own) < 1e-4, (fine, exact)
    assert np.max(np.abs(coarse - own)) < 1e-6 * np.max(np.abs(exact - own)), (coarse, own)


def test_paper_only_options_are_refused_with_method_converged(tmp_path):
    from test_duct_literal import SCENE, scenes
    with pytest.raises(scenes.SceneError, match="method 'converged'"):
        scenes.load(SCENE, sets=["electrostatics.method=converged", "electrostatics.mirror=false"])
    with pytest.raises(scenes.SceneError, match="electrostatics.tol"):
        scenes.load(SCENE, sets=["electrostatics.tol=0.5"])
    with pytest.raises(scenes.SceneError, match="cutoff_rms = 0.0001 must be at least electrostatics.tol"):
        scenes.load(SCENE, sets=["electrostatics.method=converged", "electrostatics.tol=1e-3",
                                 "electrostatics.cutoff_rms=1e-4"])


def test_refresh_reaches_the_fix(tmp_path):
    """electrostatics.refresh = charge or incremental (every 100): a charge set between two runs is
    in the force at once (the printed Eq. 17 with the new charge); refresh none holds the old one."""
    from harness import ELECTRO_DUMP, electro_forces
    from test_duct_literal import duct_run
    q_new = -0.4 * Q
    got = {}
    for refresh in ("none", "charge", "incremental"):
        probe = ""
        for n, (x, y, z, c) in enumerate((P, S), 1):
            probe += (f"create_atoms 1 single {x!r} {y!r} {z!r}\n"
                      f"set atom {n} diameter {2 * R!r} density 1050 charge {c!r}\n")
        probe += ("velocity all set 0 0 0\nunfix integr\nrun 1\n" + f"set atom 2 charge {q_new!r}\n"
                  + ELECTRO_DUMP + "run 1\n")
        r, _ = duct_run(tmp_path, ["electrostatics.every=100", f"electrostatics.refresh={refresh}"], probe,
                        f"refresh_{refresh}")
        got[refresh] = electro_forces(r)
    S_new = S[:3] + (q_new,)
    assert rel(got["charge"], printed_force(P, S_new)) < 1e-6
    assert rel(got["incremental"], printed_force(P, S_new)) < 1e-6
    assert rel(got["none"], printed_force(P, S)) < 1e-6


def test_cutoff_rms_reaches_the_fix(tmp_path):
    """electrostatics.cutoff_rms = E (method converged): after the calibrating evaluation the
    RMS error of the total forces of a powder (60 charged particles at random in the duct)
    against the converged method at tol 1e-9 is at most E, and far above what the cutoff of tol
    alone gives: the key sets the cutoff."""
    from harness import ELECTRO_DUMP, electro_forces
    from test_duct_literal import duct_run
    rng = np.random.default_rng(5)
    probe = ""
    for n in range(1, 61):
        x, y, z = rng.uniform(-1e-3 + 2 * R, 1e-3 - 2 * R), rng.uniform(-1e-3 + 2 * R, 1e-3 - 2 * R), rng.uniform(0, 2e-2)
        probe += (f"create_atoms 1 single {x!r} {y!r} {z!r}\n"
                  f"set atom {n} diameter {2 * R!r} density 1050 charge {Q * rng.uniform(0.2, 1.0)!r}\n")
    probe += "velocity all set 0 0 0\nunfix integr\n" + ELECTRO_DUMP + "run 2\n"
    conv = ["electrostatics.method=converged"]
    got = {}
    for tag, sets in (("ref", ["electrostatics.tol=1e-9"]), ("tol", ["electrostatics.tol=1e-3"]),
                      ("rms", ["electrostatics.tol=1e-3", "electrostatics.cutoff_rms=0.05"])):
        r, _ = duct_run(tmp_path, conv + sets, probe, f"crms_{tag}")
        got[tag] = electro_forces(r)
    ref = got["ref"]

    def rms(f):
        return np.sqrt(np.mean(np.sum((f - ref) ** 2, axis=1))) / np.mean(np.linalg.norm(ref, axis=1))
    e_tol, e_rms = rms(got["tol"]), rms(got["rms"])
    assert e_rms <= 0.05, e_rms
    assert e_rms > 10 * e_tol, (e_rms, e_tol)
