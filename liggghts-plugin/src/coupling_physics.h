/* The per-particle physics of the CFD-DEM coupling, done on the DEM ranks in the direct data
 * path (fix cfd/coupling with a coupler that says datapath "direct"): locating a particle in
 * the coupler's uniform grid, the deposition of its volume onto cells (void-fraction models
 * centre and divided) and the drag laws.  The same formulas as the coupler daemon's
 * (cfd-coupler/tribocoupler/grid.py, drag.py); tests/test_coupling_direct.py runs both paths
 * on the same scenes and compares them to round-off. */
#ifndef TRIBO_COUPLING_PHYSICS_H
#define TRIBO_COUPLING_PHYSICS_H

#include <string>

namespace tribocpl {

struct Grid {
  double lo[3], hi[3], h[3];
  long n[3];
  long ncell;
  void set(const double *g9);  // x0 y0 z0 x1 y1 z1 nx ny nz
  long flat(long i, long j, long k) const {  // -1 outside
    if (i < 0 || j < 0 || k < 0 || i >= n[0] || j >= n[1] || k >= n[2]) return -1;
    return (k * n[1] + j) * n[0] + i;
  }
};

enum VoidModel { CENTRE = 0, DIVIDED = 1 };
enum DragLaw { GIDASPOW = 0, SYAMLAL = 1, BVK = 2, DIFELICE = 3, BVK_POLY = 4 };

/* The cells of one particle with a weight > 0 and their weights (normalised over the cells
 * inside the grid), in corner order (bits x, y, z of the divided model's 8 corners: own cell 0,
 * the neighbour across the nearer face 1); none if the particle is not located. */
struct Stencil {
  int m;            // cells with a weight: 0 (not located) to 1 (centre) or 8 (divided)
  long cell[8];     // flat grid index
  double w[8];      // weights > 0, sum 1 if located
  bool located;     // the centre is inside the grid
};

void deposit(const Grid &g, const double x[3], double r, VoidModel model, Stencil &s);

/* K_A [kg/s] of one particle (model A convention, tribocoupler/drag.py); dmean is the Sauter
 * mean diameter of the mixture (m), used by BVK_POLY only. */
double drag_ka(DragLaw law, double eps, double d, double rho, double mu, double w, double dmean = 0.0);

/* Name -> enum; false if unknown. */
bool drag_law(const std::string &name, DragLaw &law);
bool void_model(const std::string &name, VoidModel &model);

}  // namespace tribocpl

#endif
