#include "fix_drag_disperser.h"

#include <cmath>
#include <cstring>

#include "atom.h"
#include "error.h"
#include "update.h"

#include "phys_constants.h"
#include "style_args.h"
#include "tribo_util.h"

using namespace LAMMPS_NS;
using namespace FixConst;
using tribo::fail;
using tribo::fmt;

FixDragDisperser::FixDragDisperser(LAMMPS *lmp, int narg, char **arg)
    : Fix(lmp, narg, arg), mu_(-1), rhog_(-1), r_well_(-1), r_holes_(-1), t_base_(-1), n_holes_(0),
      ring_(-1), z_funnel_(0), r_duct_(-1), slope_(0), u_jet_(-1), u_holes_(-1), u_duct_(-1),
      until_(0), law_(tribocpl::SYAMLAL) {
  cmd_ = fmt("fix %s drag/disperser", narg > 0 ? arg[0] : "?");
  bool duct = false;
  tribo::StyleArgs a(error, cmd_, narg, arg, 3);
  while (a.more()) {
    if (a.key("viscosity")) {
      mu_ = a.positive("a gas viscosity > 0 (Pa s)");
    } else if (a.key("density")) {
      rhog_ = a.positive("a gas density > 0 (kg/m^3)");
    } else if (a.key("well")) {
      r_well_ = a.positive("the well radius > 0 (m)");
    } else if (a.key("holes")) {
      a.need(4);
      n_holes_ = (int)a.integer_in(1, 1000, "a number of holes 1..1000");
      r_holes_ = a.positive("the radius of the circle of hole axes > 0 (m)");
      t_base_ = a.positive("the base thickness > 0 (m)");
      ring_ = a.positive("the half width of the ring drawn into the holes > 0 (m)");
    } else if (a.key("duct")) {
      a.need(4);
      z_funnel_ = a.number();
      r_duct_ = a.positive("the duct radius > 0 (m)");
      const double r_out = a.positive("the outlet radius > 0 (m)");
      const double l_fun = a.positive("the funnel length > 0 (m)");
      slope_ = (r_duct_ - r_out) / l_fun;
      duct = true;
    } else if (a.key("speeds")) {
      a.need(3);
      u_jet_ = a.at_least(0.0, "a speed >= 0 (m/s)");
      u_holes_ = a.at_least(0.0, "a speed >= 0 (m/s)");
      u_duct_ = a.at_least(0.0, "a speed >= 0 (m/s)");
    } else if (a.key("until")) {
      until_ = a.positive("a time > 0 (s)");
    } else if (a.key("law")) {
      const char *w = a.word();
      if (!tribocpl::drag_law(w, law_)) a.bad("gidaspow, syamlal, bvk or difelice");
    } else {
      a.unknown();
    }
  }
  const char *missing = mu_ < 0 ? "viscosity" : rhog_ < 0 ? "density" : r_well_ < 0 ? "well" :
                        n_holes_ == 0 ? "holes" : !duct ? "duct" : u_jet_ < 0 ? "speeds" : 0;
  if (missing) fail(error, cmd_, fmt("needs keyword '%s'", missing));
  if (z_funnel_ > -t_base_)
    fail(error, cmd_, fmt("keyword 'duct': the funnel top z = %g m must lie below the base (z = %g m)",
                          z_funnel_, -t_base_));
  vector_flag = 1;
  size_vector = 4;
  global_freq = 1;
  extvector = 1;
  for (int k = 0; k < 4; ++k) sum_[k] = 0.0;
}

int FixDragDisperser::setmask() { return POST_FORCE; }

void FixDragDisperser::field(const double *x, double *u) const {
  u[0] = u[1] = u[2] = 0.0;
  const double r = std::sqrt(x[0] * x[0] + x[1] * x[1]);
  if (x[2] > 0.0) {
    if (std::fabs(r - r_holes_) < ring_) {
      // toward the throat of the nearest hole (first hole on +x), on its axis at z = -t_base
      const double dth = 2.0 * tribo::phys::pi / n_holes_;
      const double k = std::floor(std::atan2(x[1], x[0]) / dth + 0.5);
      const double d[3] = {r_holes_ * std::cos(k * dth) - x[0], r_holes_ * std::sin(k * dth) - x[1],
                           -t_base_ - x[2]};
      const double n = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      if (n > 0.0)
        for (int c = 0; c < 3; ++c) u[c] = u_holes_ * d[c] / n;
    } else if (r > 0.0) {
      const double ur = u_jet_ * (r < r_well_ ? r / r_well_ : r_well_ / r);
      u[0] = ur * x[0] / r;
      u[1] = ur * x[1] / r;
    }
  } else if (x[2] > -t_base_) {
    u[2] = -u_holes_;
  } else {
    u[2] = -u_duct_;
    if (x[2] < z_funnel_) {
      u[0] = -u_duct_ * slope_ * x[0] / r_duct_;
      u[1] = -u_duct_ * slope_ * x[1] / r_duct_;
    }
  }
}

void FixDragDisperser::setup(int vflag) { post_force(vflag); }

void FixDragDisperser::post_force(int) {
  double loc[4] = {0.0, 0.0, 0.0, 0.0};
  if (until_ <= 0.0 || update->atime + (update->ntimestep - update->atimestep) * update->dt < until_) {
    const int nlocal = atom->nlocal;
    double **x = atom->x, **v = atom->v, **f = atom->f;
    const double *radius = atom->radius;
    const int *mask = atom->mask;
    for (int i = 0; i < nlocal; ++i) {
      if (!(mask[i] & groupbit)) continue;
      double u[3];
      field(x[i], u);
      const double s[3] = {u[0] - v[i][0], u[1] - v[i][1], u[2] - v[i][2]};
      const double w = std::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
      const double K = w > 0.0 ? tribocpl::drag_ka(law_, 1.0, 2.0 * radius[i], rhog_, mu_, w) : 0.0;
      for (int c = 0; c < 3; ++c) {
        f[i][c] += K * s[c];
        loc[c] += K * s[c];
      }
      loc[3] += 1.0;
    }
  }
  MPI_Allreduce(loc, sum_, 4, MPI_DOUBLE, MPI_SUM, world);
}

double FixDragDisperser::compute_vector(int n) { return sum_[n]; }
