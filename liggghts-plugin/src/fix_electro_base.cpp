#include "fix_electro_base.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <ctime>

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "neighbor.h"
#include "update.h"

#include "style_args.h"
#include "tribo_util.h"

using namespace LAMMPS_NS;
using namespace FixConst;
using tribo::fail;
using tribo::fmt;

FixElectroBase::FixElectroBase(LAMMPS *lmp, int narg, char **arg)
    : Fix(lmp, narg, arg),
      cmd_(std::string("fix ") + arg[0] + " " + arg[2]),
      every_(1),
      refresh_charge_(false),
      incremental_(false),
      nrefresh_(0),
      ninc_(0),
      nchanged_(0),
      rc_eval_(-1.0),
      fstore_(NULL),
      time_(0.0),
      cpu_(0.0),
      nevals_(0),
      npairs_(0),
      rc_lo_(0.0),
      rc_hi_(0.0),
      last_eval_(-1),
      skin_user_(-1.0),
      nbuilds_(0),
      npairs_list_(0),
      nlocal_src_(0),
      rc_built_(0.0),
      skin_built_(0.0),
      rebuild_(true) {
  prd_built_[0] = prd_built_[1] = prd_built_[2] = 0.0;
  if (strcmp(update->unit_style, "si") != 0)
    fail(error, cmd_, fmt("requires 'units si', got units '%s'", update->unit_style));
  if (!atom->q_flag)
    fail(error, cmd_,
         fmt("requires per-atom charge q (e.g. 'atom_style hybrid granular charge'), got "
             "atom_style '%s'",
             atom->atom_style));
  if (!atom->radius_flag)
    fail(error, cmd_, fmt("requires particle radii, got atom_style '%s'", atom->atom_style));
  vector_flag = 1;
  size_vector = 2;
  global_freq = 1;
  extvector = 0;
  peratom_flag = 1;
  size_peratom_cols = 3;
  peratom_freq = 1;
  restart_peratom = 1;
  create_attribute = 1;
}

FixElectroBase::~FixElectroBase() {
  atom->delete_callback(id, 0);
  atom->delete_callback(id, 1);
  memory->destroy(fstore_);
}

bool FixElectroBase::parse_common(tribo::StyleArgs &a) {
  if (a.key("every")) {
    every_ = (int)a.integer_in(1, 2147483647L, "1..2147483647");
    return true;
  }
  if (a.key("refresh")) {
    a.need(1);
    std::string w = a.peek();
    if (w != "none" && w != "charge" && w != "incremental")
      fail(error, cmd_, fmt("keyword 'refresh' expects none, charge or incremental, got '%s'", w.c_str()));
    a.word();
    refresh_charge_ = w != "none";
    incremental_ = w == "incremental";
    return true;
  }
  if (a.key("skin")) {
    a.need(1);
    if (!strcmp(a.peek(), "auto")) {
      a.word();
      skin_user_ = -1.0;
    } else {
      skin_user_ = a.at_least(0.0, "'auto' or a distance >= 0 in m");
    }
    return true;
  }
  return false;
}

void FixElectroBase::finish_parse() {
  if (incremental_ && !incremental_supported())
    fail(error, cmd_, "keyword 'refresh' value 'incremental' needs pair forces of the charges' positions only "
                      "(fix electro/plates; fix electro/coulomb with a fixed cutoff RC); use 'refresh charge'");
  grow_arrays(atom->nmax);
  atom->add_callback(0);
  atom->add_callback(1);
  for (int i = 0; i < atom->nlocal; ++i) set_arrays(i);
}

int FixElectroBase::setmask() { return POST_FORCE | POST_RUN; }

void FixElectroBase::init() {
  init_style();
  rebuild_ = true;
}

