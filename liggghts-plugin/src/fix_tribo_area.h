/* fix tribo/area: saturation-area charging (duct paper, section II.C, Eqs. 21-25).
 * Collisions come from FixTriboBase; this class holds only the model. */
#ifndef TRIBO_FIX_TRIBO_AREA_H
#define TRIBO_FIX_TRIBO_AREA_H

#include <vector>

#include "fix_tribo_base.h"

namespace LAMMPS_NS {

class FixTriboArea : public FixTriboBase {
 public:
  FixTriboArea(class LAMMPS *, int, char **);

 protected:
  void init_model();
  double collide(const Collision &c, double *acc_i, double *acc_j);
  void apply_extra(int i, const double *acc);
  bool wall_needs_phi() const { return false; }
  const char *wall_hint() const { return "sign S_1 .. S_N"; }

 private:
  double fresh_area(int i, double a_contact, double pending) const;

  double alpha_;                  // charging efficiency, dimensionless
  std::vector<double> sigma_;     // saturation charge density of each type, C/m^2
  std::vector<int> pair_sign_;    // ntypes x ntypes: sign of the charge type i gets from type j
};

}  // namespace LAMMPS_NS

#endif
