/* FixTriboBase: the fix itself - construction, init/setup/post_force, global
 * outputs, the per-atom rows (grow, migrate, restart) and the ghost
 * communication.  The detector is in fix_tribo_contacts.cpp, the keywords in
 * fix_tribo_keywords.cpp, the materials in fix_tribo_materials.cpp. */
#include "fix_tribo_base.h"

#include <cstring>

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "pair.h"
#include "pair_gran.h"
#include "fix_contact_property_atom.h"
#include "update.h"

#include "event_log.h"
#include "fix_tribo_row.h"
#include "tribo_util.h"

using namespace LAMMPS_NS;
using namespace FixConst;
using namespace tribo_row;
using tribo::fail;
using tribo::fmt;

namespace {
enum { COMM_Q = 0 };
}  // namespace

FixTriboBase::FixTriboBase(LAMMPS *lmp, int narg, char **arg, int nextra)
    : Fix(lmp, narg, arg),
      cmd_(std::string("fix ") + arg[0] + " " + arg[2]),
      nextra_(nextra),
      acc_cols_(2 + nextra),
      area_mode_(AREA_OVERLAP),
      pair_charging_(true),
      pair_charging_set_(false),
      max_contacts_(16),
      vref_(10.0),
      pair_(NULL),
      fp_youngs_(NULL),
      fp_poisson_(NULL),
      state_(NULL),
      acc_(NULL),
      nmax_acc_(0),
      row_len_(0),
      nevent_pp_(0.0),
      nevent_pw_(0.0),
      log_(NULL),
      comm_mode_(COMM_Q),
      nlocal_active_(-1),
      active_valid_(false),
      time_(0.0),
      ncalls_(0),
      log_every_(1000),
      log_append_(false),
      detect_pair_style_(true),
      pair_contacts_(NULL),
      nbusy_(0),
      busy_valid_(false),
      own_reset_(false),
      wall_cand_valid_(false),
      detect_skin_(0.1),
      skin_c_(0.0),
      cand_valid_(false),
      npasses_(0) {
  if (strcmp(update->unit_style, "si") != 0)
    fail(error, cmd_, fmt("requires 'units si', got units '%s'", update->unit_style));
  if (!atom->q_flag)
    fail(error, cmd_,
         fmt("requires per-atom charge q (e.g. 'atom_style hybrid granular charge'), "
             "got atom_style '%s'",
             atom->atom_style));
  if (!atom->radius_flag || !atom->rmass_flag)
    fail(error, cmd_,
         fmt("requires granular atoms with radius and mass, got atom_style '%s'",
             atom->atom_style));
  if (!atom->tag_enable) fail(error, cmd_, "requires atom IDs");

  vector_flag = 1;
  global_freq = 1;
  extvector = 0;
  peratom_flag = 1;
  size_peratom_cols = 2 + nextra_;
  peratom_freq = 1;
  restart_global = 1;
  restart_peratom = 1;
  create_attribute = 1;
  comm_forward = 1 + nextra_;  // q and the model columns of ghost atoms
  comm_reverse = acc_cols_;
}

FixTriboBase::~FixTriboBase() {
  atom->delete_callback(id, 0);
  atom->delete_callback(id, 1);
  memory->destroy(state_);
  memory->destroy(acc_);
  delete log_;
}

/* Asks the granular pair style to list, every step, the partners each atom
 * touches (PairGran::do_store_contact_forces: a fix contactproperty/atom
 * created at the pair style's init; its force loop adds each touching pair). */
void FixTriboBase::request_pair_contacts() {
  Pair *p = force->pair_match("gran", 0);
  if (p) static_cast<PairGran *>(p)->do_store_contact_forces();
}

int FixTriboBase::setmask() { return PRE_FORCE | POST_FORCE | POST_RUN; }

