"""Independent reference for two grounded plates at y = 0 and y = L (numpy/scipy):
the Fourier-Bessel series of the Green's function for in-plane distances
s = r/L >= S_FB, the image series with many images below, trigamma for the
self term.  Used by the tests; slow and accurate, not fast."""
import math

import numpy as np
from scipy import special

K = 1.0 / (4 * math.pi * 8.8541878128e-12)
S_FB = 0.05


def pair_force(qi, qj, dxz, yi, yj, L):
    """Force on i (3-vector: in-plane along dxz = (x_i - x_j, z_i - z_j), y) from j."""
    dxz = np.asarray(dxz, float)
    r = float(np.hypot(*dxz))
    s, a, b = r / L, yi / L, yj / L
    if s >= S_FB:
        m = np.arange(1, 1 + int(60 / (math.pi * s)) + 50)
        x = m * math.pi * s
        k0, k1 = special.k0(x), special.k1(x)
        sa, sb, ca = np.sin(m * math.pi * a), np.sin(m * math.pi * b), np.cos(m * math.pi * a)
        dK_dr = (4 / L) * np.sum(sa * sb * (-k1) * m * math.pi / L)
        dK_dy = (4 / L) * np.sum(ca * sb * k0 * m * math.pi / L)
    else:
        n = np.arange(-200000, 200001)
        u = yi - yj + 2 * n * L          # direct images
        w = yi + yj + (2 * n + 1) * L - L  # opposite-sign images: y_i + y_j + 2nL (plates at 0, L)
        # K = sum [ (r^2 + u^2)^-1/2 - (r^2 + w^2)^-1/2 ]
        du = (r * r + u * u) ** -1.5
        dw = (r * r + w * w) ** -1.5
        dK_dr = np.sum(-r * du + r * dw)
        dK_dy = np.sum(-u * du + w * dw)
    c = -K * qi * qj
    e = dxz / r if r > 0 else np.zeros(2)
    return np.array([c * dK_dr * e[0], c * dK_dy, c * dK_dr * e[1]])


def self_force(q, y, L):
    """F_y = -q^2/(16 pi eps0 L^2) [psi1(y/L) - psi1(1 - y/L)]."""
    a = y / L
    return -K * q * q / (4 * L * L) * (special.polygamma(1, a) - special.polygamma(1, 1 - a))
