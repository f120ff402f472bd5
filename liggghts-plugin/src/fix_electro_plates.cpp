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
#include "update.h"

#include "style_args.h"
#include "tribo_util.h"

using namespace LAMMPS_NS;
using tribo::fail;
using tribo::fmt;
namespace el = tribo::electro;

FixElectroPlates::FixElectroPlates(LAMMPS *lmp, int narg, char **arg)
    : FixElectroBase(lmp, narg, arg),
      axis_(-1), p1_(0), p2_(2), lo_(0.0), hi_(0.0), method_(CONVERGED), tol_(1e-6),
      cut_mode_(CUT_AUTO), cut_value_(0.0), rc_(0.0), za_(-1), rc_search_(0.0), rc_key_(0),
      rc_auto_(0.0), bin_w_(0.0), nbins_(64), calibrating_(false), calibrated_(false), n_cal_(0.0),
      q_cal_(0.0), s_cal_(-1.0), h_cal_(-1.0), step_cal_(-1), modes_rms_(false),
      mode_cut_(HUGE_VAL), mesh_(false), near_(0.0), mesh_eps_(-1.0) {
  restart_global = 1;
  bool have_lo = false, have_hi = false, have_method = false, have_mirror = false;
  static const char *const xyz[] = {"x", "y", "z", 0};
  static const char *const methods[] = {"paper", "converged", 0};
  static const char *const yesno[] = {"yes", "no", 0};
  static const char *const zaxes[] = {"inplane", "x", "y", "z", 0};
  static const char *const farfields[] = {"none", "mesh", 0};
  static const char *const modeses[] = {"tol", "rms", 0};
  bool have_modes = false;
  bool have_cutoff = false;
  double near_given = -1.0;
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
    } else if (a.key("modes")) {
      modes_rms_ = a.choice(modeses, "'tol' or 'rms'") == 1;
      have_modes = true;
    } else if (a.key("farfield")) {
      mesh_ = a.choice(farfields, "'none' or 'mesh'") == 1;
    } else if (a.key("near")) {
      near_given = a.positive("a positive in-plane distance in m (the direct part of farfield mesh)");
    } else if (a.key("meshtol")) {
      mesh_eps_ = a.number();
      if (!(mesh_eps_ >= 1e-6 && mesh_eps_ <= 0.1)) a.bad("a per-pair force error bound in [1e-6, 0.1]");
    } else if (a.key("cutoff")) {
      have_cutoff = true;
      a.need(1);
      if (!strcmp(a.peek(), "auto")) {
        a.word();
        cut_mode_ = CUT_AUTO;
      } else if (!strcmp(a.peek(), "rms")) {
        a.word();
        a.name("cutoff rms");
        cut_mode_ = CUT_RMS;
        cut_value_ = a.number();
        if (!(cut_value_ > 0.0 && cut_value_ <= 0.5)) a.bad("an RMS force error in (0, 0.5] of the mean force");
      } else if (!strcmp(a.peek(), "gravity")) {
        a.word();
        a.name("cutoff gravity");
        cut_mode_ = CUT_GRAVITY;
        cut_value_ = a.positive("a positive fraction");
      } else {
        cut_mode_ = CUT_VALUE;
        cut_value_ = a.positive("'auto', 'rms E', 'gravity F' or a positive distance in m");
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
  if (method_ == PAPER && cut_mode_ == CUT_RMS)
    fail(error, cmd_, fmt("keyword 'cutoff rms' (value '%g') chooses the converged method's "
                          "cutoff; method paper cuts at zc (keyword 'zc')",
                          cut_value_));
  if (cut_mode_ == CUT_RMS && tol_ > cut_value_)
    fail(error, cmd_, fmt("keyword 'cutoff rms' (value '%g') is a target below the pairs' own "
                          "tolerance 'tol' (value '%g'): choose tol <= the RMS target",
                          cut_value_, tol_));
  if (have_modes && method_ == PAPER)
    fail(error, cmd_, fmt("keyword 'modes' (value '%s') belongs to method converged, not method paper",
                          modes_rms_ ? "rms" : "tol"));
  if (modes_rms_ && cut_mode_ != CUT_RMS)
    fail(error, cmd_, "keyword 'modes' (value 'rms') needs 'cutoff rms E': the modes are cut in its calibration");
  static const char *const axis_names[] = {"x", "y", "z"};
  if (method_ != PAPER && (have_mirror || za_ >= 0))
    fail(error, cmd_, fmt("keyword '%s' (value '%s') belongs to method paper, not method converged",
                          have_mirror ? "mirror" : "zaxis",
                          have_mirror ? (paper_.mirror ? "yes" : "no") : axis_names[za_]));
  if (za_ >= 0 && za_ == axis_)
    fail(error, cmd_, fmt("keyword 'zaxis' (value '%c') must be parallel to the plates, not their "
                          "normal 'axis %c'",
                          "xyz"[za_], "xyz"[axis_]));
  if (mesh_ && method_ == PAPER)
    fail(error, cmd_, "keyword 'farfield' (value 'mesh') belongs to method converged, not method paper");
  if (mesh_ && have_cutoff)
    fail(error, cmd_, fmt("keyword 'cutoff' (value '%s') and 'farfield mesh' exclude each other: the mesh "
                          "takes every pair beyond the direct part's radius (keyword 'near')",
                          cut_mode_ == CUT_RMS ? "rms" : cut_mode_ == CUT_GRAVITY ? "gravity" :
                          cut_mode_ == CUT_AUTO ? "auto" : fmt("%g", cut_value_).c_str()));
  if (!mesh_ && (near_given > 0.0 || mesh_eps_ > 0.0))
    fail(error, cmd_, fmt("keyword '%s' (value '%g') belongs to 'farfield mesh'",
                          near_given > 0.0 ? "near" : "meshtol", near_given > 0.0 ? near_given : mesh_eps_));
  if (mesh_ && incremental_)
    fail(error, cmd_, "keyword 'refresh' (value 'incremental') and 'farfield mesh' exclude each other: a changed "
                      "charge's far part is on the grid; use 'refresh charge'");
  near_ = near_given;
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
    cp_ = el::ConvergedParams(tol_, modes_rms_ ? el::kModesSwitch : el::kDefaultSwitch);
    if (mesh_) {
      how = mesh_setup(L);
    } else if (cut_mode_ == CUT_VALUE) {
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
    } else if (cut_mode_ == CUT_RMS) {
      // measured at the first evaluation (update_cutoff); kept across runs and restarts
      rc_auto_ = el::cutoff_radius(tol_, L);
      if (!calibrated_) rc_ = rc_auto_;
      if (modes_rms_ && calibrated_) cp_.set_mode_cut(mode_cut_);
      how = fmt("method converged: tol %g, cutoff%s for an RMS force error %g of the mean force of "
                "the charged particles, measured on them with the cutoff of tol (%g L) at the first "
                "evaluation and whenever their number, total |q|, in-plane RMS spread or RMS distance "
                "from the mid-plane changed by more than 10 %%",
                tol_, modes_rms_ ? " and Fourier-Bessel modes per pair" : "", cut_value_, rc_auto_ / L);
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
  if (cut_mode_ == CUT_RMS) {
    // calibrate at the first evaluation with charged particles and when their number or total
    // charge changed by more than 10 % since (one decision on every rank: global sums)
    calibrating_ = st.any && (!calibrated_ || fabs(st.n - n_cal_) > 0.1 * n_cal_ ||
                              fabs(st.qsum - q_cal_) > 0.1 * q_cal_);
    // or when they rearranged at constant number and charge (a cloud that compacts, spreads or
    // moves towards or away from the plates)
    if (st.any && arrangement_moved()) calibrating_ = true;
    if (calibrating_) {
      n_cal_ = st.n;
      q_cal_ = st.qsum;
      rc_ = rc_auto_;
      if (modes_rms_) {
        mode_cut_ = HUGE_VAL;  // the calibrating evaluation sums the modes of tol
        cp_.set_mode_cut(mode_cut_);
      }
    }
    return;
  }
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

/* cutoff rms: the charged particles' in-plane RMS spread about their centroid s and their RMS
 * distance h from the mid-plane (one global sum); true when either moved by more than 10 % (of
 * at least 0.05 L) since the last calibration, whose values they become when it comes.  Cost: a
 * loop over the local atoms and a reduction of 6 numbers per evaluation. */
bool FixElectroPlates::arrangement_moved() {
  const double *q = atom->q, mid = 0.5 * (lo_ + hi_), L = hi_ - lo_;
  double **x = atom->x;
  double loc[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0}, g[6];
  for (int i = 0; i < atom->nlocal; ++i) {
    if (q[i] == 0.0 || !(atom->mask[i] & groupbit)) continue;
    const double a = x[i][p1_], b = x[i][p2_], h = x[i][axis_] - mid;
    loc[0] += 1.0;
    loc[1] += a;
    loc[2] += b;
    loc[3] += a * a;
    loc[4] += b * b;
    loc[5] += h * h;
  }
  MPI_Allreduce(loc, g, 6, MPI_DOUBLE, MPI_SUM, world);
  if (!(g[0] > 0.0)) return false;
  const double m1 = g[1] / g[0], m2 = g[2] / g[0];
  const double s = sqrt(fmax(0.0, g[3] / g[0] - m1 * m1 + g[4] / g[0] - m2 * m2)), h = sqrt(g[5] / g[0]);
  const bool moved = s_cal_ >= 0.0 && (fabs(s - s_cal_) > 0.1 * fmax(s_cal_, 0.05 * L) ||
                                       fabs(h - h_cal_) > 0.1 * fmax(h_cal_, 0.05 * L));
  if (s_cal_ < 0.0 || moved || !calibrated_ || calibrating_) {
    s_cal_ = s;
    h_cal_ = h;
  }
  return moved;
}

/* clamped height and its sin/cos of each source once per evaluation, not once per pair */
void FixElectroPlates::prepare_sources() {
  const int n = nsources();
  sites_.resize(n);
  for (int k = 0; k < n; ++k) sites_[k] = el::make_site(ps_, src(k)[axis_] - lo_, src(k)[4]);
  if (calibrating_) {
    bin_w_ = rc_auto_ / nbins_;
    bins_.assign(3 * (size_t)nbins_ * nlocal_src(), 0.0);
  }
}

/* calibration: the force F of one pair on own source k, into the bin of its in-plane distance */
void FixElectroPlates::calibrate_bin(int k, double r2, const double *F) { calibrate_at(k, sqrt(r2), F); }

/* the same at in-plane distance r (m): the bin of r */
void FixElectroPlates::calibrate_at(int k, double r, const double *F) {
  int b = (int)(r / bin_w_);
  b = b < nbins_ ? b : nbins_ - 1;
  double *t = &bins_[3 * ((size_t)nbins_ * k + b)];
  t[0] += F[0];
  t[1] += F[1];
  t[2] += F[2];
}

/* calibration of pair (k, j) (own sources k and, if own_j, j; pf its forces): without modes rms
 * all of it at its in-plane distance; with it, each Fourier-Bessel mode m >= 2 of the pair at its
 * effective distance mode_seff(m, s) L (the mode alone with exact K0, K1) and the rest at r. */
void FixElectroPlates::calibrate_pair(int k, int j, double d1, double d2, double r2, const el::PairForce &pf,
                                      bool own_j) {
  if (!modes_rms_) {
    calibrate_bin(k, r2, pf.Fi);
    if (own_j) calibrate_bin(j, r2, pf.Fj);
    return;
  }
  const double L = hi_ - lo_;
  const el::PlateSite &si = sites_[k], &sj = sites_[j];
  const el::detail::PairGeom g =
      el::detail::pair_geom_sites(ps_, d1, d2, si.a, sj.a, el::detail::pair_s_min(ps_, si, sj));
  double ri[3] = {pf.Fi[0], pf.Fi[1], pf.Fi[2]}, rj[3] = {pf.Fj[0], pf.Fj[1], pf.Fj[2]};
  if (g.s >= cp_.s_switch) {
    const int M = cp_.fb_terms(g.s);
    for (int m = 2; m <= M; ++m) {
      const double se = el::ConvergedParams::mode_seff(m, g.s);
      if (!(se < HUGE_VAL)) break;
      const el::PairForce pm =
          el::detail::assemble(ps_, src(k)[3], src(j)[3], g, el::fourier_bessel_mode(g.s, si, sj, m));
      calibrate_at(k, se * L, pm.Fi);
      if (own_j) calibrate_at(j, se * L, pm.Fj);
      for (int c = 0; c < 3; ++c) {
        ri[c] -= pm.Fi[c];
        rj[c] -= pm.Fj[c];
      }
    }
  }
  calibrate_bin(k, r2, ri);
  if (own_j) calibrate_bin(j, r2, rj);
}

/* cutoff rms E, at a calibrating evaluation (the cutoff of tol): for each bin edge c the RMS over
 * the charged particles of the force of their pairs beyond c (the error a cutoff at c makes
 * against this evaluation), the cutoff the smallest edge from which on every edge is within
 * 0.9 E of the mean force (the kernels' own error, ~0.06 tol RMS, comes on top). */
void FixElectroPlates::finish_evaluation() {
  if (!calibrating_) return;
  const int n = nlocal_src(), nb = nbins_;
  std::vector<double> loc(nb + 2, 0.0), glob(nb + 2, 0.0);
  for (int k = 0; k < n; ++k) {
    const double *F = fstore_[own_atom(k)];
    loc[nb] += sqrt(F[0] * F[0] + F[1] * F[1] + F[2] * F[2]);
    loc[nb + 1] += 1.0;
    double t[3] = {0.0, 0.0, 0.0};
    for (int b = nb - 1; b >= 1; --b) {
      const double *e = &bins_[3 * ((size_t)nb * k + b)];
      t[0] += e[0];
      t[1] += e[1];
      t[2] += e[2];
      loc[b] += t[0] * t[0] + t[1] * t[1] + t[2] * t[2];
    }
  }
  MPI_Allreduce(loc.data(), glob.data(), nb + 2, MPI_DOUBLE, MPI_SUM, world);
  const double cnt = glob[nb + 1] > 0.0 ? glob[nb + 1] : 1.0;
  const double mean = glob[nb] / cnt, target = 0.9 * cut_value_ * mean;
  int best = nb;
  for (int b = nb - 1; b >= 1 && sqrt(glob[b] / cnt) <= target; --b) best = b;
  const double L = hi_ - lo_;
  rc_ = best * bin_w_;
  if (modes_rms_) {
    mode_cut_ = best < nb ? rc_ / L : HUGE_VAL;
    cp_.set_mode_cut(mode_cut_);
  }
  calibrating_ = false;
  calibrated_ = true;
  step_cal_ = update->ntimestep;
  std::vector<double>().swap(bins_);
  if (rc_ < rc_auto_) request_rebuild();  // a list of the shorter cutoff
  if (comm->me == 0) {
    const double err = best < nb ? sqrt(glob[best] / cnt) / mean : 0.0;
    std::string m = fmt("%s: cutoff rms %g calibrated at step " BIGINT_FORMAT " on %.0f charged "
                        "particles: cutoff %g m = %g L (RMS force of the pairs beyond it %.3g of "
                        "the mean force; the cutoff of tol %g L)%s\n",
                        cmd_.c_str(), cut_value_, step_cal_, cnt, rc_, rc_ / L, err, rc_auto_ / L,
                        modes_rms_ ? ", mode m >= 2 of a pair summed where m s - ln(m)/pi is below it"
                                   : "");
    if (screen) fputs(m.c_str(), screen);
    if (logfile) fputs(m.c_str(), logfile);
  }
}

/* Global restart record: [3 if calibrated (0 if not), cutoff, n, sum |q|, s and h at the
 * calibration, the modes rms cut (-1: none)] (cutoff rms: a restarted run keeps the measured
 * cutoff as the uninterrupted run does; a record of 4 with 1 first, written before s and h,
 * leaves them to the next evaluation; one of 6 with 2 first was written before modes rms). */
void FixElectroPlates::write_restart(FILE *fp) {
  if (comm->me != 0) return;
  const double rec[7] = {calibrated_ ? 3.0 : 0.0, rc_, n_cal_, q_cal_, s_cal_, h_cal_,
                         mode_cut_ < HUGE_VAL ? mode_cut_ : -1.0};
  int size = (int)sizeof(rec);
  fwrite(&size, sizeof(int), 1, fp);
  fwrite(rec, sizeof(double), 7, fp);
}

void FixElectroPlates::restart(char *buf) {
  const double *rec = (const double *)buf;
  if (cut_mode_ != CUT_RMS || !(rec[0] > 0.0)) return;
  calibrated_ = true;
  rc_ = rec[1];
  n_cal_ = rec[2];
  q_cal_ = rec[3];
  if (rec[0] > 1.5) {
    s_cal_ = rec[4];
    h_cal_ = rec[5];
  }
  if (rec[0] > 2.5 && modes_rms_ && rec[6] > 0.0) mode_cut_ = rec[6];
}

/* Forces on sources ki and kj from their pair; false beyond the cutoff. */
bool FixElectroPlates::pair(int ki, int kj, el::PairForce &pf, double &r2) const {
  return pair_sites(src(ki), src(kj), src(ki)[3], src(kj)[3], sites_[ki], sites_[kj], pf, r2);
}

/* The same for particles at xi and xj with charges qi, qj and sites si, sj. */
bool FixElectroPlates::pair_sites(const double *xi, const double *xj, double qi, double qj, const el::PlateSite &si,
                                  const el::PlateSite &sj, el::PairForce &pf, double &r2) const {
  const double d1 = xi[p1_] - xj[p1_], d2 = xi[p2_] - xj[p2_];
  double sw = -1.0;  // the switch distance of method paper (< 0: the in-plane one)
  r2 = d1 * d1 + d2 * d2;
  if (za_ >= 0) {
    sw = fabs(xi[za_] - xj[za_]);
    if (!(sw < rc_)) return false;
  } else if (r2 >= rc_ * rc_) {
    return false;
  }
  pf = method_ == PAPER ? el::pair_paper(ps_, paper_, qi, qj, d1, d2, si, sj, sw)
                        : el::pair_converged(ps_, cp_, qi, qj, d1, d2, si, sj);
  return true;
}

/* refresh incremental: the pair forces of unit charges at xi and xj (radii ri, rj), as the full
 * evaluation gives them (sites from the positions, the same cutoff test). */
bool FixElectroPlates::pair_at(const double *xi, double ri, const double *xj, double rj, double *gi, double *gj) {
  el::PairForce pf;
  double r2;
  if (!pair_sites(xi, xj, 1.0, 1.0, el::make_site(ps_, xi[axis_] - lo_, ri), el::make_site(ps_, xj[axis_] - lo_, rj),
                  pf, r2))
    return false;
  gi[p1_] = pf.Fi[0];
  gi[axis_] = pf.Fi[1];
  gi[p2_] = pf.Fi[2];
  gj[p1_] = pf.Fj[0];
  gj[axis_] = pf.Fj[1];
  gj[p2_] = pf.Fj[2];
  return true;
}

/* refresh incremental: the image force of charge q at x (radius r), as self_force gives it. */
void FixElectroPlates::self_at(const double *x, double r, double q, double *f) {
  const el::PlateSite st = el::make_site(ps_, x[axis_] - lo_, r);
  el::SelfForce sf = method_ == PAPER ? el::self_paper(ps_, paper_, q, st) : el::self_converged(ps_, q, st);
  f[axis_] += sf.Fy;
}

void FixElectroPlates::pair_force(int, int ki, int kj, double *f) {
  el::PairForce pf;
  double r2;
  if (!pair(ki, kj, pf, r2)) return;
  if (calibrating_) calibrate_bin(ki, r2, pf.Fi);
  f[p1_] += pf.Fi[0];
  f[axis_] += pf.Fi[1];
  f[p2_] += pf.Fi[2];
}

void FixElectroPlates::pair_force_both(int ki, int kj, double *fi, double *fj) {
  el::PairForce pf;
  double r2;
  if (!pair(ki, kj, pf, r2)) return;
  if (calibrating_) {
    calibrate_bin(ki, r2, pf.Fi);
    calibrate_bin(kj, r2, pf.Fj);
  }
  fi[p1_] += pf.Fi[0];
  fi[axis_] += pf.Fi[1];
  fi[p2_] += pf.Fi[2];
  fj[p1_] += pf.Fj[0];
  fj[axis_] += pf.Fj[1];
  fj[p2_] += pf.Fj[2];
}

/* The listed pairs, inlined (no virtual call and no indirection per pair): the force on own
 * source k summed over its partners in the list's order and added to its atom's after them. */
template <bool kPaper, bool kMesh>
void FixElectroPlates::sum_pairs() {
  const int nown = nlocal_src();
  const double rc2 = rc_ * rc_;
  const bool cal = calibrating_;
  for (int k = 0; k < nown; ++k) {
    const double *xi = src(k);
    const double xi1 = xi[p1_], xi2 = xi[p2_], qi = xi[3];
    const el::PlateSite si = sites_[k];
    double a0 = 0.0, a1 = 0.0, a2 = 0.0;
    for (int n = first_[k]; n < first_[k + 1]; ++n) {
      const int j = nbr_[n];
      const double *xj = src(j);
      const double d1 = xi1 - xj[p1_], d2 = xi2 - xj[p2_], r2 = d1 * d1 + d2 * d2;
      if (r2 >= rc2) continue;
      const el::PairForce pf =
          kPaper  ? el::pair_paper(ps_, paper_, qi, xj[3], d1, d2, si, sites_[j], -1.0)
          : kMesh ? el::pair_converged_near(ps_, cp_, *pm_, qi, xj[3], d1, d2, si, sites_[j])
                  : el::pair_converged(ps_, cp_, qi, xj[3], d1, d2, si, sites_[j]);
      a0 += pf.Fi[0];
      a1 += pf.Fi[1];
      a2 += pf.Fi[2];
      if (cal) calibrate_pair(k, j, d1, d2, r2, pf, j < nown);
      if (j < nown) {
        double *fj = fstore_[own_atom(j)];
        fj[p1_] += pf.Fj[0];
        fj[axis_] += pf.Fj[1];
        fj[p2_] += pf.Fj[2];
      }
    }
    double *fi = fstore_[own_atom(k)];
    fi[p1_] += a0;
    fi[axis_] += a1;
    fi[p2_] += a2;
  }
}

void FixElectroPlates::compute_pairs() {
  if (za_ >= 0)
    FixElectroBase::compute_pairs();  // zaxis x|y|z: the switch on the axial distance (pair())
  else if (method_ == PAPER)
    sum_pairs<true>();
  else if (mesh_) {
    sum_pairs<false, true>();
    mesh_far_field();
  } else
    sum_pairs<false>();
}

/* farfield mesh: the grid spans the box's extent along the two in-plane axes (periodic ones as
 * their period, bounded ones padded: plate_mesh.h); it is the same on every rank (replicated). */
std::string FixElectroPlates::mesh_setup(double L) {
  if (!(near_ > 0.0)) near_ = 0.5 * L;
  rc_ = near_;  // the pair list's cutoff: the direct part
  el::PlateMeshConfig cfg;
  const int ax[2] = {p1_, p2_};
  for (int d = 0; d < 2; ++d) {
    cfg.lo[d] = domain->boxlo[ax[d]] / L;
    cfg.hi[d] = domain->boxhi[ax[d]] / L;
    cfg.periodic[d] = domain->periodicity[ax[d]] != 0;
  }
  cfg.s_direct = near_ / L;
  cfg.eps = mesh_eps_ > 0.0 ? mesh_eps_ : fmax(tol_, 1e-6);
  pm_.reset(new el::PlateMesh());
  std::string why;
  if (!pm_->setup(cfg, &why))
    fail(error, cmd_, fmt("farfield mesh with 'near' %g m = %g L and 'meshtol' %g: %s", near_, near_ / L, cfg.eps,
                          why.c_str()));
  return fmt("method converged: tol %g, farfield mesh: pairs within %g m = %g L summed directly, the far "
             "parts of %d modes on a replicated grid of %d x %d (FFT %d x %d, spacing %g x %g L, "
             "split tau %.4g L^2, meshtol %g)",
             tol_, near_, near_ / L, pm_->modes(), pm_->grid_n(0), pm_->grid_n(1), pm_->fft_n(0), pm_->fft_n(1),
             pm_->spacing(0), pm_->spacing(1), pm_->tau(), cfg.eps);
}

/* farfield mesh: every rank assigns its own charged particles, the grids are summed over the
 * ranks, every rank solves them and interpolates the far field at its own particles. */
void FixElectroPlates::mesh_far_field() {
  const double iL = 1.0 / (hi_ - lo_);
  const int n = nlocal_src();
  int any = n > 0 ? 1 : 0;  // nothing charged anywhere: no grid work
  if (comm->nprocs > 1) MPI_Allreduce(MPI_IN_PLACE, &any, 1, MPI_INT, MPI_MAX, world);
  if (!any) return;
  pm_->clear();
  for (int k = 0; k < n; ++k) {
    const double *x = src(k);
    pm_->assign(x[p1_] * iL, x[p2_] * iL, sites_[k].sa, sites_[k].ca, x[3]);
  }
  std::vector<double> &g = pm_->grids();
  if (comm->nprocs > 1) MPI_Allreduce(MPI_IN_PLACE, g.data(), (int)g.size(), MPI_DOUBLE, MPI_SUM, world);
  pm_->solve();
  for (int k = 0; k < n; ++k) {
    const double *x = src(k);
    double gr[3];
    pm_->gradient(x[p1_] * iL, x[p2_] * iL, sites_[k].sa, sites_[k].ca, x[3], gr);
    const double c = -el::kCoulomb * x[3] * iL * iL;
    double *f = fstore_[own_atom(k)];
    f[p1_] += c * gr[0];
    f[p2_] += c * gr[1];
    f[axis_] += c * gr[2];
  }
}

void FixElectroPlates::self_force(int, int k, double *f) {
  const double q = src(k)[3];
  el::SelfForce sf = method_ == PAPER ? el::self_paper(ps_, paper_, q, sites_[k])
                                      : el::self_converged(ps_, q, sites_[k]);
  f[axis_] += sf.Fy;
}
