/* Rolling model `rolling_friction jkr` (use with `model jkr`): the rolling and
 * twisting resistances of the turbulence paper, Eqs. 2.17b-c with the limits of
 * Eqs. 2.18b-c (Marshall 2009).  None of the stock rolling models has them: their
 * stiffness and limit are tied to coefficientRollingFriction and the normal force.
 *
 *   rolling:  xi_L = int v_L dt,  v_L = -R (w_i - w_j) x n,  k_R = 4 F_C (a/a_0)^(3/2)
 *             M_i = k_R n x xi_L + eta_R n x v_L,  |xi_L| <= theta_crit R
 *             eta_R = 2 zeta_R sqrt(k_R I* / R), I* = I_i I_j / (I_i + I_j), I = 2/5 m r^2
 *   twisting: phi = int (w_i - w_j).n dt,  M_i = -(k_T a^2/2 phi + eta_T a^2/2 W_T) n,
 *             |k_T a^2/2 phi| <= (3 pi / 16) a tau_F |F_ne + 2 F_C|
 * Beyond a limit the moment stays at it and the spring follows (no damping then),
 * as in the stock tangential history model.  Id 20 is free (stock 1, 2, 3, 4, 6). */
#ifdef ROLLING_MODEL
ROLLING_MODEL(ROLLING_JKR,jkr,20)
#else
#ifndef TRIBO_ROLLING_MODEL_JKR_H
#define TRIBO_ROLLING_MODEL_JKR_H

#include <cmath>
#include <cstdio>

#include "contact_models.h"
#include "rolling_model_base.h"
#include "global_properties.h"
#include "error.h"
#include "update.h"

#include "normal_model_jkr.h"

namespace tribo {
namespace jkr {

/* criticalRollingAngle (peratomtypepair, rad), > 0 */
inline ::MatrixProperty *create_critical_rolling_angle(::PropertyRegistry &registry, const char *caller, bool) {
  return create_positive_pair_property(registry, caller, "criticalRollingAngle", "rad", "");
}

}  // namespace jkr
}  // namespace tribo

namespace LIGGGHTS {
namespace ContactModels {

template <>
class RollingModel<ROLLING_JKR> : public RollingModelBase {
 public:
  RollingModel(LAMMPS *lmp, IContactHistorySetup *hsetup, class ContactModelBase *c)
      : RollingModelBase(lmp, hsetup, c), coeffFrict(NULL), thetaCrit(NULL), coeffRollVisc(NULL) {
    jkr_offset = c->get_history_offset(tribo::jkr::kHistoryName);
    if (jkr_offset < 0) error->all(FLERR, "rolling_friction jkr: needs model jkr");
    history_offset = hsetup->add_history_value("jkr_rollx", "0");
    hsetup->add_history_value("jkr_rolly", "0");
    hsetup->add_history_value("jkr_rollz", "0");
    hsetup->add_history_value("jkr_twist", "0");
  }

  void registerSettings(Settings &) {}
  inline void postSettings(IContactHistorySetup *, ContactModelBase *) {}
  void beginPass(SurfacesIntersectData &, ForceData &, ForceData &) {}
  void endPass(SurfacesIntersectData &, ForceData &, ForceData &) {}

  void connectToProperties(PropertyRegistry &registry) {
    registry.registerProperty("coeffFrict", &MODEL_PARAMS::createCoeffFrict);
    registry.registerProperty("criticalRollingAngle", &tribo::jkr::create_critical_rolling_angle);
    registry.registerProperty("coeffRollVisc", &MODEL_PARAMS::createCoeffRollVisc);
    registry.connect("coeffFrict", coeffFrict, "rolling_friction jkr");
    registry.connect("criticalRollingAngle", thetaCrit, "rolling_friction jkr");
    registry.connect("coeffRollVisc", coeffRollVisc, "rolling_friction jkr");
  }

