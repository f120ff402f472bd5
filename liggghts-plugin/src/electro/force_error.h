// force_error.h -- the accuracy measure of docs/electro-accuracy.md for forces of n particles
// (x, y, z per particle): |F - F_ref| per particle over the mean |F_ref|, its RMS over the
// particles and its maximum (header-only, C++17, no LIGGGHTS dependency; used by the unit tests
// and the C++ benches of the plate kernels).
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

namespace tribo {
namespace electro {

inline void force_errors(const std::vector<double>& F, const std::vector<double>& R, double& rms, double& mx) {
  const size_t n = R.size() / 3;
  double mean = 0.0, s2 = 0.0;
  for (size_t i = 0; i < n; ++i) mean += std::sqrt(R[3 * i] * R[3 * i] + R[3 * i + 1] * R[3 * i + 1] + R[3 * i + 2] * R[3 * i + 2]);
  mean /= n;
  mx = 0.0;
  for (size_t i = 0; i < n; ++i) {
    double e2 = 0.0;
    for (int d = 0; d < 3; ++d) e2 += (F[3 * i + d] - R[3 * i + d]) * (F[3 * i + d] - R[3 * i + d]);
    s2 += e2;
    mx = std::max(mx, std::sqrt(e2) / mean);
  }
  rms = std::sqrt(s2 / n) / mean;
}

}  // namespace electro
}  // namespace tribo
