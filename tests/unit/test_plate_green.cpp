// Unit tests for the electrostatics kernels in liggghts-plugin/src/electro/ (special functions,
// free-space Coulomb and one plane, the plates' paper and converged methods).
//
// Build and run (from the repository root):
//   g++ -O2 -std=c++17 -Wall -Wextra -I liggghts-plugin/src tests/unit/test_plate_green.cpp -o /tmp/test_plate_green
//   /tmp/test_plate_green            # all checks, last line "N passed, N failed", exit code != 0 on failure
//   /tmp/test_plate_green --eval     # evaluation server for tests/unit/plate_reference.py (stdin/stdout)
// The same file compiled with -DTRIBO_PLATE_NO_VECTOR_EXT tests the portable (non-vector) path.
//
// The references used here are independent of the code under test: direct image sums in
// long double with many thousands of images plus an Euler-Maclaurin tail, a Fourier-Bessel
// series evaluated with std::cyl_bessel_k (long double), and tabulated mpmath values.
#include "electro/coulomb.h"
#include "electro/plate_converged.h"
#include "electro/plate_paper.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <random>
#include <sstream>
#include <string>
#include <vector>
#include "unit_check.h"

using namespace tribo::electro;
using ld = long double;

static double relerr(double a, double b) { return std::fabs(a - b) / std::fmax(std::fabs(b), 1e-300); }

// ------------------------------------------------------------------ brute-force references
// Image sum of the dimensionless kernel and its gradient, long double:
//   k = sum_{|n|<=M} [f(u+2n) - f(v+2n)] + sum_{n>M} g(n),  g(n) = f(u+2n)+f(u-2n)-f(v+2n)-f(v-2n),
// tail = int_M^inf g - g(M)/2 - g'(M)/12 + g'''(M)/720 (Euler-Maclaurin; integral in closed form).
struct RefKG {
  ld k, ks, ka, kb;
};
static void fterm(ld s, ld z, ld sgn_dz_da, ld sgn_dz_db, ld w, RefKG& acc) {
  const ld q = 1.0L / std::sqrt(s * s + z * z), q3 = q * q * q;
  acc.k += w * q;
  acc.ks += w * (-s * q3);
  acc.ka += w * (-z * q3) * sgn_dz_da;
  acc.kb += w * (-z * q3) * sgn_dz_db;
}
// g(n) (all four terms, continuous n)
static RefKG gfun(ld s, ld u, ld v, ld n) {
  RefKG r{0, 0, 0, 0};
  fterm(s, u + 2 * n, 1, -1, 1, r);
  fterm(s, u - 2 * n, 1, -1, 1, r);
  fterm(s, v + 2 * n, 1, 1, -1, r);
  fterm(s, v - 2 * n, 1, 1, -1, r);
  return r;
}
// int_M^inf g dn in closed form: 0.5 [LP(v+2M) + LP(2M-v) - LP(u+2M) - LP(2M-u)], LP(A) = ln(A + sqrt(s^2+A^2))
static RefKG gint(ld s, ld u, ld v, ld M) {
  auto P = [&](ld A) { return A + std::sqrt(s * s + A * A); };
  auto W = [&](ld A) { return 1.0L / std::sqrt(s * s + A * A); };
  auto LPs = [&](ld A) { return s * W(A) / P(A); };
  const ld A1 = v + 2 * M, A2 = 2 * M - v, A3 = u + 2 * M, A4 = 2 * M - u;
  RefKG r;
  r.k = 0.5L * std::log(P(A1) * P(A2) / (P(A3) * P(A4)));
  r.ks = 0.5L * (LPs(A1) + LPs(A2) - LPs(A3) - LPs(A4));
  r.ka = 0.5L * (W(A1) - W(A2) - W(A3) + W(A4));
  r.kb = 0.5L * (W(A1) - W(A2) + W(A3) - W(A4));
  return r;
}
static RefKG ref_images(ld s, ld a, ld b, bool include_direct, int M = 6000) {
  const ld u = a - b, v = a + b;
  RefKG acc{0, 0, 0, 0};
  for (int n = -M; n <= M; ++n) {
    if (include_direct || n != 0) fterm(s, u + 2 * (ld)n, 1, -1, 1, acc);
    fterm(s, v + 2 * (ld)n, 1, 1, -1, acc);
  }
  const RefKG I = gint(s, u, v, M);
  const RefKG g0 = gfun(s, u, v, M);
  const ld h = 0.5L;
  const RefKG gp = gfun(s, u, v, M + h), gm = gfun(s, u, v, M - h);
  const RefKG gp2 = gfun(s, u, v, M + 2 * h), gm2 = gfun(s, u, v, M - 2 * h);
  auto em = [&](ld I_, ld g_, ld p, ld m, ld p2, ld m2) {
    const ld d1 = (p - m) / (2 * h);
    const ld d3 = (p2 - 2 * p + 2 * m - m2) / (2 * h * h * h);
    return I_ - g_ / 2 - d1 / 12 + d3 / 720;
  };
  acc.k += em(I.k, g0.k, gp.k, gm.k, gp2.k, gm2.k);
  acc.ks += em(I.ks, g0.ks, gp.ks, gm.ks, gp2.ks, gm2.ks);
  acc.ka += em(I.ka, g0.ka, gp.ka, gm.ka, gp2.ka, gm2.ka);
  acc.kb += em(I.kb, g0.kb, gp.kb, gm.kb, gp2.kb, gm2.kb);
  return acc;
}
// Fourier-Bessel series with the standard library's cyl_bessel_k (s >= 0.3)
static RefKG ref_fourier(ld s, ld a, ld b) {
  const ld pi = 3.141592653589793238462643383279502884L;
  RefKG r{0, 0, 0, 0};
  for (int m = 1; m < 400; ++m) {
    const ld x = m * pi * s;
    const ld K0 = std::cyl_bessel_k(0.0L, x), K1 = std::cyl_bessel_k(1.0L, x);
    const ld sa = std::sin(m * pi * a), ca = std::cos(m * pi * a), sb = std::sin(m * pi * b), cb = std::cos(m * pi * b);
    r.k += 4 * sa * sb * K0;
    r.ks += -4 * pi * m * sa * sb * K1;
    r.ka += 4 * pi * m * ca * sb * K0;
    r.kb += 4 * pi * m * sa * cb * K0;
    if (m * K1 < 1e-30L * std::fabs(r.ks) + 1e-300L) break;
  }
  return r;
}
static RefKG ref_pair(double s, double a, double b) {
  if (s <= 1.0) return ref_images(s, a, b, true);
  return ref_fourier(s, a, b);
}
// relative error of the force on i and on j (vectors (dk/ds, dk/da), (dk/ds, dk/db))
static double force_err(const KernelGrad& g, const RefKG& r) {
  const double ei = std::hypot(g.dk_ds - (double)r.ks, g.dk_da - (double)r.ka) / std::hypot((double)r.ks, (double)r.ka);
  const double ej = std::hypot(g.dk_ds - (double)r.ks, g.dk_db - (double)r.kb) / std::hypot((double)r.ks, (double)r.kb);
  return std::fmax(ei, ej);
}