  void surfacesIntersect(SurfacesIntersectData &sidata, ForceData &i_forces, ForceData &j_forces) {
    using namespace tribo::jkr;
    if (sidata.contact_flags) *sidata.contact_flags |= CONTACT_ROLLING_MODEL;
    const double *const hj = &sidata.contact_history[jkr_offset];
    double *const xi = &sidata.contact_history[history_offset];
    double *const phi = xi + 3;
    const double *en = sidata.en;
    const int it = sidata.itype, jt = sidata.jtype;
    const bool update_history = sidata.computeflag && sidata.shearupdate;
    const double dt = update->dt;

    const double R = sidata.is_wall ? sidata.radi : sidata.radi * sidata.radj / (sidata.radi + sidata.radj);
    double w[3] = {sidata.omega_i[0], sidata.omega_i[1], sidata.omega_i[2]};
    if (!sidata.is_wall) {
      w[0] -= sidata.omega_j[0];
      w[1] -= sidata.omega_j[1];
      w[2] -= sidata.omega_j[2];
    }
    // rolling velocity v_L = -R w x n and twisting rate W_T = w . n
    const double vL[3] = {-R * (w[1] * en[2] - w[2] * en[1]),
                          -R * (w[2] * en[0] - w[0] * en[2]),
                          -R * (w[0] * en[1] - w[1] * en[0])};
    const double WT = w[0] * en[0] + w[1] * en[1] + w[2] * en[2];
    if (update_history) {
      for (int k = 0; k < 3; ++k) xi[k] += vL[k] * dt;
      const double xn = xi[0] * en[0] + xi[1] * en[1] + xi[2] * en[2];
      for (int k = 0; k < 3; ++k) xi[k] -= xn * en[k];
      phi[0] += WT * dt;
    }

    const double Fc = hj[FC], ratio = hj[RATIO], a = hj[A], etaN = hj[ETAN];
    const double Fcrit_s = coeffFrict[it][jt] * std::fabs(hj[FNE] + 2.0 * Fc);

    // rolling (Eqs. 2.17c, 2.18c)
    const double kR = 4.0 * Fc * ratio * std::sqrt(ratio);
    const double ximax = thetaCrit[it][jt] * R;
    double xim = std::sqrt(xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]);
    double F[3];  // M_i = n x F
    if (xim > ximax) {
      const double s = ximax / xim;
      for (int k = 0; k < 3; ++k) {
        if (update_history) xi[k] *= s;
        F[k] = kR * xi[k] * (update_history ? 1.0 : s);
      }
    } else {
      const double mi = sidata.mi, ri = sidata.radi;
      const double Ii = 0.4 * mi * ri * ri;
      double Ieff = Ii;
      if (!sidata.is_wall) {
        const double Ij = 0.4 * sidata.mj * sidata.radj * sidata.radj;
        Ieff = Ii * Ij / (Ii + Ij);
      }
      const double etaR = 2.0 * coeffRollVisc[it][jt] * std::sqrt(kR * Ieff / R);
      for (int k = 0; k < 3; ++k) F[k] = kR * xi[k] + etaR * vL[k];
    }
    double M[3] = {en[1] * F[2] - en[2] * F[1], en[2] * F[0] - en[0] * F[2], en[0] * F[1] - en[1] * F[0]};

    // twisting (Eqs. 2.17b, 2.18b)
    const double ktw = 0.5 * sidata.kt * a * a;
    const double Mcrit_t = (3.0 * kPi / 16.0) * a * Fcrit_s;
    double Mt;
    if (ktw * std::fabs(phi[0]) > Mcrit_t) {
      Mt = phi[0] > 0.0 ? Mcrit_t : -Mcrit_t;
      if (update_history) phi[0] = Mt / ktw;
    } else {
      Mt = ktw * phi[0] + 0.5 * etaN * a * a * WT;
    }
    for (int k = 0; k < 3; ++k) M[k] -= Mt * en[k];

    const double ar = sidata.is_wall ? sidata.area_ratio : 1.0;
    for (int k = 0; k < 3; ++k) i_forces.delta_torque[k] += M[k] * ar;
    if (!sidata.is_wall)
      for (int k = 0; k < 3; ++k) j_forces.delta_torque[k] -= M[k];
  }

  void surfacesClose(SurfacesCloseData &scdata, ForceData &i_forces, ForceData &j_forces) {
    if (scdata.contact_history[jkr_offset + tribo::jkr::ACTIVE] > 0.5) {
      surfacesIntersect(static_cast<SurfacesIntersectData &>(scdata), i_forces, j_forces);
      return;
    }
    if (scdata.contact_flags) *scdata.contact_flags &= ~CONTACT_ROLLING_MODEL;
    if (scdata.computeflag && scdata.shearupdate) {
      double *const xi = &scdata.contact_history[history_offset];
      xi[0] = xi[1] = xi[2] = xi[3] = 0.0;
    }
  }

 private:
  double **coeffFrict;
  double **thetaCrit;
  double **coeffRollVisc;
  int history_offset;
  int jkr_offset;
};

}  // namespace ContactModels
}  // namespace LIGGGHTS

#endif
#endif
