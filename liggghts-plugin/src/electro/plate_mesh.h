// plate_mesh.h -- a mesh far field for charges between two grounded plates (header-only,
// C++17, FFTW3; no LIGGGHTS dependency). Math, error model and measured numbers:
// docs/electro-plate-kernels.md, section "Mesh far field".
//
// Dimensionless as in plate_geometry.h (lengths in units of the gap L, a = y/L). The
// Green's function of the plates is a sum of screened 2-D interactions, one per mode m:
//   k(s, a, b) = 4 sum_m sin(m pi a) sin(m pi b) K0(kappa_m s),  kappa_m = m pi.
// Each K0 is split with the heat-kernel representation K0(kappa s) = 1/2 int_0^inf
// exp(-kappa^2 t - s^2/(4t)) dt/t at t = tau:
//   far  F_m(s) = 1/2 int_tau^inf exp(-kappa^2 t - s^2/(4t)) dt/t   (smooth, F_m(0) = E1(kappa^2 tau)/2,
//                 2-D transform 2 pi exp(-(q^2 + kappa^2) tau)/(q^2 + kappa^2)),
//   near N_m(s) = K0(kappa s) - F_m(s) <= E1(s^2/(4 tau))/2 (Gaussian decay in s).
// The far parts of modes 1..M are evaluated for all particles at once on an in-plane grid:
// charge q_j sin(m pi b_j) assigned with cubic B-splines, convolved with the sampled F_m by
// FFT (Hockney's doubled grid along a bounded in-plane direction: no images; a periodic one
// is the period, the kernel summed over its images), the B-spline smoothing divided out in
// Fourier space, interpolated back with the same B-splines and their derivatives:
//   grad_i (sum_j q_j k_ij) far = 4 sum_m [ sin(m pi a_i) grad psi_m(x_i), m pi cos(m pi a_i) psi_m(x_i) ],
//   psi_m(x) = sum_j q_j sin(m pi b_j) F_m(|x - x_j|).
// The direct part, for pairs with s < s_d only, is the exact kernel (plate_converged.h)
// minus what the mesh counts: near_correction() = 4 sum_{m<=M} sin sin F_m (and gradient).
// The particle's own charge on the mesh is removed (its self energy F_m(0) from the normal
// force; the self term of the images is the closed form of plate_converged.h).
// Neglected: N_m beyond s_d (bounded by near_bound) and modes m > M beyond s_d (bounded by
// the Fourier-Bessel gradient bound), each at most eps/2 x |q_i q_j|/(4 pi eps0 L^2) per pair.
#pragma once

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "plate_converged.h"