// ------------------------------------------------------------------ tests
static void test_special_functions() {
  // mpmath (40 digits) values
  struct KV { double x, k0, k1; };
  const KV kv[] = {
      {1e-06, 13.931442073626419459, 999999.99999278432422}, {0.001, 7.0236888005623813228, 999.99623815608555346},
      {0.01, 4.7212447301610949443, 99.973894118296245561}, {0.1, 2.4270690247020165578, 9.8538447808706055744},
      {0.25, 1.5415067512483028162, 3.747025974440711638}, {0.5, 0.92441907122766586178, 1.6564411200033008937},
      {0.9, 0.48673030816290050567, 0.7165335787760190463}, {1.0, 0.42102443824070833334, 0.60190723019723457474},
      {1.5, 0.21380556264752573672, 0.27738780045684381609}, {2.0, 0.11389387274953343565, 0.13986588181652242728},
      {2.5, 0.062347553200366186029, 0.073890816347747063649}, {3.0, 0.034739504386279248072, 0.040156431128194184377},
      {4.0, 0.01115967608585302427, 0.01248349888726843147}, {6.0, 0.0012439943280131230852, 0.0013439197177355090057},
      {8.0, 0.0001464707052228153871, 0.00015536921180500113392}, {12.0, 2.2008253973114914005e-6, 2.2907574647671878159e-6},
      {16.0, 3.499411663936498936e-8, 3.6071571175287796881e-8}, {25.0, 3.4641615622131143554e-12, 3.5327780731999337702e-12},
      {40.0, 8.3928611000995670337e-19, 8.4971319548610386508e-19}, {80.0, 2.5251198425054718152e-36, 2.5408531275211700109e-36},
      {200.0, 1.2256819797765334517e-88, 1.228742373472985812e-88}, {600.0, 1.3558285309948524376e-262, 1.3569579181128060869e-262},
  };
  double ek = 0.0;
  for (const KV& t : kv) {
    double k0, k1;
    bessel_k01(t.x, k0, k1);
    ek = std::fmax(ek, std::fmax(relerr(k0, t.k0), relerr(k1, t.k1)));
  }
  std::printf("K0/K1 vs mpmath: max rel err %.2e\n", ek);
  check(ek < 2e-15, "K0/K1 vs mpmath table", ek, 2e-15);
  // dense comparison against std::cyl_bessel_k (long double) on [1e-3, 700]
  double ed = 0.0;
  for (int i = 0; i <= 20000; ++i) {
    const double x = 1e-3 * std::pow(7e5, i / 20000.0);
    double k0, k1;
    bessel_k01(x, k0, k1);
    ed = std::fmax(ed, std::fmax(relerr(k0, (double)std::cyl_bessel_k(0.0L, (ld)x)), relerr(k1, (double)std::cyl_bessel_k(1.0L, (ld)x))));
  }
  std::printf("K0/K1 vs std::cyl_bessel_k (long double), 20001 points: max rel err %.2e\n", ed);
  check(ed < 5e-15, "K0/K1 vs std::cyl_bessel_k", ed, 5e-15);
  double k0, k1;
  bessel_k01(0.0, k0, k1);
  check(std::isinf(k0) && std::isinf(k1), "K(0) = inf");
  bessel_k01(1e6, k0, k1);
  check(k0 == 0.0 && k1 == 0.0, "K(1e6) underflows to 0");

  struct PV { double x, psi1, psi; };
  const PV pv[] = {
      {1e-08, 10000000000000001.226, -100000000.57721564636}, {0.0001, 100000001.64469367835, -10000.577051183513856},
      {0.01, 10001.621213528312804, -100.56088545786867242}, {0.1, 101.4332991507927477, -10.423754940411076232},
      {0.25, 17.197329154507110739, -4.2274535333762654081}, {0.5, 4.9348022005446793094, -1.9635100260214234794},
      {0.75, 2.5418796476716064984, -1.0858608797864721696}, {0.9, 1.9225399594772034454, -0.7549269499470513492},
      {0.999, 1.6473414317770505536, -0.57886180210864542792}, {1.0, 1.6449340668482264365, -0.57721566490153286061},
      {1.5, 0.93480220054467930942, 0.036489973978576520559}, {2.0, 0.64493406684822643647, 0.42278433509846713939},
      {3.7, 0.31003785767003830216, 1.1671535393615114409}, {9.99, 0.10527695014824178439, 2.250700372831201122},
      {10.0, 0.10516633568168574612, 2.2517525890667211076}, {12.5, 0.083285224601578370444, 2.4851956512749120482},
      {100.0, 0.010050166663333571395, 4.6001618527380874002}, {10000.0, 0.00010000500016666666633, 9.2102903711428494036},
  };
  double et = 0.0, eg = 0.0;
  for (const PV& t : pv) {
    et = std::fmax(et, relerr(trigamma(t.x), t.psi1));
    eg = std::fmax(eg, relerr(digamma(t.x), t.psi));
  }
  std::printf("trigamma vs mpmath: max rel err %.2e; digamma: %.2e\n", et, eg);
  check(et < 1e-14, "trigamma vs mpmath table", et, 1e-14);
  check(eg < 1e-14, "digamma vs mpmath table", eg, 1e-14);
  // identities: psi1(x) - psi1(x+1) = 1/x^2, reflection psi1(x) + psi1(1-x) = pi^2/sin^2(pi x)
  double er = 0.0, ei = 0.0;
  for (int i = 1; i < 2000; ++i) {
    const double x = i / 2000.0;
    const double sp = std::sin(kPi * (x < 0.5 ? x : 1.0 - x));  // accurate sin(pi x) near x = 1
    er = std::fmax(er, relerr(trigamma(x) + trigamma(1.0 - x), kPi * kPi / (sp * sp)));
    ei = std::fmax(ei, relerr(trigamma(x) - trigamma(x + 1.0), 1.0 / (x * x)));
  }
  std::printf("trigamma identities: reflection %.2e, recurrence %.2e\n", er, ei);
  check(er < 1e-14, "trigamma reflection identity", er, 1e-14);
  check(ei < 1e-14, "trigamma recurrence identity", ei, 1e-14);
  check(relerr(trigamma(0.25), kPi * kPi + 8.0 * 0.915965594177219015054603514932384110774) < 1e-14,
        "trigamma(1/4) = pi^2 + 8 G");
  check(relerr(trigamma(-0.5), kPi * kPi / 2.0 + 4.0) < 1e-14, "trigamma(-1/2) = pi^2/2 + 4");
  check(std::isinf(trigamma(0.0)) && std::isinf(trigamma(-3.0)), "trigamma poles -> inf");
}

