// The mesh far field of two plates (liggghts-plugin/src/electro/plate_mesh.h) against the
// paper method and the converged method's direct sum, side by side in one process, on the
// duct-like configuration of bench/electro_accuracy.py (n charged 60 um particles in a gap
// L = 2 mm, width 1 L, length 40 L, charges 0.2-1 q_sat, 80 % positive; positions from a
// file written by that bench's configuration(), or random here). Each variant: CPU time of an
// evaluation (kernels over a prebuilt pair list, i.e. without the fix's list upkeep, plus the
// mesh), best of `reps`, and the RMS / max error of the total force (pairs + self) against
// the converged method at tol 1e-10 with a 6 L cutoff, relative to the mean total force.
//   g++ -O2 -std=c++17 -I liggghts-plugin/src bench/bench_plate_mesh.cpp -lfftw3 -o /tmp/bench_plate_mesh
//   /tmp/bench_plate_mesh [positions.txt (x y z q per line, m and C)]
#include "electro/force_error.h"
#include "electro/plate_converged.h"
#include "electro/plate_mesh.h"
#include "electro/plate_paper.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <vector>

using namespace tribo::electro;

namespace {
const double Lg = 2e-3, Rad = 30e-6;
struct P {
  double u, w, q;  // dimensionless in-plane, charge / q_sat
  PlateSite site;
};
struct Pr {
  int i, j;
  double du, dw, s;
};
double cpu() { return double(std::clock()) / CLOCKS_PER_SEC; }
// the best CPU time of `reps` calls of f (robust against other load on the machine)
template <class Fn>
double best_cpu(int reps, Fn&& f) {
  double best = 1e300;
  for (int r = 0; r < reps; ++r) {
    const double t0 = cpu();
    f();
    best = std::min(best, cpu() - t0);
  }
  return best;
}

std::vector<Pr> pairs_within(const std::vector<P>& p, double rc) {
  std::vector<int> ord(p.size());
  for (size_t i = 0; i < p.size(); ++i) ord[i] = i;
  std::sort(ord.begin(), ord.end(), [&](int a, int b) { return p[a].w < p[b].w; });
  std::vector<Pr> out;
  for (size_t a = 0; a < ord.size(); ++a)
    for (size_t b = a + 1; b < ord.size(); ++b) {
      const int i = ord[a], j = ord[b];
      const double dw = p[i].w - p[j].w;
      if (-dw >= rc) break;
      const double du = p[i].u - p[j].u, s2 = du * du + dw * dw;
      if (s2 < rc * rc) out.push_back({i, j, du, dw, std::sqrt(s2)});
    }
  return out;
}
// clamped distance of a pair (at least the sum of the radii in 3-D)
double clamp_s(const P& a, const P& b, double s) {
  const double smin = a.site.h + b.site.h, dy = a.site.a - b.site.a;
  return s * s + dy * dy < smin * smin ? std::sqrt(smin * smin - dy * dy) : s;
}
// field F_i / (-kC q_sat^2 / L^2) accumulated from a pair with dimensionless kernel gradient
// (force on i: q_i q_j (dk_ds e_r, dk_da); on j: q_i q_j (-dk_ds e_r, dk_db))
void add(std::vector<double>& F, const std::vector<P>& p, const Pr& pr, double ks, double ka, double kb) {
  const double qq = p[pr.i].q * p[pr.j].q;
  const double eu = pr.s > 0 ? pr.du / pr.s : 0.0, ew = pr.s > 0 ? pr.dw / pr.s : 0.0;
  F[3 * pr.i] += qq * ks * eu;
  F[3 * pr.i + 1] += qq * ks * ew;
  F[3 * pr.i + 2] += qq * ka;
  F[3 * pr.j] -= qq * ks * eu;
  F[3 * pr.j + 1] -= qq * ks * ew;
  F[3 * pr.j + 2] += qq * kb;
}
// F (the self terms) plus the pairs of pl, kernel(pair) giving each one's KernelGrad
template <class K>
std::vector<double> pair_sum(const std::vector<P>& p, const std::vector<Pr>& pl, std::vector<double> F, K&& kernel) {
  for (const Pr& pr : pl) {
    const KernelGrad g = kernel(pr);
    add(F, p, pr, g.dk_ds, g.dk_da, g.dk_db);
  }
  return F;
}
}  // namespace