namespace tribo {
namespace electro {

namespace detail {
// F_m(s), dF/ds, d2F/ds2 by quadrature in t = tau e^v: the trapezoid rule on [0, inf) with
// the Euler-Maclaurin end correction h^2 g'(0)/12 (the integrand decays doubly exponentially;
// relative error ~h^4 |g'''(0)|/720 ~ 1e-12 at h = 1/256).
inline void mesh_far_kernel_quad(double kappa, double tau, double s, double& F, double& F1, double& F2) {
  const double A = kappa * kappa * tau, B = s * s / (4.0 * tau), c0 = s / (2.0 * tau), it2 = 1.0 / (2.0 * tau);
  const double vmax = std::log(745.0 / A) + 1.0;  // A e^v > 745: underflow
  const double dv = 1.0 / 256.0;
  const int n = static_cast<int>(std::ceil(vmax / dv));
  double f = 0.0, f1 = 0.0, f2 = 0.0;
  for (int i = 0; i <= n; ++i) {
    const double ev = std::exp(i * dv), emv = 1.0 / ev;
    const double w = (i == 0 ? 0.5 : 1.0) * std::exp(-A * ev - B * emv);
    const double c = c0 * emv;  // -d/ds of the exponent
    f += w;
    f1 -= w * c;
    f2 += w * (c * c - emv * it2);
  }
  const double g0 = std::exp(-A - B), gp = g0 * (B - A);  // g(0), g'(0)
  const double g1p = -c0 * (gp - g0);                       // d/dv of -c0 e^-v g at 0
  const double g2p = gp * (c0 * c0 - it2) + g0 * (-2.0 * c0 * c0 + it2);
  const double e = dv * dv / 12.0;
  F = 0.5 * (dv * f + e * gp);
  F1 = 0.5 * (dv * f1 + e * g1p);
  F2 = 0.5 * (dv * f2 + e * g2p);
}
// the cubic B-spline weights of the 4 grid points i0-1..i0+2 at fraction t, and d/dt
inline void bspline4(double t, double* w, double* dw) {
  const double t2 = t * t, t3 = t2 * t, u = 1.0 - t;
  w[0] = u * u * u / 6.0;
  w[1] = (3.0 * t3 - 6.0 * t2 + 4.0) / 6.0;
  w[2] = (-3.0 * t3 + 3.0 * t2 + 3.0 * t + 1.0) / 6.0;
  w[3] = t3 / 6.0;
  dw[0] = -0.5 * u * u;
  dw[1] = 1.5 * t2 - 2.0 * t;
  dw[2] = -1.5 * t2 + t + 0.5;
  dw[3] = 0.5 * t2;
}
// smallest n' >= n with only the factors 2, 3, 5, 7 (fast FFT sizes)
inline int fft_size(int n) {
  for (int m = std::max(n, 1);; ++m) {
    int r = m;
    for (int p : {2, 3, 5, 7})
      while (r % p == 0) r /= p;
    if (r == 1) return m;
  }
}
}  // namespace detail

// Settings of the mesh far field (dimensionless lengths, units of L).
struct PlateMeshConfig {
  double lo[2] = {0.0, 0.0}, hi[2] = {1.0, 1.0};  // in-plane box (the two in-plane axes)
  bool periodic[2] = {false, false};
  double s_direct = 0.6;  // direct (near) cutoff s_d
  double eps = 1e-3;      // per-pair force error bound of each neglected part / (|q_i q_j|/(4 pi eps0 L^2))
  double h = 0.0;         // grid spacing; 0: from eps (auto)
  double h_factor = 1.0;  // auto spacing times this
};

class PlateMesh {
 public:
  PlateMesh() = default;
  PlateMesh(const PlateMesh&) = delete;
  PlateMesh& operator=(const PlateMesh&) = delete;
  ~PlateMesh() { release(); }

  // Bound of the near part's pair gradient beyond s_d for modes 1..M (dimensionless):
  // |dN/ds| <= e^-x / s, N <= E1(x)/2 <= e^-x/(2x), x = s^2/(4 tau); components 4 and 4 m pi.
  static double near_bound(double s, double tau, int M) {
    const double x = s * s / (4.0 * tau), ex = std::exp(-x);
    double b = 0.0;
    for (int m = 1; m <= M; ++m) {
      const double gs = ex / s, ga = m * kPi * ex / (2.0 * x);
      b += 4.0 * std::sqrt(gs * gs + ga * ga);
    }
    return b;
  }
  // Bound of the gradient of the modes m > M at s (all heights): 4 pi sqrt(S1^2 + S0^2),
  // S_nu = sum_{m>M} m K_nu(m pi s).
  static double mode_tail_bound(double s, int M) { return pair_gradient_bound(s, M + 1); }