static void test_self_image() {
  const double L = 2e-3, q = 3.05e-13;
  const double F0 = kCoulomb * q * q / (16.0 * L * L);
  double e_brute = 0.0, e_near = 0.0, e_paper = 0.0, e_k = 0.0;
  for (double a : {1e-4, 1e-3, 0.01, 0.015, 0.1, 0.25, 0.4, 0.49, 0.5, 0.51, 0.7, 0.9, 0.985, 0.999, 0.9999}) {
    const double Fy = self_image_force_y(q, a * L, L, 0.0);
    const RefKG r = ref_images(0.0L, a, a, false, 20000);
    const double Fy_ref = -kCoulomb * q * q / (L * L) * (double)r.ka;
    // error relative to max(|F|, F0): at a = 1/2 the force vanishes
    e_brute = std::fmax(e_brute, std::fabs(Fy - Fy_ref) / std::fmax(std::fabs(Fy_ref), F0));
    const KernelGrad se = self_kernel_exact(a);
    e_k = std::fmax(e_k, std::fabs(se.k - (double)r.k) / std::fmax(std::fabs((double)r.k), 1.0));
    const KernelGrad nk = near_image_kernel(0.0, a, a, false, 1e-13);
    e_near = std::fmax(e_near, std::fabs(nk.dk_da - se.dk_da) / std::fmax(std::fabs(se.dk_da), 0.25));
    e_near = std::fmax(e_near, std::fabs(nk.k - se.k) / std::fmax(std::fabs(se.k), 1.0));
    const SelfForce sp = self_paper(PlateSetup(L), PaperParams(), q, a * L);
    e_paper = std::fmax(e_paper, std::fabs(sp.Fy - Fy_ref) / std::fmax(std::fabs(Fy_ref), F0));
  }
  std::printf("self force closed form vs brute image sum (40001 image pairs + EM tail): %.2e; K_self: %.2e\n", e_brute,
              e_k);
  std::printf("self force: near-field series (r=0, bare charge excluded) vs closed form: %.2e\n", e_near);
  std::printf("self force: paper method (N_im=2) vs brute: %.2e (relative to max(|F|, q^2/(16 pi eps0 L^2)))\n", e_paper);
  // the self-force closed form used by self_exact (the kernel gradient) equals self_image_force_y
  double e_cf = 0.0;
  for (double a : {1e-3, 0.1, 0.3, 0.77, 0.999})
    e_cf = std::fmax(e_cf, relerr(self_exact(PlateSetup(L), q, a * L).Fy, self_image_force_y(q, a * L, L, 0.0)));
  check(e_cf < 1e-15, "self_exact().Fy == self_image_force_y()", e_cf, 1e-15);
  check(e_brute < 1e-12, "self force closed form vs brute force", e_brute, 1e-12);
  check(e_k < 1e-12, "self kernel closed form vs brute force", e_k, 1e-12);
  check(e_near < 1e-12, "near-field series at r = 0 vs closed form", e_near, 1e-12);
  // the paper's truncation (A+ over (2n+1) L, n = -N..N) is not symmetric about the
  // mid-plane: about 12 % of q^2/(16 pi eps0 L^2) there with N_im = 2 (regression bound)
  check(e_paper < 0.15, "paper self force error (measured ~0.12 of q^2/(16 pi eps0 L^2))", e_paper, 0.15);
  // sign convention and single-plane limit
  check(self_image_force_y(q, 0.1 * L, L, 0.0) < 0.0, "self force near y=0 points to y=0");
  check(self_image_force_y(q, 0.9 * L, L, 0.0) > 0.0, "self force near y=L points to y=L");
  check(std::fabs(self_image_force_y(q, 0.5 * L, L, 0.0)) < 1e-12 * F0, "self force vanishes at mid-plane");
  const double y = 30e-6;
  const double Fbig = self_image_force_y(q, y, 1e4 * y, 0.0);
  check(relerr(Fbig, single_plane_image_force(q, y, 0.0)) < 1e-6, "self force -> single-plane image for L >> y",
        relerr(Fbig, single_plane_image_force(q, y, 0.0)), 1e-6);
  // self kernel at mid-plane: -2 ln 2 / L
  check(relerr(self_exact(PlateSetup(L), q, 0.5 * L).K, -2.0 * std::log(2.0) / L) < 1e-14, "K_self(L/2) = -2 ln2 / L");
  // clamping: y below y_min is evaluated at y_min, also for y <= 0 and NaN
  const PlateSetup ps(L, 30e-6, 60e-6);
  const double Fmin = self_exact(ps, q, 30e-6).Fy;
  check(self_exact(ps, q, 1e-9).Fy == Fmin && self_exact(ps, q, -1.0).Fy == Fmin && self_exact(ps, q, NAN).Fy == Fmin,
        "self force clamped to y_min (y tiny, negative, NaN)");
  check(relerr(self_exact(ps, q, L + 1.0).Fy, -Fmin) < 1e-12, "self force clamped to L - y_min");
}

