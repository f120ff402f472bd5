/* Normal contact model `model jkr` for LIGGGHTS 3.8 `pair_style gran` and
 * `fix wall/gran`: JKR adhesion with hysteresis and viscoelastic damping
 * (turbulence paper, Eq. 2.16; docs/pair_gran_jkr.md).
 *
 * Layout as the stock model headers: with NORMAL_MODEL defined this file is one
 * line of the model list (stub-include/style_normal_model.h includes it), else
 * the class.  Id 20 is free in the stock list (0-4, 8-12; 9 is NORMAL_OFF).
 *
 * Hysteresis: a contact forms when the spheres touch (delta >= 0) and then holds
 * while delta >= -delta_c, also in the gap, where LIGGGHTS calls surfacesClose
 * (the model enlarges neighbor->contactDistanceFactor so that those calls happen).
 * The state lives in the pair's contact history (kept by fix contact/history,
 * written to restart files). */
#ifdef NORMAL_MODEL
NORMAL_MODEL(NORMAL_JKR,jkr,20)
#else
#ifndef TRIBO_NORMAL_MODEL_JKR_H
#define TRIBO_NORMAL_MODEL_JKR_H

#include <mpi.h>
#include <cmath>
#include <cstdio>
#include <string>

#include "contact_models.h"
#include "normal_model_base.h"
#include "global_properties.h"
#include "atom.h"
#include "comm.h"
#include "error.h"
#include "force.h"
#include "neighbor.h"
#include "update.h"

#include "jkr_contact.h"

namespace tribo {
namespace jkr {

// slots of the normal model's contact history, relative to its offset
enum Slot { FORMED = 0, STEP, ACTIVE, A, RATIO, FNE, FC, ETAN, NSLOT };
const char *const kHistoryName = "jkr_formed";

/* A per-type-pair property (fix property/global NAME peratomtypepair) that must be > 0 and
 * finite for every pair of the types in use, with an error that names the caller, the keyword,
 * the types and the value (in UNIT), then HINT. */
inline ::MatrixProperty *create_positive_pair_property(::PropertyRegistry &registry, const char *caller,
                                                       const char *name, const char *unit, const char *hint) {
  LAMMPS_NS::LAMMPS *lmp = registry.getLAMMPS();
  const int max_type = registry.max_type();
  ::MatrixProperty *m = new ::MatrixProperty(max_type + 1, max_type + 1);
  LAMMPS_NS::FixPropertyGlobal *p = registry.getGlobalProperty(
      name, "property/global", "peratomtypepair", max_type, max_type, caller);
  for (int i = 1; i <= max_type; ++i)
    for (int j = 1; j <= max_type; ++j) {
      const double v = p->compute_array(i - 1, j - 1);
      if (!(v > 0.0) || !std::isfinite(v)) {
        char buf[256];
        snprintf(buf, sizeof buf, "%s: fix property/global %s for types %d %d is %g %s; it must be > 0%s",
                 caller, name, i, j, v, unit, hint);
        lmp->error->all(FLERR, buf);
      }
      m->data[i][j] = v;
    }
  return m;
}

/* surfaceEnergy (peratomtypepair, J/m^2), > 0 */
inline ::MatrixProperty *create_surface_energy(::PropertyRegistry &registry, const char *caller, bool) {
  return create_positive_pair_property(registry, caller, "surfaceEnergy", "J/m^2",
                                       " (use model hertz without adhesion)");
}

/* In the gap (surfacesClose) LIGGGHTS passes no normal, relative velocity or
 * effective mass; fill them the way the pair style and the default surface model
 * do for touching spheres.  Both callers (pair gran, fix wall/gran) pass a
 * SurfacesIntersectData object.  For walls r, en, meff are already set. */
inline void fill_gap_geometry(LAMMPS_NS::LAMMPS *lmp, LIGGGHTS::ContactModels::SurfacesIntersectData &sd) {
  LAMMPS_NS::Atom *atom = lmp->atom;
  if (!sd.is_wall) {
    const double r = std::sqrt(sd.rsq);
    sd.r = r;
    sd.rinv = 1.0 / r;
    sd.en[0] = sd.delta[0] * sd.rinv;
    sd.en[1] = sd.delta[1] * sd.rinv;
    sd.en[2] = sd.delta[2] * sd.rinv;
    const double mi = atom->rmass ? atom->rmass[sd.i] : atom->mass[sd.itype];
    const double mj = atom->rmass ? atom->rmass[sd.j] : atom->mass[sd.jtype];
    sd.mi = mi;
    sd.mj = mj;
    sd.meff = mi * mj / (mi + mj);
    sd.omega_i = atom->omega[sd.i];
    sd.omega_j = atom->omega[sd.j];
  }
  const double *en = sd.en;
  const double vr1 = sd.v_i[0] - sd.v_j[0];
  const double vr2 = sd.v_i[1] - sd.v_j[1];
  const double vr3 = sd.v_i[2] - sd.v_j[2];
  const double vn = vr1 * en[0] + vr2 * en[1] + vr3 * en[2];
  const double deltan = sd.radsum - sd.r;
  double wr1, wr2, wr3;
  if (sd.is_wall) {
    const double cr = sd.radi - 0.5 * deltan;
    wr1 = cr * sd.omega_i[0] * sd.rinv;
    wr2 = cr * sd.omega_i[1] * sd.rinv;
    wr3 = cr * sd.omega_i[2] * sd.rinv;
    sd.cri = cr;
  } else {
    const double cri = sd.radi - 0.5 * deltan;
    const double crj = sd.radj - 0.5 * deltan;
    wr1 = (cri * sd.omega_i[0] + crj * sd.omega_j[0]) * sd.rinv;
    wr2 = (cri * sd.omega_i[1] + crj * sd.omega_j[1]) * sd.rinv;
    wr3 = (cri * sd.omega_i[2] + crj * sd.omega_j[2]) * sd.rinv;
    sd.cri = cri;
    sd.crj = crj;
  }
  const double dx = sd.delta[0], dy = sd.delta[1], dz = sd.delta[2];
  sd.vn = vn;
  sd.deltan = deltan;
  sd.wr1 = wr1;
  sd.wr2 = wr2;
  sd.wr3 = wr3;
  sd.vtr1 = vr1 - vn * en[0] - (dz * wr2 - dy * wr3);
  sd.vtr2 = vr2 - vn * en[1] - (dx * wr3 - dz * wr1);
  sd.vtr3 = vr3 - vn * en[2] - (dy * wr1 - dx * wr2);
  sd.P_diss = 0.0;
}

}  // namespace jkr
}  // namespace tribo

