// Unit test of the mesh far field for two plates (liggghts-plugin/src/electro/plate_mesh.h):
//  * its split kernel: F_m (far, tabulated) + N_m (near, an independent quadrature of the other
//    half of the heat-kernel integral) = K0(m pi s) of std::cyl_bessel_k;
//  * mesh + direct part within s_d against every pair of the converged kernel (tol 1e-10, itself
//    tested against independent references in test_plate_green.cpp) for random charges in a
//    bounded strip and in a strip periodic along its length: the RMS error of the pair field of a
//    particle relative to the mean pair field is below the target eps, the error bound of the
//    settings holds per particle.
// Build and run (from the repository root):
//   g++ -O2 -std=c++17 -Wall -I liggghts-plugin/src tests/unit/test_plate_mesh.cpp -lfftw3 -o /tmp/test_plate_mesh
//   /tmp/test_plate_mesh            # last line "N passed, N failed"
#include "electro/force_error.h"
#include "electro/plate_converged.h"
#include "electro/plate_mesh.h"
#include "electro/plate_paper.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <random>
#include <vector>
#include "unit_check.h"

using namespace tribo::electro;


// N_m(s) = 1/2 int_0^tau exp(-kappa^2 t - s^2/(4t)) dt/t, t = tau e^-v (independent of the code's
// quadrature of the other half), long double trapezoid with a fine step
static double near_part(double kappa, double tau, double s) {
  const long double A = kappa * kappa * tau, B = s * s / (4.0 * tau);
  const long double h = 1.0L / 2048;
  long double sum = 0.5L * std::exp(-A - B);
  for (int i = 1; i < 200000; ++i) {
    const long double v = i * h, t = std::exp(-v);
    const long double g = std::exp(-A * t - B / t);
    sum += g;
    if (v > 2.0 && g < 1e-30L * sum) break;
  }
  // end correction h^2/12 g'(0), g'(v) = g (A t - B / t) at t = 1 (derivative in v of -A e^-v - B e^v)
  const long double g0 = std::exp(-A - B), gp = g0 * (A - B);
  return static_cast<double>(0.5L * (h * sum + h * h / 12.0L * gp));
}

struct Charges {
  std::vector<double> u, w, q;
  std::vector<PlateSite> site;
};
static Charges random_charges(int n, double W, double len, double rad, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  Charges c;
  for (int i = 0; i < n; ++i) {
    c.u.push_back(rad + (W - 2 * rad) * U(rng));
    c.w.push_back(len * U(rng));
    const double a = rad + (1.0 - 2 * rad) * U(rng);
    PlateSite st = make_site_dimless(a);
    st.h = rad;
    c.site.push_back(st);
    c.q.push_back((U(rng) < 0.8 ? 1.0 : -1.0) * (0.2 + 0.8 * U(rng)));
  }
  return c;
}
// dimensionless pair field of i: sum_j q_j (dk/ds e_r, dk/da) (the force is -q_i kC/L^2 times it)
static void add_pair(const KernelGrad& g, double du, double dw, double s_true, double qj, double* G) {
  if (s_true > 0.0) {
    G[0] += qj * g.dk_ds * du / s_true;
    G[1] += qj * g.dk_ds * dw / s_true;
  }
  G[2] += qj * g.dk_da;
}
// in-plane offset of i from j (image p) and the pair's distance clamped at the sum of the radii
static double pair_s(const Charges& c, int i, int j, double shift, double& du, double& dw, double& s) {
  du = c.u[i] - c.u[j];
  dw = c.w[i] - c.w[j] + shift;
  s = std::sqrt(du * du + dw * dw);
  const double smin = c.site[i].h + c.site[j].h, dy = c.site[i].a - c.site[j].a;
  return s * s + dy * dy < smin * smin ? std::sqrt(smin * smin - dy * dy) : s;
}
// f(i, j, du, dw, s, s_clamped) for every ordered pair and its images p = -K..K along w
template <class Fn>
static void each_pair(const Charges& c, int K, double P, Fn&& f) {
  const int n = c.q.size();
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int p = -K; p <= K; ++p) {
        if (i == j && p == 0) continue;
        double du, dw, s;
        const double se = pair_s(c, i, j, p * P, du, dw, s);
        f(i, j, du, dw, s, se);
      }
}
// every pair (and images along a periodic w) with the converged kernel at tol 1e-10
static std::vector<double> reference(const Charges& c, double P) {
  const ConvergedParams cp(1e-10);
  const int n = c.q.size();
  std::vector<double> G(3 * n, 0.0);
  const int K = P > 0.0 ? static_cast<int>(std::ceil(12.0 / P)) : 0;
  each_pair(c, K, P, [&](int i, int j, double du, double dw, double s, double se) {
    add_pair(converged_kernel(se, c.site[i], c.site[j], cp), du, dw, s, c.q[j], &G[3 * i]);
  });
  return G;
}
// mesh + direct part (converged kernel at tol minus what the mesh counts) within s_d
static std::vector<double> mesh_sum(const Charges& c, PlateMesh& pm, double tol, double P) {
  const ConvergedParams cp(tol);
  const int n = c.q.size();
  std::vector<double> G(3 * n, 0.0);
  const double sd = pm.s_direct();
  pm.clear();
  for (int j = 0; j < n; ++j) pm.assign(c.u[j], c.w[j], c.site[j].sa, c.site[j].ca, c.q[j]);
  pm.solve();
  for (int i = 0; i < n; ++i) {
    double g[3];
    pm.gradient(c.u[i], c.w[i], c.site[i].sa, c.site[i].ca, c.q[i], g);
    G[3 * i] += g[0];
    G[3 * i + 1] += g[1];
    G[3 * i + 2] += g[2];
  }
  each_pair(c, P > 0.0 ? 1 : 0, P, [&](int i, int j, double du, double dw, double s, double se) {
    if (s >= sd) return;
    KernelGrad g = converged_kernel(se, c.site[i], c.site[j], cp);
    double k3[3];
    pm.near_correction(s, c.site[i].sa, c.site[i].ca, c.site[j].sa, c.site[j].ca, k3);
    g.dk_ds -= k3[0];
    g.dk_da -= k3[1];
    add_pair(g, du, dw, s, c.q[j], &G[3 * i]);
  });
  return G;
}

