#include "coupling_physics.h"

#include <algorithm>
#include <cmath>

namespace tribocpl {

void Grid::set(const double *g) {
  for (int a = 0; a < 3; ++a) {
    lo[a] = g[a];
    hi[a] = g[3 + a];
    n[a] = (long)std::llround(g[6 + a]);
    h[a] = (hi[a] - lo[a]) / (double)n[a];
  }
  ncell = n[0] * n[1] * n[2];
}

namespace {
// fraction of a sphere's volume beyond a plane at distance t r from its centre, 0 <= t <= 1
double cap_fraction(double t) { return (1.0 - t) * (1.0 - t) * (2.0 + t) / 4.0; }
}  // namespace

void deposit(const Grid &g, const double x[3], double r, VoidModel model, Stencil &s) {
  double f[3], frac[3], q[3];
  long i0[3], side[3];
  for (int a = 0; a < 3; ++a) {
    f[a] = (x[a] - g.lo[a]) / g.h[a];
    i0[a] = (long)std::floor(f[a]);
  }
  if (model == CENTRE) {
    const long c = g.flat(i0[0], i0[1], i0[2]);
    s.located = c >= 0;
    s.m = s.located ? 1 : 0;
    s.cell[0] = c;
    s.w[0] = 1.0;
    return;
  }
  // per axis: the factor of the own cell (bit 0) and of the neighbour across the nearer face
  // (bit 1), and their grid index along the axis (-1 outside); corner b = bits (x, y, z).  Only
  // the corners with a weight are kept: along an axis the neighbour has one if it is in the grid
  // and the sphere crosses the face (q > 0); the own cell's factor is at least 1/2.
  double fa[3][2];
  long ia[3][2];
  int nb[3];
  for (int a = 0; a < 3; ++a) {
    frac[a] = f[a] - (double)i0[a];
    double dlo = frac[a] * g.h[a], dhi = (1.0 - frac[a]) * g.h[a];
    side[a] = dlo < dhi ? -1 : 1;
    double dist = std::min(dlo, dhi);
    q[a] = cap_fraction(std::min(std::max(dist / r, 0.0), 1.0));
    fa[a][0] = 1.0 - q[a];
    fa[a][1] = q[a];
    for (int bit = 0; bit < 2; ++bit) {
      long i = i0[a] + side[a] * bit;
      ia[a][bit] = i >= 0 && i < g.n[a] ? i : -1;
    }
    nb[a] = q[a] > 0.0 && ia[a][1] >= 0 ? 2 : 1;
  }
  s.m = 0;
  // located: the own cell (corner 0, weight >= 1/8) is in the grid
  s.located = ia[0][0] >= 0 && ia[1][0] >= 0 && ia[2][0] >= 0;
  if (!s.located) return;
  double wsum = 0.0;
  for (int bz = 0; bz < nb[2]; ++bz)
    for (int by = 0; by < nb[1]; ++by)
      for (int bx = 0; bx < nb[0]; ++bx) {
        const double w = fa[0][bx] * fa[1][by] * fa[2][bz];
        if (w == 0.0) continue;   // underflow
        s.cell[s.m] = (ia[2][bz] * g.n[1] + ia[1][by]) * g.n[0] + ia[0][bx];   // Grid::flat
        s.w[s.m++] = w;
        wsum += w;
      }
  for (int b = 0; b < s.m; ++b) s.w[b] /= wsum;
}

namespace {
// Beetstra et al. (2007): the fluid force over 3 pi mu d U (U = eps |u - v|)
double bvk_F(double phi, double re) {
  re = std::max(re, 1e-30);
  return 10.0 * phi / ((1 - phi) * (1 - phi)) + (1 - phi) * (1 - phi) * (1 + 1.5 * std::sqrt(phi)) +
         0.413 * re / (24.0 * (1 - phi) * (1 - phi)) *
             (1.0 / (1 - phi) + 3 * phi * (1 - phi) + 8.4 * std::pow(re, -0.343)) /
             (1 + std::pow(10.0, 3 * phi) * std::pow(re, -(1 + 4 * phi) / 2));
}
}  // namespace

double drag_ka(DragLaw law, double eps, double d, double rho, double mu, double w, double dmean) {
  const double pi = 3.14159265358979323846;
  double vp = pi / 6.0 * d * d * d;
  switch (law) {
    case GIDASPOW: {
      if (eps < 0.8) return vp * (150.0 * (1.0 - eps) * mu / (eps * d * d) + 1.75 * rho * w / d);
      double re = eps * rho * w * d / mu;
      double cdw = re < 1000.0 ? 24.0 * mu / (eps * rho * d) * (1.0 + 0.15 * std::pow(re, 0.687)) : 0.44 * w;
      return vp * (0.75 * cdw * eps * rho / d * std::pow(eps, -2.65));
    }
    case SYAMLAL: {
      double re = rho * d * w / mu;
      double a = std::pow(eps, 4.14);
      double b = eps <= 0.85 ? 0.8 * std::pow(eps, 1.28) : std::pow(eps, 2.65);
      double vr = 0.5 * (a - 0.06 * re + std::sqrt((0.06 * re) * (0.06 * re) + 0.12 * re * (2 * b - a) + a * a));
      double s = 0.63 * std::sqrt(w) + 4.8 * std::sqrt(vr * mu / (rho * d));
      return vp * 0.75 * eps * rho * (s * s) / (vr * vr * d);
    }
    case BVK:
      return 3 * pi * mu * d * eps * eps * bvk_F(1.0 - eps, eps * rho * w * d / mu);
    case BVK_POLY: {
      // the polydisperse factor, y = d / <d>_32, Re on <d>_32
      double phi = 1.0 - eps, y = d / dmean;
      double P = (1 - phi) * y + phi * y * y + 0.064 * (1 - phi) * y * y * y;
      return 3 * pi * mu * d * eps * eps * bvk_F(phi, eps * rho * w * dmean / mu) * P;
    }
    case DIFELICE: {
      double re = std::max(eps * rho * w * d / mu, 1e-300);
      double l = 1.5 - std::log10(re);
      double zeta = 3.7 - 0.65 * std::exp(-0.5 * l * l);
      return 3 * pi * mu * d * std::pow(eps, 2.0 - zeta);
    }
  }
  return 0.0;
}

bool drag_law(const std::string &name, DragLaw &law) {
  const char *names[] = {"gidaspow", "syamlal", "bvk", "difelice", "bvk-poly"};
  for (int k = 0; k < 5; ++k)
    if (name == names[k]) {
      law = (DragLaw)k;
      return true;
    }
  return false;
}

bool void_model(const std::string &name, VoidModel &model) {
  if (name == "centre") model = CENTRE;
  else if (name == "divided") model = DIVIDED;
  else return false;
  return true;
}

}  // namespace tribocpl