namespace LIGGGHTS {
namespace ContactModels {

template <>
class NormalModel<NORMAL_JKR> : public NormalModelBase {
 public:
  NormalModel(LAMMPS *lmp, IContactHistorySetup *hsetup, class ContactModelBase *c)
      : NormalModelBase(lmp, hsetup, c), Yeff(NULL), Geff(NULL), betaeff(NULL),
        gamma(NULL), cmb(c) {
    offset = hsetup->add_history_value("jkr_formed", "0");
    hsetup->add_history_value("jkr_step", "0");
    hsetup->add_history_value("jkr_active", "0");
    hsetup->add_history_value("jkr_a", "0");
    hsetup->add_history_value("jkr_ratio", "0");
    hsetup->add_history_value("jkr_Fne", "0");
    hsetup->add_history_value("jkr_FC", "0");
    hsetup->add_history_value("jkr_etaN", "0");
    c->add_history_offset(tribo::jkr::kHistoryName, offset);
  }

  void registerSettings(Settings &) {}
  inline void postSettings(IContactHistorySetup *, ContactModelBase *) {}

  void connectToProperties(PropertyRegistry &registry) {
    const char *caller = cmb->is_wall() ? "fix wall/gran model jkr" : "pair_style gran model jkr";
    if (force->nktv2p != 1.0)
      error->all(FLERR, "model jkr: needs units si or cgs (force in the units of the moduli)");
    registry.registerProperty("Yeff", &MODEL_PARAMS::createYeff, caller);
    registry.registerProperty("Geff", &MODEL_PARAMS::createGeff, caller);
    registry.registerProperty("betaeff", &MODEL_PARAMS::createBetaEff, caller);
    registry.registerProperty("surfaceEnergy", &tribo::jkr::create_surface_energy, caller);
    registry.connect("Yeff", Yeff, caller);
    registry.connect("Geff", Geff, caller);
    registry.connect("betaeff", betaeff, caller);
    registry.connect("surfaceEnergy", gamma, caller);
    memo_R = -1.0;  // the materials may have changed since the last run
    register_gap_distance(registry.max_type());
  }

