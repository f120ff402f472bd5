/* FixElectroBase: what every electrostatics style shares.
 *
 * Charged particles only (an uncharged particle costs nothing): each
 * evaluation collects the charged local and ghost atoms, bins them in cells of
 * the cutoff, and asks the derived style for the force on each charged local
 * atom from every charged atom (local or ghost) within the cutoff and from
 * itself (images).  Forces are recomputed every `every` steps and held in
 * between (multiple time stepping); they are added to atom->f at post_force.
 * Ghost atoms are acquired out to the cutoff plus the neighbour skin, so the
 * result does not depend on the number of ranks. */
#ifndef TRIBO_FIX_ELECTRO_BASE_H
#define TRIBO_FIX_ELECTRO_BASE_H

#include <string>
#include <vector>

#include "fix.h"

namespace LAMMPS_NS {

class FixElectroBase : public Fix {
 public:
  FixElectroBase(class LAMMPS *, int narg, char **arg);
  virtual ~FixElectroBase();
  int setmask();
  void init();
  void setup(int);
  void post_force(int);
  void post_run();
  double compute_vector(int);
  double extend_cut_ghost();

  void grow_arrays(int);
  void copy_arrays(int, int, int);
  void set_arrays(int);
  int pack_exchange(int, double *);
  int unpack_exchange(int, double *);
  int pack_restart(int, double *);
  void unpack_restart(int, int);
  int size_restart(int) { return 5; }
  int maxsize_restart() { return 5; }
  double memory_usage();

 protected:
  int parse_common(int narg, char **arg, int iarg);
  void unknown_keyword(int narg, char **arg, int iarg);
  void finish_parse();

  /* The style's physics. cutoff() is known after init_style(). */
  virtual void init_style() {}
  virtual double cutoff() const = 0;
  /* Which coordinates the cutoff and the cells use: all three (free space) or
   * the two parallel to plates (axis = the normal). */
  virtual int plate_axis() const { return -1; }
  /* Force on local atom i from atom j (j != i, both charged), added to f. */
  virtual void pair_force(int i, int j, double *f) = 0;
  /* Force on local atom i from its own images (and walls), added to f. */
  virtual void self_force(int, double *) {}

  std::string cmd_;
  int every_;              // steps between evaluations
  double **fstore_;        // held force of each atom, N (column 3: step of evaluation)
  double time_;
  long nevals_, npairs_;
  bigint last_eval_;

 private:
  void evaluate();
  void build_cells(const std::vector<int> &charged, double rc);
  std::vector<int> cell_head_, cell_next_;
  int ncell_[3];
  double cell_lo_[3], cell_inv_[3];
};

}  // namespace LAMMPS_NS

#endif