void FixElectroBase::setup(int) {
  time_ = 0.0;
  cpu_ = 0.0;
  nevals_ = 0;
  rc_lo_ = 1e300;
  rc_hi_ = 0.0;
  nbuilds_ = 0;
  nrefresh_ = 0;
  ninc_ = nchanged_ = 0;
  rebuild_ = true;  // the atoms were exchanged and sorted; the box may have changed
  // held forces restored from a restart file stay valid until the next evaluation
  bigint due = update->ntimestep - update->ntimestep % every_;
  bool restored = true;  // a rank without atoms holds nothing stale
  for (int i = 0; i < atom->nlocal && restored; ++i) restored = fstore_[i][3] == (double)due;
  int all = 0, mine = restored ? 1 : 0;
  MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_MIN, world);
  if (!(all && update->ntimestep % every_ != 0)) {
    evaluate();
  } else if (incremental_) {  // charges set between two runs
    update_changed();
  } else if (refresh_charge_ && charges_changed()) {
    evaluate();
    ++nrefresh_;
  }
  double **f = atom->f;
  for (int i = 0; i < atom->nlocal; ++i)
    if (atom->mask[i] & groupbit)
      for (int d = 0; d < 3; ++d) f[i][d] += fstore_[i][d];
}

/* CPU time of this process, s: what the evaluations cost on a machine shared with other jobs,
 * where the wall time also counts the waits for a core. */
static double cpu_seconds() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

/* refresh charge: whether any charge of the group differs from the one of the last evaluation
 * (a particle charged at a wall, a charged particle inserted), on any rank. */
bool FixElectroBase::charges_changed() {
  int mine = 0, any = 0;
  double *q = atom->q;
  int *mask = atom->mask;
  for (int i = 0; i < atom->nlocal && !mine; ++i)
    if ((mask[i] & groupbit) && q[i] != fstore_[i][4]) mine = 1;
  any = mine;
  if (comm->nprocs > 1) MPI_Allreduce(&mine, &any, 1, MPI_INT, MPI_MAX, world);
  return any != 0;
}

/* refresh incremental: the held forces are those of one evaluation with the current charges, each
 * charged particle at the position of its held terms (column 5-7: that of the last evaluation,
 * or of its last charge change).  At a step where charges changed, only their terms are updated:
 * a changed particle c is moved to its current position, its force recomputed from its pairs
 * with every other charged particle (at their held positions, summed over all ranks) and its own
 * image term at the new position and charge; every other charged particle k within the cutoff
 * loses the old pair term q_k q_c,old G(x_k, x_c,old) and gains q_k q_c G(x_k, x_c).  The
 * changed charges (old and new charge and position, radius) are gathered on every rank, so a pair
 * across ranks or a periodic boundary is found as the full evaluation finds it; the same
 * forces as a full evaluation at those positions, to round-off.  More than 1/8 of the charged
 * particles changed: a full evaluation instead (it costs about as much).  Returns whether
 * anything changed. */