  inline double stressStrainExponent() { return 1.5; }

  void beginPass(SurfacesIntersectData &, ForceData &, ForceData &) {}
  void endPass(SurfacesIntersectData &, ForceData &, ForceData &) {}

  inline void surfacesIntersect(SurfacesIntersectData &sidata, ForceData &i_forces,
                                ForceData &j_forces) {
    if (sidata.contact_flags) *sidata.contact_flags |= CONTACT_NORMAL_MODEL;
    double *const h = &sidata.contact_history[offset];
    if (sidata.computeflag && sidata.shearupdate) {
      if (h[tribo::jkr::FORMED] < 0.5) ensure_gap_distance(sidata);
      h[tribo::jkr::FORMED] = 1.0;
      h[tribo::jkr::STEP] = (double)update->ntimestep;
    }
    apply(sidata, h, i_forces, j_forces);
  }

  void surfacesClose(SurfacesCloseData &scdata, ForceData &i_forces, ForceData &j_forces) {
    using namespace tribo::jkr;
    double *const h = &scdata.contact_history[offset];
    h[ACTIVE] = 0.0;
    const bool update_history = scdata.computeflag && scdata.shearupdate;
    // a contact formed earlier and seen last step (a pair that left the close range
    // between two steps and came back must not keep a stale state)
    bool formed = h[FORMED] > 0.5 && (double)update->ntimestep - h[STEP] < 1.5;
    if (formed) {
      const double r = std::sqrt(scdata.rsq);
      const double R = reff(scdata);
      const Scales s = pair_scales(scdata.itype, scdata.jtype, R);
      if (scdata.radsum - r < -s.deltac) formed = false;  // the neck breaks
    }
    if (!formed) {
      if (update_history)
        for (int k = 0; k < NSLOT; ++k) h[k] = 0.0;
      if (scdata.contact_flags) *scdata.contact_flags &= ~CONTACT_NORMAL_MODEL;
      return;
    }
    if (scdata.contact_flags) *scdata.contact_flags |= CONTACT_NORMAL_MODEL;
    SurfacesIntersectData &sidata = static_cast<SurfacesIntersectData &>(scdata);
    fill_gap_geometry(lmp, sidata);
    if (update_history) h[STEP] = (double)update->ntimestep;
    sidata.has_force_update = true;
    apply(sidata, h, i_forces, j_forces);
  }

 private:
  /* F_C, a_0, delta_c of a type pair and reduced radius; the last result is kept
   * (equal spheres of one type pair need one cube root per step, not per contact). */
  tribo::jkr::Scales pair_scales(int it, int jt, double R) {
    if (R != memo_R || it != memo_it || jt != memo_jt) {
      memo = tribo::jkr::scales(gamma[it][jt], R, Yeff[it][jt]);
      memo_R = R;
      memo_it = it;
      memo_jt = jt;
    }
    return memo;
  }

  static double reff(const SurfacesCloseData &d) {
    return d.is_wall ? d.radi : d.radi * d.radj / (d.radi + d.radj);
  }

