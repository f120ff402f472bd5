/* fix duct/inlet: the inlet and the outlet of a rectangular duct along z
 * (duct paper, section II.D and Table I).
 *
 * Inserts spheres at a mass flow rate at random (x, y) in a thin slab just
 * downstream of z0; their axial velocity is the local gas velocity of the
 * developed laminar duct profile (Table I, scaled to the mean velocity) plus a
 * Rayleigh-distributed random part with scale u_z/10, the transverse
 * components Gaussian with standard deviation u_z/10.  Deletes the particles
 * whose centre passed z_out and sums their number, charge and mass.
 *
 * Every rank draws the same candidates from one generator (same seed, same
 * sequence), tests them against the particles it owns (the flags are reduced,
 * so every existing particle is seen exactly once) and creates those in its
 * sub-domain: the result does not depend on the number of ranks, IDs
 * included (an accepted candidate k gets ID maxtag + k). */
#ifndef TRIBO_FIX_DUCT_INLET_H
#define TRIBO_FIX_DUCT_INLET_H

#include <string>
#include <vector>

#include "fix.h"

namespace LAMMPS_NS {

class FixDuctInlet : public Fix {
 public:
  FixDuctInlet(class LAMMPS *, int narg, char **arg);
  ~FixDuctInlet() {}

  int setmask();
  void init();
  void pre_exchange();
  double compute_vector(int);
  void write_restart(FILE *);
  void restart(char *);

  /* What LIGGGHTS asks the inserting fixes (neighbour cut-off, type range). */
  double min_rad(int t) { return t == type_ ? 0.5 * diameter_ : 0.0; }
  double max_rad(int t) { return t == type_ ? 0.5 * diameter_ : 0.0; }
  int min_type() { return type_; }
  int max_type() { return type_; }

  /* Axial gas velocity at (x, y) relative to the corner (x0, y0), m/s. */
  double profile(double x, double y) const;

 private:
  /* Park-Miller minimal standard generator (as LAMMPS RanPark), no cached
   * state besides the seed: the restart record holds it exactly. */
  double uniform();
  double gaussian();

  void delete_outlet(double *loc);
  void insert(int n);

  std::string cmd_;
  int type_;
  double diameter_, density_, massrate_;
  double x0_, x1_, y0_, y1_, z0_, zout_, umean_;
  int seed_;
  int every_;
  double charge_;
  double slab_;
  int attempts_;

  // duct series
  int nterms_;
  std::vector<double> coef_;  // 16 beta^2/pi^4 * umean/series_mean / (n m (beta^2 n^2 + m^2))

  // state (identical on every rank; in the restart record)
  int rng_;
  double ninserted_, ndeleted_, qout_, mout_, nrejected_;
  double due_;     // particles due but not yet inserted (fraction and any shortfall)
  bigint last_;    // step of the last insertion (-1: not yet set)
  double maxtag_;  // largest atom ID handed out or seen
};

}  // namespace LAMMPS_NS

#endif