bool FixElectroBase::update_changed() {
  const int nlocal = atom->nlocal;
  double *q = atom->q, **x = atom->x, *radius = atom->radius;
  int *mask = atom->mask;
  std::vector<int> mine;
  long cnt[2] = {0, 0}, all[2] = {0, 0};  // changed, charged now
  for (int i = 0; i < nlocal; ++i)
    if (mask[i] & groupbit) {
      if (q[i] != fstore_[i][4]) mine.push_back(i);
      if (q[i] != 0.0) ++cnt[1];
    }
  cnt[0] = (long)mine.size();
  if (comm->nprocs > 1)
    MPI_Allreduce(cnt, all, 2, MPI_LONG, MPI_SUM, world);
  else
    all[0] = cnt[0], all[1] = cnt[1];
  if (all[0] == 0) return false;
  // a cutoff other than the held terms' (cutoff rms measured at the last evaluation, cutoff
  // gravity): a full evaluation
  if (rc_eval_ < 0.0) rc_eval_ = cutoff();  // held forces restored from a restart file
  if (8 * all[0] > all[1] || cutoff() != rc_eval_) {
    evaluate();
    ++nrefresh_;
    return true;
  }
  // each changed charge: old position and charge, new position and charge, radius
  const int R = 9, np = comm->nprocs;
  std::vector<double> rec(R * mine.size() + 1);
  for (size_t n = 0; n < mine.size(); ++n) {
    const int i = mine[n];
    double *r = &rec[R * n];
    for (int d = 0; d < 3; ++d) {
      r[d] = fstore_[i][5 + d];
      r[4 + d] = x[i][d];
    }
    r[3] = fstore_[i][4];
    r[7] = q[i];
    r[8] = radius[i];
  }
  std::vector<int> counts(np, 0), disp(np, 0);
  int mycount = R * (int)mine.size();
  if (np > 1) MPI_Allgather(&mycount, 1, MPI_INT, counts.data(), 1, MPI_INT, world);
  else counts[0] = mycount;
  int tot = 0;
  for (int r = 0; r < np; ++r) {
    disp[r] = tot;
    tot += counts[r];
  }
  std::vector<double> chg(tot + 1);
  if (np > 1)
    MPI_Allgatherv(rec.data(), mycount, MPI_DOUBLE, chg.data(), counts.data(), disp.data(), MPI_DOUBLE, world);
  else
    std::copy(rec.begin(), rec.begin() + tot, chg.begin());
  const int nc = tot / R, first = disp[comm->me] / R;
  // the changed particles' new state; slot[i]: 1 + the changed charge that local atom i is
  std::vector<int> slot(nlocal, 0);
  for (size_t n = 0; n < mine.size(); ++n) {
    const int i = mine[n];
    slot[i] = first + (int)n + 1;
    for (int d = 0; d < 3; ++d) fstore_[i][5 + d] = x[i][d];
    fstore_[i][4] = q[i];
  }
  // periodic images of a changed charge within the cutoff (a held position may lie a box outside)
  const double rc = cutoff(), rc2 = rc * rc;
  const int ax = plate_axis();
  const double *prd = domain->prd;
  int nimg[3];
  for (int d = 0; d < 3; ++d) nimg[d] = domain->periodicity[d] && rc > 0.0 ? (int)ceil(rc / prd[d]) + 1 : 0;
  std::vector<double> P(3 * (size_t)nc + 1, 0.0);  // per changed charge: sum of q_k G(x_c, x_k)
  double gk[3], gc[3];
  for (int k = 0; k < nlocal && rc > 0.0; ++k) {
    if (!(mask[k] & groupbit) || q[k] == 0.0) continue;
    const double qk = q[k], rk = radius[k], *xk = &fstore_[k][5];
    const bool kch = slot[k] != 0;
    double dF[3] = {0.0, 0.0, 0.0};
    for (int c = 0; c < nc; ++c) {
      const double *r = &chg[R * (size_t)c];
      for (int sx = -nimg[0]; sx <= nimg[0]; ++sx)
        for (int sy = -nimg[1]; sy <= nimg[1]; ++sy)
          for (int sz = -nimg[2]; sz <= nimg[2]; ++sz) {
            const double sh[3] = {sx * prd[0], sy * prd[1], sz * prd[2]};
            for (int pass = 0; pass < 2; ++pass) {  // 0: the new term, 1: the old one (unchanged k)
              if (pass == 1 && (kch || r[3] == 0.0)) break;
              if (pass == 0 && slot[k] == c + 1 && !(sx || sy || sz)) continue;  // itself
              const double *xc = pass == 0 ? r + 4 : r;
              double p[3], d2 = 0.0;
              for (int d = 0; d < 3; ++d) {
                p[d] = xc[d] + sh[d];
                if (d == ax) continue;
                const double g = xk[d] - p[d];
                d2 += g * g;
              }
              if (!(d2 < rc2) || !pair_at(xk, rk, p, r[8], gk, gc)) continue;
              if (pass == 0) {
                for (int d = 0; d < 3; ++d) P[3 * c + d] += qk * gc[d];
                if (!kch)
                  for (int d = 0; d < 3; ++d) dF[d] += r[7] * gk[d];
              } else {
                for (int d = 0; d < 3; ++d) dF[d] -= r[3] * gk[d];
              }
            }
          }
    }
    if (!kch)
      for (int d = 0; d < 3; ++d) fstore_[k][d] += qk * dF[d];
  }
  if (np > 1) MPI_Allreduce(MPI_IN_PLACE, P.data(), 3 * nc, MPI_DOUBLE, MPI_SUM, world);
  for (size_t n = 0; n < mine.size(); ++n) {
    const int i = mine[n], c = first + (int)n;
    for (int d = 0; d < 3; ++d) fstore_[i][d] = q[i] * P[3 * c + d];
    self_at(&fstore_[i][5], radius[i], q[i], fstore_[i]);
  }
  ++ninc_;
  nchanged_ += nc;
  return true;
}