int main(int argc, char** argv) {
  std::vector<P> p;
  const double Wd = 1.0, Len = 40.0;
  const PlateSetup ps(Lg);
  if (argc > 1) {
    std::ifstream in(argv[1]);
    double x, y, z, q;
    while (in >> x >> y >> z >> q) {
      P a;
      a.u = (x + 1e-3) / Lg;
      a.w = z / Lg;
      a.q = q / 3.05e-13;
      a.site = make_site(ps, y, Rad);
      p.push_back(a);
    }
  } else {
    std::mt19937_64 rng(1);
    std::uniform_real_distribution<double> U(0, 1);
    for (int i = 0; i < 5000; ++i) {
      P a;
      a.u = Rad / Lg + (1 - 2 * Rad / Lg) * U(rng);
      a.w = Len * U(rng);
      a.q = (U(rng) < 0.8 ? 1 : -1) * (0.2 + 0.8 * U(rng));
      a.site = make_site(ps, Lg * (Rad / Lg + (1 - 2 * Rad / Lg) * U(rng)), Rad);
      p.push_back(a);
    }
  }
  const size_t n = p.size();
  std::vector<double> self(3 * n, 0.0), selfp(3 * n, 0.0);
  for (size_t i = 0; i < n; ++i) {
    self[3 * i + 2] = p[i].q * p[i].q * self_kernel_exact(p[i].site.a).dk_da;
    selfp[3 * i + 2] = p[i].q * p[i].q * paper_kernel(0.0, p[i].site, p[i].site, true, 2, 1.5, 3.0).dk_da;
  }
  // reference
  auto converged = [&](const ConvergedParams& cp) {
    return [&p, cp](const Pr& pr) {
      return converged_kernel(clamp_s(p[pr.i], p[pr.j], pr.s), p[pr.i].site, p[pr.j].site, cp);
    };
  };
  const std::vector<double> R = pair_sum(p, pairs_within(p, 6.0), self, converged(ConvergedParams(1e-10)));
  const int reps = 5;
  double t_paper = 0.0;
  auto report = [&](const char* name, double t, const std::vector<double>& F, size_t npairs) {
    double rms, mx;
    force_errors(F, R, rms, mx);
    std::printf("%-44s CPU %7.2f ms  / paper %.3f  RMS %.2e  max %.2e  pairs %zu\n", name, t * 1e3,
                t_paper > 0 ? t / t_paper : 1.0, rms, mx, npairs);
    std::fflush(stdout);
  };
  // paper method, N_im 2, z_c 3 L
  {
    const std::vector<Pr> pl = pairs_within(p, 3.0);
    std::vector<double> F;
    const double best = best_cpu(reps, [&] {
      F = pair_sum(p, pl, selfp, [&](const Pr& pr) {
        return paper_kernel(clamp_s(p[pr.i], p[pr.j], pr.s), p[pr.i].site, p[pr.j].site, false, 2, 1.5, 3.0);
      });
    });
    t_paper = best;
    report("paper N_im=2 z_c=3L", best, F, pl.size());
  }
  // converged, direct sum
  for (auto [tol, rc] : {std::pair<double, double>{1e-3, 1.78}, {1e-6, 4.10}}) {
    const std::vector<Pr> pl = pairs_within(p, rc);
    const auto kernel = converged(ConvergedParams(tol));
    std::vector<double> F;
    const double best = best_cpu(reps, [&] { F = pair_sum(p, pl, self, kernel); });
    char nm[96];
    std::snprintf(nm, sizeof nm, "converged tol %g cutoff %g L", tol, rc);
    report(nm, best, F, pl.size());
  }
  // mesh far field + direct part within s_d
  struct V {
    double tol, eps, sd, hf;
  };
  for (const V& v : {V{1e-3, 1e-3, 0.5, 1.0}, V{1e-3, 3e-3, 0.5, 1.0}, V{1e-3, 1e-2, 0.5, 1.0}, V{1e-3, 3e-3, 0.4, 1.0},
                     V{1e-3, 3e-3, 0.6, 1.0}, V{1e-4, 1e-4, 0.8, 1.0}}) {
    const ConvergedParams cp(v.tol);
    PlateMesh pm;
    PlateMeshConfig cfg;
    cfg.lo[0] = 0.0;
    cfg.hi[0] = Wd;
    cfg.lo[1] = -0.01 * Len;
    cfg.hi[1] = 1.01 * Len;
    cfg.s_direct = v.sd;
    cfg.eps = v.eps;
    cfg.h_factor = v.hf;
    const double ts = cpu();
    if (!pm.setup(cfg)) continue;
    const double t_setup = cpu() - ts;
    const std::vector<Pr> pl = pairs_within(p, v.sd);
    std::vector<double> F;
    double bm = 1e9;
    const double best = best_cpu(reps, [&] {
      const double t0 = cpu();
      F = self;
      pm.clear();
      for (size_t j = 0; j < n; ++j) pm.assign(p[j].u, p[j].w, p[j].site.sa, p[j].site.ca, p[j].q);
      pm.solve();
      for (size_t i = 0; i < n; ++i) {
        double g[3];
        pm.gradient(p[i].u, p[i].w, p[i].site.sa, p[i].site.ca, p[i].q, g);
        F[3 * i] += p[i].q * g[0];
        F[3 * i + 1] += p[i].q * g[1];
        F[3 * i + 2] += p[i].q * g[2];
      }
      const double t1 = cpu();
      for (const Pr& pr : pl) {
        const P &a = p[pr.i], &b = p[pr.j];
        const KernelGrad g = converged_kernel(clamp_s(a, b, pr.s), a.site, b.site, cp);
        double k3[3];
        pm.near_correction(pr.s, a.site.sa, a.site.ca, b.site.sa, b.site.ca, k3);
        add(F, p, pr, g.dk_ds - k3[0], g.dk_da - k3[1], g.dk_db - k3[2]);
      }
      bm = std::min(bm, t1 - t0);
    });
    char nm[160];
    std::snprintf(nm, sizeof nm, "mesh tol %g eps %g s_d %g h x%g (M %d, %dx%d)", v.tol, v.eps, v.sd, v.hf, pm.modes(),
                  pm.fft_n(0), pm.fft_n(1));
    report(nm, best, F, pl.size());
    std::printf("    of which mesh %.2f ms, setup %.1f ms\n", bm * 1e3, t_setup * 1e3);
  }
  return 0;
}
