/* fix electro/plates: charged particles between two grounded parallel plates
 * (duct paper, section II.B, Eqs. 16-20): the force from every other charged
 * particle and its images, and from the particle's own images. */
#ifndef TRIBO_FIX_ELECTRO_PLATES_H
#define TRIBO_FIX_ELECTRO_PLATES_H

#include <memory>
#include <string>
#include <vector>

#include "fix_electro_base.h"
#include "electro/plate_converged.h"
#include "electro/plate_mesh.h"
#include "electro/plate_paper.h"

namespace LAMMPS_NS {

class FixElectroPlates : public FixElectroBase {
 public:
  FixElectroPlates(class LAMMPS *, int, char **);

 protected:
  void init_style();
  double cutoff() const { return za_ < 0 ? rc_ : rc_search_; }
  int plate_axis() const { return axis_; }
  bool dynamic_cutoff() const { return method_ == CONVERGED && (cut_mode_ == CUT_GRAVITY || cut_mode_ == CUT_RMS); }
  void update_cutoff(const ChargedStats &st);
  void prepare_sources();
  void pair_force(int i, int ki, int kj, double *f);
  bool symmetric_pairs() const { return true; }
  void pair_force_both(int ki, int kj, double *fi, double *fj);
  void compute_pairs();
  void self_force(int i, int k, double *f);
  bool incremental_supported() const { return true; }
  bool pair_at(const double *xi, double ri, const double *xj, double rj, double *gi, double *gj);
  void self_at(const double *x, double r, double q, double *f);
  void finish_evaluation();
  void write_restart(FILE *);
  void restart(char *);

 private:
  bool pair(int ki, int kj, tribo::electro::PairForce &pf, double &r2) const;
  bool pair_sites(const double *xi, const double *xj, double qi, double qj, const tribo::electro::PlateSite &si,
                  const tribo::electro::PlateSite &sj, tribo::electro::PairForce &pf, double &r2) const;
  template <bool kPaper, bool kMesh = false> void sum_pairs();
  void mesh_far_field();
  std::string mesh_setup(double L);         // farfield mesh: the far part of all own sources (plate_mesh.h)
  void calibrate_bin(int k, double r2, const double *F);
  void calibrate_at(int k, double r, const double *F);
  void calibrate_pair(int k, int j, double d1, double d2, double r2, const tribo::electro::PairForce &pf, bool own_j);
  bool arrangement_moved();
  enum Method { PAPER, CONVERGED };
  enum CutMode { CUT_AUTO, CUT_VALUE, CUT_GRAVITY, CUT_RMS };
  int axis_, p1_, p2_;           // normal axis and the two in-plane axes
  double lo_, hi_;               // plate positions along the axis, m
  Method method_;
  tribo::electro::PaperParams paper_;
  double tol_;
  CutMode cut_mode_;
  double cut_value_;             // m (CUT_VALUE), fraction of gravity (CUT_GRAVITY) or RMS target (CUT_RMS)
  double rc_;                    // cutoff, m (in-plane; along za_ with zaxis x|y|z)
  int za_;                       // zaxis: -1 in-plane distance, else the axis of z_ij
  double rc_search_;             // zaxis x|y|z: in-plane radius holding every pair within rc_ along za_
  int rc_key_;                   // CUT_GRAVITY: tolerance grid point of rc_ (1/32 decade)
  tribo::electro::PlateSetup ps_;
  tribo::electro::ConvergedParams cp_;
  std::vector<tribo::electro::PlateSite> sites_;  // per source: height clamped at its radius, sin, cos
  // CUT_RMS: the cutoff is measured at a calibrating evaluation with the cutoff of tol (rc_auto_):
  // each own source's pair forces binned by in-plane distance (bins_, nbins_ x 3 per source, width
  // bin_w_), the cutoff the smallest bin edge whose neglected pairs' RMS force is within the target
  double rc_auto_, bin_w_;
  int nbins_;
  bool calibrating_, calibrated_;
  double n_cal_, q_cal_;         // charged particles and their sum |q| at the last calibration
  double s_cal_, h_cal_;         // their in-plane RMS spread and RMS distance from the mid-plane
                                 // there, m (arrangement_moved; < 0: not known yet)
  bigint step_cal_;
  std::vector<double> bins_;
  // modes rms: the Fourier-Bessel modes m >= 2 of a pair binned at their effective distance
  // (ConvergedParams::mode_seff) in the same calibration, summed only below the cutoff found
  bool modes_rms_;
  double mode_cut_;              // dimensionless cut on mode_seff (+inf: none)
  // farfield mesh: the direct part within near_ (m), the modes' far parts on an in-plane grid
  bool mesh_;
  double near_, mesh_eps_;
  std::unique_ptr<tribo::electro::PlateMesh> pm_;
};

}  // namespace LAMMPS_NS

#endif
