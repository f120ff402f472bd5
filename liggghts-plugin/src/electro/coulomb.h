// coulomb.h -- free-space Coulomb force of a pair and the image force of one grounded
// plane (disperser paper Eqs. 17-18), with the contact clamping: the one implementation,
// used by fix electro/coulomb and by the plates' kernels, tested by
// tests/unit/test_plate_green.cpp (header-only, C++17, no LIGGGHTS dependency).
#pragma once

#include <cmath>

#include <emmintrin.h>  // SSE2: part of every x86-64

#include "../phys_constants.h"

namespace tribo {
namespace electro {

inline constexpr double kCoulomb = 1.0 / (4.0 * phys::pi * phys::eps0);  // 1/(4 pi eps0), N m^2/C^2

// k_e q_i q_j / (max(d, d_min)^2 d), d = sqrt(d2) > 0 finite, kqi = k_e q_i: the force on i
// due to j is this times x_i - x_j (the pair loop of fix electro/coulomb calls it directly).
inline double coulomb_scale(double kqi, double qj, double d2, double d_min) {
  const double d = std::sqrt(d2);
  const double de = d > d_min ? d : d_min;  // a comparison: std::fmax is a library call
  return kqi * qj / (de * de * d);
}

// coulomb_scale for two pairs at once (the lanes of SSE2 registers): the same operations in the
// same order, correctly rounded as the scalar ones, so each lane equals coulomb_scale bit for bit
// (tests/unit/test_plate_green.cpp); the pair loop of fix electro/coulomb issues its square
// roots and divisions two at a time.
inline __m128d coulomb_scale2(__m128d kqi, __m128d qj, __m128d d2, __m128d d_min) {
  const __m128d d = _mm_sqrt_pd(d2);
  const __m128d de = _mm_max_pd(d, d_min);  // d > d_min ? d : d_min, as the scalar comparison
  return _mm_div_pd(_mm_mul_pd(kqi, qj), _mm_mul_pd(_mm_mul_pd(de, de), d));
}

// Free-space Coulomb force on i due to j; (dx,dy,dz) = x_i - x_j. Distances below d_min
// are evaluated at d_min along the same direction (zero force if the direction is undefined).
inline void coulomb_pair(double qi, double qj, double dx, double dy, double dz, double d_min, double F[3]) {
  const double d2 = dx * dx + dy * dy + dz * dz;
  F[0] = F[1] = F[2] = 0.0;
  if (!(d2 > 0.0) || !std::isfinite(d2)) return;
  const double c = coulomb_scale(kCoulomb * qi, qj, d2, d_min);  // times (dx,dy,dz)/d * 1/de^2
  F[0] = c * dx;
  F[1] = c * dy;
  F[2] = c * dz;
}
inline double coulomb_potential_kernel(double d, double d_min) { return 1.0 / std::fmax(d, std::fmax(d_min, 1e-100)); }

// Image force of a charge q at distance d from ONE grounded plane:
// |F| = q^2 / (4 pi eps0 (2d)^2), directed toward the plane. Returned as the component
// along the plane normal pointing into the domain (always <= 0 = attraction). d is
// clamped to >= d_min (> 0).
inline double single_plane_image_force(double q, double d, double d_min) {
  const double de = std::fmax(std::fmax(d, d_min), 1e-100);  // floor keeps q^2/d^2 finite
  if (!std::isfinite(de)) return 0.0;
  return -kCoulomb * q * q / (4.0 * de * de);
}

}  // namespace electro
}  // namespace tribo