// Sites clamped at their own radius (make_site with a radius): the same as a setup whose
// y_min, d_min are that radius and the sum of the radii.
static void test_site_radius_clamp() {
  const double L = 2e-3, q = 3e-13, r1 = 0.1 * L, r2 = 0.05 * L;
  const PlateSetup bare(L), pa(L, r1, r1 + r2);
  const PlateSite s1 = make_site(bare, 0.2 * r1, r1), s2 = make_site(bare, L - 0.5 * r2, r2);
  check(s1.a == r1 / L && s2.a == 1.0 - r2 / L, "site: centre clamped at its own radius");
  check(self_converged(bare, q, s1).Fy == self_exact(pa, q, 0.2 * r1).Fy, "site self force = closed form at the radius");
  check(self_paper(bare, PaperParams(), q, s1).Fy == self_paper(pa, PaperParams(), q, 0.2 * r1).Fy,
        "site paper self force = at the radius");
  // a pair closer than r1 + r2 in 3-D is evaluated at r1 + r2
  const PlateSite t1 = make_site(bare, 0.5 * L, r1), t2 = make_site(bare, 0.5 * L + 0.01 * L, r2);
  const PairForce f = pair_converged(bare, ConvergedParams(1e-10), q, q, 0.02 * L, 0.0, t1, t2);
  const PairForce g = pair_converged(pa, ConvergedParams(1e-10), q, q, 0.02 * L, 0.0, 0.5 * L, 0.5 * L + 0.01 * L);
  check(relerr(f.Fi[0], g.Fi[0]) < 1e-14 && relerr(f.Fi[1], g.Fi[1]) < 1e-14, "site pair clamped at r_i + r_j",
        relerr(f.Fi[0], g.Fi[0]), 1e-14);
  const PlateSite n1 = make_site(bare, std::nan(""), r1);
  check(n1.a == r1 / L, "site: NaN height -> its radius");
}

static void test_single_plane_and_coulomb() {
  const double q = 2e-13, d = 40e-6;
  const double F = single_plane_image_force(q, d, 0.0);
  // image charge -q at distance 2d: Coulomb attraction
  double Fc[3];
  coulomb_pair(q, -q, 0.0, 2 * d, 0.0, 0.0, Fc);  // charge at y = d, image at y = -d
  check(F < 0.0 && relerr(F, Fc[1]) < 1e-15, "single-plane image force = Coulomb with image charge", relerr(F, Fc[1]), 1e-15);
  check(relerr(-F, q * q / (4 * kPi * tribo::phys::eps0 * 4 * d * d)) < 1e-15, "single-plane image force magnitude q^2/(4 pi eps0 (2d)^2)");
  check(single_plane_image_force(q, 0.0, 10e-6) == single_plane_image_force(q, 10e-6, 0.0), "single plane: d clamped to d_min");
  check(std::isfinite(single_plane_image_force(q, 0.0, 0.0)), "single plane: d = 0 finite");
  // Coulomb: magnitude, direction, Newton's third law
  double F1[3], F2[3];
  coulomb_pair(q, 2 * q, 3e-5, -4e-5, 12e-5, 0.0, F1);
  coulomb_pair(2 * q, q, -3e-5, 4e-5, -12e-5, 0.0, F2);
  const double dd = std::sqrt(3e-5 * 3e-5 + 4e-5 * 4e-5 + 12e-5 * 12e-5);
  const double mag = std::sqrt(F1[0] * F1[0] + F1[1] * F1[1] + F1[2] * F1[2]);
  check(relerr(mag, kCoulomb * 2 * q * q / (dd * dd)) < 1e-15, "Coulomb magnitude");
  check(F1[0] > 0 && F1[1] < 0 && F1[2] > 0, "Coulomb repulsion along x_i - x_j");
  check(F1[0] == -F2[0] && F1[1] == -F2[1] && F1[2] == -F2[2], "Coulomb Newton's third law");
  coulomb_pair(q, q, 0, 0, 0, 1e-5, F1);
  check(F1[0] == 0 && F1[1] == 0 && F1[2] == 0, "Coulomb at zero distance: zero (direction undefined)");
  coulomb_pair(q, q, 1e-9, 0, 0, 1e-5, F1);
  check(relerr(F1[0], kCoulomb * q * q / 1e-10) < 1e-14, "Coulomb clamped to d_min");
  {
    // the two-lane kernel of fix electro/coulomb's pair loop equals the scalar one bit for bit
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> u(1e-12, 1e-6), w(0.0, 4e-5), c(-1.0, 1.0);
    bool same = true;
    for (int t = 0; t < 10000; ++t) {
      const double kq = kCoulomb * q * c(rng), qa = q * c(rng), qb = q * c(rng);
      const double d2a = u(rng) * u(rng) * 1e6, d2b = u(rng), ma = w(rng), mb = t % 7 ? w(rng) : 0.0;
      double o[2];
      _mm_storeu_pd(o, coulomb_scale2(_mm_set1_pd(kq), _mm_set_pd(qb, qa), _mm_set_pd(d2b, d2a),
                                      _mm_set_pd(mb, ma)));
      same = same && o[0] == coulomb_scale(kq, qa, d2a, ma) && o[1] == coulomb_scale(kq, qb, d2b, mb);
    }
    check(same, "Coulomb two-lane kernel = scalar kernel, bit for bit");
  }
  // two-plate kernel -> free space + images for a pair far from both plates at small r
  const KernelGrad kg = converged_kernel(1e-3, 0.5, 0.5 + 1e-3, 1e-10);
  const RefKG rr = ref_images(1e-3L, 0.5L, 0.5L + 1e-3L, true);
  check(force_err(kg, rr) < 1e-10, "converged kernel at tiny separation", force_err(kg, rr), 1e-10);
}