void FixElectroBase::post_force(int) {
  bool due = update->ntimestep % every_ == 0;
  if (!due && refresh_charge_ && !incremental_ && charges_changed()) {
    due = true;
    ++nrefresh_;
  }
  if (due || incremental_) {
    double t0 = MPI_Wtime(), c0 = cpu_seconds();
    if (due)
      evaluate();
    else
      update_changed();  // the changed charges' terms, or a full evaluation if many changed
    time_ += MPI_Wtime() - t0;
    cpu_ += cpu_seconds() - c0;
  }
  double **f = atom->f;
  for (int i = 0; i < atom->nlocal; ++i)
    if (atom->mask[i] & groupbit)
      for (int d = 0; d < 3; ++d) f[i][d] += fstore_[i][d];
}

void FixElectroBase::post_run() {
  double tmax = 0.0, cmax = 0.0;
  MPI_Allreduce(&time_, &tmax, 1, MPI_DOUBLE, MPI_MAX, world);
  MPI_Allreduce(&cpu_, &cmax, 1, MPI_DOUBLE, MPI_MAX, world);
  if (comm->me == 0 && nevals_ > 0) {
    std::string rc = rc_lo_ == rc_hi_ ? fmt("cutoff %g m", rc_hi_)
                                      : fmt("cutoff %g .. %g m (it follows the charged particles)",
                                            rc_lo_, rc_hi_);
    std::string rf = refresh_charge_ ? fmt(" (%ld of them for changed charges)", nrefresh_) : "";
    if (incremental_) rf += fmt(" and %ld incremental updates for %ld changed charges", ninc_, nchanged_);
    std::string m = fmt("%s: %.6g s in %ld evaluations%s (%.4g ms each, slowest rank; CPU time %.6g s), "
                        "%ld pair-list builds (skin %g m), %s\n",
                        cmd_.c_str(), tmax, nevals_, rf.c_str(), 1e3 * tmax / nevals_, cmax, nbuilds_,
                        skin_built_, rc.c_str());
    if (screen) fputs(m.c_str(), screen);
    if (logfile) fputs(m.c_str(), logfile);
  }
}

/* The skin of the pair list: given, or LIGGGHTS' neighbour skin but at least
 * 5 % of the cutoff (a list 16 % longer than the pairs within the cutoff,
 * rebuilt when a particle has moved 2.5 % of the cutoff). */
double FixElectroBase::skin(double rc) const {
  if (skin_user_ >= 0.0) return skin_user_;
  return fmax(neighbor->skin, 0.05 * rc);
}

/* Whether the list of the last build still holds every pair within rc (this
 * rank's part; the caller reduces over ranks): the same charged particles
 * (their local indices may have changed with LIGGGHTS' sorting and exchange:
 * own_ is then remapped by tag), none moved more than skin/2, the cutoff not
 * grown, the periodic box unchanged. */
bool FixElectroBase::list_valid(const std::vector<int> &charged, double rc) {
  if (rebuild_ || rc > rc_built_ || (rc_built_ > 0.0 && !(rc > 0.0))) return false;
  for (int d = 0; d < 3; ++d)
    if (domain->periodicity[d] && domain->prd[d] != prd_built_[d]) return false;
  if (charged.size() != own_.size()) return false;
  const int *tag = atom->tag;
  if (charged != own_) {
    // the same atoms in other local slots (sorting, exchange) or other atoms; without atom IDs
    // ('atom_modify id no') they cannot be told apart: a new list
    if (!atom->tag_enable) return false;
    for (size_t n = 0; n < charged.size(); ++n) {
      const int i = charged[n];
      std::unordered_map<int, int>::const_iterator it = slot_of_.find(tag[i]);
      if (it == slot_of_.end()) return false;
      own_[it->second] = i;
    }
    // each slot taken exactly once: the tags of the slots are those of the build
    for (size_t k = 0; k < own_.size(); ++k)
      if (own_[k] >= atom->nlocal || tag[own_[k]] != tag_[k]) return false;
  } else {
    for (size_t k = 0; k < own_.size(); ++k)
      if (tag[own_[k]] != tag_[k]) return false;
  }
  const double lim = 0.25 * skin_built_ * skin_built_;
  double **x = atom->x;
  for (size_t k = 0; k < own_.size(); ++k) {
    const double *xb = &xbuild_[3 * k], *xi = x[own_[k]];
    const double dx = xi[0] - xb[0], dy = xi[1] - xb[1], dz = xi[2] - xb[2];
    if (dx * dx + dy * dy + dz * dz > lim) return false;
  }
  return true;
}

