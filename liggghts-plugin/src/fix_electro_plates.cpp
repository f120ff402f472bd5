#include "fix_electro_plates.h"

#include <climits>
#include <cmath>
#include <cstring>

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_gravity.h"
#include "modify.h"

#include "style_args.h"
#include "tribo_util.h"

using namespace LAMMPS_NS;
using tribo::fail;
using tribo::fmt;
namespace el = tribo::electro;

FixElectroPlates::FixElectroPlates(LAMMPS *lmp, int narg, char **arg)
    : FixElectroBase(lmp, narg, arg),
      axis_(-1), p1_(0), p2_(2), lo_(0.0), hi_(0.0), method_(CONVERGED), tol_(1e-6),
      cut_mode_(CUT_AUTO), cut_value_(0.0), rc_(0.0), za_(-1), rc_search_(0.0), rc_key_(0) {
  bool have_lo = false, have_hi = false, have_method = false, have_mirror = false;
  static const char *const xyz[] = {"x", "y", "z", 0};
  static const char *const methods[] = {"paper", "converged", 0};
  static const char *const yesno[] = {"yes", "no", 0};
  static const char *const zaxes[] = {"inplane", "x", "y", "z", 0};
  tribo::StyleArgs a(error, cmd_, narg, arg, 3);
  while (a.more()) {
    if (parse_common(a)) continue;
    if (a.key("axis")) {
      axis_ = a.choice(xyz, "x, y or z");
    } else if (a.key("lo")) {
      lo_ = a.number();
      have_lo = true;
    } else if (a.key("hi")) {
      hi_ = a.number();
      have_hi = true;
    } else if (a.key("method")) {
      method_ = a.choice(methods, "'paper' or 'converged'") == 0 ? PAPER : CONVERGED;
      have_method = true;
    } else if (a.key("nim")) {
      paper_.N_im = (int)a.integer_in(0, 1000, "0..1000 image pairs");
    } else if (a.key("zff")) {
      paper_.z_ff_over_L = a.positive("a positive multiple of the gap");
    } else if (a.key("zc")) {
      paper_.z_c_over_L = a.positive("a positive multiple of the gap");
    } else if (a.key("mirror")) {
      paper_.mirror = a.choice(yesno, "'yes' or 'no'") == 0;
      have_mirror = true;
    } else if (a.key("zaxis")) {
      za_ = a.choice(zaxes, "inplane, x, y or z") - 1;
    } else if (a.key("tol")) {
      tol_ = a.number();
      if (tol_ < 1e-13 || tol_ > 0.1) a.bad("a relative force error in [1e-13, 0.1]");
    } else if (a.key("cutoff")) {
      a.need(1);
      if (!strcmp(a.peek(), "auto")) {
        a.word();
        cut_mode_ = CUT_AUTO;
      } else if (!strcmp(a.peek(), "gravity")) {
        a.word();
        a.name("cutoff gravity");
        cut_mode_ = CUT_GRAVITY;
        cut_value_ = a.positive("a positive fraction");
      } else {
        cut_mode_ = CUT_VALUE;
        cut_value_ = a.positive("'auto', 'gravity F' or a positive distance in m");
      }
    } else {
      a.unknown();
    }
  }
  if (axis_ < 0) fail(error, cmd_, "needs keyword 'axis x|y|z' (the plates' normal)");
  if (!have_lo || !have_hi || !(hi_ > lo_))
    fail(error, cmd_, fmt("needs keywords 'lo Y0 hi Y1' with Y1 > Y0 (got lo %g, hi %g)", lo_, hi_));
  if (!have_method) fail(error, cmd_, "needs keyword 'method paper|converged'");
  if (method_ == PAPER && cut_mode_ == CUT_GRAVITY)
    fail(error, cmd_, fmt("keyword 'cutoff gravity' (value '%g') chooses the converged method's "
                          "cutoff; method paper cuts at zc (keyword 'zc')",
                          cut_value_));
  static const char *const axis_names[] = {"x", "y", "z"};
  if (method_ != PAPER && (have_mirror || za_ >= 0))
    fail(error, cmd_, fmt("keyword '%s' (value '%s') belongs to method paper, not method converged",
                          have_mirror ? "mirror" : "zaxis",
                          have_mirror ? (paper_.mirror ? "yes" : "no") : axis_names[za_]));
  if (za_ >= 0 && za_ == axis_)
    fail(error, cmd_, fmt("keyword 'zaxis' (value '%c') must be parallel to the plates, not their "
                          "normal 'axis %c'",
                          "xyz"[za_], "xyz"[axis_]));
  p1_ = axis_ == 0 ? 1 : 0;
  p2_ = axis_ == 2 ? 1 : 2;
  finish_parse();
}

