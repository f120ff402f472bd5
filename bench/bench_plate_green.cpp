// Benchmark of the plates' kernels (liggghts-plugin/src/electro/plate_paper.h, plate_converged.h)
// on a duct-like configuration.
//
//   g++ -O2 -std=c++17 -I liggghts-plugin/src bench/bench_plate_green.cpp -o /tmp/bench_plate_green
//   /tmp/bench_plate_green [n_particles=3000] [seed=1] [wall_fraction=0]
// wall_fraction: share of particles placed within one diameter of a wall (y in [R, 3R] or
// [L-3R, L-R]), as charged particles accumulate there (duct paper, Fig. 2).
//
// Scene: square duct L = Lx = 2 mm (conducting plates y = 0, y = L), length 40 L, particles
// of diameter 60 um uniformly placed (centres at least one radius from the walls), charges
// q = q_sat U(0.5, 1), q_sat = 3.05e-13 C (same sign). Half neighbour list of all pairs with
// axial separation below 8 L.
// Reference: per pair an independent brute force (long double image sum with 2 x 3001
// image pairs + Euler-Maclaurin tail for r < 0.5 L, Fourier-Bessel series with
// std::cyl_bessel_k otherwise) on a random sample of pairs; per particle the converged
// method at tol 1e-12 (validated against the brute force in the same run) summed over all
// pairs plus the exact self-image force.
// Printed: ns per pair (sum over chunks of 20000 pairs of the best of 9 timings), per-pair relative force error
// |F_i - F_i,ref| / |F_i,ref| (RMS and max) and per-particle net-force error.
#include "electro/coulomb.h"
#include "electro/plate_converged.h"
#include "electro/plate_paper.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>
#include <string>
#include <vector>

using namespace tribo::electro;
using ld = long double;

namespace {

const double L = 2e-3, Lx = 2e-3, Dp = 60e-6, R = 30e-6, qsat = 3.05e-13;

struct Particle {
  double x, y, z, q;
};
struct Pair {
  int i, j;
  double dx, dz, r;
};

// ---------------- brute-force reference (independent of the header) ----------------
struct Ref {
  ld ks, ka;
};
Ref ref_images(ld s, ld a, ld b, int M = 3000) {
  const ld u = a - b, v = a + b;
  auto add = [&](ld z, ld w, Ref& acc) {
    const ld q = 1.0L / std::sqrt(s * s + z * z), q3 = q * q * q;
    acc.ks += w * (-s * q3);
    acc.ka += w * (-z * q3);
  };
  Ref acc{0, 0};
  for (int n = -M; n <= M; ++n) {
    add(u + 2 * (ld)n, 1, acc);
    add(v + 2 * (ld)n, -1, acc);
  }
  // tail n > M: closed-form integral of the derivatives minus g(M)/2 (g(M) ~ 1e-11 ab)
  auto W = [&](ld A) { return 1.0L / std::sqrt(s * s + A * A); };
  auto P = [&](ld A) { return A + std::sqrt(s * s + A * A); };
  const ld A1 = v + 2 * (ld)M, A2 = 2 * (ld)M - v, A3 = u + 2 * (ld)M, A4 = 2 * (ld)M - u;
  acc.ks += 0.5L * s * (W(A1) / P(A1) + W(A2) / P(A2) - W(A3) / P(A3) - W(A4) / P(A4));
  acc.ka += 0.5L * (W(A1) - W(A2) - W(A3) + W(A4));
  Ref g{0, 0};
  add(u + 2 * (ld)M, 1, g);
  add(u - 2 * (ld)M, 1, g);
  add(v + 2 * (ld)M, -1, g);
  add(v - 2 * (ld)M, -1, g);
  acc.ks -= g.ks / 2;
  acc.ka -= g.ka / 2;
  return acc;
}
Ref ref_fourier(ld s, ld a, ld b) {
  const ld pi = 3.141592653589793238462643383279502884L;
  Ref r{0, 0};
  for (int m = 1; m < 400; ++m) {
    const ld x = m * pi * s, K0 = std::cyl_bessel_k(0.0L, x), K1 = std::cyl_bessel_k(1.0L, x);
    r.ks += -4 * pi * m * std::sin(m * pi * a) * std::sin(m * pi * b) * K1;
    r.ka += 4 * pi * m * std::cos(m * pi * a) * std::sin(m * pi * b) * K0;
    if (m * K1 < 1e-30L * std::fabs(r.ks)) break;
  }
  return r;
}
Ref ref_pair(double s, double a, double b) { return s < 0.5 ? ref_images(s, a, b) : ref_fourier(s, a, b); }

// Best-of-many timing: the pair set is cut into chunks of <= 20000 pairs; each chunk is
// timed `reps` times and the minimum kept (robust against other load on the machine).
template <class F>
double time_ns_per_pair(const std::vector<Pair>& pairs, F&& f, int reps = 9) {
  if (pairs.empty()) return 0.0;
  const size_t chunk = 20000;
  double total = 0.0;
  double sink = 0.0;
  for (size_t c0 = 0; c0 < pairs.size(); c0 += chunk) {
    const size_t c1 = std::min(pairs.size(), c0 + chunk);
    double best = 1e300;
    for (int rep = 0; rep < reps; ++rep) {
      const auto t0 = std::chrono::steady_clock::now();
      for (size_t k = c0; k < c1; ++k) sink += f(pairs[k]);
      const auto t1 = std::chrono::steady_clock::now();
      best = std::min(best, std::chrono::duration<double, std::nano>(t1 - t0).count());
    }
    total += best;
  }
  if (sink == 1.234567) std::printf(" ");
  return total / pairs.size();
}

}  // namespace