/* Which own sources (and periodic images of them) each rank needs until the
 * next build: those within `reach` (cutoff + skin) of the bounding box of that
 * rank's charged particles, measured as the cutoff is: in 3-D, or in the plane
 * of the plates (a source far along the normal is still within an in-plane
 * cutoff).  While no particle moves more than skin/2, every pair within the
 * cutoff was within the reach at the build.  O(own charged particles x ranks),
 * no rank holds all particles. */
void FixElectroBase::choose_sends(double reach) {
  double **x = atom->x;
  const int np = comm->nprocs, me = comm->me;
  const int ax = plate_axis();
  double mybox[6] = {1e300, 1e300, 1e300, -1e300, -1e300, -1e300};
  for (size_t k = 0; k < own_.size(); ++k)
    for (int d = 0; d < 3; ++d) {
      mybox[d] = fmin(mybox[d], x[own_[k]][d]);
      mybox[3 + d] = fmax(mybox[3 + d], x[own_[k]][d]);
    }
  std::vector<double> boxes(6 * np);
  if (np > 1)
    MPI_Allgather(mybox, 6, MPI_DOUBLE, boxes.data(), 6, MPI_DOUBLE, world);
  else
    memcpy(boxes.data(), mybox, sizeof(mybox));
  int nimg[3];
  for (int d = 0; d < 3; ++d)
    nimg[d] = domain->periodicity[d] && reach > 0.0 ? (int)ceil(reach / domain->prd[d]) : 0;
  send_.assign(np, std::vector<int>());
  if (reach > 0.0)
    for (size_t k = 0; k < own_.size(); ++k) {
      const int i = own_[k];
      for (int sx = -nimg[0]; sx <= nimg[0]; ++sx)
        for (int sy = -nimg[1]; sy <= nimg[1]; ++sy)
          for (int sz = -nimg[2]; sz <= nimg[2]; ++sz) {
            const bool shifted = sx || sy || sz;
            double p[3] = {x[i][0] + sx * domain->prd[0], x[i][1] + sy * domain->prd[1],
                           x[i][2] + sz * domain->prd[2]};
            for (int r = 0; r < np; ++r) {
              if (r == me && !shifted) continue;
              const double *b = &boxes[6 * r];
              if (b[0] > b[3]) continue;  // no charged particle there
              double d2 = 0.0;
              for (int d = 0; d < 3; ++d) {
                if (d == ax) continue;  // the plates' cutoff is in-plane
                double g = p[d] < b[d] ? b[d] - p[d] : (p[d] > b[3 + d] ? p[d] - b[3 + d] : 0.0);
                d2 += g * g;
              }
              if (d2 >= reach * reach) continue;
              const int rec[4] = {(int)k, sx, sy, sz};
              send_[r].insert(send_[r].end(), rec, rec + 4);
            }
          }
    }
  scount_.assign(np, 0);
  rcount_.assign(np, 0);
  sdisp_.assign(np, 0);
  rdisp_.assign(np, 0);
  for (int r = 0; r < np; ++r) scount_[r] = 5 * (int)(send_[r].size() / 4);
  if (np > 1)
    MPI_Alltoall(scount_.data(), 1, MPI_INT, rcount_.data(), 1, MPI_INT, world);
  else
    rcount_[0] = scount_[0];
  int stot = 0, rtot = 0;
  for (int r = 0; r < np; ++r) {
    sdisp_[r] = stot;
    rdisp_[r] = rtot;
    stot += scount_[r];
    rtot += rcount_[r];
  }
  sbuf_.assign(stot > 0 ? stot : 1, 0.0);
  src_.assign(5 * own_.size() + rtot, 0.0);
}

/* The sources of this evaluation: the own ones from the atoms, the others as
 * chosen at the last build, with their present positions, charges and radii. */