  // Build the parameters, tables and FFT plans; false (and why) if the settings cannot work.
  bool setup(const PlateMeshConfig& cfg, std::string* why = nullptr) {
    release();
    cfg_ = cfg;
    const double sd = cfg.s_direct, eps = cfg.eps;
    if (!(sd > 0.05 && sd <= 3.0) || !(eps > 0.0 && eps < 1.0)) return fail(why, "s_direct in (0.05, 3], eps in (0, 1)");
    // modes: the tail beyond M within eps/2 at s_d
    M_ = 1;
    while (mode_tail_bound(sd, M_) > 0.5 * eps && M_ < 200) ++M_;
    if (M_ >= 200) return fail(why, "too many modes (s_direct too small for eps)");
    // split: the near bound at s_d within eps/2 (bisection in tau; the bound grows with tau)
    double lo = 1e-6, hi = sd * sd;
    for (int it = 0; it < 80; ++it) {
      const double mid = std::sqrt(lo * hi);
      if (near_bound(sd, mid, M_) > 0.5 * eps) hi = mid; else lo = mid;
    }
    tau_ = lo;
    // grid: the spacing in units of the kernel's width sqrt(tau); the RMS pair-field error of
    // the cubic B-splines (their smoothing divided out) measured 4.7e-4 at h = 0.8 sqrt(tau),
    // 4.7e-5 at 0.4 sqrt(tau) (tests/unit/test_plate_mesh.cpp, ~h^3.3):
    // h = 0.6 sqrt(tau) (eps/1e-3)^(1/3.3), at most sqrt(tau)
    double h = cfg.h;
    if (!(h > 0.0)) h = cfg.h_factor * std::sqrt(tau_) * std::min(1.0, 0.6 * std::pow(eps / 1e-3, 1.0 / 3.3));
    const double range = cutoff_radius(0.01 * eps, 1.0);
    for (int d = 0; d < 2; ++d) {
      const double ext = cfg.hi[d] - cfg.lo[d];
      if (!(ext > 0.0)) return fail(why, "empty in-plane box");
      if (cfg.periodic[d]) {
        n_[d] = std::max(4, static_cast<int>(std::ceil(ext / h)));
        h_[d] = ext / n_[d];
        N_[d] = n_[d];
        o_[d] = cfg.lo[d];
      } else {
        h_[d] = h;
        n_[d] = static_cast<int>(std::ceil(ext / h)) + 5;  // stencil room: positions in [lo, hi]
        o_[d] = cfg.lo[d] - 2.0 * h;
        // the kernel is exact up to the largest offset on the grid or its range R (every mode's
        // pair force beyond R below eps/100), then tapered smoothly to 0 over kTaper points (a
        // cut would leak through the B-spline division everywhere); the FFT is long enough that
        // no offset of the kernel wraps onto the grid (n + K + kTaper points)
        K_[d] = std::min(n_[d] - 1, static_cast<int>(std::ceil(range / h)));
        N_[d] = detail::fft_size(n_[d] + K_[d] + kTaper + 1);
      }
    }
    if (static_cast<double>(N_[0]) * N_[1] * M_ > 5e7)  // 400 MB of grids
      return fail(why, "grid too large (more than 5e7 points over the modes: a smaller box, a larger near or meshtol)");
    // radial tables of F_m on [0, s_t): beyond, F_m = K0 to below 1e-16 relative
    tab_h_ = std::sqrt(tau_) / 32.0;
    s_tab_ = std::max(2.0 * std::sqrt(tau_) * std::sqrt(40.0), sd + 4.0 * tab_h_);  // N_m(s)/K0 < e^-40 beyond
    tab_n_ = static_cast<int>(std::ceil(s_tab_ / tab_h_)) + 1;
    // layout [node][mode][F, h F', h^2 F'', 0]: one pair's modes share the node and the basis
    tab_.assign(static_cast<size_t>(M_) * tab_n_ * 4, 0.0);
    for (int i = 0; i < tab_n_; ++i)
      for (int m = 1; m <= M_; ++m) {
        double* t = &tab_[4 * (static_cast<size_t>(i) * M_ + m - 1)];
        detail::mesh_far_kernel_quad(m * kPi, tau_, i * tab_h_, t[0], t[1], t[2]);
        t[1] *= tab_h_;
        t[2] *= tab_h_ * tab_h_;
      }
    F0_.resize(M_);
    for (int m = 1; m <= M_; ++m) F0_[m - 1] = tab_[4 * static_cast<size_t>(m - 1)];
    // grids and plans
    const size_t nr = static_cast<size_t>(N_[0]) * N_[1], nc = static_cast<size_t>(N_[0]) * (N_[1] / 2 + 1);
    grid_.assign(static_cast<size_t>(M_) * nr, 0.0);
    spec_ = static_cast<fftw_complex*>(fftw_malloc(sizeof(fftw_complex) * nc));
    work_ = static_cast<double*>(fftw_malloc(sizeof(double) * nr));
    fwd_ = fftw_plan_dft_r2c_2d(N_[0], N_[1], work_, spec_, FFTW_ESTIMATE);
    bwd_ = fftw_plan_dft_c2r_2d(N_[0], N_[1], spec_, work_, FFTW_ESTIMATE);
    // kernel transforms (real: the sampled kernel is even), divided by the B-splines' squared
    // transforms and by the FFT's normalisation
    ghat_.assign(static_cast<size_t>(M_) * nc, 0.0);
    std::vector<double> bu(N_[0]), bw(N_[1] / 2 + 1);
    auto bsp = [](int k, int N) {
      const double th = kPi * k / N;  // half the phase per grid spacing
      const double sn = th == 0.0 ? 1.0 : std::sin(th) / th;
      const double s2 = sn * sn;
      return s2 * s2;
    };
    for (int k = 0; k < N_[0]; ++k) bu[k] = bsp(k <= N_[0] / 2 ? k : k - N_[0], N_[0]);
    for (int k = 0; k <= N_[1] / 2; ++k) bw[k] = bsp(k, N_[1]);
    for (int m = 1; m <= M_; ++m) {
      for (int i = 0; i < N_[0]; ++i)
        for (int j = 0; j < N_[1]; ++j) work_[static_cast<size_t>(i) * N_[1] + j] = kernel_sample(m, i, j);
      fftw_execute(fwd_);
      double* gh = &ghat_[static_cast<size_t>(m - 1) * nc];
      for (int i = 0; i < N_[0]; ++i)
        for (int j = 0; j <= N_[1] / 2; ++j) {
          const size_t c = static_cast<size_t>(i) * (N_[1] / 2 + 1) + j;
          const double b = bu[i] * bw[j];
          gh[c] = spec_[c][0] / (b * b) / static_cast<double>(nr);
        }
    }
    ready_ = true;
    return true;
  }