static void test_split_kernel() {
  PlateMesh pm;
  PlateMeshConfig cfg;
  cfg.hi[0] = 1.0;
  cfg.hi[1] = 4.0;
  cfg.s_direct = 0.6;
  cfg.eps = 1e-6;
  check(pm.setup(cfg), "setup");
  double worst = 0.0, worst_t = 0.0, worst_t1 = 0.0;
  for (int m = 1; m <= pm.modes(); ++m) {
    double F00, d0, d1;
    tribo::electro::detail::mesh_far_kernel_quad(m * kPi, pm.tau(), 0.0, F00, d0, d1);
    for (double s : {0.003, 0.0171, 0.05, 0.1033, 0.2, 0.35, 0.5987, 0.9, 1.5}) {
      // the quadrature of the far part + the independent near part = K0
      double Fq, F1q, F2q;
      tribo::electro::detail::mesh_far_kernel_quad(m * kPi, pm.tau(), s, Fq, F1q, F2q);
      const double K0 = std::cyl_bessel_k(0.0, m * kPi * s);
      const double N = near_part(m * kPi, pm.tau(), s);
      worst = std::fmax(worst, std::fabs(Fq + N - K0) / K0);
      // the table between its nodes against the quadrature, relative to F_m(0) (the scale of
      // the mode's pair terms)
      double F, F1;
      pm.far(m, s, F, F1);
      worst_t = std::fmax(worst_t, std::fabs(F - Fq) / F00);
      worst_t1 = std::fmax(worst_t1, std::fabs(F1 - F1q) / (m * kPi * F00));
    }
  }
  check(worst < 1e-10, "quadrature of the far part + near part of each mode = K0(m pi s) (relative)", worst, 1e-10);
  check(worst_t < 1e-7, "table of F_m / F_m(0)", worst_t, 1e-7);
  check(worst_t1 < 1e-7, "table of dF_m/ds / (m pi F_m(0))", worst_t1, 1e-7);
}

static void test_against_every_pair(bool periodic, double eps, double sd) {
  const double W = 1.0, len = 10.0, rad = 0.015;
  const Charges c = random_charges(600, W, len, rad, periodic ? 104729u : 7919u);
  PlateMesh pm;
  PlateMeshConfig cfg;
  cfg.lo[0] = 0.0;
  cfg.hi[0] = W;
  cfg.lo[1] = 0.0;
  cfg.hi[1] = len;
  cfg.periodic[1] = periodic;
  cfg.s_direct = sd;
  cfg.eps = eps;
  check(pm.setup(cfg), "setup");
  const std::vector<double> R = reference(c, periodic ? len : 0.0);
  const std::vector<double> G = mesh_sum(c, pm, 0.1 * eps, periodic ? len : 0.0);
  double rms, mx;
  force_errors(G, R, rms, mx);
  char what[256];
  std::snprintf(what, sizeof what,
                "%s strip, eps %g, s_d %g (M %d, tau %.4g, grid %d x %d, h %.3g): RMS pair-field error",
                periodic ? "periodic" : "bounded", eps, sd, pm.modes(), pm.tau(), pm.fft_n(0), pm.fft_n(1),
                pm.spacing(1));
  check(rms < eps, what, rms, eps);
  std::snprintf(what, sizeof what, "%s strip, eps %g: max pair-field error", periodic ? "periodic" : "bounded", eps);
  check(mx < 10 * eps, what, mx, 10 * eps);
}

int main() {
  g_verbose = true;
  test_split_kernel();
  for (bool per : {false, true}) {
    test_against_every_pair(per, 1e-3, 0.6);
    test_against_every_pair(per, 1e-4, 0.8);
  }
  return check_summary();
}