// random configuration generator: mixes interior, near-plate (down to 1e-3 L) and small-r cases
struct Cfg {
  double s, a, b;
};
static std::vector<Cfg> make_configs(int n, unsigned seed, double smin, double smax) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::vector<Cfg> v;
  auto rand_y = [&](int mode) {
    switch (mode) {
      case 0: return U(rng);                                 // anywhere
      case 1: return 1e-3 * (0.5 + U(rng));                  // within ~1e-3 L of y = 0
      case 2: return 1.0 - 1e-3 * (0.5 + U(rng));            // within ~1e-3 L of y = L
      default: return 0.015 + 0.02 * U(rng);                 // about one particle radius
    }
  };
  for (int i = 0; i < n; ++i) {
    Cfg c;
    c.s = smin * std::pow(smax / smin, U(rng));
    const int ma = (i % 4 == 0) ? 0 : static_cast<int>(U(rng) * 4);
    const int mb = static_cast<int>(U(rng) * 4);
    c.a = rand_y(ma);
    c.b = rand_y(mb);
    v.push_back(c);
  }
  return v;
}

static void test_converged_vs_brute() {
  const auto cfgs = make_configs(700, 12345u, 1e-4, 1.0);
  const auto cfgs_far = make_configs(500, 777u, 0.5, 8.0);
  std::vector<RefKG> ref(cfgs.size()), ref_far(cfgs_far.size());
  for (size_t i = 0; i < cfgs.size(); ++i) ref[i] = ref_pair(cfgs[i].s, cfgs[i].a, cfgs[i].b);
  for (size_t i = 0; i < cfgs_far.size(); ++i) ref_far[i] = ref_pair(cfgs_far[i].s, cfgs_far[i].a, cfgs_far[i].b);
  // the two references agree where both apply
  double e_refs = 0.0;
  for (const Cfg& c : make_configs(200, 99u, 0.4, 1.2)) {
    const RefKG r1 = ref_images(c.s, c.a, c.b, true), r2 = ref_fourier(c.s, c.a, c.b);
    const double e = std::hypot((double)(r1.ks - r2.ks), (double)(r1.ka - r2.ka)) / std::hypot((double)r2.ks, (double)r2.ka);
    e_refs = std::fmax(e_refs, e);
  }
  std::printf("brute-force references: image sum vs Fourier-Bessel (0.4 <= s <= 1.2): %.2e\n", e_refs);
  check(e_refs < 1e-11, "image-sum and Fourier-Bessel references agree", e_refs, 1e-11);
  for (double tol : {1e-3, 1e-4, 1e-6, 1e-8, 1e-10, 1e-12}) {
    const ConvergedParams cp(tol);
    double emax = 0.0, ek = 0.0;
    for (int pass = 0; pass < 2; ++pass) {
      const auto& cs = pass ? cfgs_far : cfgs;
      const auto& rs = pass ? ref_far : ref;
      for (size_t i = 0; i < cs.size(); ++i) {
        const KernelGrad g =
            converged_kernel(cs[i].s, make_site_dimless(cs[i].a), make_site_dimless(cs[i].b), cp);
        emax = std::fmax(emax, force_err(g, rs[i]));
        ek = std::fmax(ek, std::fabs(g.k - (double)rs[i].k) / std::fabs((double)rs[i].k));
      }
    }
    std::printf("converged tol=%.0e: max rel force err %.2e (1200 configs, s in [1e-4, 8], y down to 5e-4 L); max rel K err %.2e\n",
                tol, emax, ek);
    char buf[96];
    std::snprintf(buf, sizeof buf, "converged method within tol = %.0e", tol);
    check(emax <= tol, buf, emax, tol);
  }
  // switch radius: both series used on either side agree within tol
  for (double sw : {0.65, 0.75, 1.0, 1.25, 1.5}) {
    const ConvergedParams cp(1e-8, sw);
    double e = 0.0;
    for (const Cfg& c0 : make_configs(100, 5u, 0.1, 1.0)) {
      const KernelGrad g1 = converged_kernel(sw * (1 - 1e-12), make_site_dimless(c0.a), make_site_dimless(c0.b), cp);
      const KernelGrad g2 = converged_kernel(sw, make_site_dimless(c0.a), make_site_dimless(c0.b), cp);
      const RefKG r = ref_pair(sw, c0.a, c0.b);
      e = std::fmax(e, std::fmax(force_err(g1, r), force_err(g2, r)));
    }
    char buf[96];
    std::snprintf(buf, sizeof buf, "continuity at s_switch = %.2f (tol 1e-8)", sw);
    check(e <= 1e-8, buf, e, 1e-8);
  }
  // tabulated radial factors (ConvergedParams::build_tables): present for tol >= 1e-9, each
  // factor within its delta of bessel_k01 (dense check, 7 points per interval), the kernel
  // within tol of the brute-force reference and within 0.05 tol of the untabulated series
  for (double tol : {1e-3, 1e-6, 1e-9}) {
    const ConvergedParams cp(tol), cs(tol, kDefaultSwitch, false);
    char buf[112];
    std::snprintf(buf, sizeof buf, "far-field tables built (tol %.0e)", tol);
    check(cp.tab_modes >= 1 && cs.tab_modes == 0, buf, cp.tab_modes, 1);
    double ef = 0.0, dmax = 0.0;
    for (int m = 1; m <= cp.tab_modes; ++m) {
      const auto& t = cp.tab[m - 1];
      for (int i = 0; i < t.n; ++i)
        for (int q = 1; q < 8; ++q) {
          const double sv = t.s0 + (i + q / 8.0) / t.inv_h;
          double k0, k1, t0, t1;
          bessel_k01(m * kPi * sv, k0, k1);
          t.eval(sv, t0, t1);
          dmax = std::fmax(dmax, std::fmax(std::fabs(t0 - k0) / k0, std::fabs(t1 - k1) / k1));
        }
    }
    std::snprintf(buf, sizeof buf, "tabulated K0, K1 within their bound delta = 0.02 tol / C (tol %.0e)", tol);
    check(dmax <= 1.5 * cp.tab_delta && cp.tab_delta <= 0.02 * tol, buf, dmax, 1.5 * cp.tab_delta);
    double eser = 0.0;
    for (const Cfg& c : make_configs(400, 77u, cp.s_switch, 7.9)) {
      const PlateSite sa = make_site_dimless(c.a), sb = make_site_dimless(c.b);
      const KernelGrad g = fourier_bessel_kernel(c.s, sa, sb, cp);
      ef = std::fmax(ef, force_err(g, ref_fourier(c.s, c.a, c.b)));
      const KernelGrad h = fourier_bessel_kernel(c.s, sa, sb, cs);
      const double n = std::hypot(h.dk_ds, h.dk_da), nj = std::hypot(h.dk_ds, h.dk_db);
      eser = std::fmax(eser, std::fmax(std::hypot(g.dk_ds - h.dk_ds, g.dk_da - h.dk_da) / n,
                                       std::hypot(g.dk_ds - h.dk_ds, g.dk_db - h.dk_db) / nj));
    }
    std::printf("far-field tables tol=%.0e: %d modes, factor err %.2e, force err vs reference %.2e, vs series %.2e\n",
                tol, cp.tab_modes, dmax, ef, eser);
    std::snprintf(buf, sizeof buf, "tabulated far field within tol of the reference (tol %.0e)", tol);
    check(ef <= tol, buf, ef, tol);
    std::snprintf(buf, sizeof buf, "tabulated far field within 0.05 tol of the series (tol %.0e)", tol);
    check(eser <= 0.05 * tol, buf, eser, 0.05 * tol);
  }
  // a priori Fourier-Bessel term counts are safe also for adversarial a, b (scan)
  {
    const ConvergedParams cp(1e-6, 0.65);
    double e = 0.0;
    for (double s : {0.65, 0.7, 0.9, 1.2, 1.8, 2.6, 3.7, 5.0})
      for (double a : {5e-4, 0.01, 0.25, 0.5, 0.75, 0.99, 0.9995})
        for (double b : {5e-4, 0.01, 0.25, 0.5, 0.75, 0.99, 0.9995}) {
          const KernelGrad g = fourier_bessel_kernel(s, make_site_dimless(a), make_site_dimless(b), cp);
          e = std::fmax(e, force_err(g, ref_fourier(s, a, b)));
        }
    check(e <= 1e-6, "Fourier-Bessel a-priori truncation on a grid (tol 1e-6)", e, 1e-6);
  }
}

