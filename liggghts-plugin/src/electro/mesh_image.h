// mesh_image.h -- the nearest point of a static triangle mesh to a particle, for the image
// force of a grounded wall given as an STL mesh (disperser paper Eq. 18 with r_is the
// distance to the nearest wall point): closest point on a triangle (Ericson, Real-Time
// Collision Detection, 5.1.5) and a uniform grid of the triangles' bounding boxes.
// Header-only, C++17, no LIGGGHTS dependency; used by fix electro/coulomb.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace tribo {
namespace electro {

// Closest point c of triangle (a, b, c) to p; returns the squared distance.
inline double closest_point_on_triangle(const double p[3], const double a[3], const double b[3],
                                        const double c[3], double out[3]) {
  double ab[3], ac[3], ap[3];
  for (int k = 0; k < 3; ++k) ab[k] = b[k] - a[k], ac[k] = c[k] - a[k], ap[k] = p[k] - a[k];
  auto dot = [](const double *u, const double *v) { return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]; };
  auto set = [&](double u, double v) {  // out = a + u ab + v ac
    for (int k = 0; k < 3; ++k) out[k] = a[k] + u * ab[k] + v * ac[k];
  };
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0.0 && d2 <= 0.0) {
    set(0.0, 0.0);
  } else {
    double bp[3];
    for (int k = 0; k < 3; ++k) bp[k] = p[k] - b[k];
    const double d3 = dot(ab, bp), d4 = dot(ac, bp);
    if (d3 >= 0.0 && d4 <= d3) {
      set(1.0, 0.0);
    } else {
      const double vc = d1 * d4 - d3 * d2;
      if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
        set(d1 / (d1 - d3), 0.0);
      } else {
        double cp[3];
        for (int k = 0; k < 3; ++k) cp[k] = p[k] - c[k];
        const double d5 = dot(ab, cp), d6 = dot(ac, cp);
        if (d6 >= 0.0 && d5 <= d6) {
          set(0.0, 1.0);
        } else {
          const double vb = d5 * d2 - d1 * d6;
          if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
            set(0.0, d2 / (d2 - d6));
          } else {
            const double va = d3 * d6 - d5 * d4;
            if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
              const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));  // on edge bc
              for (int k = 0; k < 3; ++k) out[k] = b[k] + w * (c[k] - b[k]);
            } else {
              const double den = 1.0 / (va + vb + vc);
              set(vb * den, vc * den);
            }
          }
        }
      }
    }
  }
  double s = 0.0;
  for (int k = 0; k < 3; ++k) s += (p[k] - out[k]) * (p[k] - out[k]);
  return s;
}

// Static triangles (9 doubles each: three corners) binned by their bounding boxes in a
// uniform grid; nearest() visits only the cells within reach of the point.
class TriangleGrid {
 public:
  void build(const std::vector<double> &tri) {
    tri_ = tri;
    const size_t n = tri_.size() / 9;
    head_.clear();
    idx_.clear();
    if (n == 0) return;
    double ext = 0.0;
    for (int k = 0; k < 3; ++k) lo_[k] = 1e300, hi_[k] = -1e300;
    for (size_t t = 0; t < n; ++t) {
      double tlo[3], thi[3];
      box(t, tlo, thi);
      double e = 0.0;
      for (int k = 0; k < 3; ++k) {
        lo_[k] = std::min(lo_[k], tlo[k]);
        hi_[k] = std::max(hi_[k], thi[k]);
        e = std::max(e, thi[k] - tlo[k]);
      }
      ext += e;
    }
    // cells of twice the mean largest extent of a triangle, at most ~8 cells per triangle
    h_ = std::max(2.0 * ext / (double)n, 1e-12);
    for (;;) {
      size_t total = 1;
      for (int k = 0; k < 3; ++k) {
        n_[k] = std::max(1, (int)std::ceil((hi_[k] - lo_[k]) / h_));
        total *= (size_t)n_[k];
      }
      if (total <= 8 * n + 64) break;
      h_ *= 1.26;
    }
    // counting sort of the (cell, triangle) entries
    std::vector<size_t> count((size_t)n_[0] * n_[1] * n_[2] + 1, 0);
    for (int pass = 0; pass < 2; ++pass) {
      for (size_t t = 0; t < n; ++t) {
        double tlo[3], thi[3];
        box(t, tlo, thi);
        int c0[3], c1[3];
        for (int k = 0; k < 3; ++k) c0[k] = cell(tlo[k], k), c1[k] = cell(thi[k], k);
        for (int i = c0[0]; i <= c1[0]; ++i)
          for (int j = c0[1]; j <= c1[1]; ++j)
            for (int l = c0[2]; l <= c1[2]; ++l) {
              const size_t c = ((size_t)i * n_[1] + j) * n_[2] + l;
              if (pass == 0) ++count[c + 1];
              else idx_[head_[c] + fill_[c]++] = (int)t;
            }
      }
      if (pass == 0) {
        for (size_t c = 1; c < count.size(); ++c) count[c] += count[c - 1];
        head_ = count;
        idx_.assign(count.back(), 0);
        fill_.assign(count.size() - 1, 0);
      }
    }
  }

  size_t size() const { return tri_.size() / 9; }

  // Nearest point q of the triangles to p closer than reach: returns the distance (m), or
  // a negative number when no triangle is within reach.
  double nearest(const double p[3], double reach, double q[3]) const {
    if (head_.empty() || !(reach > 0.0)) return -1.0;
    int c0[3], c1[3];
    for (int k = 0; k < 3; ++k) {
      if (p[k] + reach < lo_[k] || p[k] - reach > hi_[k]) return -1.0;
      c0[k] = cell(p[k] - reach, k), c1[k] = cell(p[k] + reach, k);
    }
    double best = reach * reach, tmp[3];
    bool found = false;
    for (int i = c0[0]; i <= c1[0]; ++i)
      for (int j = c0[1]; j <= c1[1]; ++j)
        for (int l = c0[2]; l <= c1[2]; ++l) {
          const size_t c = ((size_t)i * n_[1] + j) * n_[2] + l;
          for (size_t e = head_[c]; e < head_[c + 1]; ++e) {
            const double *t = &tri_[9 * (size_t)idx_[e]];
            const double d2 = closest_point_on_triangle(p, t, t + 3, t + 6, tmp);
            if (d2 < best) best = d2, found = true, q[0] = tmp[0], q[1] = tmp[1], q[2] = tmp[2];
          }
        }
    return found ? std::sqrt(best) : -1.0;
  }

 private:
  void box(size_t t, double lo[3], double hi[3]) const {
    const double *x = &tri_[9 * t];
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(x[k], std::min(x[3 + k], x[6 + k]));
      hi[k] = std::max(x[k], std::max(x[3 + k], x[6 + k]));
    }
  }
  int cell(double x, int k) const {
    const int c = (int)std::floor((x - lo_[k]) / h_);
    return std::min(std::max(c, 0), n_[k] - 1);
  }
  std::vector<double> tri_;
  std::vector<size_t> head_, fill_;
  std::vector<int> idx_;
  double lo_[3] = {0, 0, 0}, hi_[3] = {0, 0, 0}, h_ = 1.0;
  int n_[3] = {1, 1, 1};
};

}  // namespace electro
}  // namespace tribo
