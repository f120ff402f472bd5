/* fix drag/disperser: the drag of an analytic STAND-IN gas in the disperser (disperser paper,
 * section 4.2, in the geometry of inputs/disperser): radial outflow over the sample well, flow
 * into the nearest of the holes, down the holes and the duct.  The gas is given, not solved;
 * the drag law is one of the coupler's (tribocpl::drag_ka, default Syamlal-O'Brien, Eqs. 8-9)
 * at void fraction 1.  A DEM-only stand-in until the coupled gas runs on the snappy mesh. */
#ifndef TRIBO_FIX_DRAG_DISPERSER_H
#define TRIBO_FIX_DRAG_DISPERSER_H

#include <string>

#include "coupling_physics.h"
#include "fix.h"

namespace LAMMPS_NS {

class FixDragDisperser : public Fix {
 public:
  FixDragDisperser(class LAMMPS *, int, char **);

  int setmask();
  void setup(int);
  void post_force(int);
  double compute_vector(int);

  /* The stand-in gas velocity at x (m/s). */
  void field(const double *x, double *u) const;

 private:
  std::string cmd_;
  double mu_, rhog_;                   // Pa s, kg/m^3
  double r_well_, r_holes_, t_base_;   // m
  int n_holes_;
  double ring_;                        // m: |r - r_holes| < ring over the floor draws into a hole
  double z_funnel_, r_duct_, slope_;   // funnel top (m), duct radius (m), (r_duct - r_outlet)/l_funnel
  double u_jet_, u_holes_, u_duct_;    // m/s
  double until_;                       // s: no gas after this time (0: always)
  tribocpl::DragLaw law_;
  double sum_[4];                      // total drag force (N) and particles under drag
};

}  // namespace LAMMPS_NS

#endif
