/* fix electro/coulomb: pairwise Coulomb forces between charged particles
 * within a cutoff (disperser paper Eq. 17) and, optionally, the image force of
 * grounded walls (Eq. 18): plane walls and STL meshes. */
#ifndef TRIBO_FIX_ELECTRO_COULOMB_H
#define TRIBO_FIX_ELECTRO_COULOMB_H

#include <string>
#include <vector>

#include "electro/mesh_image.h"
#include "fix_electro_base.h"

namespace LAMMPS_NS {

class FixElectroCoulomb : public FixElectroBase {
 public:
  FixElectroCoulomb(class LAMMPS *, int, char **);
  void setup(int);

 protected:
  void init_style();
  double cutoff() const { return rc_; }
  bool dynamic_cutoff() const { return rc_radii_ > 0.0; }
  void update_cutoff(const ChargedStats &st);
  void pair_force(int i, int ki, int kj, double *f);
  bool symmetric_pairs() const { return true; }
  void pair_force_both(int ki, int kj, double *fi, double *fj);
  void compute_pairs();
  template <bool RADII> void sum_pairs();
  bool pair(int ki, int kj, double F[3]) const;
  bool pair_of(const double *xi, const double *xj, double rsum, double qi, double qj, double F[3]) const;
  void self_force(int i, int k, double *f);
  // refresh incremental (a fixed cutoff: with cutoff radii the reach follows the charged radii)
  bool incremental_supported() const { return rc_radii_ <= 0.0; }
  bool pair_at(const double *xi, double ri, const double *xj, double rj, double *gi, double *gj);
  void self_at(const double *x, double r, double q, double *f);

 private:
  double rc_user_;     // m (0: from radii)
  double rc_radii_;    // cutoff as a multiple of r_i + r_j (0: fixed cutoff)
  double rc_;          // global cutoff, m (cutoff radii: 2 F r_max of the charged particles)
  std::vector<std::string> image_ids_;
  std::vector<class PrimitiveWall *> images_;
  std::vector<class FixMeshSurface *> meshes_;  // image meshes (keyword image)
  tribo::electro::TriangleGrid grid_;             // their triangles, all ranks'
  std::vector<double> facc_;   // forces on the own sources during the pair sum, N
};

}  // namespace LAMMPS_NS

#endif
