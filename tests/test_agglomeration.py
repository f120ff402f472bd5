"""tribopost.agglomeration (turbulence paper section 3) against hand-computed values and closed
forms on synthetic data with known answers."""
import math

import numpy as np
import pytest

from tribopost import agglomeration as ag


def test_saffman_turner_and_kernel_by_hand():
    # eps = 0.1 m^2/s^3, nu = 1.5e-5 m^2/s, r_p = 10 um: (8 pi 0.1 / (15 1.5e-5))^0.5 (2e-5)^3
    g0 = ag.saffman_turner_kernel(0.1, 1.5e-5, 1e-5)
    assert g0 == pytest.approx(math.sqrt(8 * math.pi * 0.1 / (15 * 1.5e-5)) * 8e-15, rel=1e-15)
    assert g0 == pytest.approx(105.6887e-15 * 8, rel=1e-5)   # sqrt(11170.1) = 105.689
    # 500 collisions of 1000 particles in 1e-6 m^3 over 2 s: 2 * (500 / 2e-6) / (1e9)^2 = 5e-10
    assert ag.collision_kernel(500, 1000, 1e-6, 2.0) == pytest.approx(5e-10, rel=1e-15)
    pref, sling = ag.kernel_decomposition(3.0, 2.0, 1.2)
    assert (pref, sling) == (2.4, pytest.approx(0.6))


def test_rdf_of_an_ideal_gas_is_one_and_of_a_lattice_peaks_at_its_spacing():
    rng = np.random.default_rng(10007)
    L = 1.0
    x = rng.random((4000, 3)) * L
    _, g, counts = ag.rdf(x, L, np.linspace(0.02, 0.2, 10))
    sigma = 1.0 / np.sqrt(counts)
    assert np.all(np.abs(g - 1.0) < 4 * sigma), (g, sigma)
    a = L / 10
    grid = (np.stack(np.meshgrid(*[np.arange(10)] * 3, indexing="ij"), -1).reshape(-1, 3) + 0.5) * a
    c, g, counts = ag.rdf(grid, L, np.array([0.9, 1.1, 1.3, 1.5]) * a)
    # 6 neighbours at a, 12 at sqrt(2) a: counts N 6 / 2, N 12 / 2
    assert counts[0] == 1000 * 6 // 2 and counts[2] == 1000 * 12 // 2 and counts[1] == 0


def test_radial_relative_velocity_of_a_maxwellian_gas():
    """Uncorrelated Maxwellian velocities (sigma per component): <|w_r|> = 2 sigma / sqrt(pi), and
    the spherical kernel 2 pi R^2 <|w_r|> equals the kinetic-theory kernel pi R^2 <|v_rel|> with
    <|v_rel|> = 4 sigma / sqrt(pi)."""
    rng = np.random.default_rng(10009)
    n, L, s = 6000, 1.0, 0.3
    x = rng.random((n, 3)) * L
    v = rng.normal(0.0, s, (n, 3))
    wr, inflow, m = ag.radial_relative_velocity(x, v, L, 0.02, 0.05)
    assert m > 5000
    assert wr == pytest.approx(2 * s / math.sqrt(math.pi), rel=4 / math.sqrt(m))
    assert inflow == pytest.approx(0.5 * wr, rel=6 / math.sqrt(m))
    R = 1e-3
    assert ag.spherical_kernel(R, 1.0, 2 * s / math.sqrt(math.pi)) == pytest.approx(
        math.pi * R ** 2 * 4 * s / math.sqrt(math.pi), rel=1e-14)


def test_grouped_collisions_and_the_sticking_fit():
    vc = np.array([1.0, 1.5, 2.0, 11.0, 12.0, 100.0])
    stuck = np.array([1, 1, 0, 0, 1, 0], bool)
    g = ag.grouped_collisions(vc, stuck, nbins=2)
    # edges 1, 10, 100: [1, 1.5, 2] then [11, 12, 100]
    assert list(g["N_c"]) == [3, 3] and list(g["N_s"]) == [2, 1]
    assert list(g["v_ci"]) == [1.5, 12.0] and g["theta"][0] == pytest.approx(2 / 3)
    # Eq. 3.7 by hand: gamma 0.05 J/m^2, rho 1000, v 0.1 m/s, r 10 um: 0.05 / (1000 0.01 1e-5) = 500
    assert ag.adhesion_number(0.05, 1000.0, 0.1, 1e-5) == pytest.approx(500.0, rel=1e-14)
    # the logistic (Eq. 3.9) is 1/2 at Ad_C and the fit recovers the paper's a and Ad_C
    assert ag.sticking_probability(58.7, 18.71, 58.7) == 0.5
    ad = np.geomspace(20, 200, 15)
    th = ag.sticking_probability(ad, 18.71, 58.7)
    a, adc, sa, sadc = ag.fit_sticking(ad, th, n=np.full(15, 1000.0))
    assert a == pytest.approx(18.71, rel=1e-4) and adc == pytest.approx(58.7, rel=1e-5)