void FixElectroPlates::init_style() {
  const double L = hi_ - lo_;
  // each particle's centre is evaluated at least its own radius from a plate, each pair at
  // least at the sum of the radii (PlateSite); the setup adds only the floor 1e-9 L
  ps_ = el::PlateSetup(L, 0.0, 0.0);
  std::string how;
  if (method_ == PAPER) {
    rc_ = paper_.z_c_over_L * L;
    how = fmt("method paper: N_im %d, z_ff %g L, z_c %g L", paper_.N_im, paper_.z_ff_over_L,
              paper_.z_c_over_L);
    if (cut_mode_ == CUT_VALUE) {
      rc_ = fmin(rc_, cut_value_);
      how += fmt(", cutoff %g m", cut_value_);
    }
    if (!paper_.mirror) how += ", mirror no (the truncation as printed near the upper plate too)";
    if (za_ >= 0) {
      // the pair search is in-plane: its radius must hold every pair within rc_ along za_
      const int other = 3 - axis_ - za_;
      const double w = domain->boxhi[other] - domain->boxlo[other];
      rc_search_ = sqrt(rc_ * rc_ + w * w);
      how += fmt(", z_ff and z_c on the distance along %c (the paper's reading)", "xyz"[za_]);
    }
  } else {
    cp_ = el::ConvergedParams(tol_);
    if (cut_mode_ == CUT_VALUE) {
      rc_ = cut_value_;
      how = fmt("method converged: tol %g, cutoff %g m (given)", tol_, rc_);
    } else if (cut_mode_ == CUT_GRAVITY) {
      // follows the charged particles: update_cutoff() at each evaluation
      rc_ = 0.3 * L;
      rc_key_ = INT_MIN;
      how = fmt("method converged: tol %g, cutoff follows the charged particles (pair force "
                "beyond it below %g of the weight of the lightest charged particle for the "
                "largest charge, recomputed at each evaluation)",
                tol_, cut_value_);
    } else {
      rc_ = el::cutoff_radius(tol_, L);
      how = fmt("method converged: tol %g, cutoff %g m = %g L (pair force beyond it below tol x "
                "q_i q_j/(4 pi eps0 L^2))",
                tol_, rc_, rc_ / L);
    }
  }
  if (comm->me == 0) {
    std::string m = fmt("%s: plates %c = %g and %g m (gap %g m), %s\n", cmd_.c_str(), "xyz"[axis_],
                        lo_, hi_, L, how.c_str());
    if (screen) fputs(m.c_str(), screen);
    if (logfile) fputs(m.c_str(), logfile);
  }
}

/* cutoff gravity F: the in-plane distance beyond which every pair force is below
 * F m_min g (g of the run's fix gravity) for the largest charge, i.e. cutoff_radius at the tolerance
 * F m_min g L^2 / (q_max^2 / (4 pi eps0)).  The tolerance is rounded down to a
 * grid of 1/32 decade (a cutoff at most 1/32 decade too conservative), so that
 * the bisection runs only when the grid point changes, not at every evaluation
 * of a powder whose charge grows. */
namespace {
/* |g| of the run's `fix gravity` (the first one), m/s^2; without one the project's g_earth */
double run_gravity(Modify *modify) {
  Fix *f = modify->find_fix_style("gravity", 0);
  if (!f) return tribo::phys::g_earth;
  double g[3];
  static_cast<FixGravity *>(f)->get_gravity(g);
  return sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
}
}  // namespace

void FixElectroPlates::update_cutoff(const ChargedStats &st) {
  if (!st.any || !(st.mmin < 1e300)) return;  // nothing charged (or no masses): nothing to cut
  const double L = hi_ - lo_;
  const double F0 = el::kCoulomb * st.qmax * st.qmax / (L * L);
  double lt = log10(cut_value_ * st.mmin * run_gravity(modify) / F0);
  if (!(lt < 10.0)) lt = 10.0;
  if (!(lt > -30.0)) lt = -30.0;
  const int key = (int)floor(32.0 * lt);
  if (key == rc_key_) return;
  rc_key_ = key;
  rc_ = el::cutoff_radius(pow(10.0, key / 32.0), L);
}

/* clamped height and its sin/cos of each source once per evaluation, not once per pair */
void FixElectroPlates::prepare_sources() {
  const int n = nsources();
  sites_.resize(n);
  for (int k = 0; k < n; ++k) sites_[k] = el::make_site(ps_, src(k)[axis_] - lo_, src(k)[4]);
}

/* Forces on sources ki and kj from their pair; false beyond the cutoff. */
bool FixElectroPlates::pair(int ki, int kj, el::PairForce &pf) const {
  const double *xi = src(ki), *xj = src(kj);
  const double d1 = xi[p1_] - xj[p1_], d2 = xi[p2_] - xj[p2_];
  double sw = -1.0;  // the switch distance of method paper (< 0: the in-plane one)
  if (za_ >= 0) {
    sw = fabs(xi[za_] - xj[za_]);
    if (!(sw < rc_)) return false;
  } else if (d1 * d1 + d2 * d2 >= rc_ * rc_) {
    return false;
  }
  const double qi = xi[3], qj = xj[3];
  pf = method_ == PAPER ? el::pair_paper(ps_, paper_, qi, qj, d1, d2, sites_[ki], sites_[kj], sw)
                        : el::pair_converged(ps_, cp_, qi, qj, d1, d2, sites_[ki], sites_[kj]);
  return true;
}

void FixElectroPlates::pair_force(int, int ki, int kj, double *f) {
  el::PairForce pf;
  if (!pair(ki, kj, pf)) return;
  f[p1_] += pf.Fi[0];
  f[axis_] += pf.Fi[1];
  f[p2_] += pf.Fi[2];
}

void FixElectroPlates::pair_force_both(int ki, int kj, double *fi, double *fj) {
  el::PairForce pf;
  if (!pair(ki, kj, pf)) return;
  fi[p1_] += pf.Fi[0];
  fi[axis_] += pf.Fi[1];
  fi[p2_] += pf.Fi[2];
  fj[p1_] += pf.Fj[0];
  fj[axis_] += pf.Fj[1];
  fj[p2_] += pf.Fj[2];
}

void FixElectroPlates::self_force(int, int k, double *f) {
  const double q = src(k)[3];
  el::SelfForce sf = method_ == PAPER ? el::self_paper(ps_, paper_, q, sites_[k])
                                      : el::self_converged(ps_, q, sites_[k]);
  f[axis_] += sf.Fy;
}