  bool ready() const { return ready_; }
  int modes() const { return M_; }
  double tau() const { return tau_; }
  double s_direct() const { return cfg_.s_direct; }
  int grid_n(int d) const { return n_[d]; }
  int fft_n(int d) const { return N_[d]; }
  double spacing(int d) const { return h_[d]; }
  // the charge grids of all modes (the caller may sum them over MPI ranks before solve())
  std::vector<double>& grids() { return grid_; }

  void clear() { std::fill(grid_.begin(), grid_.end(), 0.0); }
  // assign charge q at in-plane (u, w) with sin(pi a), cos(pi a) of its clamped height
  void assign(double u, double w, double sa, double ca, double q) {
    int iu[4], iw[4];
    double wu[4], ww[4], du[4], dw[4];
    stencil(0, u, iu, wu, du);
    stencil(1, w, iw, ww, dw);
    const size_t nr = static_cast<size_t>(N_[0]) * N_[1];
    double S = sa, C = ca;
    for (int m = 1; m <= M_; ++m) {
      double* g = &grid_[(m - 1) * nr];
      const double qm = q * S;
      for (int a = 0; a < 4; ++a) {
        double* row = g + static_cast<size_t>(iu[a]) * N_[1];
        const double qa = qm * wu[a];
        for (int b = 0; b < 4; ++b) row[iw[b]] += qa * ww[b];
      }
      const double S2 = S * ca + C * sa, C2 = C * ca - S * sa;
      S = S2;
      C = C2;
    }
  }
  // the grids become the potentials psi_m on the grid points
  void solve() {
    const size_t nr = static_cast<size_t>(N_[0]) * N_[1], nc = static_cast<size_t>(N_[0]) * (N_[1] / 2 + 1);
    for (int m = 1; m <= M_; ++m) {
      double* g = &grid_[(m - 1) * nr];
      std::copy(g, g + nr, work_);
      fftw_execute(fwd_);
      const double* gh = &ghat_[(m - 1) * nc];
      for (size_t c = 0; c < nc; ++c) {
        spec_[c][0] *= gh[c];
        spec_[c][1] *= gh[c];
      }
      fftw_execute(bwd_);
      std::copy(work_, work_ + nr, g);
    }
  }
  // far-field gradient of sum_j q_j k_ij at particle i (charge q, at (u, w), sin/cos of pi a):
  // g[0], g[1] = in-plane (u, w), g[2] = d/da; the particle's own charge removed. The force
  // on i is -q q_scale/(4 pi eps0 L^2) g (q_scale the charge unit of the assigned charges).
  void gradient(double u, double w, double sa, double ca, double q, double* g) const {
    int iu[4], iw[4];
    double wu[4], ww[4], du[4], dw[4];
    stencil(0, u, iu, wu, du);
    stencil(1, w, iw, ww, dw);
    const size_t nr = static_cast<size_t>(N_[0]) * N_[1];
    double S = sa, C = ca, gu = 0.0, gw = 0.0, ga = 0.0;
    for (int m = 1; m <= M_; ++m) {
      const double* G = &grid_[(m - 1) * nr];
      double p = 0.0, pu = 0.0, pw = 0.0;
      for (int a = 0; a < 4; ++a) {
        const double* row = G + static_cast<size_t>(iu[a]) * N_[1];
        double r = 0.0, rw = 0.0;
        for (int b = 0; b < 4; ++b) {
          r += ww[b] * row[iw[b]];
          rw += dw[b] * row[iw[b]];
        }
        p += wu[a] * r;
        pu += du[a] * r;
        pw += wu[a] * rw;
      }
      p -= q * S * F0_[m - 1];  // own charge (in-plane self gradient 0 to the scheme's error)
      gu += S * pu;
      gw += S * pw;
      ga += m * kPi * C * p;
      const double S2 = S * ca + C * sa, C2 = C * ca - S * sa;
      S = S2;
      C = C2;
    }
    g[0] = 4.0 * gu / h_[0];
    g[1] = 4.0 * gw / h_[1];
    g[2] = 4.0 * ga;
  }
  // what the mesh counts for a pair at in-plane distance s (true, unclamped; s < s_direct)
  // with heights (sa, ca), (sb, cb): dk/ds, dk/da, dk/db of 4 sum_{m<=M} sin sin F_m(s)
  void near_correction(double s, double sa, double ca, double sb, double cb, double* k3) const {
    using detail::v2;
    using detail::v2d;
    double x = s / tab_h_;
    x = x < tab_n_ - 1.001 ? x : tab_n_ - 1.001;
    const int i = static_cast<int>(x);
    const double t = x - i, t2 = t * t, t3 = t2 * t;
    const double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + t, h01 = -2 * t3 + 3 * t2, h11 = t3 - t2;
    const double* A = &tab_[4 * static_cast<size_t>(i) * M_];
    const double* B = A + 4 * M_;
    const v2d c1 = v2(ca, cb), s1 = v2(sa, sb);
    v2d S = s1, C = c1, acc = v2(0.0, 0.0);
    double ks = 0.0;
    for (int m = 0; m < M_; ++m) {
      const double* a = A + 4 * m;
      const double* b = B + 4 * m;
      const double F = h00 * a[0] + h10 * a[1] + h01 * b[0] + h11 * b[1];
      const double F1 = h00 * a[1] + h10 * a[2] + h01 * b[1] + h11 * b[2];
      const double sab = detail::lane0(S) * detail::lane1(S), mp = (m + 1) * F;
      ks += sab * F1;
      acc = acc + v2(mp, mp) * C * v2(detail::lane1(S), detail::lane0(S));
      const v2d S2 = S * c1 + C * s1, C2 = C * c1 - S * s1;
      S = S2;
      C = C2;
    }
    k3[0] = 4.0 * ks / tab_h_;
    k3[1] = 4.0 * kPi * detail::lane0(acc);
    k3[2] = 4.0 * kPi * detail::lane1(acc);
  }
  // F_m(s) and dF_m/ds (table for s < s_t: cubic Hermite of F with F', of F' with F'')
  void far(int m, double s, double& F, double& F1) const {
    if (s >= s_tab_ - tab_h_) {
      double k0, k1;
      bessel_k01(m * kPi * s, k0, k1);
      F = k0;
      F1 = -m * kPi * k1;
      return;
    }
    const double x = s / tab_h_;
    const int i = static_cast<int>(x);
    const double t = x - i, t2 = t * t, t3 = t2 * t;
    const double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + t, h01 = -2 * t3 + 3 * t2, h11 = t3 - t2;
    const double* a = &tab_[4 * (static_cast<size_t>(i) * M_ + m - 1)];
    const double* b = a + 4 * M_;
    F = h00 * a[0] + h10 * a[1] + h01 * b[0] + h11 * b[1];
    F1 = (h00 * a[1] + h10 * a[2] + h01 * b[1] + h11 * b[2]) / tab_h_;
  }