def test_agglomerates_each_particle_once_and_the_gyration_radius_of_a_chain():
    labels = ag.agglomerates(7, [(0, 1), (1, 2), (4, 5), (2, 0)])
    assert len(set(labels)) == 4 and labels[0] == labels[1] == labels[2] and labels[4] == labels[5]
    assert sorted(np.bincount(labels)) == [1, 1, 2, 3]          # 7 particles, no one twice
    assert ag.size_fractions(labels) == {1: 2 / 7, 2: 2 / 7, 3: 3 / 7}
    # a straight chain of A touching spheres across the periodic boundary: Rg^2 = d^2 (A^2 - 1) / 12
    d, A, L = 0.1, 5, 1.0
    x = np.array([[(0.85 + k * d) % L, 0.5, 0.5] for k in range(A)])
    bonds = [(k, k + 1) for k in range(A - 1)]
    size, rg = ag.gyration_radii(x, ag.agglomerates(A, bonds), bonds, box=L)
    assert size[0] == A and rg[0] == pytest.approx(d * math.sqrt((A * A - 1) / 12), rel=1e-12)


def test_fractal_fit_recovers_a_known_law():
    rng = np.random.default_rng(10037)
    A = np.repeat(np.arange(2, 40), 5)
    rg = (A / 0.29) ** (1 / 1.39) * np.exp(rng.normal(0, 0.01, A.size))
    D, k, sD, sk = ag.fractal_fit(A, rg, 1.0)
    assert D == pytest.approx(1.39, abs=4 * sD) and k == pytest.approx(0.29, abs=4 * sk)
    assert sD < 0.02
    with pytest.raises(ValueError):
        ag.fractal_fit([2, 2], [1.0, 1.0], 1.0)


def test_crossing_collisions_counts_inward_crossings():
    """Two points approaching head-on along x in a periodic box of 1 (through the boundary):
    one crossing of R when they come within R, none while they stay inside, one more after they
    leave and come back; a third point far away adds none."""
    R = 0.1
    frames = []
    for gap in (0.3, 0.2, 0.09, 0.05, 0.2, 0.08):
        frames.append(np.array([[0.99, 0.5, 0.5], [(0.99 + gap) % 1.0, 0.5, 0.5], [0.5, 0.1, 0.1]]))
    c = ag.crossing_collisions(frames, 1.0, R)
    assert c.tolist() == [0, 1, 0, 0, 1]


def test_contact_events_velocity_and_sticking():
    """Pair (1, 2) touches at step 10 with v1 - v2 = (0.3, 0.4, 0) along n = x: v_c = 0.3; it stays
    30 steps (stuck for stick_steps 20); pair (3, 4) touches at step 20 and parts at step 30
    (rebound); pair (5, 6) touches in the last frame (undecided) and is a bond there."""
    def row(a, b, x1, x2, v1, v2):
        return np.array([*x1, *x2, *v1, *v2, a, b], float)
    A = row(1, 2, (0.99, 0.5, 0.5), (0.01, 0.5, 0.5), (0.3, 0.4, 0), (0, 0, 0))   # across the boundary
    B = row(4, 3, (0.2, 0.2, 0.2), (0.2, 0.22, 0.2), (0, 0, 0), (0, -0.5, 0))
    C = row(5, 6, (0.7, 0.7, 0.7), (0.7, 0.7, 0.72), (0, 0, 0.1), (0, 0, 0))
    frames = [(0, np.zeros((0, 14))), (10, np.stack([A])), (20, np.stack([A, B])), (30, np.stack([A])),
              (40, np.stack([A, C]))]
    ev = ag.contact_events(frames, 1.0, 20, 1e-6)
    assert ev["pairs"].tolist() == [[1, 2], [3, 4], [5, 6]]
    assert np.allclose(ev["vc"], [0.3, 0.5, 0.1])
    assert np.allclose(ev["time"], [10e-6, 20e-6, 40e-6])
    assert ev["stuck"].tolist() == [1, 0, -1]
    assert ev["bonds"].tolist() == [[1, 2], [5, 6]]


def test_read_local_dump(tmp_path):
    p = tmp_path / "c.txt"
    p.write_text("ITEM: TIMESTEP\n0\nITEM: NUMBER OF ENTRIES\n0\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\n"
                 "ITEM: ENTRIES a b\nITEM: TIMESTEP\n5\nITEM: NUMBER OF ENTRIES\n2\nITEM: BOX BOUNDS pp pp pp\n"
                 "0 1\n0 1\n0 1\nITEM: ENTRIES a b\n1 2\n3 4\nITEM: TIMESTEP\n10\nITEM: NUMBER OF ENTRIES\n3\n"
                 "ITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\nITEM: ENTRIES a b\n1 2\n")
    fr = ag.read_local_dump(p)
    assert [s for s, _ in fr] == [0, 5]          # the frame cut short is dropped
    assert fr[1][1].tolist() == [[1, 2], [3, 4]]