static void test_paper_method() {
  // far-field form (1.5 L < r <= 3 L) against the exact kernel; near field (r <= 1.5 L)
  const auto far = make_configs(2000, 4242u, 1.5, 3.0);
  double efar = 0.0, efar_int = 0.0, efar_pot = 0.0;
  for (const Cfg& c : far) {
    const KernelGrad p = paper_kernel(c.s, c.a, c.b, false, 2, 1.5, 3.0);
    const RefKG r = ref_fourier(c.s, c.a, c.b);
    const double e = force_err(p, r);
    efar = std::fmax(efar, e);
    if (std::fmin(std::fmin(c.a, 1 - c.a), std::fmin(c.b, 1 - c.b)) > 0.015) efar_int = std::fmax(efar_int, e);
    efar_pot = std::fmax(efar_pot, relerr(p.k, (double)r.k));
  }
  std::printf("paper far field (1.5 < r/L <= 3): max rel force err %.3f (all y incl. 5e-4 L), %.3f (y >= 0.015 L); potential %.3f\n",
              efar, efar_int, efar_pot);
  check(efar < 0.10, "paper far-field force within 10 %", efar, 0.10);
  // near field: the relative error of the smaller of the two forces can be large when
  // that force is small (image cancellation), so also report it relative to the larger
  double enear = 0.0, enear_int = 0.0, enear_pair = 0.0, enear1 = 0.0, e2sum = 0.0, e16sum = 0.0;
  int n2 = 0;
  for (const Cfg& c : make_configs(600, 4343u, 1e-3, 1.5)) {
    const KernelGrad p = paper_kernel(c.s, c.a, c.b, false, 2, 1.5, 3.0);
    const RefKG r = ref_pair(c.s, c.a, c.b);
    const double e = force_err(p, r);
    enear = std::fmax(enear, e);
    const bool interior = std::fmin(std::fmin(c.a, 1 - c.a), std::fmin(c.b, 1 - c.b)) > 0.015;
    if (interior) enear_int = std::fmax(enear_int, e);
    if (interior && c.s <= 1.0) enear1 = std::fmax(enear1, e);
    const double big = std::fmax(std::hypot((double)r.ks, (double)r.ka), std::hypot((double)r.ks, (double)r.kb));
    enear_pair = std::fmax(enear_pair, std::fmax(std::hypot(p.dk_ds - (double)r.ks, p.dk_da - (double)r.ka),
                                                 std::hypot(p.dk_ds - (double)r.ks, p.dk_db - (double)r.kb)) / big);
    const KernelGrad p16 = paper_kernel(c.s, c.a, c.b, false, 16, 9, 9);
    e2sum += e * e;
    e16sum += std::pow(force_err(p16, r), 2);
    ++n2;
  }
  std::printf("paper near field N_im=2 (r/L <= 1.5): max rel force err %.2e (all y), %.2e (y >= 0.015 L), %.2e (y >= 0.015 L, r <= L);\n"
              "  relative to the larger force of the pair %.2e; RMS %.2e, with N_im=16 RMS %.2e\n",
              enear, enear_int, enear1, enear_pair, std::sqrt(e2sum / n2), std::sqrt(e16sum / n2));
  check(enear1 < 0.10, "paper near field within 10 % for y >= 0.015 L and r <= L (measured 8.5 %)", enear1, 0.10);
  // the README's A+ truncation ((2n+1) L, n = -N..N) is balanced only next to the plate
  // y = 0; the kernel evaluates the mirror configuration next to y = L, so both plates
  // are treated alike
  double elow = 0.0, ehigh = 0.0;
  for (double s : {0.1, 0.3, 0.5, 0.8, 1.0, 1.3})
    for (double a : {0.015, 0.03, 0.1})
      for (double b : {0.015, 0.05, 0.2}) {
        elow = std::fmax(elow, force_err(paper_kernel(s, a, b, false, 2, 1.5, 3.0), ref_pair(s, a, b)));
        ehigh = std::fmax(ehigh, force_err(paper_kernel(s, 1 - a, 1 - b, false, 2, 1.5, 3.0), ref_pair(s, 1 - a, 1 - b)));
      }
  std::printf("paper near field N_im=2, both particles near y=0: max err %.2e; mirrored near y=L: %.2e\n", elow, ehigh);
  check(elow < 0.03, "paper near field accurate next to y = 0 (< 3 %)", elow, 0.03);
  check(std::fabs(ehigh - elow) <= 1e-9 * elow, "paper near field the same next to both plates", ehigh, elow);
  check(e16sum < 0.01 * e2sum, "paper near field converges with N_im (RMS error drops 10x from 2 to 16)", std::sqrt(e16sum / n2),
        0.1 * std::sqrt(e2sum / n2));
  const KernelGrad z = paper_kernel(3.01, 0.3, 0.6, false, 2, 1.5, 3.0);
  check(z.k == 0 && z.dk_ds == 0 && z.dk_da == 0 && z.dk_db == 0, "paper kernel zero beyond z_c");
}