  /* Force of a formed contact at overlap sidata.deltan (negative in the gap). */
  void apply(SurfacesIntersectData &sidata, double *const h, ForceData &i_forces,
             ForceData &j_forces) {
    using namespace tribo::jkr;
    const int it = sidata.itype, jt = sidata.jtype;
    const double R = reff(sidata);
    const double E = Yeff[it][jt];
    const Scales s = pair_scales(it, jt, R);
    // warm start from the previous step's a/a_0 (0 for a new contact)
    const double y = sqrt_ratio(sidata.deltan / (kCbrt6 * s.deltac), std::sqrt(h[RATIO]));
    const double ratio = y * y;
    const double a = ratio * s.a0;
    const double Fne = elastic_force(s.FC, y);
    // viscoelastic damping (Eq. 2.16c) with the Tsuji-type coefficient of model
    // hertz evaluated at the JKR contact radius: eta_N = -2 sqrt(5/6) beta sqrt(2 E a m*)
    const double sqrtFiveOverSix = 0.91287092917527685576;
    const double etaN = -2.0 * sqrtFiveOverSix * betaeff[it][jt] * std::sqrt(2.0 * E * a * sidata.meff);
    const double Fn = Fne - etaN * sidata.vn;

    sidata.Fn = Fn;
    sidata.kn = 2.0 * E * a;         // Hertz tangent stiffness at this contact radius
    sidata.kt = 8.0 * Geff[it][jt] * a;  // k_T = 8 G_s a (Eq. 2.17)
    sidata.gamman = etaN;
    sidata.gammat = etaN;            // eta_T = eta_N (paper: eta_T ~ eta_N)

    h[ACTIVE] = 1.0;
    h[A] = a;
    h[RATIO] = ratio;
    h[FNE] = Fne;
    h[FC] = s.FC;
    h[ETAN] = etaN;

    if (sidata.is_wall) {
      const double f = Fn * sidata.area_ratio;
      i_forces.delta_F[0] += f * sidata.en[0];
      i_forces.delta_F[1] += f * sidata.en[1];
      i_forces.delta_F[2] += f * sidata.en[2];
    } else {
      i_forces.delta_F[0] += Fn * sidata.en[0];
      i_forces.delta_F[1] += Fn * sidata.en[1];
      i_forces.delta_F[2] += Fn * sidata.en[2];
      j_forces.delta_F[0] -= Fn * sidata.en[0];
      j_forces.delta_F[1] -= Fn * sidata.en[1];
      j_forces.delta_F[2] -= Fn * sidata.en[2];
    }
  }

  /* A new contact of spheres smaller than those present at `run` (inserted later)
   * may need a larger gap range: enlarge it now.  Pair style and walls read the
   * factor at every step; the pair's neighbor list covers the gap while the skin
   * exceeds delta_c.  Every rank that computes the pair sees it touch at the same
   * step, so the ranks agree. */
  void ensure_gap_distance(const SurfacesIntersectData &sidata) {
    const double R = reff(sidata);
    const tribo::jkr::Scales s = pair_scales(sidata.itype, sidata.jtype, R);
    const double need = 1.0 + s.deltac / sidata.radsum;
    if (need > neighbor->contactDistanceFactor)
      neighbor->register_contact_dist_factor(1.0 + 1.5 * (need - 1.0));
  }

  /* LIGGGHTS calls surfacesClose only within contactDistanceFactor * (r_i + r_j)
   * (walls: gap < (factor - 1) r_i).  delta_c / r is largest for the smallest
   * sphere against a wall (R = r); take the smallest radius present now and a
   * margin of 1.5. */
  void register_gap_distance(int max_type) {
    double rmin_local = 1e300;
    for (int i = 0; i < atom->nlocal; ++i)
      if (atom->radius[i] > 0.0 && atom->radius[i] < rmin_local) rmin_local = atom->radius[i];
    double rmin = 1e300;
    MPI_Allreduce(&rmin_local, &rmin, 1, MPI_DOUBLE, MPI_MIN, world);
    if (rmin >= 1e299) {
      if (comm->me == 0)
        error->warning(FLERR, "model jkr: no particles at init; the gap range of the contacts "
                              "is set by the particles present at the next run (or set "
                              "neigh_modify contact_distance_factor)");
      return;
    }
    double ratio = 0.0;
    for (int i = 1; i <= max_type; ++i)
      for (int j = 1; j <= max_type; ++j) {
        const tribo::jkr::Scales s = tribo::jkr::scales(gamma[i][j], rmin, Yeff[i][j]);
        ratio = std::fmax(ratio, s.deltac / rmin);
      }
    neighbor->register_contact_dist_factor(1.0 + 1.5 * ratio);
  }

  double **Yeff;
  double **Geff;
  double **betaeff;
  double **gamma;
  int offset;
  class ContactModelBase *cmb;
  double memo_R = -1.0;
  int memo_it = -1, memo_jt = -1;
  tribo::jkr::Scales memo = {0.0, 0.0, 0.0};
};

}  // namespace ContactModels
}  // namespace LIGGGHTS

#endif
#endif
