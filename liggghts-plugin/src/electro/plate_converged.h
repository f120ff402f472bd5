// plate_converged.h -- the converged method for charges between two grounded plates: the
// image series with a Legendre-expanded tail (near field) and the Fourier-Bessel series (far
// field), each truncated by a relative force tolerance, the self term in closed form
// (digamma/trigamma), and the cutoff radius of a tolerance (header-only, C++17, no LIGGGHTS
// dependency). Error model and measured numbers: docs/electro-plate-kernels.md.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "plate_geometry.h"

namespace tribo {
namespace electro {

// ===================================================================== self term (exact)
// Self kernel (image part) in closed form: k = gamma + (psi(a) + psi(1-a))/2. Its total
// derivative is (psi1(a) - psi1(1-a))/2; the force needs the field-point derivative with
// the source held fixed, which by symmetry is half of it: dk/da = (psi1(a) - psi1(1-a))/4.
inline KernelGrad self_kernel_exact(double a) {
  KernelGrad g;
  g.k = kEulerGamma + 0.5 * (digamma(a) + digamma(1.0 - a));
  g.dk_da = 0.25 * (trigamma(a) - trigamma(1.0 - a));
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
// at the clamped height a = y/L
inline SelfForce self_exact_dimless(const PlateSetup& ps, double q, double a) {
  const KernelGrad g = self_kernel_exact(a);
  SelfForce out;
  out.Fy = -kCoulomb * q * q * ps.invL * ps.invL * g.dk_da;
  out.K = g.k * ps.invL;
  return out;
}
inline SelfForce self_exact(const PlateSetup& ps, double q, double y) { return self_exact_dimless(ps, q, ps.clamp_a(y)); }

// ===================================================================== converged method
namespace detail {

#ifndef TRIBO_PLATE_NEAR_N
#define TRIBO_PLATE_NEAR_N 2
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

namespace detail {
// Remainder bound of the Legendre tail after order l (even):
//   R(l) = G[l+2] rm^(l+1) / (1 - q),  q = 1.4 rm^2 / (2N+2)^2,
// rm = max(rho_u, rho_v) (|grad Q_l| <= (l+1) rho^(l-1), Z_{l+2} <= Z_l / (2N+2)^2).
// Near-field image series (valid for s <= ~2; used for s < s_switch):
//   k = sum_{n=-N..N} [f(u+2n) - f(v+2n)] + 2 sum_{l=2,4,..} [Q_l(u) - Q_l(v)] Z_l,
// f(z) = (s^2+z^2)^-1/2, u = a-b, v = a+b, Q_l(c) = rho^l P_l(c/rho), rho^2 = c^2+s^2
// (multipole expansion of the images with |n| > N; Z_l = sum_{n>N} (2n)^-(l+1)).
// Before summing, a + b > 1 is reflected (a,b -> 1-a,1-b) so that rho <= sqrt(1+s^2).
// Orders 2..L0 are always summed (L0 from the caller: a speculative, usually sufficient
// order; a loop whose length does not depend on the result is much cheaper), then
// R(L) (1 + thr) <= thr min(|grad_i k|, |grad_j k|), thr = tol/2, is verified; if it fails
// orders are added one by one until it holds. include_direct = false omits the bare charge.
#if defined(__GNUC__)
#define TRIBO_PLATE_INLINE inline __attribute__((always_inline))
#else
#define TRIBO_PLATE_INLINE inline
#endif
// State of the two-lane (u, v) Legendre recurrence and its accumulators.
struct LegState {
  v2d c, r2, two_s;       // (u, v), (rho_u^2, rho_v^2), 2s
  v2d Q0, Q1, S0, S1;     // Q_{l-2}, Q_{l-1} and their s-derivatives
  v2d accQ, accS, accD;   // sum 2 Z_l Q_l, sum 2 Z_l dQ_l/ds, sum 2 Z_l l Q_{l-1}
};
// one even order l and the odd order l+1 of the recurrence, from their coefficients
TRIBO_PLATE_INLINE void leg_pair(LegState& st, double c1e, double c2e, double c1o, double c2o, double Z2,
                                 double dl) {
  const v2d Q2 = v2(c1e, c1e) * st.c * st.Q1 - v2(c2e, c2e) * st.r2 * st.Q0;
  const v2d S2 = v2(c1e, c1e) * st.c * st.S1 - v2(c2e, c2e) * (st.two_s * st.Q0 + st.r2 * st.S0);
  st.accQ = st.accQ + v2(Z2, Z2) * Q2;
  st.accS = st.accS + v2(Z2, Z2) * S2;
  st.accD = st.accD + v2(dl, dl) * st.Q1;
  const v2d Q3 = v2(c1o, c1o) * st.c * Q2 - v2(c2o, c2o) * st.r2 * st.Q1;
  const v2d S3 = v2(c1o, c1o) * st.c * S2 - v2(c2o, c2o) * (st.two_s * st.Q1 + st.r2 * st.S1);
  st.Q0 = Q2;
  st.Q1 = Q3;
  st.S0 = S2;
  st.S1 = S3;
}
// order l with compile-time coefficients (fully inlined and unrolled)
template <int l>
TRIBO_PLATE_INLINE void leg_step(LegState& st) {
  constexpr double Z2 = 2.0 * kNear.Z[l];
  leg_pair(st, kNear.c1[l], kNear.c2[l], kNear.c1[l + 1], kNear.c2[l + 1], Z2, Z2 * l);
}
// orders l0, l0+2, ..., L
template <int l0, int L>
TRIBO_PLATE_INLINE void leg_seq(LegState& st) {
  if constexpr (l0 <= L) {
    leg_step<l0>(st);
    leg_seq<l0 + 2, L>(st);
  }
}
// runtime-coefficient order (rare extension path)
inline void leg_step_rt(LegState& st, int l) {
  const double Z2 = 2.0 * kNear.Z[l];
  leg_pair(st, kNear.c1[l], kNear.c2[l], kNear.c1[l + 1], kNear.c2[l + 1], Z2, Z2 * l);
}
// Rare path: add orders until the remainder bound passes (state copied to keep the
// hot path's state in registers).
#if defined(__GNUC__)
__attribute__((noinline))
#endif
inline LegState leg_extend(LegState st, int Ld, double rpow, double rm2, double geo, double ks, double ka, double kb,
                           double t2f) {
  for (int l = Ld; l + 2 <= kLegMax; l += 2) {
    leg_step_rt(st, l + 2);
    rpow *= rm2;
    const double R = kNear.G[l + 4] * rpow * geo, R2 = R * R;
    const double ksn = ks + lane0(st.accS) - lane1(st.accS);
    const double kan = ka + lane0(st.accD) - lane1(st.accD);
    const double kbn = kb - lane0(st.accD) - lane1(st.accD);
    const double k2 = ksn * ksn, gi2 = k2 + kan * kan, gj2 = k2 + kbn * kbn;
    if (R2 <= t2f * (gi2 < gj2 ? gi2 : gj2)) break;
  }
  return st;
}
inline constexpr int kLegUnrolled = 24;  // speculative orders up to this are unrolled
// orders 2..L0 (even), unrolled for L0 <= kLegUnrolled; returns the last order done
TRIBO_PLATE_INLINE int leg_prefix(LegState& st, int L0) {
  switch (L0) {
    case 2: leg_seq<2, 2>(st); return 2;
    case 4: leg_seq<2, 4>(st); return 4;
    case 6: leg_seq<2, 6>(st); return 6;
    case 8: leg_seq<2, 8>(st); return 8;
    case 10: leg_seq<2, 10>(st); return 10;
    case 12: leg_seq<2, 12>(st); return 12;
    case 14: leg_seq<2, 14>(st); return 14;
    case 16: leg_seq<2, 16>(st); return 16;
    case 18: leg_seq<2, 18>(st); return 18;
    case 20: leg_seq<2, 20>(st); return 20;
    case 22: leg_seq<2, 22>(st); return 22;
    case 24: leg_seq<2, 24>(st); return 24;
    default: break;
  }
  leg_seq<2, kLegUnrolled>(st);
  int l = kLegUnrolled;
  for (; l + 2 <= L0 && l + 2 <= kLegMax; l += 2) leg_step_rt(st, l + 2);
  return l;
}

inline KernelGrad near_image_core(double s, double a, double b, bool include_direct, double tol, int L0) {
  constexpr int N = kNearN;
  double sign = 1.0;
  if (a + b > 1.0) {
    a = 1.0 - a;
    b = 1.0 - b;
    sign = -1.0;
  }
  const double u = a - b, v = a + b, s2 = s * s;
  // direct images, lanes (A-: z = u + 2n, sign +; A+: z = v + 2n, sign -)
  const v2d vs2 = v2(s2, s2);
  v2d accK = v2(0.0, 0.0), acc3 = accK, accZ = accK;
  for (int n = -N; n <= N; ++n) {
    const v2d z = v2((n == 0 && !include_direct) ? 1e200 : u + 2.0 * n, v + 2.0 * n);  // 1e200^2 = inf -> q = 0
    const v2d q = vrsqrt(vs2 + z * z), q3 = q * q * q;
    accK = accK + q;
    acc3 = acc3 + q3;
    accZ = accZ + z * q3;
  }
  double k = lane0(accK) - lane1(accK);
  const double q3s = lane0(acc3) - lane1(acc3), du = lane0(accZ), dv = lane1(accZ);
  double ks = -s * q3s, ka = dv - du, kb = dv + du;
  // Legendre tail, lanes (u, v)
  const double ru2 = u * u + s2, rv2 = v * v + s2;
  const double rm2 = ru2 > rv2 ? ru2 : rv2;
  const double qrat = 1.4 * rm2 / ((2.0 * N + 2.0) * (2.0 * N + 2.0));
  const double geo = qrat < 0.9 ? 1.0 / (1.0 - qrat) : 10.0;
  const double thr = 0.5 * tol, t2 = thr * thr, t2f = t2 / ((1.0 + thr) * (1.0 + thr));
  LegState st;
  st.c = v2(u, v);
  st.r2 = v2(ru2, rv2);
  st.two_s = v2(2.0 * s, 2.0 * s);
  st.Q0 = v2(1.0, 1.0);
  st.Q1 = st.c;
  st.S0 = st.S1 = st.accQ = st.accS = st.accD = v2(0.0, 0.0);
  L0 = L0 < 2 ? 2 : (L0 > kLegMax ? kLegMax : (L0 & ~1));
  const int Ld = leg_prefix(st, L0);
  // verification (normally passes; the branch is then well predicted)
  const double rm = std::sqrt(rm2);
  double rpow = rm;
  for (int i = 0; i < Ld; i += 2) rpow *= rm2;  // rm^(Ld+1)
  {
    const double R = kNear.G[Ld + 2] * rpow * geo, R2 = R * R;
    const double ksn = ks + lane0(st.accS) - lane1(st.accS);
    const double kan = ka + lane0(st.accD) - lane1(st.accD);
    const double kbn = kb - lane0(st.accD) - lane1(st.accD);
    const double k2 = ksn * ksn, gi2 = k2 + kan * kan, gj2 = k2 + kbn * kbn;
    if (!(R2 <= t2f * (gi2 < gj2 ? gi2 : gj2)) && Ld + 2 <= kLegMax)
      st = leg_extend(st, Ld, rpow, rm2, geo, ks, ka, kb, t2f);
  }
  k += lane0(st.accQ) - lane1(st.accQ);
  ks += lane0(st.accS) - lane1(st.accS);
  ka += lane0(st.accD) - lane1(st.accD);
  kb -= lane0(st.accD) + lane1(st.accD);
  KernelGrad g;
  g.k = k;
  g.dk_ds = ks;
  g.dk_da = sign * ka;
  g.dk_db = sign * kb;
  return g;
}

}  // namespace detail

inline constexpr double kDefaultSwitch = 1.0;  // s = r/L where near field -> Fourier-Bessel (bench-tuned)
// the same with the modes cut by an RMS calibration (fix electro/plates modes rms: at s = 0.65 the
// cut at 4.1 L keeps 7 of the 10 modes of tol 1e-6; 5000 duct charges, tol 1e-6 cutoff rms 1e-6:
// instructions per evaluation 1.087e9 at 1.0, 1.041e9 at 0.75, 1.032e9 at 0.65)
inline constexpr double kModesSwitch = 0.65;

namespace detail {
constexpr double csqrt_newton(double x) {
  double r = x > 1.0 ? x : 1.0;
  for (int i = 0; i < 100; ++i) r = 0.5 * (r + x / r);
  return r;
}
struct InvSqrtTables {
  double v[kInvTab] = {};
  constexpr InvSqrtTables() {
    for (int m = 1; m < kInvTab; ++m) v[m] = 1.0 / csqrt_newton(static_cast<double>(m));
  }
};
inline constexpr InvSqrtTables kInvSqrt{};
}  // namespace detail

namespace detail {
// sum_{m>=m0} m^2 K1(m pi s) (terms until negligible).
inline double fb_m2k1_tail(double s, int m0) {
  double sum = 0.0;
  for (int m = m0; m < 100000; ++m) {
    double k0, k1;
    bessel_k01(kPi * s * m, k0, k1);
    const double t = static_cast<double>(m) * m * k1;
    sum += t;
    if (t <= 1e-18 * sum || t == 0.0) break;
  }
  return sum;
}
// A-priori truncation ratio of the Fourier-Bessel series after M terms:
//   sqrt2 sum_{m>M} m^2 K1(m pi s) / (K0(pi s) (1 - rho)),  rho = sqrt2 sum_{m>=2} m^2 K1 / K0(pi s).
// Using |sin(m x)| <= m |sin x|, the gradient of terms m >= 2 is bounded by rho times the
// lower bound 4 pi |sin(pi b)| K0(pi s) of the first term's gradient (for particle i; same
// for j with a), so |grad k| >= (1 - rho) 4 pi |sin(pi b)| K0(pi s) and the truncation error
// after M terms is <= ratio * |grad k|, for every a and b. rho < 1 needs s >= 0.6.
inline double fb_apriori_ratio(double s, int M) {
  const double k0 = bessel_k0(kPi * s);
  const double rho = 1.4142135623730951 * fb_m2k1_tail(s, 2) / k0;
  if (!(rho < 0.98)) return std::numeric_limits<double>::infinity();
  return 1.4142135623730951 * fb_m2k1_tail(s, M + 1) / (k0 * (1.0 - rho));
}
inline constexpr double kFixedMinS = 0.65;  // a-priori term counts used for s >= this
inline constexpr int kFixedMaxM = 48;
}  // namespace detail

namespace detail {
// Tabulated radial factors of one Fourier-Bessel mode m: K0(m pi s) and K1(m pi s) on
// [s0, s0 + n h) as cubic Hermite interpolants in s (values and exact derivatives at the
// nodes, dK0(m pi s)/ds = -m pi K1, dK1(m pi s)/ds = -m pi (K0 + K1/(m pi s))), each
// interval's two cubics as 8 monomial coefficients in u = (s - s_k)/h (one cache line), the
// K0 and K1 coefficient of each power side by side (both evaluated in one two-lane Horner).
// Relative error of each factor <= delta on its whole range, checked at construction
// against bessel_k01 at three points per interval (the spacing from the Hermite bound
// h^4 max|f|/384 with |f| <= (m pi)^4 (1 + 2/(m pi s0))^4 f).
struct FBModeTable {
  double s0 = 0.0, inv_h = 0.0, s_end = 0.0;
  int n = 0;
  std::vector<double> c;  // 8 per interval
  bool build(int m, double s_lo, double s_hi, double delta) {
    const double w = m * kPi;
    const double grow = 1.0 + 2.0 / (w * s_lo);
    double h = 0.8 * std::pow(384.0 * delta, 0.25) / (w * grow);
    for (int attempt = 0; attempt < 4; ++attempt, h *= 0.5) {
      n = static_cast<int>(std::ceil((s_hi - s_lo) / h));
      if (n < 1) n = 1;
      if (n > 200000) return false;
      s0 = s_lo;
      inv_h = 1.0 / h;
      s_end = s_lo + n * h;
      c.assign(8 * static_cast<size_t>(n), 0.0);
      double k0a, k1a;
      bessel_k01(w * s0, k0a, k1a);
      for (int i = 0; i < n; ++i) {
        const double sa = s0 + i * h, sb = s0 + (i + 1) * h;
        double k0b, k1b;
        bessel_k01(w * sb, k0b, k1b);
        // f and h f' at both ends, for K0 and K1
        const double f[2][4] = {{k0a, -w * k1a * h, k0b, -w * k1b * h},
                                {k1a, -w * (k0a + k1a / (w * sa)) * h, k1b, -w * (k0b + k1b / (w * sb)) * h}};
        for (int q = 0; q < 2; ++q) {
          const double y0 = f[q][0], d0 = f[q][1], y1 = f[q][2], d1 = f[q][3];
          double* cc = &c[8 * static_cast<size_t>(i) + q];
          cc[0] = y0;
          cc[2] = d0;
          cc[4] = 3.0 * (y1 - y0) - 2.0 * d0 - d1;
          cc[6] = 2.0 * (y0 - y1) + d0 + d1;
        }
        k0a = k0b;
        k1a = k1b;
      }
      if (max_rel_error(m) <= delta) return true;
    }
    return false;
  }
  double max_rel_error(int m) const {
    double e = 0.0;
    for (int i = 0; i < n; ++i)
      for (double u : {0.25, 0.5, 0.75}) {
        const double s = s0 + (i + u) / inv_h;
        double k0, k1, t0, t1;
        bessel_k01(m * kPi * s, k0, k1);
        eval(s, t0, t1);
        e = std::fmax(e, std::fmax(std::fabs(t0 - k0) / k0, std::fabs(t1 - k1) / k1));
      }
    return e;
  }
  // (K0, K1) at s in [s0, s_end)
  v2d eval2(double s) const {
    const double x = (s - s0) * inv_h;
    int i = static_cast<int>(x);
    i = i < n ? i : n - 1;
    const double u = x - i;
    const double* cc = &c[8 * static_cast<size_t>(i)];
    const v2d uu = v2(u, u);
    return v2(cc[0], cc[1]) + uu * (v2(cc[2], cc[3]) + uu * (v2(cc[4], cc[5]) + uu * v2(cc[6], cc[7])));
  }
  void eval(double s, double& k0, double& k1) const {
    const v2d r = eval2(s);
    k0 = lane0(r);
    k1 = lane1(r);
  }
};
inline constexpr double kTabMaxS = 8.0;  // tables cover s < this (beyond: the polynomials)
}  // namespace detail

// Converged-method settings. tol = target relative force error (clamped to [1e-13, 0.1]);
// s_switch = r/L below which the image series is used (clamped to [0.65, 1.5]).
// The constructor precomputes (i) the lowest polynomial degree of the K0/K1 approximations
// whose truncation error is below 0.02 tol, (ii) the a-priori number of Fourier-Bessel
// terms as a step function of s: M terms suffice for s >= s_thr[M] (ratio <= 0.5 tol).
struct ConvergedParams {
  static constexpr int kNearBinsPerUnit = 8, kNearBins = 13;  // bins cover s < 1.625
#ifndef TRIBO_PLATE_NEAR_GREF
#define TRIBO_PLATE_NEAR_GREF 0.2
#endif
  static constexpr double kNearGref = TRIBO_PLATE_NEAR_GREF;
  double tol = 1e-6;
  double s_switch = kDefaultSwitch;
  int deg = 13;
  int near_L0[kNearBins] = {};                     // speculative Legendre order per s bin
  int m_cap = 1;                                   // s_thr defined for M = 1..m_cap
  double s_thr[detail::kFixedMaxM + 1] = {};       // decreasing; s_thr[m_cap] <= kFixedMinS
  static constexpr int kLutPerUnit = 64, kLutSize = 64 * 12;  // covers s in [0.65, 12.65)
  unsigned char m_lut[kLutSize] = {};
  // modes rms (set_mode_cut): m_lut_tol the counts of tol alone, mode_cut the dimensionless
  // cut c on the modes' effective distance (mode_seff; +inf: none, m_lut = m_lut_tol)
  unsigned char m_lut_tol[kLutSize] = {};
  double mode_cut = std::numeric_limits<double>::infinity();
  // tabulated radial factors (tab_modes > 0): mode m on [s_switch, tab[m-1].s_end)
  int tab_modes = 0;
  double tab_delta = 0.0;  // relative error bound of each tabulated factor
  std::vector<detail::FBModeTable> tab;
  explicit ConvergedParams(double tol_ = 1e-6, double s_switch_ = kDefaultSwitch, bool tabulate = true) {
    tol = std::fmin(std::fmax(tol_, 1e-13), 0.1);
    if (std::isnan(tol_)) tol = 1e-6;
    s_switch = std::fmin(std::fmax(s_switch_, 0.65), 1.5);
    if (std::isnan(s_switch_)) s_switch = kDefaultSwitch;
    // (i) polynomial degree; intervals reachable: x >= pi * 0.65 > 2 -> idx 0..3
    deg = 1;
    for (int idx = 0; idx <= 3; ++idx) {
      int d = 13;
      while (d > 1) {
        double e = 0.0;  // error of dropping coefficients >= d (|tau| <= 1, g >= 1.1)
        for (int kk = d; kk <= 13; ++kk)
          e += std::fmax(std::fabs(detail::kK01.c[idx][kk][0]), std::fabs(detail::kK01.c[idx][kk][1]));
        if (e / 1.1 > 0.02 * tol) break;
        --d;
      }
      deg = std::max(deg, d);
    }
    // (iii) near field: speculative order per bin of width 1/kNearBinsPerUnit in s,
    // sized for a reference gradient kNearGref (verified and extended at run time)
    for (int ib = 0; ib < kNearBins; ++ib) {
      const double s_hi = (ib + 1.0) / kNearBinsPerUnit;
      const double rm2 = 1.0 + s_hi * s_hi;
      const double qrat = 1.4 * rm2 / ((2.0 * detail::kNearN + 2.0) * (2.0 * detail::kNearN + 2.0));
      const double geo = qrat < 0.9 ? 1.0 / (1.0 - qrat) : 10.0;
      double rpow = std::sqrt(rm2) * rm2;
      int L = 2;
      while (L < detail::kLegMax && detail::kNear.G[L + 2] * rpow * geo > 0.5 * tol * kNearGref) {
        L += 2;
        rpow *= rm2;
      }
      near_L0[ib] = L;
    }
    // (ii) term-count thresholds
    const double target = 0.5 * tol;
    m_cap = detail::kFixedMaxM;
    for (int M = 1; M <= detail::kFixedMaxM; ++M) {
      if (detail::fb_apriori_ratio(detail::kFixedMinS, M) <= target) {
        s_thr[M] = detail::kFixedMinS;
        m_cap = M;
        break;
      }
      double lo = detail::kFixedMinS, hi = 1.0;
      while (detail::fb_apriori_ratio(hi, M) > target) hi *= 1.5;
      for (int it = 0; it < 40; ++it) {
        const double mid = 0.5 * (lo + hi);
        if (detail::fb_apriori_ratio(mid, M) > target) lo = mid; else hi = mid;
      }
      s_thr[M] = hi;
    }
    for (int i = 0; i < kLutSize; ++i) {
      const double s_lo = detail::kFixedMinS + static_cast<double>(i) / kLutPerUnit;
      int M = 1;
      while (M < m_cap && s_lo < s_thr[M]) ++M;
      m_lut[i] = m_lut_tol[i] = static_cast<unsigned char>(M);
    }
    if (tabulate) build_tables();
  }
  // (iv) the tables: relative error delta of each factor, so that the error of grad k is
  // <= delta C(s_switch) |grad k| <= 0.02 tol (C(s) = sum m^2 (K0+K1)(m pi s) / ((1 - rho)
  // K0(pi s)), the bound of fb_apriori_ratio with |sin(m x)| <= m |sin x|, decreasing in s);
  // mode m is tabulated where fb_terms(s) >= m, up to kTabMaxS. Off below delta = 1e-13.
  void build_tables() {
    tab.clear();
    tab_modes = 0;
    const double s_lo = s_switch;
    const double k0 = bessel_k0(kPi * s_lo);
    const double rho = 1.4142135623730951 * detail::fb_m2k1_tail(s_lo, 2) / k0;
    if (!(rho < 0.98)) return;
    double sum = 0.0;
    for (int m = 1; m < 200; ++m) {
      double a, b;
      bessel_k01(m * kPi * s_lo, a, b);
      const double t = static_cast<double>(m) * m * (a + b);
      sum += t;
      if (t <= 1e-18 * sum) break;
    }
    const double C = sum / ((1.0 - rho) * k0);
    const double delta = 0.02 * tol / C;
    if (!(delta >= 1e-13)) return;
    const int M = fb_terms(s_lo);
    std::vector<detail::FBModeTable> t(M);
    for (int m = 1; m <= M; ++m) {
      // fb_terms(s) >= m only below s_thr[m-1] (+ one LUT bin of quantisation)
      double s_hi = m == 1 ? detail::kTabMaxS : s_thr[m - 1] + 2.0 / kLutPerUnit;
      s_hi = std::fmin(std::fmax(s_hi, s_lo + 1e-3), detail::kTabMaxS);
      if (!t[m - 1].build(m, s_lo, s_hi, delta)) return;
    }
    tab = std::move(t);
    tab_modes = M;
    tab_delta = delta;
  }
  // lower edge of term-count bin i (fb_terms)
  static double lut_lo(int i) { return detail::kFixedMinS + static_cast<double>(i) / kLutPerUnit; }
  // Effective distance of Fourier-Bessel mode m >= 2 of a pair at s (modes rms): m s_lo -
  // ln(m)/pi with s_lo the lower edge of s's term-count bin, the distance at which the first
  // mode's bound (~ e^(-pi s)/sqrt(s)) equals this mode's (~ m e^(-m pi s)/sqrt(m s)); mode m
  // is summed iff mode_seff(m, s) < mode_cut. +inf outside the bins (no cut there).
  static double mode_seff(int m, double s) {
    const double x = (s - detail::kFixedMinS) * kLutPerUnit;
    if (!(x >= 0.0 && x < kLutSize)) return std::numeric_limits<double>::infinity();
    return m * lut_lo(static_cast<int>(x)) - std::log(static_cast<double>(m)) / kPi;
  }
  // modes rms: sum mode m >= 2 of a pair only where mode_seff(m, s) < c (c = +inf: tol alone)
  void set_mode_cut(double c) {
    mode_cut = c;
    for (int i = 0; i < kLutSize; ++i) {
      int M = 1;
      while (M < m_lut_tol[i] && mode_seff(M + 1, lut_lo(i)) < c) ++M;
      m_lut[i] = static_cast<unsigned char>(M);
    }
  }
  int near_order(double s) const {
    int ib = static_cast<int>(s * kNearBinsPerUnit);
    ib = ib < 0 ? 0 : (ib >= kNearBins ? kNearBins - 1 : ib);
    return near_L0[ib];
  }
  // number of Fourier-Bessel terms for s >= kFixedMinS: O(1) table lookup on a grid of
  // width 1/kLutPerUnit (each bin stores the count needed at its lower edge, which is
  // sufficient in the whole bin because the count decreases with s), scan beyond the grid
  int fb_terms(double s) const {
    const double x = (s - detail::kFixedMinS) * kLutPerUnit;
    if (x >= 0.0 && x < kLutSize) return m_lut[static_cast<int>(x)];
    int M = 1;
    while (M < m_cap && s < s_thr[M]) ++M;
    return M;
  }
};



namespace detail {
// The sum over the Fourier-Bessel modes shared by its three evaluations (tabulated radial
// factors, polynomials, the series below s = 0.65): mode m's term from K0, K1 of m pi s, and
// sin/cos(m pi a), sin/cos(m pi b) advanced to the next mode by rotation.
struct FBSum {
  v2d S1, C1;                          // (sin pi a, sin pi b), (cos pi a, cos pi b)
  v2d S, C;                            // the same of m pi a, m pi b
  v2d kk = v2(0.0, 0.0), kab = kk;     // (k, dk/ds), (dk/da, dk/db) without their factors
  FBSum(const PlateSite& si, const PlateSite& sj)
      : S1(v2(si.sa, sj.sa)), C1(v2(si.ca, sj.ca)), S(S1), C(C1) {}
  // K01 = (K0, K1) of m pi s: k += sa sb K0, ks -= m sa sb K1, ka += m K0 ca sb, kb += m K0 sa cb
  TRIBO_PLATE_INLINE void add(double dm, v2d K01) {
    const double sab = lane0(S) * lane1(S), mK0 = dm * lane0(K01);
    kk = kk + v2(sab, -(dm * sab)) * K01;
    kab = kab + v2(mK0, mK0) * v2(lane0(C), lane0(S)) * v2(lane1(S), lane1(C));
  }
  TRIBO_PLATE_INLINE void add(double dm, double K0, double K1) { add(dm, v2(K0, K1)); }
  // m -> m + 1: sin((m+1)x) = sin(mx) cos x + cos(mx) sin x, cos((m+1)x) = cos(mx) cos x - sin(mx) sin x
  TRIBO_PLATE_INLINE void next() {
    const v2d S2 = S * C1 + C * S1, C2 = C * C1 - S * S1;
    S = S2;
    C = C2;
  }
  double ks() const { return lane1(kk); }
  double ka() const { return lane0(kab); }
  double kb() const { return lane1(kab); }
  KernelGrad grad() const {
    KernelGrad g;
    g.k = 4.0 * lane0(kk);
    g.dk_ds = 4.0 * kPi * lane1(kk);
    g.dk_da = 4.0 * kPi * lane0(kab);
    g.dk_db = 4.0 * kPi * lane1(kab);
    return g;
  }
};
}  // namespace detail

// Fourier-Bessel series (valid for s >= 0.3; used for s >= s_switch):
//   k = 4 sum_m sin(m pi a) sin(m pi b) K0(m pi s), dk/ds = -4 pi sum m sin sin K1,
//   dk/da = 4 pi sum m cos(m pi a) sin(m pi b) K0, dk/db likewise.
// Truncation: for s >= 0.65 the a-priori term count of ConvergedParams (bound valid for
// all a, b); below, terms are added until a rigorous bound of the remainder (e^x K1(x)
// decreasing, K0 <= K1, |sin(m pi b)| <= min(1, m pi b^)) is below 0.5 tol |grad k|.
inline KernelGrad fourier_bessel_kernel(double s, const PlateSite& si, const PlateSite& sj, const ConvergedParams& cp) {
  detail::FBSum fb(si, sj);
  if (cp.tab_modes > 0 && s >= cp.tab[0].s0 && s < detail::kTabMaxS) {
    const int M = cp.fb_terms(s);
    if (M <= cp.tab_modes && s < cp.tab[M - 1].s_end) {
      for (int m = 1; m <= M; ++m) {
        fb.add(static_cast<double>(m), cp.tab[m - 1].eval2(s));
        if (m < M) fb.next();
      }
      return fb.grad();
    }
  }
  const double ps = kPi * s;
  const double e1 = std::exp(-ps);
  if (!(e1 > 0.0)) return KernelGrad();  // s huge (or +inf): everything underflows to 0
  const double sips = 1.0 / std::sqrt(ps), ips = sips * sips;
  double em = 1.0;
  if (s >= detail::kFixedMinS) {
    const int M = cp.fb_terms(s);
    const int D = cp.deg;
    for (int m = 1; m <= M; ++m) {
      em *= e1;
      const bool tab = m < detail::kInvTab;
      const double im = tab ? detail::kInv.inv[m] : 1.0 / m;
      const detail::v2d gk = detail::k01_scaled_deg(ips * im, D);
      const double f = em * sips * (tab ? detail::kInvSqrt.v[m] : std::sqrt(im));
      fb.add(static_cast<double>(m), gk * detail::v2(f, f));
      if (m < M) fb.next();
    }
  } else {
    const double q = e1 * 2.25;  // >= ratio bound ((m+2)/(m+1))^2 e1 of the remainder terms
    const double geo = q < 0.9 ? 1.4142135623730951 * e1 / (1.0 - q) : 1e300;
    const double ah = si.a < 0.5 ? si.a : 1.0 - si.a, bh = sj.a < 0.5 ? sj.a : 1.0 - sj.a;
    const double thr2 = 0.25 * cp.tol * cp.tol;
    for (int m = 1; m < 4000; ++m) {
      em *= e1;
      double K0, K1;
      const double x = ps * m;
      if (x > 1.0) {
        double g0, g1;
        detail::k01_scaled_large(1.0 / x, g0, g1);
        const double f = em / std::sqrt(x);
        K0 = g0 * f;
        K1 = g1 * f;
      } else {
        detail::k01_small(x, K0, K1);
      }
      const double dm = static_cast<double>(m);
      fb.add(dm, K0, K1);
      const double base = geo * K1 * (dm + 1.0);
      const double wb = (dm + 1.0) * kPi * bh, wa = (dm + 1.0) * kPi * ah;
      const double Ri = base * (wb < 1.0 ? wb : 1.0), Rj = base * (wa < 1.0 ? wa : 1.0);
      const double ks2 = fb.ks() * fb.ks();
      if (Ri * Ri <= thr2 * (ks2 + fb.ka() * fb.ka()) && Rj * Rj <= thr2 * (ks2 + fb.kb() * fb.kb())) break;
      fb.next();
    }
  }
  return fb.grad();
}
// Mode m alone of the Fourier-Bessel series (exact K0, K1; modes rms calibration):
//   k = 4 sin(m pi a) sin(m pi b) K0(m pi s), its gradient as in fourier_bessel_kernel.
inline KernelGrad fourier_bessel_mode(double s, const PlateSite& si, const PlateSite& sj, int m) {
  double K0, K1;
  bessel_k01(m * kPi * s, K0, K1);
  const double sa = std::sin(m * kPi * si.a), ca = std::cos(m * kPi * si.a);
  const double sb = std::sin(m * kPi * sj.a), cb = std::cos(m * kPi * sj.a);
  KernelGrad g;
  g.k = 4.0 * sa * sb * K0;
  g.dk_ds = -4.0 * kPi * m * sa * sb * K1;
  g.dk_da = 4.0 * kPi * m * ca * sb * K0;
  g.dk_db = 4.0 * kPi * m * sa * cb * K0;
  return g;
}
namespace detail {
// Cached ConvergedParams for the convenience overloads taking a bare tol.
inline const ConvergedParams& cached_params(double tol, double s_switch) {
  thread_local ConvergedParams cp(tol, s_switch);
  thread_local double last_tol = tol, last_sw = s_switch;
  if (!(tol == last_tol && s_switch == last_sw)) {
    cp = ConvergedParams(tol, s_switch);
    last_tol = tol;
    last_sw = s_switch;
  }
  return cp;
}
}  // namespace detail
// Near-field image series with the speculative order of cp (see detail::near_image_core).
// Valid for 0 <= s <= ~2 (the multipole tail converges for rho < 2N+2); with the bare
// charge included, s > 2 is passed to the Fourier-Bessel series instead.
inline KernelGrad near_image_kernel(double s, double a, double b, bool include_direct, const ConvergedParams& cp) {
  if (include_direct && s > 2.0) return fourier_bessel_kernel(s, make_site_dimless(a), make_site_dimless(b), cp);
  return detail::near_image_core(s, a, b, include_direct, cp.tol, cp.near_order(s));
}
inline KernelGrad near_image_kernel(double s, double a, double b, bool include_direct, double tol) {
  return near_image_kernel(s, a, b, include_direct, detail::cached_params(tol, kDefaultSwitch));
}
inline KernelGrad fourier_bessel_kernel(double s, double a, double b, double tol) {
  return fourier_bessel_kernel(s, make_site_dimless(a), make_site_dimless(b),
                               detail::cached_params(tol, kDefaultSwitch));
}

// Converged pair kernel (dimensionless), relative force error <= tol.
inline KernelGrad converged_kernel(double s, const PlateSite& si, const PlateSite& sj, const ConvergedParams& cp) {
  if (s < cp.s_switch) return detail::near_image_core(s, si.a, sj.a, true, cp.tol, cp.near_order(s));
  return fourier_bessel_kernel(s, si, sj, cp);
}
inline KernelGrad converged_kernel(double s, double a, double b, double tol, double s_switch = kDefaultSwitch) {
  const ConvergedParams& cp = detail::cached_params(tol, s_switch);
  if (s < cp.s_switch) return detail::near_image_core(s, a, b, true, cp.tol, cp.near_order(s));
  return fourier_bessel_kernel(s, make_site_dimless(a), make_site_dimless(b), cp);
}

// Bound of |grad k| (dimensionless) for every a, b at in-plane distance s >= 0.3:
// 4 pi sqrt(S1^2 + S0^2), S_nu = sum_m m K_nu(m pi s). |F_ij| <= |q_i q_j|/(4 pi eps0 L^2) * bound.
// m0 > 1: the same of the modes m >= m0 only (what a truncation after m0 - 1 modes leaves out).
inline double pair_gradient_bound(double s, int m0 = 1) {
  if (!(s > 0.0)) return std::numeric_limits<double>::infinity();
  double S0 = 0.0, S1 = 0.0;
  for (int m = m0; m < m0 + 10000; ++m) {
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

// Converged method, pair i != j (no cut-off applied: use cutoff_radius for the neighbour list).
inline PairForce pair_converged(const PlateSetup& ps, const ConvergedParams& cp, double qi, double qj, double dx,
                                double dz, double yi, double yj) {
  const detail::PairGeom g = detail::pair_geom(ps, dx, dz, yi, yj);
  // sin/cos are only needed by the Fourier-Bessel branch
  const KernelGrad kg = (g.s < cp.s_switch)
                            ? detail::near_image_core(g.s, g.a, g.b, true, cp.tol, cp.near_order(g.s))
                            : fourier_bessel_kernel(g.s, make_site_dimless(g.a), make_site_dimless(g.b), cp);
  return detail::assemble(ps, qi, qj, g, kg);
}
// Same with precomputed sites (make_site once per particle): saves two sincos per pair.
inline PairForce pair_converged(const PlateSetup& ps, const ConvergedParams& cp, double qi, double qj, double dx,
                                double dz, const PlateSite& si, const PlateSite& sj) {
  const detail::PairGeom g = detail::pair_geom_sites(ps, dx, dz, si.a, sj.a, detail::pair_s_min(ps, si, sj));
  return detail::assemble(ps, qi, qj, g, converged_kernel(g.s, si, sj, cp));
}
// Converged method, self term = exact closed form (digamma/trigamma).
inline SelfForce self_converged(const PlateSetup& ps, double q, double y) { return self_exact(ps, q, y); }
// Same for a site (clamped at the particle's own radius, make_site(ps, y, radius)).
inline SelfForce self_converged(const PlateSetup& ps, double q, const PlateSite& si) {
  return self_exact_dimless(ps, q, si.a);
}


}  // namespace electro
}  // namespace tribo

#undef TRIBO_PLATE_INLINE