 private:
  bool fail(std::string* why, const char* msg) {
    if (why) *why = msg;
    return false;
  }
  void release() {
    if (fwd_) fftw_destroy_plan(fwd_);
    if (bwd_) fftw_destroy_plan(bwd_);
    if (spec_) fftw_free(spec_);
    if (work_) fftw_free(work_);
    fwd_ = bwd_ = nullptr;
    spec_ = nullptr;
    work_ = nullptr;
    ready_ = false;
  }
  // the 4 grid indices (wrapped into the FFT grid) and weights along axis d at coordinate x
  void stencil(int d, double x, int* idx, double* w, double* dw) const {
    if (!cfg_.periodic[d]) x = std::min(std::max(x, cfg_.lo[d]), cfg_.hi[d]);
    double xi = (x - o_[d]) / h_[d];
    if (cfg_.periodic[d]) xi -= n_[d] * std::floor(xi / n_[d]);
    int i0 = static_cast<int>(xi);
    if (i0 >= n_[d]) i0 = n_[d] - 1;
    detail::bspline4(xi - i0, w, dw);
    for (int a = 0; a < 4; ++a) {
      int g = i0 - 1 + a;
      if (cfg_.periodic[d]) g = ((g % N_[d]) + N_[d]) % N_[d];
      idx[a] = g;
    }
  }
  // the kernel F_m at the FFT grid offset (i, j): Hockney's wrapped offsets along a bounded
  // axis (zero beyond the grid's extent), the sum over images along a periodic one
  double kernel_sample(int m, int i, int j) const {
    double off[2][64];
    int no[2];
    const int idx[2] = {i, j};
    for (int d = 0; d < 2; ++d) {
      const int N = N_[d];
      int k = idx[d] <= N / 2 ? idx[d] : idx[d] - N;
      no[d] = 0;
      if (cfg_.periodic[d]) {
        const double P = n_[d] * h_[d];
        const int K = static_cast<int>(std::ceil(40.0 / (m * kPi * P))) + 1;
        for (int p = -K; p <= K && no[d] < 64; ++p) off[d][no[d]++] = k * h_[d] + p * P;
      } else {
        if (std::abs(k) <= K_[d] + kTaper) off[d][no[d]++] = k * h_[d];
      }
    }
    double taper = 1.0;  // smooth step 1 -> 0 beyond the kernel's range (erfc, width 2 h)
    for (int d = 0; d < 2; ++d)
      if (!cfg_.periodic[d] && no[d] > 0) {
        const double lam = kTaper * h_[d] / 10.0, x0 = K_[d] * h_[d] + 5.0 * lam;
        taper *= 0.5 * std::erfc((std::fabs(off[d][0]) - x0) / lam);
      }
    double sum = 0.0;
    for (int a = 0; a < no[0]; ++a)
      for (int b = 0; b < no[1]; ++b) {
        const double s = std::sqrt(off[0][a] * off[0][a] + off[1][b] * off[1][b]);
        double F, F1;
        far(m, s, F, F1);
        sum += F;
      }
    return taper * sum;
  }

