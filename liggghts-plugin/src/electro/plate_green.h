// plate_green.h -- electrostatics of point charges between two grounded,
// parallel, conducting plates (header-only, C++17, no LIGGGHTS dependency).
//
// Geometry: plates at y = 0 and y = L (the caller shifts its coordinates so that
// the lower plate is y = 0). Charges q_i at (x_i, y_i, z_i), 0 < y_i < L.
// For a pair (i, j): r = distance parallel to the plates (in x-z),
//   Phi_i = sum_j q_j K_ij / (4 pi eps0)
// with the grounded-plates Green's function
//   K(r, y_i, y_j) = sum_n [ (r^2 + (y_i - y_j + 2nL)^2)^-1/2 - (r^2 + (y_i + y_j + 2nL)^2)^-1/2 ]
//                  = (4/L) sum_{m>=1} sin(m pi y_i/L) sin(m pi y_j/L) K0(m pi r/L).
// The self term (i == j) omits the bare charge (n = 0 of the first sum).
// Math, error model and measured numbers: docs/electro-plate-kernels.md.
//
// Internally everything is dimensionless: s = r/L, a = y_i/L, b = y_j/L,
// k = L K, and the gradient (dk/ds, dk/da, dk/db) (= L^2 dK/dr, L^2 dK/dy_i, L^2 dK/dy_j).
// Force on i due to j: F_i = -q_i q_j/(4 pi eps0 L^2) (dk/ds e_r, dk/da), e_r the
// in-plane unit vector from j to i. The in-plane parts of F_i and F_j are equal and
// opposite; the normal parts are not (the plates take up momentum).
//
// Clamping / safety (never NaN for any finite or non-finite input):
//  * y: a centre closer than y_min to a plate (PlateSetup::y_min, e.g. the particle
//    radius) is evaluated at distance y_min from that plate, i.e. a is clamped to
//    [a_min, 1 - a_min], a_min = max(y_min/L, 1e-9) (capped at 0.5). NaN y -> a_min.
//  * pair separation: if the 3-D distance between two different particles is below
//    d_min (PlateSetup::d_min, e.g. the sum of radii for overlap, floor 1e-9 L), the
//    in-plane distance is increased to sqrt(d_min^2 - (y_i - y_j)^2) (y values kept),
//    so the pair is evaluated at 3-D distance d_min. If the true in-plane distance is
//    exactly 0 the in-plane force direction is undefined and the in-plane force is 0.
//
// Special functions (trigamma, digamma, K0, K1) are written from their mathematical
// definitions: recurrence + asymptotic series for psi and psi1; power series for
// x <= 1 and piecewise polynomials in 1/x (Chebyshev interpolants of e^x sqrt(x) K_nu(x),
// converted to monomials; regenerate with `plate_reference.py coeffs`) for x > 1.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