int main(int argc, char** argv) {
  const int np = argc > 1 ? std::atoi(argv[1]) : 3000;
  const unsigned seed = argc > 2 ? static_cast<unsigned>(std::atoi(argv[2])) : 1u;
  const double wall_fraction = argc > 3 ? std::atof(argv[3]) : 0.0;
  const double Lz = 40 * L, zrange = 8 * L;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::vector<Particle> P(np);
  for (Particle& p : P) {
    p.x = R + (Lx - 2 * R) * U(rng);
    p.y = R + (L - 2 * R) * U(rng);
    if (U(rng) < wall_fraction) p.y = (U(rng) < 0.5) ? R + 2 * R * U(rng) : L - R - 2 * R * U(rng);
    p.z = Lz * U(rng);
    p.q = qsat * (0.5 + 0.5 * U(rng));
  }
  std::sort(P.begin(), P.end(), [](const Particle& a, const Particle& b) { return a.z < b.z; });
  std::vector<Pair> pairs;
  for (int i = 0; i < np; ++i)
    for (int j = i + 1; j < np && P[j].z - P[i].z < zrange; ++j) {
      const double dx = P[i].x - P[j].x, dz = P[i].z - P[j].z;
      pairs.push_back({i, j, dx, dz, std::sqrt(dx * dx + dz * dz)});
    }
  const PlateSetup ps(L, R, Dp);
  std::vector<PlateSite> site(np);
  for (int i = 0; i < np; ++i) site[i] = make_site(ps, P[i].y);
  std::printf("duct L = Lx = %.1f mm, length %.0f L, %d particles (d = %.0f um, q = q_sat U(0.5,1), %.0f %% within one diameter of a wall),\n"
              "%zu pairs with |dz| < %.0f L\n",
              L * 1e3, Lz / L, np, Dp * 1e6, 100 * wall_fraction, pairs.size(), zrange / L);
  auto sub = [&](double rmax) {
    std::vector<Pair> v;
    for (const Pair& p : pairs)
      if (p.r <= rmax) v.push_back(p);
    return v;
  };

  // ---------------- per-pair accuracy on a random sample
  std::vector<Pair> sample;
  {
    std::vector<Pair> tmp = pairs;
    std::shuffle(tmp.begin(), tmp.end(), rng);
    // half uniform over the list, half with r < 1.5 L (the expensive near field)
    for (const Pair& p : tmp)
      if (sample.size() < 2000) sample.push_back(p);
    int added = 0;
    for (const Pair& p : tmp)
      if (p.r < 1.5 * L && added < 2000) sample.push_back(p), ++added;
  }
  std::vector<Ref> ref(sample.size());
  for (size_t k = 0; k < sample.size(); ++k) {
    const Pair& p = sample[k];
    ref[k] = ref_pair(std::max(p.r / L, 1e-9), ps.clamp_a(P[p.i].y), ps.clamp_a(P[p.j].y));
  }
  struct Err {
    double rms, max;
    int n;
  };
  auto pair_err = [&](const std::function<KernelGrad(const Pair&)>& f, double rmax) {
    double s2 = 0.0, mx = 0.0;
    int n = 0;
    for (size_t k = 0; k < sample.size(); ++k) {
      const Pair& p = sample[k];
      if (p.r > rmax) continue;
      const KernelGrad g = f(p);
      const double e = std::hypot(g.dk_ds - (double)ref[k].ks, g.dk_da - (double)ref[k].ka) /
                       std::hypot((double)ref[k].ks, (double)ref[k].ka);
      s2 += e * e;
      mx = std::max(mx, e);
      ++n;
    }
    return Err{std::sqrt(s2 / std::max(n, 1)), mx, n};
  };

  // ---------------- per-particle net force (pairs + self)
  const int nsel = std::min(np, 300);
  std::vector<int> sel(nsel);
  for (int k = 0; k < nsel; ++k) sel[k] = (k * 7919) % np;
  const ConvergedParams cp_ref(1e-12);
  std::vector<std::vector<double>> Fnet_ref(np, std::vector<double>(3, 0.0));
  auto accumulate = [&](const std::function<PairForce(const Pair&)>& f, double rmax,
                        const std::function<double(int)>& self, std::vector<std::vector<double>>& F) {
    for (auto& v : F) v.assign(3, 0.0);
    for (const Pair& p : pairs) {
      if (p.r > rmax) continue;
      const PairForce pf = f(p);
      for (int c = 0; c < 3; ++c) {
        F[p.i][c] += pf.Fi[c];
        F[p.j][c] += pf.Fj[c];
      }
    }
    for (int i = 0; i < np; ++i) F[i][1] += self(i);
  };
  accumulate([&](const Pair& p) { return pair_converged(ps, cp_ref, P[p.i].q, P[p.j].q, p.dx, p.dz, site[p.i], site[p.j]); },
             1e300, [&](int i) { return self_exact(ps, P[i].q, P[i].y).Fy; }, Fnet_ref);
  auto net_err = [&](const std::vector<std::vector<double>>& F) {
    double s2 = 0.0, mx = 0.0;
    for (int i : sel) {
      const double e = std::sqrt(std::pow(F[i][0] - Fnet_ref[i][0], 2) + std::pow(F[i][1] - Fnet_ref[i][1], 2) +
                                 std::pow(F[i][2] - Fnet_ref[i][2], 2)) /
                       std::sqrt(std::pow(Fnet_ref[i][0], 2) + std::pow(Fnet_ref[i][1], 2) + std::pow(Fnet_ref[i][2], 2));
      s2 += e * e;
      mx = std::max(mx, e);
    }
    return Err{std::sqrt(s2 / nsel), mx, nsel};
  };
  // reference check: converged 1e-12 vs brute force on the sample
  {
    const Err e = pair_err([&](const Pair& p) {
      const detail::PairGeom g = detail::pair_geom_sites(ps, p.dx, p.dz, site[p.i].a, site[p.j].a);
      return converged_kernel(g.s, site[p.i], site[p.j], cp_ref);
    }, 1e300);
    std::printf("per-particle reference (converged tol 1e-12) vs brute force on %d sampled pairs: max rel err %.1e\n\n", e.n, e.max);
  }
  // in-plane force only: fraction of the net force carried by the self-image term
  {
    double fs = 0.0, ft = 0.0;
    for (int i : sel) {
      fs += std::fabs(self_exact(ps, P[i].q, P[i].y).Fy);
      ft += std::sqrt(std::pow(Fnet_ref[i][0], 2) + std::pow(Fnet_ref[i][1], 2) + std::pow(Fnet_ref[i][2], 2));
    }
    std::printf("mean |self-image force| / mean |net force| = %.2f\n\n", fs / ft);
  }

  std::printf("%-44s %9s %9s %10s %10s %10s %10s %10s\n", "method / knob", "ns/pair", "ns/pair", "pair err", "pair err",
              "pairs", "net err", "net err");
  std::printf("%-44s %9s %9s %10s %10s %10s %10s %10s\n", "", "own set", "r<=3L", "RMS", "max", "evaluated", "RMS", "max");
  const std::vector<Pair> common = sub(3 * L);
  std::vector<std::vector<double>> F(np, std::vector<double>(3, 0.0));

  auto row = [&](const std::string& name, double rcut, const std::function<PairForce(const Pair&)>& fp,
                 const std::function<KernelGrad(const Pair&)>& fk, const std::function<double(int)>& self) {
    const std::vector<Pair> own = sub(rcut);
    const double t_own = time_ns_per_pair(own, [&](const Pair& p) { const PairForce f = fp(p); return f.Fi[0] + f.Fi[1] + f.Fj[1]; });
    const double t_3 = time_ns_per_pair(common, [&](const Pair& p) { const PairForce f = fp(p); return f.Fi[0] + f.Fi[1] + f.Fj[1]; });
    const Err pe = pair_err(fk, rcut);
    accumulate(fp, rcut, self, F);
    const Err ne = net_err(F);
    std::printf("%-44s %9.1f %9.1f %10.2e %10.2e %10zu %10.2e %10.2e\n", name.c_str(), t_own, t_3, pe.rms, pe.max, own.size(), ne.rms,
                ne.max);
  };
  auto geom = [&](const Pair& p) { return detail::pair_geom_sites(ps, p.dx, p.dz, site[p.i].a, site[p.j].a); };

  // paper method
  for (int nim : {1, 2, 3, 5, 10})
    for (double zc : {2.0, 3.0}) {
      if (nim != 2 && zc != 3.0) continue;
      PaperParams pp;
      pp.N_im = nim;
      pp.z_c_over_L = zc;
      char name[96];
      std::snprintf(name, sizeof name, "paper N_im=%d z_ff=1.5L z_c=%.0fL", nim, zc);
      row(name, zc * L,
          [&](const Pair& p) { return pair_paper(ps, pp, P[p.i].q, P[p.j].q, p.dx, p.dz, P[p.i].y, P[p.j].y); },
          [&](const Pair& p) { const auto g = geom(p); return paper_kernel(g.s, g.a, g.b, false, pp.N_im, 1.5, zc); },
          [&](int i) { return self_paper(ps, pp, P[i].q, P[i].y).Fy; });
    }
  {
    PaperParams pp;
    row("paper N_im=2 z_c=3L, cached sin/cos (sites)", 3 * L,
        [&](const Pair& p) { return pair_paper(ps, pp, P[p.i].q, P[p.j].q, p.dx, p.dz, site[p.i], site[p.j]); },
        [&](const Pair& p) { const auto g = geom(p); return paper_kernel(g.s, site[p.i], site[p.j], false, 2, 1.5, 3.0); },
        [&](int i) { return self_paper(ps, pp, P[i].q, P[i].y).Fy; });
  }
  // converged method
  for (double tol : {1e-3, 1e-4, 1e-6, 1e-8, 1e-10}) {
    const ConvergedParams cp_tab(tol);
    // variant 3: the series without tables at the former switch 1.25 (the method before the tables)
    const ConvergedParams cp_series(tol, 1.25, false);
    const double rc = cutoff_radius(tol, L);
    for (int variant = 0; variant < 4; ++variant) {
      const double rcut = variant == 2 ? 3 * L : rc;
      if (variant == 2 && tol != 1e-6) continue;
      const ConvergedParams& cp = variant == 3 ? cp_series : cp_tab;
      char name[96];
      if (variant == 3)
        std::snprintf(name, sizeof name, "converged tol=%.0e r_c=%.2fL (sites, series 1.25)", tol, rc / L);
      else if (variant == 0)
        std::snprintf(name, sizeof name, "converged tol=%.0e r_c=%.2fL (sites)", tol, rc / L);
      else if (variant == 1)
        std::snprintf(name, sizeof name, "converged tol=%.0e r_c=%.2fL (y only)", tol, rc / L);
      else
        std::snprintf(name, sizeof name, "converged tol=%.0e cut at 3L (sites)", tol);
      row(name, rcut,
          variant == 1
              ? std::function<PairForce(const Pair&)>(
                    [&](const Pair& p) { return pair_converged(ps, cp, P[p.i].q, P[p.j].q, p.dx, p.dz, P[p.i].y, P[p.j].y); })
              : std::function<PairForce(const Pair&)>(
                    [&](const Pair& p) { return pair_converged(ps, cp, P[p.i].q, P[p.j].q, p.dx, p.dz, site[p.i], site[p.j]); }),
          [&](const Pair& p) { const auto g = geom(p); return converged_kernel(g.s, site[p.i], site[p.j], cp); },
          [&](int i) { return self_exact(ps, P[i].q, P[i].y).Fy; });
    }
  }
  // per-pair accuracy of the paper method by distance band (the pages quote it per pair):
  // relative error of the force on i, |F_i - F_i,ref| / |F_i,ref|, over the sampled pairs
  {
    const double bands[] = {0.0, 0.5, 1.0, 1.5, 2.0, 3.0};
    std::printf("\nper-pair relative force error by band of r/L (sampled pairs, brute-force reference):\n%-28s", "method");
    for (int b = 0; b + 1 < 6; ++b) std::printf("      [%.1f,%.1f) median/RMS/p95/max    ", bands[b], bands[b + 1]);
    std::printf("\n");
    for (int nim : {2, 5}) {
      PaperParams pp;
      pp.N_im = nim;
      std::printf("paper N_im=%-2d z_ff=1.5 z_c=3 ", nim);
      for (int b = 0; b + 1 < 6; ++b) {
        std::vector<double> e;
        for (size_t k = 0; k < sample.size(); ++k) {
          const Pair& p = sample[k];
          if (p.r < bands[b] * L || p.r >= bands[b + 1] * L) continue;
          const auto g = geom(p);
          const KernelGrad kg = paper_kernel(g.s, g.a, g.b, false, pp.N_im, 1.5, 3.0);
          e.push_back(std::hypot(kg.dk_ds - (double)ref[k].ks, kg.dk_da - (double)ref[k].ka) /
                      std::hypot((double)ref[k].ks, (double)ref[k].ka));
        }
        std::sort(e.begin(), e.end());
        double s2 = 0.0;
        for (double v : e) s2 += v * v;
        const size_t n = e.size();
        if (n == 0) {
          std::printf("  %38s", "-");
          continue;
        }
        std::printf("  %8.1e %8.1e %8.1e %8.1e (%4zu)", e[n / 2], std::sqrt(s2 / n), e[std::min(n - 1, (size_t)(0.95 * n))],
                    e[n - 1], n);
      }
      std::printf("\n");
    }
  }
  // cost by distance band and switch radius (tol 1e-6, sites)
  std::printf("\nconverged tol=1e-6, ns/pair by band of r/L, for several switch radii (sites):\n%-12s", "s_switch");
  const double bands[] = {0.0, 0.5, 1.0, 1.5, 2.0, 3.0, 5.0};
  for (int b = 0; b + 1 < 7; ++b) std::printf("  [%.1f,%.1f)", bands[b], bands[b + 1]);
  std::printf("   r<=3L  r<=r_c\n");
  auto by_band = [&](const auto& f) {   // ns/pair of f in each band of r/L
    for (int b = 0; b + 1 < 7; ++b) {
      std::vector<Pair> v;
      for (const Pair& p : pairs)
        if (p.r >= bands[b] * L && p.r < bands[b + 1] * L) v.push_back(p);
      std::printf("  %9.1f", time_ns_per_pair(v, f));
    }
  };
  for (double sw : {0.65, 0.75, 0.9, 1.0, 1.1, 1.25, 1.5}) {
    const ConvergedParams cp(1e-6, sw);
    std::printf("%-12.2f", sw);
    auto f = [&](const Pair& p) {
      const PairForce pf = pair_converged(ps, cp, P[p.i].q, P[p.j].q, p.dx, p.dz, site[p.i], site[p.j]);
      return pf.Fi[0] + pf.Fi[1] + pf.Fj[1];
    };
    by_band(f);
    std::printf("  %6.1f  %6.1f\n", time_ns_per_pair(common, f), time_ns_per_pair(sub(cutoff_radius(1e-6, L)), f));
  }
  {
    PaperParams pp;
    std::printf("%-12s", "paper N=2");
    auto f = [&](const Pair& p) {
      const PairForce pf = pair_paper(ps, pp, P[p.i].q, P[p.j].q, p.dx, p.dz, P[p.i].y, P[p.j].y);
      return pf.Fi[0] + pf.Fi[1] + pf.Fj[1];
    };
    by_band(f);
    std::printf("  %6.1f\n", time_ns_per_pair(common, f));
  }
  std::printf("\nself term (per particle): closed form %.1f ns, paper N_im=2 %.1f ns\n",
              time_ns_per_pair(pairs, [&](const Pair& p) { return self_exact(ps, P[p.i].q, P[p.i].y).Fy; }),
              time_ns_per_pair(pairs, [&](const Pair& p) { return self_paper(ps, PaperParams(), P[p.i].q, P[p.i].y).Fy; }));
  return 0;
}