  static constexpr int kTaper = 20;  // points of the kernel's taper along a bounded axis
  PlateMeshConfig cfg_;
  bool ready_ = false;
  int M_ = 0;
  double tau_ = 0.0;
  int n_[2] = {0, 0}, N_[2] = {0, 0}, K_[2] = {0, 0};
  double h_[2] = {0.0, 0.0}, o_[2] = {0.0, 0.0};
  double s_tab_ = 0.0, tab_h_ = 0.0;
  int tab_n_ = 0;
  std::vector<double> tab_, F0_, grid_, ghat_;
  fftw_complex* spec_ = nullptr;
  double* work_ = nullptr;
  fftw_plan fwd_ = nullptr, bwd_ = nullptr;
};

// The direct part of a pair with farfield mesh (s < s_direct): the converged pair force minus what
// the mesh counts for it (the modes' far parts at the true in-plane distance).
inline PairForce pair_converged_near(const PlateSetup& ps, const ConvergedParams& cp, const PlateMesh& pm, double qi,
                                     double qj, double dx, double dz, const PlateSite& si, const PlateSite& sj) {
  const detail::PairGeom g = detail::pair_geom_sites(ps, dx, dz, si.a, sj.a, detail::pair_s_min(ps, si, sj));
  KernelGrad kg = converged_kernel(g.s, si, sj, cp);
  double k3[3];
  pm.near_correction(std::sqrt(dx * dx + dz * dz) * ps.invL, si.sa, si.ca, sj.sa, sj.ca, k3);
  kg.dk_ds -= k3[0];
  kg.dk_da -= k3[1];
  kg.dk_db -= k3[2];
  return detail::assemble(ps, qi, qj, g, kg);
}

}  // namespace electro
}  // namespace tribo