static void test_symmetry_and_safety() {
  const double L = 2e-3, q1 = 3e-13, q2 = -1.7e-13;
  const PlateSetup ps(L, 30e-6, 60e-6);
  const ConvergedParams cp(1e-8);
  const PaperParams pp;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  double e_swap = 0.0, e_in = 0.0;
  for (int i = 0; i < 500; ++i) {
    const double dx = (U(rng) - 0.5) * 2 * L, dz = (U(rng) - 0.5) * 10 * L, yi = U(rng) * L, yj = U(rng) * L;
    for (int method = 0; method < 2; ++method) {
      const PairForce a = method ? pair_paper(ps, pp, q1, q2, dx, dz, yi, yj) : pair_converged(ps, cp, q1, q2, dx, dz, yi, yj);
      const PairForce b = method ? pair_paper(ps, pp, q2, q1, -dx, -dz, yj, yi) : pair_converged(ps, cp, q2, q1, -dx, -dz, yj, yi);
      const double sc = std::fmax(std::hypot(a.Fi[0], a.Fi[2]), 1e-300);
      e_swap = std::fmax(e_swap, std::hypot(a.Fi[0] + b.Fi[0], a.Fi[2] + b.Fi[2]) / sc);
      e_swap = std::fmax(e_swap, std::fabs(a.Fj[1] - b.Fi[1]) / std::fmax(std::fabs(b.Fi[1]), 1e-300));
      e_in = std::fmax(e_in, std::hypot(a.Fi[0] + a.Fj[0], a.Fi[2] + a.Fj[2]) / sc);
      e_swap = std::fmax(e_swap, relerr(a.K, b.K));
    }
  }
  std::printf("pair symmetry: swapped evaluation %.2e, in-call F_j = -F_i (in-plane) %.2e\n", e_swap, e_in);
  check(e_swap < 1e-12, "in-plane forces equal and opposite, F_j(i,j) = F_i(j,i), K symmetric", e_swap, 1e-12);
  check(e_in == 0.0, "in-call in-plane F_j = -F_i exactly", e_in, 0.0);
  // direction: like charges repel in-plane
  const PairForce rep = pair_converged(ps, cp, q1, q1, 3e-4, 4e-4, 0.4 * L, 0.5 * L);
  check(rep.Fi[0] > 0 && rep.Fi[2] > 0 && relerr(rep.Fi[0] / rep.Fi[2], 0.75) < 1e-12, "in-plane force along e_ij, repulsive");
  // never NaN / inf for hostile inputs
  const double bad[] = {0.0, -1.0, 1e-300, 1e-12, 0.5 * L, L, L + 1e-3, 1e300, NAN, INFINITY, -INFINITY};
  const double dists[] = {0.0, 1e-300, 1e-12, 1e-7, 1e-4, 2.9e-3, 1e-2, 1e300, NAN, INFINITY};
  bool finite = true;
  const PlateSetup ps0(L, 0.0, 0.0);  // no clamping distances given: internal floors
  for (const PlateSetup* P : {&ps, &ps0})
    for (double yi : bad)
      for (double yj : bad)
        for (double d : dists) {
          const PairForce f1 = pair_converged(*P, cp, q1, q2, d, 0.3 * d, yi, yj);
          const PairForce f2 = pair_paper(*P, pp, q1, q2, d, 0.3 * d, yi, yj);
          const SelfForce s1 = self_converged(*P, q1, yi), s2 = self_paper(*P, pp, q1, yi);
          for (const PairForce* f : {&f1, &f2})
            for (int c = 0; c < 3; ++c) finite = finite && std::isfinite(f->Fi[c]) && std::isfinite(f->Fj[c]);
          finite = finite && std::isfinite(f1.K) && std::isfinite(f2.K) && std::isfinite(s1.Fy) && std::isfinite(s1.K) &&
                   std::isfinite(s2.Fy) && std::isfinite(s2.K);
        }
  check(finite, "all outputs finite for y in {0, <0, >L, NaN, inf}, r in {0, NaN, inf, huge}");
  // overlap clamp: two particles at the same point -> evaluated at 3-D distance d_min
  const PairForce ov = pair_converged(ps, cp, q1, q1, 0.0, 0.0, 0.3 * L, 0.3 * L + 1e-5);
  const PairForce ref = pair_converged(ps, cp, q1, q1, std::sqrt(60e-6 * 60e-6 - 1e-10), 0.0, 0.3 * L, 0.3 * L + 1e-5);
  check(ov.Fi[0] == 0.0 && ov.Fi[2] == 0.0 && relerr(ov.Fi[1], ref.Fi[1]) < 1e-14 && relerr(ov.K, ref.K) < 1e-14,
        "overlap: evaluated at d_min, in-plane force 0 for r = 0");
}

