/* fix electro/ewald: Coulomb forces in a triply periodic box by a mesh Ewald
 * method (P3M: B-spline charge assignment of order P, Hockney-Eastwood optimal
 * influence function, ik differentiation, FFTW), with the splitting parameter
 * and the mesh chosen from a requested absolute RMS force accuracy
 * (Kolafa-Perram real-space and Deserno-Holm mesh error estimates); or, with
 * `images N`, the turbulence paper's direct sum over (2N+1)^3 image boxes
 * (Eq. 2.13), whose bias against the periodic limit is the surface term. */
#ifndef TRIBO_FIX_ELECTRO_EWALD_H
#define TRIBO_FIX_ELECTRO_EWALD_H

#include <complex>
#include <vector>

#include "fix_electro_base.h"

namespace LAMMPS_NS {

class FixElectroEwald : public FixElectroBase {
 public:
  FixElectroEwald(class LAMMPS *, int, char **);
  ~FixElectroEwald();
  double compute_scalar();
  double compute_vector(int);

  // the held mesh force of each atom migrates and is written to restart files
  void grow_arrays(int);
  void copy_arrays(int, int, int);
  void set_arrays(int);
  int pack_exchange(int, double *);
  int unpack_exchange(int, double *);
  int pack_restart(int, double *);
  void unpack_restart(int, int);
  int size_restart(int) { return 1 + kHeld + 4; }
  int maxsize_restart() { return 1 + kHeld + 4; }
  int extra_restart() const { return 4; }
  double memory_usage();

 protected:
  void init_style() override;
  double cutoff() const { return images_ >= 0 ? 0.0 : rc_; }
  void prepare_sources() override;
  void pair_force(int i, int ki, int kj, double *f) override;
  bool symmetric_pairs() const { return true; }
  void pair_force_both(int ki, int kj, double *fi, double *fj) override;
  void self_force(int i, int k, double *f) override;

 private:
  bool pair_scale(int ki, int kj, double d[3], double &s, double &e) const;
  void choose_parameters();
  void build_influence();
  void mesh_forces();
  void image_forces();
  void weights(double u, int n, int *g, double *w) const;
  double real_error(double alpha) const;
  double mesh_error(double alpha, const int *n) const;

  // user input
  double acc_;        // requested absolute RMS force accuracy, N (0: not given)
  double rc_;         // real-space cutoff, m
  int order_;         // charge assignment order (2..7)
  int mesh_user_[3];  // 0: chosen
  double alpha_user_; // 0: chosen
  int images_;        // -1: Ewald; N >= 0: direct sum over (2N+1)^3 boxes
  int kevery_;        // mesh part recomputed every kevery_ evaluations, held in between
  // chosen
  double alpha_;
  int mesh_[3];
  double err_real_, err_mesh_;
  double prd_[3], boxlo_[3];
  long ncharged_;
  double qsum_, qsqsum_;
  // mesh work
  std::vector<double> rho_, field_[3];
  std::vector<std::complex<double> > rhok_, work_;
  std::vector<double> green_;   // influence function on the r2c half mesh
  std::vector<double> dk_[3];   // ik differentiation operator per axis (0 at Nyquist)
  void *plan_fwd_, *plan_bwd_;
  // per-evaluation results
  std::vector<double> flong_;   // mesh (or image-sum) force on each own source
  std::vector<int> kof_;        // own source index of each local atom (-1)
  double e_local_;              // this rank's share of the energy, J
  double **fk_;                 // held mesh force of each atom, N (column 3: step of evaluation)
  double e_mesh_;               // this rank's share of the energy of the last mesh evaluation
  bool e_mesh_valid_;
  long nmesh_;                  // mesh evaluations in this run
};

}  // namespace LAMMPS_NS

#endif