void FixElectroBase::send_sources() {
  double **x = atom->x, *q = atom->q, *radius = atom->radius;
  const int np = comm->nprocs;
  const size_t nown = own_.size();
  for (size_t k = 0; k < nown; ++k) {
    const int i = own_[k];
    double *s = &src_[5 * k];
    s[0] = x[i][0];
    s[1] = x[i][1];
    s[2] = x[i][2];
    s[3] = q[i];
    s[4] = radius[i];
  }
  nlocal_src_ = (int)nown;
  const double *prd = domain->prd;
  for (int r = 0; r < np; ++r) {
    const std::vector<int> &sl = send_[r];
    double *b = &sbuf_[sdisp_[r]];
    for (size_t n = 0; n < sl.size(); n += 4) {
      const int i = own_[sl[n]];
      b[0] = x[i][0] + sl[n + 1] * prd[0];
      b[1] = x[i][1] + sl[n + 2] * prd[1];
      b[2] = x[i][2] + sl[n + 3] * prd[2];
      b[3] = q[i];
      b[4] = radius[i];
      b += 5;
    }
  }
  double *recv = src_.size() > 5 * nown ? &src_[5 * nown] : NULL;
  if (np > 1)
    MPI_Alltoallv(sbuf_.data(), scount_.data(), sdisp_.data(), MPI_DOUBLE, recv, rcount_.data(),
                  rdisp_.data(), MPI_DOUBLE, world);
  else if (scount_[0])
    memcpy(recv, sbuf_.data(), sizeof(double) * scount_[0]);
}

/* The pair list: cells of edge >= reach over the sources (in the plane of
 * plates, if any), and for each own source its partners closer than reach. */
void FixElectroBase::build_list(double reach) {
  const int ax = plate_axis();
  const int ns = nsources(), nown = nlocal_src_;
  const bool half = symmetric_pairs();
  first_.assign(nown + 1, 0);
  nbr_.clear();
  npairs_list_ = 0;
  if (!(reach > 0.0) || ns < 2) return;
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (int k = 0; k < ns; ++k)
    for (int d = 0; d < 3; ++d) {
      lo[d] = fmin(lo[d], src_[5 * k + d]);
      hi[d] = fmax(hi[d], src_[5 * k + d]);
    }
  int ncell[3];
  double cinv[3];
  long total = 1;
  for (int d = 0; d < 3; ++d) {
    double ext = hi[d] - lo[d];
    // cells no smaller than the reach, so that the 27 (9) neighbour cells hold every partner
    int n = (d == ax || !(ext > 0.0)) ? 1 : (int)fmax(1.0, fmin(floor(ext / reach), 1e6));
    ncell[d] = n;
    cinv[d] = n > 1 ? n / (ext * (1.0 + 1e-12)) : 0.0;
    total *= n;
  }
  // never more cells than a few per source
  while (total > 8 * (long)ns + 27) {
    total = 1;
    for (int d = 0; d < 3; ++d) {
      if (ncell[d] > 1) {
        double ext = ncell[d] / cinv[d];
        ncell[d] /= 2;
        cinv[d] = ncell[d] / ext;
      }
      total *= ncell[d];
    }
  }
  std::vector<int> head(total, -1), next(ns, -1), cell(3 * (size_t)ns);
  // sources enter their cells in descending order, so that each cell lists them ascending
  for (int k = ns - 1; k >= 0; --k) {
    int *c = &cell[3 * (size_t)k];
    for (int d = 0; d < 3; ++d) {
      c[d] = (int)((src_[5 * k + d] - lo[d]) * cinv[d]);
      if (c[d] >= ncell[d]) c[d] = ncell[d] - 1;
      if (c[d] < 0) c[d] = 0;
    }
    int idx = (c[2] * ncell[1] + c[1]) * ncell[0] + c[0];
    next[k] = head[idx];
    head[idx] = k;
  }
  const double r2 = reach * reach;
  for (int k = 0; k < nown; ++k) {
    const double *xi = &src_[5 * k];
    const int *c = &cell[3 * (size_t)k];
    for (int cz = c[2] - 1; cz <= c[2] + 1; ++cz) {
      if (cz < 0 || cz >= ncell[2]) continue;
      for (int cy = c[1] - 1; cy <= c[1] + 1; ++cy) {
        if (cy < 0 || cy >= ncell[1]) continue;
        for (int cx = c[0] - 1; cx <= c[0] + 1; ++cx) {
          if (cx < 0 || cx >= ncell[0]) continue;
          for (int j = head[(cz * ncell[1] + cy) * ncell[0] + cx]; j >= 0; j = next[j]) {
            if (j == k || (half && j < nown && j < k)) continue;
            const double *xj = &src_[5 * j];
            double d2 = 0.0;
            for (int d = 0; d < 3; ++d) {
              if (d == ax) continue;
              const double g = xi[d] - xj[d];
              d2 += g * g;
            }
            if (d2 < r2) nbr_.push_back(j);
          }
        }
      }
    }
    first_[k + 1] = (int)nbr_.size();
  }
  npairs_list_ = 0;
  for (size_t n = 0; n < nbr_.size(); ++n) npairs_list_ += half && nbr_[n] < nown ? 2 : 1;
}

