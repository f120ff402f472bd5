"""Drag laws of the coupler, vectorised over particles.

Every law returns K_A [kg/s], the drag coefficient of one particle in the
convention of model A (Zhou et al. 2010, set I): the drag force is

    f_d = K_A (u - v)

and the particle also feels the pressure-gradient force -V_p grad(p), which
the gas sees through its -eps grad(p) term (it is not part of the exchanged
source).  In model B (set II) the particle feels f = (K_A / eps) (u - v)
instead and no dynamic pressure-gradient force; the gas sees -grad(p) and
the source S^B = S^A / eps.  In steady uniform flow both give the same
pressure drop.

Arguments: eps (gas volume fraction at the particle), d (diameter, m),
rho_g (kg/m3), mu (Pa s), w (|u - v|, m/s).  All arrays of one length (or
scalars).

  gidaspow  K_A = V_p beta / (1 - eps), beta from Ergun (eps < 0.8) or
            Wen-Yu (eps >= 0.8), Re = eps rho |u-v| d / mu
            (duct paper Eqs. 7-10, restated in shared/papers/README.md)
  syamlal   K_A = V_p (3/4) eps rho_g C_D(Re/V_r) |u-v| / (V_r^2 d),
            C_D = (0.63 + 4.8 (Re/V_r)^-1/2)^2, Re = rho d |u-v| / mu,
            V_r after Garside & Al-Dibouni (MFIX theory guide; disperser
            paper Eqs. 8-9)
  bvk       K_A = 3 pi mu d eps^2 F(phi, Re), phi = 1 - eps,
            Re = eps rho |u-v| d / mu, F of Beetstra, van der Hoef & Kuipers
            (2007): F is the total fluid force normalised by 3 pi mu d U
            (U = eps |u-v|), and f_d = eps * (total force) in model A
  difelice  Stokes drag with Di Felice's voidage factor (turbulence paper
            Eqs. 2.6-2.7): total force 3 pi mu d (u - v) eps^(1 - zeta),
            zeta = 3.7 - 0.65 exp(-(1.5 - log10 Re)^2 / 2),
            Re = eps rho |u-v| d / mu; K_A = eps * 3 pi mu d eps^(1-zeta).
            (Di Felice 1994 uses log10; the paper prints ln.)
  bvk-poly  Beetstra, van der Hoef & Kuipers (2007) for polydisperse
            suspensions: K_A = 3 pi mu d eps^2 F(phi, Re_m) P(y),
            P(y) = eps y + phi y^2 + 0.064 eps y^3, y = d / <d>,
            Re_m = eps rho |u-v| <d> / mu, <d> the Sauter mean diameter of
            the mixture (option dmean, m; one value for the whole run, as
            fix drag/bvk).  With one size (y = 1) P = 1 and it is bvk.
"""
import numpy as np

LAWS = ("gidaspow", "syamlal", "bvk", "difelice", "bvk-poly")


def _vp(d):
    return np.pi / 6.0 * d ** 3


def gidaspow(eps, d, rho, mu, w):
    eps, d, w = np.broadcast_arrays(np.asarray(eps, float), np.asarray(d, float),
                                    np.asarray(w, float))
    re = eps * rho * w * d / mu
    # C_D |u-v| without dividing by Re (finite at w = 0)
    cdw = np.where(re < 1000.0,
                   24.0 * mu / (eps * rho * d) * (1.0 + 0.15 * re ** 0.687),
                   0.44 * w)
    # beta / (1 - eps)
    wen_yu = 0.75 * cdw * eps * rho / d * eps ** -2.65
    ergun = 150.0 * (1.0 - eps) * mu / (eps * d ** 2) + 1.75 * rho * w / d
    return _vp(d) * np.where(eps < 0.8, ergun, wen_yu)


def syamlal_vr(eps, re):
    a = eps ** 4.14
    b = np.where(eps <= 0.85, 0.8 * eps ** 1.28, eps ** 2.65)
    return 0.5 * (a - 0.06 * re + np.sqrt((0.06 * re) ** 2 + 0.12 * re * (2 * b - a) + a ** 2))


def syamlal(eps, d, rho, mu, w):
    eps, d, w = np.broadcast_arrays(np.asarray(eps, float), np.asarray(d, float),
                                    np.asarray(w, float))
    re = rho * d * w / mu
    vr = syamlal_vr(eps, re)
    cdw = (0.63 * np.sqrt(w) + 4.8 * np.sqrt(vr * mu / (rho * d))) ** 2
    return _vp(d) * 0.75 * eps * rho * cdw / (vr ** 2 * d)


def bvk_F(phi, re):
    re = np.maximum(re, 1e-30)
    return (10.0 * phi / (1 - phi) ** 2 + (1 - phi) ** 2 * (1 + 1.5 * np.sqrt(phi))
            + 0.413 * re / (24.0 * (1 - phi) ** 2)
            * (1.0 / (1 - phi) + 3 * phi * (1 - phi) + 8.4 * re ** -0.343)
            / (1 + 10.0 ** (3 * phi) * re ** (-(1 + 4 * phi) / 2)))


def bvk(eps, d, rho, mu, w):
    eps, d, w = np.broadcast_arrays(np.asarray(eps, float), np.asarray(d, float),
                                    np.asarray(w, float))
    re = eps * rho * w * d / mu
    return 3 * np.pi * mu * d * eps ** 2 * bvk_F(1 - eps, re)


def bvk_poly_factor(phi, y):
    """The polydisperse factor of Beetstra et al. (2007), y = d_i / <d>_32."""
    return (1 - phi) * y + phi * y ** 2 + 0.064 * (1 - phi) * y ** 3


def bvk_poly(eps, d, rho, mu, w, dmean):
    eps, d, w = np.broadcast_arrays(np.asarray(eps, float), np.asarray(d, float),
                                    np.asarray(w, float))
    re = eps * rho * w * dmean / mu
    phi = 1 - eps
    return 3 * np.pi * mu * d * eps ** 2 * bvk_F(phi, re) * bvk_poly_factor(phi, d / dmean)


def difelice_zeta(re):
    re = np.maximum(re, 1e-300)
    return 3.7 - 0.65 * np.exp(-0.5 * (1.5 - np.log10(re)) ** 2)


def difelice(eps, d, rho, mu, w):
    eps, d, w = np.broadcast_arrays(np.asarray(eps, float), np.asarray(d, float),
                                    np.asarray(w, float))
    re = eps * rho * w * d / mu
    return 3 * np.pi * mu * d * eps ** (2.0 - difelice_zeta(re))


def law(name, dmean=0.0):
    """The law's K_A(eps, d, rho, mu, w); bvk-poly needs the Sauter mean diameter dmean > 0."""
    if name == "bvk-poly":
        if not dmean > 0:
            raise ValueError(f"drag law 'bvk-poly' needs the Sauter mean diameter dmean > 0 (m), got {dmean}")
        return lambda eps, d, rho, mu, w: bvk_poly(eps, d, rho, mu, w, dmean)
    try:
        return {"gidaspow": gidaspow, "syamlal": syamlal, "bvk": bvk,
                "difelice": difelice}[name]
    except KeyError:
        raise ValueError(f"unknown drag law '{name}' (valid: {', '.join(LAWS)})") from None