static void test_cutoff() {
  const double L = 2e-3;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (double tol : {1e-3, 1e-6, 1e-9}) {
    const double rc = cutoff_radius(tol, L);
    const ConvergedParams cp(1e-8);
    double worst = 0.0, at_rc = 0.0;
    for (int i = 0; i < 3000; ++i) {
      const double s = rc / L * (1.0 + 2.0 * U(rng) * U(rng));
      const double a = U(rng), b = U(rng);
      const KernelGrad g = converged_kernel(s, make_site_dimless(a), make_site_dimless(b), cp);
      worst = std::fmax(worst, std::hypot(g.dk_ds, std::fmax(std::fabs(g.dk_da), std::fabs(g.dk_db))));
    }
    for (double a : {0.0, 0.25, 0.5})
      for (double b : {0.25, 0.5}) {
        const KernelGrad g = converged_kernel(rc / L, make_site_dimless(a), make_site_dimless(b), cp);
        at_rc = std::fmax(at_rc, std::hypot(g.dk_ds, std::fmax(std::fabs(g.dk_da), std::fabs(g.dk_db))));
      }
    std::printf("cutoff tol=%.0e: r_c = %.3f L; max |F|/F0 beyond r_c = %.2e; max at r_c = %.2e\n", tol, rc / L, worst / tol * tol,
                at_rc);
    char buf[96];
    std::snprintf(buf, sizeof buf, "pair force below tol*F0 beyond r_c (tol %.0e)", tol);
    check(worst <= tol, buf, worst, tol);
    std::snprintf(buf, sizeof buf, "cutoff not overly conservative (tol %.0e)", tol);
    check(at_rc >= 0.5 * tol, buf, at_rc, 0.5 * tol);
  }
  check(relerr(cutoff_radius_force(1e-9, 1e-24, L), cutoff_radius(1e-9 / (kCoulomb * 1e-24 / (L * L)), L)) < 1e-15,
        "cutoff_radius_force consistent");
}

// ------------------------------------------------------------------ evaluation server
// stdin lines:  conv L yi yj r tol | paper L yi yj r N_im | self_conv L y | self_paper L y N_im
// stdout: pair -> "Fi_par Fi_y Fj_y K" (q_i = q_j = 1 C, Fi_par along e_ij); self -> "Fy K"
static int eval_server() {
  std::string line;
  while (std::getline(std::cin, line)) {
    std::istringstream is(line);
    std::string m;
    is >> m;
    if (m.empty()) continue;
    if (m == "conv" || m == "paper") {
      double L, yi, yj, r, p;
      is >> L >> yi >> yj >> r >> p;
      const PlateSetup ps(L, 0.0, 0.0);
      PairForce f;
      if (m == "conv") {
        f = pair_converged(ps, ConvergedParams(p), 1.0, 1.0, r, 0.0, yi, yj);
      } else {
        PaperParams pp;
        pp.N_im = static_cast<int>(p);
        f = pair_paper(ps, pp, 1.0, 1.0, r, 0.0, yi, yj);
      }
      std::printf("%.17g %.17g %.17g %.17g\n", f.Fi[0], f.Fi[1], f.Fj[1], f.K);
    } else if (m == "self_conv" || m == "self_paper") {
      double L, y, p = 2;
      is >> L >> y;
      if (m == "self_paper") is >> p;
      const PlateSetup ps(L, 0.0, 0.0);
      PaperParams pp;
      pp.N_im = static_cast<int>(p);
      const SelfForce f = (m == "self_conv") ? self_converged(ps, 1.0, y) : self_paper(ps, pp, 1.0, y);
      std::printf("%.17g %.17g\n", f.Fy, f.K);
    } else {
      std::printf("error unknown method %s\n", m.c_str());
    }
    std::fflush(stdout);
  }
  return 0;
}

int main(int argc, char** argv) {
  if (argc > 1 && std::strcmp(argv[1], "--eval") == 0) return eval_server();
  test_special_functions();
  test_self_image();
  test_site_radius_clamp();
  test_single_plane_and_coulomb();
  test_converged_vs_brute();
  test_paper_method();
  test_symmetry_and_safety();
  test_cutoff();
  return check_summary();
}