namespace tribo {
namespace electro {

inline constexpr double kEps0 = 8.8541878128e-12;              // F/m
inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kCoulomb = 1.0 / (4.0 * kPi * kEps0);  // 1/(4 pi eps0)
inline constexpr double kEulerGamma = 0.57721566490153286061;

// ===================================================================== special functions
namespace detail {

// e^x sqrt(x) K_nu(x) on x in [1,2],[2,4],[4,8],[8,16],[16,inf) as polynomials in
// tau = (1/x - tmid) * tscale (|tau| <= 1). Max. relative error ~3e-16 (double Horner).
inline constexpr double kK0Large[5][14] = {
    {1.1658263717940325, -0.022704234086460336, 0.0014668157923236787, -0.0001405204629343948, 1.6601827940029777e-05, -2.2425461112600597e-06, 3.3295031334296835e-07, -5.3073931067405734e-08, 8.947591047521073e-09, -1.5781829902729867e-09, 2.8657673397673e-10, -5.404986907622143e-11, 1.2271515870164522e-11, -2.483901172090536e-12},
    {1.2037634037320843, -0.014177617202758265, 0.0006092626404397988, -4.10938732955575e-05, 3.552625512718081e-06, -3.612230650293704e-07, 4.126233933732085e-08, -5.1499912784497815e-09, 6.882219363727063e-10, -9.75207091334452e-11, 1.569822282562236e-11, -2.4630815944584967e-12, 0.0, 0.0},
    {1.226560671018869, -0.008171153812338223, 0.00021464872856232886, -9.333185837814635e-06, 5.409566966122612e-07, -3.801545879162796e-08, 3.0755794988934297e-09, -2.7731517344540254e-10, 2.7291393989539633e-11, -2.997929903065244e-12, 3.3960277184699175e-13, 0.0, 0.0, 0.0},
    {1.239334928758195, -0.004443265494316476, 6.638068959446268e-05, -1.7132862450555911e-06, 6.101020222662011e-08, -2.7101197092596914e-09, 1.4196452156236886e-10, -8.557020863136413e-12, 5.687506913067147e-13, 0.0, 0.0, 0.0, 0.0, 0.0},
    {1.2485017620221532, -0.004731548567236226, 7.838246602228156e-05, -2.338517187685445e-06, 9.984976510334164e-08, -5.494521219424352e-09, 3.6707200227481345e-10, -2.866118878027263e-11, 2.619081722982232e-12, -2.6213769036431614e-13, 0.0, 0.0, 0.0, 0.0},
};
inline constexpr double kK1Large[5][14] = {
    {1.551926734522259, 0.08705429454116478, -0.003045281815804374, 0.00024061860103289848, -2.5745568153274842e-05, 3.2692969746427235e-06, -4.650520105804254e-07, 7.181718479528353e-08, -1.181282810398132e-08, 2.0427449256999125e-09, -3.650788320957818e-10, 6.792080319791034e-11, -1.5192317125584213e-11, 3.0440507590203567e-12},
    {1.4135192225787474, 0.049136920343868656, -0.0011596017017418167, 6.512120124361929e-05, -5.133829364424577e-06, 4.933289175533541e-07, -5.42209803201157e-08, 6.579075246627402e-09, -8.604397166787359e-10, 1.1984179134691125e-10, -1.8987683124620738e-11, 2.9443396239854046e-12, 0.0, 0.0},
    {1.336954459907448, 0.026570118627101454, -0.0003860368277363201, 1.4048010302987084e-05, -7.454463062977153e-07, 4.966592881002513e-08, -3.876229145200188e-09, 3.405357444254077e-10, -3.285646212609203e-11, 3.5502071843611138e-12, -3.97098715568203e-13, 0.0, 0.0, 0.0},
    {1.2961790851234585, 0.013917291555193494, -0.00011533861228120059, 2.4973078520140725e-06, -8.157418459310248e-08, 3.4410246534747657e-09, -1.741264105893063e-10, 1.0234547913499628e-11, -6.676088765735495e-13, 0.0, 0.0, 0.0, 0.0, 0.0},
    {1.2678617411610231, 0.014411538136671237, -0.00013260557476260296, 3.322582882903795e-06, -1.302615302389157e-07, 6.8128068482174605e-09, -4.4002555999319453e-10, 3.353891105932695e-11, -3.0077279694375228e-12, 2.9681059146964053e-13, 0.0, 0.0, 0.0, 0.0},
};
// Power series, t = x^2/4 (x <= 1):
//   I0 = sum t^k/(k!)^2,  K0 = -(ln(x/2)+gamma) I0 + sum H_k t^k/(k!)^2,
//   K1 = 1/x + (x/2) [ (ln(x/2)+gamma) sum t^k/(k!(k+1)!) - sum (H_k + 1/(2(k+1))) t^k/(k!(k+1)!) ].
inline constexpr double kI0Ser[11] = {1.0, 1.0, 0.25, 0.027777777777777776, 0.001736111111111111, 6.944444444444444e-05, 1.9290123456790124e-06, 3.936759889140842e-08, 6.151187326782565e-10, 7.594058428126624e-12, 7.594058428126623e-14};
inline constexpr double kK0Ser[11] = {0.0, 1.0, 0.375, 0.05092592592592592, 0.003616898148148148, 0.0001585648148148148, 4.72608024691358e-06, 1.0207455998272325e-07, 1.6718048413148328e-09, 2.1483350211950277e-11, 2.224275605476294e-13};
inline constexpr double kI1Ser[11] = {1.0, 0.5, 0.08333333333333333, 0.006944444444444444, 0.00034722222222222224, 1.1574074074074073e-05, 2.755731922398589e-07, 4.920949861426052e-09, 6.834652585313961e-11, 7.594058428126623e-13, 6.903689480115112e-15};
inline constexpr double kK1Ser[11] = {0.5, 0.625, 0.1388888888888889, 0.013599537037037037, 0.0007581018518518518, 2.7391975308641977e-05, 6.948381204333586e-07, 1.3066879364179534e-08, 1.895531226934892e-10, 2.1863053133356607e-12, 2.0534491389789724e-14};

template <int Deg>
inline void horner2(const double* c0, const double* c1, double x, double& p0, double& p1) {
  double r0 = c0[Deg], r1 = c1[Deg];
  for (int i = Deg - 1; i >= 0; --i) {
    r0 = r0 * x + c0[i];
    r1 = r1 * x + c1[i];
  }
  p0 = r0;
  p1 = r1;
}

// e^x sqrt(x) K0(x), e^x sqrt(x) K1(x) for t = 1/x <= 1 (x >= 1).
inline void k01_scaled_large(double t, double& g0, double& g1) {
  if (t <= 0.0625) {
    horner2<9>(kK0Large[4], kK1Large[4], (t - 0.03125) * 32.0, g0, g1);
  } else if (t <= 0.125) {
    horner2<8>(kK0Large[3], kK1Large[3], (t - 0.09375) * 32.0, g0, g1);
  } else if (t <= 0.25) {
    horner2<10>(kK0Large[2], kK1Large[2], (t - 0.1875) * 16.0, g0, g1);
  } else if (t <= 0.5) {
    horner2<11>(kK0Large[1], kK1Large[1], (t - 0.375) * 8.0, g0, g1);
  } else {
    horner2<13>(kK0Large[0], kK1Large[0], (t - 0.75) * 4.0, g0, g1);
  }
}

// K0(x), K1(x) for 0 < x <= 1 (power series).
inline void k01_small(double x, double& k0, double& k1) {
  const double t = 0.25 * x * x;
  double i0, p0, i1, p1;
  horner2<10>(kI0Ser, kK0Ser, t, i0, p0);
  horner2<10>(kI1Ser, kK1Ser, t, i1, p1);
  const double lg = std::log(0.5 * x) + kEulerGamma;
  k0 = -lg * i0 + p0;
  k1 = 1.0 / x + 0.5 * x * (lg * i1 - p1);
}

}  // namespace detail

// Modified Bessel functions of the second kind K0, K1 (x > 0; relative error < 1e-15).
// K(0) = +inf, K(+inf) = 0, x < 0 or NaN -> +inf... never NaN for x >= 0.
inline void bessel_k01(double x, double& k0, double& k1) {
  if (!(x > 0.0)) {  // x <= 0 or NaN: the functions diverge at 0
    k0 = k1 = std::numeric_limits<double>::infinity();
    return;
  }
  if (x <= 1.0) {
    detail::k01_small(x, k0, k1);
    return;
  }
  double g0, g1;
  detail::k01_scaled_large(1.0 / x, g0, g1);
  const double f = std::exp(-x) / std::sqrt(x);
  k0 = g0 * f;
  k1 = g1 * f;
}
inline double bessel_k0(double x) { double a, b; bessel_k01(x, a, b); return a; }
inline double bessel_k1(double x) { double a, b; bessel_k01(x, a, b); return b; }

// Trigamma psi1(x) = sum_{k>=0} 1/(x+k)^2. Recurrence psi1(x) = psi1(x+1) + 1/x^2 up to
// x >= 10, then the asymptotic series 1/x + 1/(2x^2) + sum_k B_2k / x^(2k+1).
// x < 0 by reflection psi1(1-x) + psi1(x) = pi^2/sin^2(pi x). Poles (x = 0,-1,..) -> +inf.
inline double trigamma(double x) {
  if (std::isnan(x)) return std::numeric_limits<double>::infinity();
  if (x <= 0.0) {
    if (x == std::floor(x)) return std::numeric_limits<double>::infinity();
    const double sp = std::sin(kPi * (x - std::floor(x)));  // sin^2(pi x) without huge args
    return kPi * kPi / (sp * sp) - trigamma(1.0 - x);
  }
  double acc = 0.0;
  while (x < 10.0) {
    acc += 1.0 / (x * x);
    x += 1.0;
  }
  const double z = 1.0 / x, z2 = z * z;
  // B2=1/6, B4=-1/30, B6=1/42, B8=-1/30, B10=5/66, B12=-691/2730, B14=7/6
  const double ser =
      1.0 / 6.0 + z2 * (-1.0 / 30.0 + z2 * (1.0 / 42.0 + z2 * (-1.0 / 30.0 + z2 * (5.0 / 66.0 + z2 * (-691.0 / 2730.0 + z2 * (7.0 / 6.0))))));
  return acc + z + 0.5 * z2 + z2 * z * ser;
}

// Digamma psi(x): recurrence psi(x) = psi(x+1) - 1/x up to x >= 10, then
// ln x - 1/(2x) - sum_k B_2k/(2k x^2k). x < 0 by reflection psi(1-x) - psi(x) = pi cot(pi x).
inline double digamma(double x) {
  if (std::isnan(x)) return -std::numeric_limits<double>::infinity();
  if (x <= 0.0) {
    if (x == std::floor(x)) return -std::numeric_limits<double>::infinity();
    const double fr = x - std::floor(x);
    return digamma(1.0 - x) - kPi / std::tan(kPi * fr);
  }
  double acc = 0.0;
  while (x < 10.0) {
    acc -= 1.0 / x;
    x += 1.0;
  }
  const double z = 1.0 / x, z2 = z * z;
  const double ser =
      1.0 / 12.0 + z2 * (-1.0 / 120.0 + z2 * (1.0 / 252.0 + z2 * (-1.0 / 240.0 + z2 * (1.0 / 132.0 + z2 * (-691.0 / 32760.0 + z2 * (1.0 / 12.0))))));
  return acc + std::log(x) - 0.5 * z - z2 * ser;
}

// ===================================================================== results
// Dimensionless kernel and gradient: k = L K, dk_ds = L^2 dK/dr, dk_da = L^2 dK/dy_i
// (field point), dk_db = L^2 dK/dy_j (source point). For the self kernel dk_da is the
// derivative at the field point with the source held fixed (that is the force), dk_db
// the same by symmetry, dk_ds = 0.
struct KernelGrad {
  double k = 0.0, dk_ds = 0.0, dk_da = 0.0, dk_db = 0.0;
};

// Pair result in SI. Fi = force on i due to j, Fj = force on j due to i [N],
// components (x, y, z) with y normal to the plates; K = K_ij [1/m]
// (Phi_i contribution = q_j K / (4 pi eps0)).
struct PairForce {
  double Fi[3] = {0.0, 0.0, 0.0};
  double Fj[3] = {0.0, 0.0, 0.0};
  double K = 0.0;
};

// Self (image) result: Fy = normal force on the charge from its own images [N];
// K = K_ii (image part only) [1/m]; self energy U = q^2 K / (8 pi eps0).
struct SelfForce {
  double Fy = 0.0;
  double K = 0.0;
};

// Plate gap and clamping distances (see the header comment).
struct PlateSetup {
  double L = 1.0;      // plate gap [m]
  double y_min = 0.0;  // minimum centre-plate distance [m] (e.g. particle radius)
  double d_min = 0.0;  // minimum pair 3-D distance [m] (e.g. sum of radii)
  double invL = 1.0, a_min = 1e-9, s_min = 1e-9;  // derived
  PlateSetup() = default;
  PlateSetup(double L_, double y_min_ = 0.0, double d_min_ = 0.0) : L(L_), y_min(y_min_), d_min(d_min_) {
    if (!(L > 0.0) || !std::isfinite(L)) L = 1.0;
    invL = 1.0 / L;
    a_min = std::fmin(std::fmax(y_min * invL, 1e-9), 0.5);
    s_min = std::fmax(d_min * invL, 1e-9);
  }
  double clamp_a(double y) const { return std::fmin(std::fmax(y * invL, a_min), 1.0 - a_min); }
};

// ===================================================================== free space, one plane
// Free-space Coulomb force on i due to j; (dx,dy,dz) = x_i - x_j. Distances below d_min
// are evaluated at d_min along the same direction (zero force if the direction is undefined).
inline void coulomb_pair(double qi, double qj, double dx, double dy, double dz, double d_min, double F[3]) {
  const double d2 = dx * dx + dy * dy + dz * dz;
  F[0] = F[1] = F[2] = 0.0;
  if (!(d2 > 0.0) || !std::isfinite(d2)) return;
  const double d = std::sqrt(d2);
  const double de = std::fmax(d, d_min);
  const double c = kCoulomb * qi * qj / (de * de * d);  // times (dx,dy,dz)/d * 1/de^2
  F[0] = c * dx;
  F[1] = c * dy;
  F[2] = c * dz;
}
inline double coulomb_potential_kernel(double d, double d_min) { return 1.0 / std::fmax(d, std::fmax(d_min, 1e-300)); }

// Image force of a charge q at distance d from ONE grounded plane:
// |F| = q^2 / (4 pi eps0 (2d)^2), directed toward the plane. Returned as the component
// along the plane normal pointing into the domain (always <= 0 = attraction). d is
// clamped to >= d_min (> 0).
inline double single_plane_image_force(double q, double d, double d_min) {
  const double de = std::fmax(std::fmax(d, d_min), 1e-300);
  if (!std::isfinite(de)) return 0.0;
  return -kCoulomb * q * q / (4.0 * de * de);
}

// ===================================================================== self term (exact)
// Self kernel (image part) in closed form: k = gamma + (psi(a) + psi(1-a))/2,
// field derivative dk/da = (psi1(a) - psi1(1-a))/2.
inline KernelGrad self_kernel_exact(double a) {
  KernelGrad g;
  g.k = kEulerGamma + 0.5 * (digamma(a) + digamma(1.0 - a));
  g.dk_da = 0.5 * (trigamma(a) - trigamma(1.0 - a));
  g.dk_db = g.dk_da;
  return g;
}
// F_y = -q^2/(16 pi eps0 L^2) [psi1(y/L) - psi1(1 - y/L)], y from the plate at y = 0
// (a charge near y = 0 is pulled toward y = 0, i.e. F_y < 0). y clamped to [y_min, L-y_min].
inline double self_image_force_y(double q, double y, double L, double y_min) {
  const PlateSetup ps(L, y_min, 0.0);
  const double a = ps.clamp_a(y);
  return -0.25 * kCoulomb * q * q * ps.invL * ps.invL * (trigamma(a) - trigamma(1.0 - a));
}
inline SelfForce self_exact(const PlateSetup& ps, double q, double y) {
  const KernelGrad g = self_kernel_exact(ps.clamp_a(y));
  SelfForce out;
  out.Fy = -kCoulomb * q * q * ps.invL * ps.invL * g.dk_da;
  out.K = g.k * ps.invL;
  return out;
}

// ===================================================================== paper method
namespace detail {

// ln(A + sqrt(s^2 + A^2)) pieces for the residual integral; A > 0 required.
struct LogP {
  double P, w;  // P = A + sqrt(s^2+A^2), w = 1/sqrt(s^2+A^2)
};
inline LogP logp(double A, double s2) {
  const double rt = std::sqrt(s2 + A * A);
  return {A + rt, 1.0 / rt};
}

}  // namespace detail

// Paper (Eqs. 17-19) kernel, dimensionless. N_im >= 1 image pairs, residual
// xi = (I(N_im) + I(N_im+1))/2 with I(M) = int_M^inf [A-_n + A-_-n - A+_n - A+_-n] dn
// (closed form via asinh); far-field form sqrt(8/s) sin(pi a) sin(pi b) exp(-pi s) for
// s_ff < s <= s_c; zero beyond s_c. self = true omits the bare charge.
inline KernelGrad paper_kernel(double s, double a, double b, bool self, int N_im, double s_ff, double s_c) {
  KernelGrad g;
  if (!(s <= s_c)) return g;  // also catches NaN
  if (s > s_ff) {
    const double sa = std::sin(kPi * a), ca = std::cos(kPi * a);
    const double sb = std::sin(kPi * b), cb = std::cos(kPi * b);
    const double pre = std::sqrt(8.0 / s) * std::exp(-kPi * s);
    g.k = pre * sa * sb;
    g.dk_ds = -g.k * (0.5 / s + kPi);
    g.dk_da = pre * kPi * ca * sb;
    g.dk_db = pre * kPi * sa * cb;
    return g;
  }
  const int N = std::max(1, N_im);
  const double u = a - b, v = a + b, s2 = s * s;
  double k = 0.0, ks = 0.0, du = 0.0, dv = 0.0;  // du = sum z q^3 (A-), dv = sum z q^3 (A+)
  for (int n = -N; n <= N; ++n) {
    if (!(self && n == 0)) {
      const double z = u + 2.0 * n;
      const double q = 1.0 / std::sqrt(s2 + z * z), q3 = q * q * q;
      k += q;
      ks -= s * q3;
      du += z * q3;
    }
    {
      const double z = v + 2.0 * n;
      const double q = 1.0 / std::sqrt(s2 + z * z), q3 = q * q * q;
      k -= q;
      ks += s * q3;
      dv += z * q3;
    }
  }
  double ka = -du + dv, kb = du + dv;
  // residual xi = 0.5 (I(N) + I(N+1))
  for (int M = N; M <= N + 1; ++M) {
    const double twoM = 2.0 * M;
    const detail::LogP p1 = detail::logp(twoM + v, s2), p2 = detail::logp(twoM - v, s2);
    const detail::LogP p3 = detail::logp(twoM + u, s2), p4 = detail::logp(twoM - u, s2);
    // I = 0.5 ln(P1 P2 / (P3 P4)); weight 0.5 for the average -> 0.25
    k += 0.25 * std::log((p1.P * p2.P) / (p3.P * p4.P));
    ks += 0.25 * s * (p1.w / p1.P + p2.w / p2.P - p3.w / p3.P - p4.w / p4.P);
    ka += 0.25 * (p1.w - p2.w - p3.w + p4.w);
    kb += 0.25 * (p1.w - p2.w + p3.w - p4.w);
  }
  g.k = k;
  g.dk_ds = ks;
  g.dk_da = ka;
  g.dk_db = self ? ka : kb;
  return g;
}

struct PaperParams {
  int N_im = 2;             // image pairs (the paper: two or more)
  double z_ff_over_L = 1.5; // far-field switch z_ff / L (paper 1.5)
  double z_c_over_L = 3.0;  // cut-off z_c / L (paper 2..3)
};

// ===================================================================== converged method
namespace detail {

#ifndef TRIBO_PLATE_NEAR_N
#define TRIBO_PLATE_NEAR_N 1
#endif
inline constexpr int kNearN = TRIBO_PLATE_NEAR_N;  // direct image pairs n = -N..N (near field)
inline constexpr int kLegMax = 80;   // max. Legendre order of the tail expansion

// Z[l] = sum_{n>N} (2n)^-(l+1) for even l >= 2 (Hurwitz-zeta tail constants) and
// G[l] = 4 (l+1) Z[l] (bound coefficient of the gradient of Legendre term l).
struct NearTables {
  double Z[kLegMax + 3] = {};
  double G[kLegMax + 3] = {};
  double c1[kLegMax + 3] = {};  // (2l-1)/l
  double c2[kLegMax + 3] = {};  // (l-1)/l
  constexpr NearTables() {
    for (int l = 2; l <= kLegMax + 2; ++l) {
      c1[l] = (2.0 * l - 1.0) / l;
      c2[l] = (l - 1.0) / l;
      if (l % 2) continue;
      const int p = l + 1;
      const int Mem = 40;
      double sum = 0.0;
      for (int n = kNearN + 1; n < Mem; ++n) {
        double t = 1.0;
        for (int i = 0; i < p; ++i) t /= n;
        sum += t;
      }
      // Euler-Maclaurin for sum_{n>=Mem} n^-p
      double Mp = 1.0;
      for (int i = 0; i < p; ++i) Mp /= Mem;  // Mem^-p
      const double Mi = 1.0 / Mem;
      sum += Mp * Mem / (p - 1.0) + 0.5 * Mp + p * Mp * Mi / 12.0 -
             p * (p + 1.0) * (p + 2.0) * Mp * Mi * Mi * Mi / 720.0 +
             p * (p + 1.0) * (p + 2.0) * (p + 3.0) * (p + 4.0) * Mp * Mi * Mi * Mi * Mi * Mi / 30240.0;
      double two = 1.0;
      for (int i = 0; i < p; ++i) two *= 0.5;
      Z[l] = two * sum;
      G[l] = 4.0 * (l + 1.0) * Z[l];
    }
  }
};
inline constexpr NearTables kNear{};

inline constexpr int kInvTab = 64;
struct InvTables {
  double inv[kInvTab] = {};
  constexpr InvTables() {
    for (int m = 1; m < kInvTab; ++m) inv[m] = 1.0 / m;
  }
};
inline constexpr InvTables kInv{};

}  // namespace detail

// Near-field image series (valid for s <= ~2; used for s < s_switch):
//   k = sum_{n=-N..N} [f(u+2n) - f(v+2n)] + 2 sum_{l=2,4,..} [Q_l(u) - Q_l(v)] Z_l,
// f(z) = (s^2+z^2)^-1/2, u = a-b, v = a+b, Q_l(c) = rho^l P_l(c/rho), rho^2 = c^2+s^2
// (multipole expansion of the images with |n| > N; Z_l = sum_{n>N} (2n)^-(l+1)).
// Before summing, a + b > 1 is reflected (a,b -> 1-a,1-b) so that rho <= sqrt(1+s^2).
// Terms are added until a rigorous bound of the remaining tail gradient is below
// 0.5 tol |grad k| (for both particles). include_direct = false omits the bare charge.
inline KernelGrad near_image_kernel(double s, double a, double b, bool include_direct, double tol) {
  using detail::kNear;
  constexpr int N = detail::kNearN;
  double sign = 1.0;
  if (a + b > 1.0) {
    a = 1.0 - a;
    b = 1.0 - b;
    sign = -1.0;
  }
  const double u = a - b, v = a + b, s2 = s * s;
  double k = 0.0, ks = 0.0, du = 0.0, dv = 0.0;
  for (int n = -N; n <= N; ++n) {
    if (include_direct || n != 0) {
      const double z = u + 2.0 * n;
      const double q = 1.0 / std::sqrt(s2 + z * z), q3 = q * q * q;
      k += q;
      ks -= s * q3;
      du += z * q3;
    }
    const double z = v + 2.0 * n;
    const double q = 1.0 / std::sqrt(s2 + z * z), q3 = q * q * q;
    k -= q;
    ks += s * q3;
    dv += z * q3;
  }
  double ka = dv - du, kb = dv + du;
  // Legendre tail
  const double ru2 = u * u + s2, rv2 = v * v + s2;
  const double rm2 = std::fmax(ru2, rv2), rm = std::sqrt(rm2);
  const double qrat = 1.4 * rm2 / ((2.0 * N + 2.0) * (2.0 * N + 2.0));
  const double thr = 0.5 * tol;
  const double geo = qrat < 0.9 ? 1.0 / (1.0 - qrat) : 10.0;
  double Qu0 = 1.0, Qu1 = u, Su0 = 0.0, Su1 = 0.0;  // Q_{l-2}, Q_{l-1}, dQ/ds
  double Qv0 = 1.0, Qv1 = v, Sv0 = 0.0, Sv1 = 0.0;
  double rpow = rm;  // rm^(l-1) for the current even l
  for (int l = 2; l <= detail::kLegMax; l += 2) {
    // order l (even)
    const double c1 = kNear.c1[l], c2 = kNear.c2[l];
    const double Qu2 = c1 * u * Qu1 - c2 * ru2 * Qu0;
    const double Su2 = c1 * u * Su1 - c2 * (2.0 * s * Qu0 + ru2 * Su0);
    const double Qv2 = c1 * v * Qv1 - c2 * rv2 * Qv0;
    const double Sv2 = c1 * v * Sv1 - c2 * (2.0 * s * Qv0 + rv2 * Sv0);
    const double Z2 = 2.0 * kNear.Z[l];
    k += Z2 * (Qu2 - Qv2);
    ks += Z2 * (Su2 - Sv2);
    const double dl = Z2 * l;  // dQ_l/dc = l Q_{l-1}; du/da = 1, du/db = -1, dv/da = dv/db = 1
    ka += dl * (Qu1 - Qv1);
    kb -= dl * (Qu1 + Qv1);
    // remainder bound for orders >= l+2: G[l+2] rm^(l+1) / (1 - q)
    rpow *= rm2;  // rm^(l+1)
    const double R = kNear.G[l + 2] * rpow * geo;
    const double gi2 = ks * ks + ka * ka, gj2 = ks * ks + kb * kb;
    const double R2 = R * R, t2 = thr * thr;
    if (R2 <= t2 * gi2 && R2 <= t2 * gj2) break;
    // order l+1 (odd) to continue the recurrence
    const double c1o = kNear.c1[l + 1], c2o = kNear.c2[l + 1];
    const double Qu3 = c1o * u * Qu2 - c2o * ru2 * Qu1;
    const double Su3 = c1o * u * Su2 - c2o * (2.0 * s * Qu1 + ru2 * Su1);
    const double Qv3 = c1o * v * Qv2 - c2o * rv2 * Qv1;
    const double Sv3 = c1o * v * Sv2 - c2o * (2.0 * s * Qv1 + rv2 * Sv1);
    Qu0 = Qu2; Qu1 = Qu3; Su0 = Su2; Su1 = Su3;
    Qv0 = Qv2; Qv1 = Qv3; Sv0 = Sv2; Sv1 = Sv3;
  }
  KernelGrad g;
  g.k = k;
  g.dk_ds = ks;
  g.dk_da = sign * ka;
  g.dk_db = sign * kb;
  return g;
}

// Fourier-Bessel series (valid for s >= 0.3; used for s >= s_switch):
//   k = 4 sum_m sin(m pi a) sin(m pi b) K0(m pi s), dk/ds = -4 pi sum m sin sin K1,
//   dk/da = 4 pi sum m cos(m pi a) sin(m pi b) K0, dk/db likewise.
// Stops when a rigorous bound of the remaining terms (using e^x K1(x) decreasing,
// |sin(m pi b)| <= min(1, m pi b^)) is below 0.5 tol |grad k| for both particles.
inline KernelGrad fourier_bessel_kernel(double s, double a, double b, double tol) {
  KernelGrad g;
  const double ps = kPi * s;
  const double e1 = std::exp(-ps);
  if (!(e1 > 0.0)) return g;  // s huge: everything underflows to 0
  const double s1a = std::sin(kPi * a), c1a = std::cos(kPi * a);
  const double s1b = std::sin(kPi * b), c1b = std::cos(kPi * b);
  const double ah = std::fmin(a, 1.0 - a) * kPi, bh = std::fmin(b, 1.0 - b) * kPi;
  const double ips = 1.0 / ps, sips = std::sqrt(ips);
  const double thr2 = 0.25 * tol * tol;
  double sa = s1a, ca = c1a, sb = s1b, cb = c1b;
  double em = 1.0;
  double k = 0.0, ks = 0.0, ka = 0.0, kb = 0.0;
  for (int m = 1; m < 2000; ++m) {
    em *= e1;
    double K0, K1;
    const double im = (m < detail::kInvTab) ? detail::kInv.inv[m] : 1.0 / m;
    const double t = ips * im;  // 1/x
    if (t <= 1.0) {
      double g0, g1;
      detail::k01_scaled_large(t, g0, g1);
      const double f = em * sips * std::sqrt(im);
      K0 = g0 * f;
      K1 = g1 * f;
    } else {
      detail::k01_small(ps * m, K0, K1);
    }
    const double dm = static_cast<double>(m);
    k += sa * sb * K0;
    ks -= dm * sa * sb * K1;
    ka += dm * ca * sb * K0;
    kb += dm * sa * cb * K0;
    // remainder bound (common factor 4 pi dropped on both sides)
    const double rr = (dm + 2.0) / (dm + 1.0);
    const double q = e1 * rr * rr;  // ratio bound of successive remainder terms
    if (q < 0.95) {
      const double base = 1.4142135623730951 * K1 * (dm + 1.0) * e1 / (1.0 - q);
      const double Ri = base * std::fmin(1.0, (dm + 1.0) * bh);
      const double Rj = base * std::fmin(1.0, (dm + 1.0) * ah);
      const double gi2 = ks * ks + ka * ka, gj2 = ks * ks + kb * kb;
      if (Ri * Ri <= thr2 * gi2 && Rj * Rj <= thr2 * gj2) break;
    }
    // rotate to m+1
    const double sa2 = sa * c1a + ca * s1a, ca2 = ca * c1a - sa * s1a;
    const double sb2 = sb * c1b + cb * s1b, cb2 = cb * c1b - sb * s1b;
    sa = sa2; ca = ca2; sb = sb2; cb = cb2;
  }
  g.k = 4.0 * k;
  g.dk_ds = 4.0 * kPi * ks;
  g.dk_da = 4.0 * kPi * ka;
  g.dk_db = 4.0 * kPi * kb;
  return g;
}

inline constexpr double kDefaultSwitch = 0.75;  // s = r/L where near-field -> Fourier-Bessel

struct ConvergedParams {
  double tol = 1e-6;                 // relative force error target (1e-13 .. 1e-1)
  double s_switch = kDefaultSwitch;  // switch radius / L, clamped to [0.35, 1.5]
};

// Converged pair kernel (dimensionless), relative force error <= tol.
inline KernelGrad converged_kernel(double s, double a, double b, double tol, double s_switch = kDefaultSwitch) {
  tol = std::fmin(std::fmax(tol, 1e-13), 0.1);
  s_switch = std::fmin(std::fmax(s_switch, 0.35), 1.5);
  if (s < s_switch) return near_image_kernel(s, a, b, true, tol);
  return fourier_bessel_kernel(s, a, b, tol);
}

// Bound of |grad k| (dimensionless) for every a, b at in-plane distance s >= 0.3:
// 4 pi sqrt(S1^2 + S0^2), S_nu = sum_m m K_nu(m pi s). |F_ij| <= |q_i q_j|/(4 pi eps0 L^2) * bound.
inline double pair_gradient_bound(double s) {
  if (!(s > 0.0)) return std::numeric_limits<double>::infinity();
  double S0 = 0.0, S1 = 0.0;
  for (int m = 1; m < 10000; ++m) {
    double k0, k1;
    bessel_k01(kPi * s * m, k0, k1);
    S0 += m * k0;
    S1 += m * k1;
    if (m * k1 <= 1e-17 * S1) break;
  }
  return 4.0 * kPi * std::sqrt(S0 * S0 + S1 * S1);
}

// Neighbour cut-off: smallest r_c (>= 0.3 L) such that for all r >= r_c and all y_i, y_j
// the pair force satisfies |F_ij| <= tol * |q_i q_j| / (4 pi eps0 L^2)
// (tol relative to the Coulomb force at distance L).
inline double cutoff_radius(double tol, double L) {
  if (!(tol > 0.0)) return std::numeric_limits<double>::infinity();
  double lo = 0.3, hi = 0.3;
  if (pair_gradient_bound(lo) <= tol) return lo * L;
  while (pair_gradient_bound(hi) > tol && hi < 300.0) hi *= 1.5;
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (pair_gradient_bound(mid) > tol) lo = mid; else hi = mid;
  }
  return hi * L;
}
// Same with an absolute force threshold F_thr [N] for charges |q_i q_j| <= qq_max [C^2].
inline double cutoff_radius_force(double F_thr, double qq_max, double L) {
  const double F0 = kCoulomb * std::fabs(qq_max) / (L * L);
  return cutoff_radius(F0 > 0.0 ? F_thr / F0 : std::numeric_limits<double>::infinity(), L);
}

// ===================================================================== SI wrappers
namespace detail {

// Clamped dimensionless pair coordinates.
struct PairGeom {
  double s, a, b, ex, ez;
};
inline PairGeom pair_geom(const PlateSetup& ps, double dx, double dz, double yi, double yj) {
  PairGeom g;
  g.a = ps.clamp_a(yi);
  g.b = ps.clamp_a(yj);
  const double r = std::sqrt(dx * dx + dz * dz);
  g.ex = g.ez = 0.0;
  if (r > 0.0 && std::isfinite(r)) {
    g.ex = dx / r;
    g.ez = dz / r;
  }
  double s = r * ps.invL;
  if (std::isnan(s)) s = std::numeric_limits<double>::infinity();
  const double dy = g.a - g.b;
  if (s * s + dy * dy < ps.s_min * ps.s_min) s = std::sqrt(ps.s_min * ps.s_min - dy * dy);
  g.s = s;
  return g;
}
inline PairForce assemble(const PlateSetup& ps, double qi, double qj, const PairGeom& pg, const KernelGrad& kg) {
  PairForce out;
  const double c = -kCoulomb * qi * qj * ps.invL * ps.invL;
  const double fpar = c * kg.dk_ds;
  out.Fi[0] = fpar * pg.ex;
  out.Fi[1] = c * kg.dk_da;
  out.Fi[2] = fpar * pg.ez;
  out.Fj[0] = -out.Fi[0];
  out.Fj[1] = c * kg.dk_db;
  out.Fj[2] = -out.Fi[2];
  out.K = kg.k * ps.invL;
  return out;
}

}  // namespace detail

// Paper method, pair i != j. (dx, dz) = in-plane x_i - x_j, z_i - z_j; y from the plate y=0.
// The switches z_ff, z_c are applied to the in-plane distance r.
inline PairForce pair_paper(const PlateSetup& ps, const PaperParams& pp, double qi, double qj, double dx, double dz,
                            double yi, double yj) {
  const detail::PairGeom g = detail::pair_geom(ps, dx, dz, yi, yj);
  return detail::assemble(ps, qi, qj, g, paper_kernel(g.s, g.a, g.b, false, pp.N_im, pp.z_ff_over_L, pp.z_c_over_L));
}
// Paper method, self term (images of the charge itself).
inline SelfForce self_paper(const PlateSetup& ps, const PaperParams& pp, double q, double y) {
  const double a = ps.clamp_a(y);
  const KernelGrad kg = paper_kernel(0.0, a, a, true, pp.N_im, pp.z_ff_over_L, pp.z_c_over_L);
  SelfForce out;
  out.Fy = -kCoulomb * q * q * ps.invL * ps.invL * kg.dk_da;
  out.K = kg.k * ps.invL;
  return out;
}
// Converged method, pair i != j (no cut-off applied: use cutoff_radius for the neighbour list).
inline PairForce pair_converged(const PlateSetup& ps, const ConvergedParams& cp, double qi, double qj, double dx,
                                double dz, double yi, double yj) {
  const detail::PairGeom g = detail::pair_geom(ps, dx, dz, yi, yj);
  return detail::assemble(ps, qi, qj, g, converged_kernel(g.s, g.a, g.b, cp.tol, cp.s_switch));
}
// Converged method, self term = exact closed form (digamma/trigamma).
inline SelfForce self_converged(const PlateSetup& ps, double q, double y) { return self_exact(ps, q, y); }

}  // namespace electro
}  // namespace tribo