/* The own sources of a new list in the order of cells of half the reach (z, then y, then
 * x), so that the partners of a source lie close in memory (the order of the local atoms
 * is that of their creation or of LIGGGHTS' sorting). */
void FixElectroBase::sort_own(double reach) {
  const size_t n = own_.size();
  if (n < 2 || !(reach > 0.0)) return;
  double **x = atom->x;
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (size_t k = 0; k < n; ++k)
    for (int d = 0; d < 3; ++d) {
      lo[d] = fmin(lo[d], x[own_[k]][d]);
      hi[d] = fmax(hi[d], x[own_[k]][d]);
    }
  const double h = 0.5 * reach;
  double nc[3];
  for (int d = 0; d < 3; ++d) nc[d] = fmin(floor((hi[d] - lo[d]) / h) + 1.0, 1e5);
  std::vector<std::pair<double, int> > key(n);
  for (size_t k = 0; k < n; ++k) {
    const double *p = x[own_[k]];
    double c[3];
    for (int d = 0; d < 3; ++d) c[d] = fmin(floor((p[d] - lo[d]) / h), nc[d] - 1.0);
    key[k] = std::make_pair((c[2] * nc[1] + c[1]) * nc[0] + c[0], own_[k]);
  }
  std::sort(key.begin(), key.end());
  for (size_t k = 0; k < n; ++k) own_[k] = key[k].second;
}

void FixElectroBase::compute_pairs() {
  const bool half = symmetric_pairs();
  for (int k = 0; k < nlocal_src_; ++k) {
    double *fi = fstore_[own_[k]];
    const int i = own_[k];
    for (int n = first_[k]; n < first_[k + 1]; ++n) {
      const int j = nbr_[n];
      if (half && j < nlocal_src_)
        pair_force_both(k, j, fi, fstore_[own_[j]]);
      else
        pair_force(i, k, j, fi);
    }
  }
}

void FixElectroBase::evaluate() {
  const int nlocal = atom->nlocal;
  double *q = atom->q;
  int *mask = atom->mask;
  std::vector<int> charged;
  for (int i = 0; i < nlocal; ++i)
    if (q[i] != 0.0 && (mask[i] & groupbit)) charged.push_back(i);
  for (int i = 0; i < nlocal; ++i) fstore_[i][0] = fstore_[i][1] = fstore_[i][2] = 0.0;
  if (dynamic_cutoff()) {
    // max |q|, max r, min m (the min as the maximum of the negatives); count and sum |q|
    double loc[3] = {0.0, 0.0, -1e300}, glob[3], lsum[2] = {(double)charged.size(), 0.0}, gsum[2];
    for (size_t k = 0; k < charged.size(); ++k) {
      const int i = charged[k];
      loc[0] = fmax(loc[0], fabs(q[i]));
      loc[1] = fmax(loc[1], atom->radius[i]);
      if (atom->rmass_flag) loc[2] = fmax(loc[2], -atom->rmass[i]);
      lsum[1] += fabs(q[i]);
    }
    MPI_Allreduce(loc, glob, 3, MPI_DOUBLE, MPI_MAX, world);
    MPI_Allreduce(lsum, gsum, 2, MPI_DOUBLE, MPI_SUM, world);
    ChargedStats st;
    st.any = glob[0] > 0.0;
    st.qmax = glob[0];
    st.rmax = glob[1];
    st.mmin = -glob[2];
    st.n = gsum[0];
    st.qsum = gsum[1];
    update_cutoff(st);
  }
  const double rc = cutoff();
  rc_eval_ = rc;
  rc_lo_ = fmin(rc_lo_, rc);
  rc_hi_ = fmax(rc_hi_, rc);
  int stale = list_valid(charged, rc) ? 0 : 1, any = stale;
  if (comm->nprocs > 1) MPI_Allreduce(&stale, &any, 1, MPI_INT, MPI_MAX, world);
  if (any) {
    own_.swap(charged);
    const double sk = rc > 0.0 ? skin(rc) : 0.0;
    const double reach = rc > 0.0 ? rc + sk : 0.0;
    sort_own(reach);
    choose_sends(reach);
    send_sources();
    build_list(reach);
    tag_.resize(own_.size());
    xbuild_.resize(3 * own_.size());
    slot_of_.clear();
    for (size_t k = 0; k < own_.size(); ++k) {
      const int i = own_[k];
      tag_[k] = atom->tag[i];
      slot_of_[tag_[k]] = (int)k;
      for (int d = 0; d < 3; ++d) xbuild_[3 * k + d] = atom->x[i][d];
    }
    rc_built_ = rc;
    skin_built_ = sk;
    for (int d = 0; d < 3; ++d) prd_built_[d] = domain->prd[d];
    rebuild_ = false;
    ++nbuilds_;
  } else {
    send_sources();
  }
  prepare_sources();
  compute_pairs();
  for (int k = 0; k < nlocal_src_; ++k) self_force(own_[k], k, fstore_[own_[k]]);
  finish_evaluation();
  const double now = (double)update->ntimestep;
  for (int i = 0; i < nlocal; ++i) {
    fstore_[i][3] = now;
    fstore_[i][4] = q[i];
    for (int d = 0; d < 3; ++d) fstore_[i][5 + d] = atom->x[i][d];
  }
  npairs_ = npairs_list_;
  last_eval_ = update->ntimestep;
  ++nevals_;
}