void FixTriboBase::init() {
  if (force->newton_pair)
    fail(error, cmd_, "requires 'newton off' (pair contacts are followed on both ranks)");
  if (atom->map_style == 0)
    fail(error, cmd_, "requires 'atom_modify map array' (or hash) before the box is created");
  if (!comm->ghost_velocity)
    fail(error, cmd_, "requires ghost velocities: 'communicate single vel yes'");

  pair_ = force->pair_match("gran", 0);
  if (pair_charging_ && !pair_) {
    if (pair_charging_set_)
      fail(error, cmd_, "keyword 'pair yes' needs a granular pair style (pair_style gran)");
    pair_charging_ = false;
  }
  // The pair style's own list of touching partners (filled in its force loop):
  // requested in finish_parse(); absent if the pair style was defined after
  // this fix, then the distance pass finds the pair contacts.
  pair_contacts_ = NULL;
  own_reset_ = busy_valid_ = false;
  if (pair_charging_ && detect_pair_style_) {
    PairGran *pg = static_cast<PairGran *>(pair_);
    if (pg->storeContactForces() && pg->storeContactForcesEvery() == 1)
      pair_contacts_ = pg->fix_contact_forces();
    else
      request_pair_contacts();
    take_over_reset();
    if (!pair_contacts_ && comm->me == 0) {
      std::string m = cmd_ + ": pair contacts by a distance pass this run (the pair style "
                      "was defined after the fix)\n";
      if (screen) fputs(m.c_str(), screen);
      if (logfile) fputs(m.c_str(), logfile);
    }
  }
  fp_youngs_ = fp_poisson_ = NULL;
  resolve_walls();
  init_model();
  if (log_) {
    std::vector<std::string> names;
    for (size_t w = 0; w < wall_specs_.size(); ++w) names.push_back(wall_specs_[w].id);
    log_->init(names);
  }
}

void FixTriboBase::setup(int) {
  time_ = 0.0;
  ncalls_ = 0;
  npasses_ = 0;
  cand_valid_ = false;
  wall_cand_valid_ = false;
  skin_c_ = 0.0;
  detect_and_charge();
}

void FixTriboBase::post_force(int) {
  double t0 = MPI_Wtime();
  detect_and_charge();
  time_ += MPI_Wtime() - t0;
  ++ncalls_;
}

/* The fix's own cost, so that its overhead can be read off any run. */
void FixTriboBase::post_run() {
  give_back_reset();
  if (log_) log_->flush();
  double tmax = 0.0;
  MPI_Allreduce(&time_, &tmax, 1, MPI_DOUBLE, MPI_MAX, world);
  if (comm->me == 0 && ncalls_ > 0) {
    std::string m = fmt("%s: %.6g s in %ld steps (%.4g us/step, slowest rank), %ld passes over "
                        "the pair list (skin_c %g m)\n",
                        cmd_.c_str(), tmax, ncalls_, 1e6 * tmax / ncalls_, npasses_, skin_c_);
    if (screen) fputs(m.c_str(), screen);
    if (logfile) fputs(m.c_str(), logfile);
  }
}

/* ---------------------------------------------------------------------- */

double FixTriboBase::compute_vector(int n) {
  if (n == 0 || n == 1) {
    double loc = n == 0 ? nevent_pp_ : nevent_pw_, glob = 0;
    MPI_Allreduce(&loc, &glob, 1, MPI_DOUBLE, MPI_SUM, world);
    return glob;
  }
  if (n == 2) {
    double loc = 0, glob = 0;
    for (int i = 0; i < atom->nlocal; ++i)
      if (atom->mask[i] & groupbit) loc += atom->q[i];
    MPI_Allreduce(&loc, &glob, 1, MPI_DOUBLE, MPI_SUM, world);
    return glob;
  }
  int s = n - 3;
  if (s < 0 || s >= (int)wall_specs_.size()) return 0.0;
  double glob = 0;
  MPI_Allreduce(&wall_q_local_[s], &glob, 1, MPI_DOUBLE, MPI_SUM, world);
  return glob;
}

/* ---------------------------------------------------------------------- */

void FixTriboBase::grow_arrays(int nmax) {
  memory->grow(state_, nmax, row_len_, "tribo:state");
  array_atom = state_;
}

void FixTriboBase::copy_arrays(int i, int j, int) {
  memcpy(state_[j], state_[i], sizeof(double) * row_len_);
}

void FixTriboBase::set_arrays(int i) {
  memset(state_[i], 0, sizeof(double) * row_len_);
  state_[i][HDR - 2] = (double)atom->tag[i];
}

int FixTriboBase::pack_exchange(int i, double *buf) {
  int n = HDR + E * (int)state_[i][HDR - 1];
  memcpy(buf, state_[i], sizeof(double) * n);
  return n;
}

int FixTriboBase::unpack_exchange(int nlocal, double *buf) {
  int n = HDR + E * (int)buf[HDR - 1];
  memcpy(state_[nlocal], buf, sizeof(double) * n);
  return n;
}

int FixTriboBase::pack_restart(int i, double *buf) {
  int n = HDR + E * (int)state_[i][HDR - 1];
  buf[0] = n + 1;
  memcpy(buf + 1, state_[i], sizeof(double) * n);
  return n + 1;
}

