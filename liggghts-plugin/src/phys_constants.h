/* Physical and mathematical constants of the project, each written once (C++ and
 * no LIGGGHTS dependency: the plugin's styles, the electrostatics kernels and their
 * unit tests and benchmarks include it). */
#ifndef TRIBO_PHYS_CONSTANTS_H
#define TRIBO_PHYS_CONSTANTS_H

namespace tribo {
namespace phys {
inline constexpr double eps0 = 8.8541878128e-12;  // vacuum permittivity, F/m (CODATA 2018)
inline constexpr double pi = 3.14159265358979323846;
// the gravity of the project's scenes, m/s^2: the weight scale of a style when the run has no
// `fix gravity` (fix electro/plates `cutoff gravity F`)
inline constexpr double g_earth = 9.81;
}  // namespace phys
}  // namespace tribo

#endif