double FixElectroBase::compute_vector(int n) {
  if (n == 0) return (double)nevals_;
  double loc = (double)npairs_, glob = 0.0;
  MPI_Allreduce(&loc, &glob, 1, MPI_DOUBLE, MPI_SUM, world);
  return glob;
}

void FixElectroBase::grow_arrays(int nmax) {
  memory->grow(fstore_, nmax, kHeld, "electro:fstore");
  array_atom = fstore_;
}

void FixElectroBase::copy_arrays(int i, int j, int) {
  memcpy(fstore_[j], fstore_[i], kHeld * sizeof(double));
}

void FixElectroBase::set_arrays(int i) {
  fstore_[i][0] = fstore_[i][1] = fstore_[i][2] = 0.0;
  fstore_[i][3] = -1.0;
  fstore_[i][4] = 0.0;  // a particle created charged is a changed charge (refresh charge)
  for (int d = 0; d < 3; ++d) fstore_[i][5 + d] = atom->x[i][d];
}

int FixElectroBase::pack_exchange(int i, double *buf) {
  memcpy(buf, fstore_[i], kHeld * sizeof(double));
  return kHeld;
}

int FixElectroBase::unpack_exchange(int nlocal, double *buf) {
  memcpy(fstore_[nlocal], buf, kHeld * sizeof(double));
  return kHeld;
}

int FixElectroBase::pack_restart(int i, double *buf) {
  buf[0] = 1 + kHeld;
  memcpy(buf + 1, fstore_[i], kHeld * sizeof(double));
  return 1 + kHeld;
}

int FixElectroBase::base_restart_len(int nlocal, int nth) const {
  double **extra = atom->extra;
  int m = 0;
  for (int k = 0; k < nth; ++k) m += static_cast<int>(extra[nlocal][m]);
  const int n = static_cast<int>(extra[nlocal][m]) - 1 - extra_restart();
  return n >= kHeld ? kHeld : (n >= 5 ? 5 : 4);
}

void FixElectroBase::unpack_restart(int nlocal, int nth) {
  double **extra = atom->extra;
  int m = 0;
  for (int k = 0; k < nth; ++k) m += static_cast<int>(extra[nlocal][m]);
  const int n = base_restart_len(nlocal, nth);
  memcpy(fstore_[nlocal], &extra[nlocal][m + 1], n * sizeof(double));
  // a file without the charges of the last evaluation: the charges as restored
  if (n == 4) fstore_[nlocal][4] = atom->q[nlocal];
  if (n < kHeld) {
    // without the positions of the held terms: refresh incremental cannot update them, a new evaluation
    for (int d = 0; d < 3; ++d) fstore_[nlocal][5 + d] = atom->x[nlocal][d];
    if (incremental_) fstore_[nlocal][3] = -1.0;
  }
}

double FixElectroBase::memory_usage() {
  return (double)atom->nmax * kHeld * sizeof(double) + sizeof(int) * (double)(nbr_.size() + first_.size()) +
         sizeof(double) * (double)(src_.size() + sbuf_.size() + xbuild_.size());
}