void FixTriboBase::unpack_restart(int nlocal, int nth) {
  double **extra = atom->extra;
  int m = 0;
  for (int k = 0; k < nth; ++k) m += static_cast<int>(extra[nlocal][m]);
  int n = static_cast<int>(extra[nlocal][m]) - 1;
  memset(state_[nlocal], 0, sizeof(double) * row_len_);
  if (n > row_len_) n = row_len_;
  memcpy(state_[nlocal], &extra[nlocal][m + 1], sizeof(double) * n);
}

int FixTriboBase::size_restart(int i) { return HDR + E * (int)state_[i][HDR - 1] + 1; }

int FixTriboBase::maxsize_restart() { return row_len_ + 1; }

/* Global restart record: [len, nspecs, n_pp, n_pw, wall charges..., model...] */
void FixTriboBase::write_restart(FILE *fp) {
  double loc[2] = {nevent_pp_, nevent_pw_}, glob[2];
  MPI_Allreduce(loc, glob, 2, MPI_DOUBLE, MPI_SUM, world);
  std::vector<double> wq(wall_specs_.size(), 0.0);
  if (!wq.empty())
    MPI_Allreduce(wall_q_local_.data(), wq.data(), (int)wq.size(), MPI_DOUBLE, MPI_SUM, world);
  std::vector<double> model;
  pack_model_restart(model);
  if (comm->me != 0) return;
  std::vector<double> rec;
  rec.push_back((double)wall_specs_.size());
  rec.push_back(glob[0]);
  rec.push_back(glob[1]);
  rec.insert(rec.end(), wq.begin(), wq.end());
  rec.push_back((double)model.size());
  rec.insert(rec.end(), model.begin(), model.end());
  int size = (int)(rec.size() * sizeof(double));
  fwrite(&size, sizeof(int), 1, fp);
  fwrite(rec.data(), sizeof(double), rec.size(), fp);
}

void FixTriboBase::restart(char *buf) {
  double *rec = (double *)buf;
  int ns = (int)rec[0];
  if (ns != (int)wall_specs_.size())
    fail(error, cmd_,
         fmt("restart file has %d wall(s) for this fix, the input names %d", ns,
             (int)wall_specs_.size()));
  bool me0 = comm->me == 0;
  nevent_pp_ = me0 ? rec[1] : 0.0;
  nevent_pw_ = me0 ? rec[2] : 0.0;
  for (int s = 0; s < ns; ++s) wall_q_local_[s] = me0 ? rec[3 + s] : 0.0;
  int nm = (int)rec[3 + ns];
  unpack_model_restart(rec + 4 + ns, nm);
}

/* ---------------------------------------------------------------------- */

int FixTriboBase::pack_comm(int n, int *list, double *buf, int, int *) {
  double *q = atom->q;
  int m = 0;
  for (int k = 0; k < n; ++k) {
    buf[m++] = q[list[k]];
    for (int c = 0; c < nextra_; ++c) buf[m++] = state_[list[k]][col_extra(c)];
  }
  return 1 + nextra_;  // LIGGGHTS 3.8 (old LAMMPS) convention: values per atom
}

void FixTriboBase::unpack_comm(int n, int first, double *buf) {
  double *q = atom->q;
  int m = 0;
  for (int k = first; k < first + n; ++k) {
    q[k] = buf[m++];
    for (int c = 0; c < nextra_; ++c) state_[k][col_extra(c)] = buf[m++];
  }
}

int FixTriboBase::pack_reverse_comm(int n, int first, double *buf) {
  int m = 0;
  for (int k = first; k < first + n; ++k)
    for (int c = 0; c < acc_cols_; ++c) buf[m++] = acc_[k][c];
  return acc_cols_;  // values per atom (LIGGGHTS 3.8 convention)
}

void FixTriboBase::unpack_reverse_comm(int n, int *list, double *buf) {
  int m = 0;
  for (int k = 0; k < n; ++k) {
    bool any = false;
    for (int c = 0; c < acc_cols_; ++c, ++m)
      if (buf[m] != 0.0) {
        acc_[list[k]][c] += buf[m];
        any = true;
      }
    if (any) touched_.push_back(list[k]);
  }
}

double FixTriboBase::memory_usage() {
  return (double)atom->nmax * row_len_ * sizeof(double) +
         (double)nmax_acc_ * acc_cols_ * sizeof(double);
}
