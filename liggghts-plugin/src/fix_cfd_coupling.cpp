#include "fix_cfd_coupling.h"

#include <mpi.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <sstream>
#include <vector>

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "memory.h"
#include "update.h"

#include "style_args.h"
#include "tribo_util.h"
// the client and the message layout, shared with the triboGasFoam solver hook
#include "triboCouplerClient.H"

using namespace LAMMPS_NS;
using namespace FixConst;
using tribo::fail;
using tribo::fmt;
namespace tc = tribocoupler;
namespace pw = tribowire::particles;
namespace fw = tribowire::forces;
namespace sw_ = tribowire::spins;
namespace tw = tribowire::torques;
namespace k = tribowire::key;

namespace {
// ---- the message headers (tc::Header; their keys: wire.toml, messages)
// to a CFD rank on the direct path: type, exchange, this rank
tc::Header to_cfd(const char *type, long ex, int rank) {
  return tc::Header(type).num(k::exchange, ex).num(k::rank, rank);
}

// and the senders' count it carries if any (FixCfdCoupling::send_senders; -1: none, then none)
std::string carrying(tc::Header &h, long &senders) {
  if (senders >= 0) h.num(k::senders, senders);
  senders = -1;
  return h.str();
}

// the checks of a DEM rank: the values both paths have, before and after those of locate "mesh"
tc::Header checks_head(long ex, int rank, double n, double nlost) {
  return tc::Header(tribowire::msg::checks).num(k::exchange, ex).text(k::role, "dem").num(k::rank, rank)
      .num(k::n, n).num(k::n_lost, nlost);
}

void checks_tail(tc::Header &h, double vp, double vlost, const double pp[3], double pabs, const double imp[3],
                 double t0) {
  h.num(k::v_particles, vp).num(k::v_lost, vlost).nums(k::p_particles, pp, 3).num(k::p_abs, pabs)
      .nums(k::impulse, imp, 3).num(k::t_compute, tc::now_s() - t0);
}

// the position of a particle's wire row appended as "[x,y,z]" to a JSON list's items s (the
// count-th item, 1-based: a comma before all but the first); the lists name the first 10 only
void append_position(std::string &s, long count, const double *row) {
  if (count > 10) return;
  s += std::string(count > 1 ? "," : "") + "[" + tc::json_num(row[pw::x]) + "," + tc::json_num(row[pw::y]) + "," +
       tc::json_num(row[pw::z]) + "]";
}

// CPU time of this thread, s (the fix's own work, without the waits; a system call: taken
// around every exchange and, for the drag loop, at every 16th step only)
double cpu_now() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}
const int CPU_SAMPLE = 16;

// per-atom array: the forces row of the last exchange (K, u, f: wire order), the
// velocity at that exchange, a valid flag, (spin) the torques row (K_r, O: wire order), and the
// drag coefficient of every step until the next exchange (implicit: m (1 - exp(-K dt/m))/dt,
// explicit: K; computed once per exchange)
const int C_K = fw::K, C_U = fw::ux, C_F = fw::fx, C_V = fw::ncol, C_VALID = fw::ncol + 3;
const int C_KR = fw::ncol + 4 + tw::Kr, C_O = fw::ncol + 4 + tw::Ox;
const int C_KSTEP = fw::ncol + 4 + tw::ncol;
const int NCOL = fw::ncol + 5 + tw::ncol;
}  // namespace

FixCfdCoupling::FixCfdCoupling(LAMMPS *lmp, int narg, char **arg)
    : Fix(lmp, narg, arg),
      cmd_(std::string("fix ") + arg[0] + " " + arg[2]),
      implicit_(true),
      timeout_(30.0),
      client_(NULL),
      connected_(false),
      nsteps_(0),
      dt_(0.0),
      nexchange_(0),
      last_step_(-1),
      data_(NULL),
      in_setup_(false),
      time_(0.0),
      cpu_(0.0),
      cpu_ex_(0.0),
      direct_(false),
      spin_(false),
      ncfd_(0),
      overlap_(false),
      nfetched_(0),
      mesh_(false),
      nsamples_(1.0) {
  if (strcmp(update->unit_style, "si") != 0)
    fail(error, cmd_, fmt("requires 'units si', got units '%s'", update->unit_style));
  if (!atom->radius_flag || !atom->rmass_flag)
    fail(error, cmd_, fmt("requires granular atoms with radius and mass, got atom_style '%s'",
                          atom->atom_style));
  if (const char *e = getenv("TRIBO_COUPLER_ENDPOINT")) endpoint_ = e;
  if (const char *t = getenv("TRIBO_COUPLER_TOKEN")) token_ = t;
  tribo::StyleArgs a(error, cmd_, narg, arg, 3);
  while (a.more()) {
    if (a.key("endpoint")) {
      const char *e = a.word();
      if (strncmp(e, "ipc://", 6) && strncmp(e, "tcp://", 6)) a.bad("ipc://PATH or tcp://HOST:PORT");
      endpoint_ = e;
    } else if (a.key("token")) {
      token_ = a.word();
    } else if (a.key("force")) {
      static const char *const ways[] = {"implicit", "explicit", 0};
      implicit_ = a.choice(ways, "'implicit' or 'explicit'") == 0;
    } else if (a.key("timeout")) {
      timeout_ = a.positive("a positive time in s");
    } else {
      a.unknown();
    }
  }
  if (endpoint_.empty())
    fail(error, cmd_, "no coupler endpoint: give 'endpoint ipc://PATH' or set TRIBO_COUPLER_ENDPOINT");
  if (!endpoint_.compare(0, 6, "tcp://") && token_.empty())
    fail(error, cmd_, "a tcp:// endpoint needs a token ('token T' or TRIBO_COUPLER_TOKEN)");

  vector_flag = 1;
  size_vector = 8;
  global_freq = 1;
  extvector = 0;
  peratom_flag = 1;
  size_peratom_cols = NCOL;
  peratom_freq = 1;
  create_attribute = 1;
  impulse_[0] = impulse_[1] = impulse_[2] = 0.0;
  half_pending_[0] = half_pending_[1] = half_pending_[2] = 0.0;
  carry_[0] = carry_[1] = carry_[2] = 0.0;
  carry_pending_ = false;
  restart_global = 1;
  force_last_[0] = force_last_[1] = force_last_[2] = 0.0;
  grow_arrays(atom->nmax);
  atom->add_callback(0);
  for (int i = 0; i < atom->nlocal; ++i) set_arrays(i);
}

FixCfdCoupling::~FixCfdCoupling() {
  if (client_ && connected_) {
    std::string err;
    send_checks_rows(err);
    std::string h = tc::Header(tribowire::msg::bye).num(k::exchanges, nexchange_).str();
    client_->send(h, std::vector<tc::Frame>(), err);
  }
  delete client_;
  atom->delete_callback(id, 0);
  memory->destroy(data_);
}

int FixCfdCoupling::setmask() { return POST_FORCE | INITIAL_INTEGRATE; }

/* The drag impulse counts what velocity Verlet applies: a step's force acts half in that step's
 * final_integrate (counted in post_force) and half in the next step's initial_integrate (counted
 * here); the force of a run's setup acts only in the second half. */
void FixCfdCoupling::initial_integrate(int) {
  for (int c = 0; c < 3; ++c) {
    impulse_[c] += half_pending_[c];
    half_pending_[c] = 0.0;
  }
}

void FixCfdCoupling::die(const std::string &msg) { tribo::fail_one(error, cmd_, msg); }

void FixCfdCoupling::init() {
  if (connected_ && std::fabs(update->dt - dt_) > 1e-12 * dt_)
    fail(error, cmd_, fmt("the time step changed from %g s (handshake) to %g s", dt_, update->dt));
}

void FixCfdCoupling::handshake() {
  client_ = new tc::Client();
  std::string err;
  if (!client_->connect(endpoint_, err)) die(err);
  std::string h = tc::Header(tribowire::msg::hello).text(k::role, "dem").num(k::protocol, tc::kProtocol)
      .text(k::units, tribowire::kUnits).num(k::rank, comm->me).num(k::nranks, comm->nprocs)
      .num(k::dt, update->dt).text(k::token, token_).str();
  if (!client_->send(h, std::vector<tc::Frame>(), err)) die(err);
  std::string rh;
  std::vector<std::string> fr;
  // the handshake waits for every peer of the run: allow start-up time
  if (!client_->recv(rh, fr, timeout_ + 60.0, err)) die("handshake: " + err);
  double ns = 0;
  if (tc::json_string(rh, k::type) != "welcome" || !tc::json_number(rh, k::nsteps, ns) || ns < 1)
    die("handshake: unexpected answer of the coupler: " + rh);
  nsteps_ = (long)ns;
  dt_ = update->dt;
  connected_ = true;
  double sp = 0.0;
  spin_ = tc::json_number(rh, k::spin, sp) && sp == 1.0;
  if (spin_ && !(atom->omega_flag && atom->torque_flag))
    die("the coupler asks for particle spins (Magnus force or drag torque): needs atoms with omega and torque");
  direct_ = tc::json_string(rh, k::datapath) == "direct";
  mesh_ = direct_ && tc::json_string(rh, k::locate) == "mesh";
  if (mesh_) {
    namespace ml = tribowire::meshlayout;
    model_ = tc::json_string(rh, k::model);
    model_a_ = model_ == "A";
    mode_ = tc::json_string(rh, k::mode);
    double ncfd = 0;
    if (!tribocpl::drag_law(tc::json_string(rh, k::drag), law_) ||
        !tribocpl::void_model(tc::json_string(rh, k::voidfraction), vfmodel_) ||
        !tc::json_number(rh, k::rho, rho_g_) || !tc::json_number(rh, k::mu, mu_g_) ||
        !tc::json_number(rh, k::eps_min, eps_min_) || !tc::json_number(rh, k::ncfd, ncfd) ||
        !tc::json_number(rh, k::samples, nsamples_) || nsamples_ < 1 || fr.size() != (size_t)ml::nframes || fr[ml::gravity].size() != 3 * sizeof(double) ||
        fr[ml::bbox].size() != (size_t)ncfd * 6 * sizeof(double))
      die("handshake: incomplete mesh-locate welcome of the coupler: " + rh.substr(0, 300));
    memcpy(gravity_, fr[ml::gravity].data(), 3 * sizeof(double));
    ncfd_ = (int)ncfd;
    bbox_.resize(6 * (size_t)ncfd_);
    memcpy(bbox_.data(), fr[ml::bbox].data(), bbox_.size() * sizeof(double));
  } else if (direct_) {
    double ov = 0;
    overlap_ = tc::json_number(rh, k::overlap, ov) && ov != 0;
    namespace lw = tribowire::layout;
    model_ = tc::json_string(rh, k::model);
    model_a_ = model_ == "A";
    mode_ = tc::json_string(rh, k::mode);
    double ncfd = 0;
    if (!tribocpl::drag_law(tc::json_string(rh, k::drag), law_) ||
        !tribocpl::void_model(tc::json_string(rh, k::voidfraction), vfmodel_) ||
        !tc::json_number(rh, k::rho, rho_g_) || !tc::json_number(rh, k::mu, mu_g_) ||
        !tc::json_number(rh, k::dmean, dmean_) || (law_ == tribocpl::BVK_POLY && !(dmean_ > 0)) ||
        !tc::json_number(rh, k::eps_min, eps_min_) || !tc::json_number(rh, k::vcell, vcell_) ||
        !tc::json_number(rh, k::ncfd, ncfd) || fr.size() != (size_t)lw::nframes ||
        fr[lw::grid].size() != 9 * sizeof(double) || fr[lw::gravity].size() != 3 * sizeof(double))
      die("handshake: incomplete direct-path welcome of the coupler: " + rh.substr(0, 300));
    grid_.set(reinterpret_cast<const double *>(fr[lw::grid].data()));
    memcpy(gravity_, fr[lw::gravity].data(), 3 * sizeof(double));
    size_t nc = (size_t)grid_.ncell;
    if (fr[lw::owner].size() != nc * sizeof(double) || fr[lw::local].size() != nc * sizeof(double))
      die("handshake: the coupler's cell owners do not match its grid");
    const double *ow = reinterpret_cast<const double *>(fr[lw::owner].data());
    const double *lc = reinterpret_cast<const double *>(fr[lw::local].data());
    owner_.resize(nc);
    local_.resize(nc);
    row_.assign(nc, -1);
    mark_.assign(nc, 0);
    val_.assign(nc, nullptr);
    for (size_t c = 0; c < nc; ++c) {
      owner_[c] = (int)ow[c];
      local_[c] = (long)lc[c];
    }
    ncfd_ = (int)ncfd;
  }
  if (direct_) {
    std::vector<std::string> peers;
    std::istringstream ps(tc::json_string(rh, k::peers));
    for (std::string e; ps >> e;) peers.push_back(e);
    if ((int)peers.size() != ncfd_) die("handshake: the coupler sent " + tc::json_num(peers.size()) +
                                        " CFD endpoints for " + tc::json_num(ncfd_) + " CFD ranks");
    client_->set_peers(peers);
  }
  if (comm->me == 0) {
    std::string m = cmd_ + ": coupled to " + endpoint_ + ", interval " + tc::json_num(nsteps_) +
                    " steps, drag " + (implicit_ ? "implicit" : "explicit") +
                    (direct_ ? ", direct data path to " + tc::json_num(ncfd_) + " CFD rank(s)" : "") +
                    (overlap_ ? ", overlapped (gas of the previous exchange)" : "") +
                    (mesh_ ? ", located in the CFD mesh" : "") + "\n";
    if (screen) fputs(m.c_str(), screen);
    if (logfile) fputs(m.c_str(), logfile);
  }
}

void FixCfdCoupling::setup(int vflag) {
  if (!connected_) handshake();
  in_setup_ = true;
  post_force(vflag);
  in_setup_ = false;
}

/* The wire rows (x, v, d, rho) of this rank's particles of the group, positions wrapped into a
 * periodic box; a non-finite value is an error naming the atom. */
void FixCfdCoupling::particle_rows(std::vector<int> &idx, std::vector<double> &buf) {
  const int nlocal = atom->nlocal, *mask = atom->mask;
  double **x = atom->x, **v = atom->v;
  const double *radius = atom->radius, *rmass = atom->rmass;
  idx.resize(nlocal);
  buf.resize(pw::ncol * (size_t)nlocal);
  // between re-neighbourings an atom may be outside a periodic box: wrap
  int per[3], nper = 0;
  for (int dim = 0; dim < 3; ++dim)
    if (domain->periodicity[dim]) per[nper++] = dim;
  const double *boxlo = domain->boxlo, *prd = domain->prd;
  size_t n = 0;
  bool finite = true;
  for (int i = 0; i < nlocal; ++i) {
    if (!(mask[i] & groupbit)) continue;
    idx[n] = i;
    double *row = &buf[pw::ncol * n++];
    const double d = 2.0 * radius[i];
    double xc[3] = {x[i][0], x[i][1], x[i][2]};
    for (int k = 0; k < nper; ++k) {
      const int dim = per[k];
      const double lo = boxlo[dim], len = prd[dim];
      xc[dim] -= len * std::floor((xc[dim] - lo) / len);
      if (xc[dim] >= lo + len) xc[dim] -= len;
    }
    row[pw::x] = xc[0], row[pw::y] = xc[1], row[pw::z] = xc[2];
    row[pw::vx] = v[i][0], row[pw::vy] = v[i][1], row[pw::vz] = v[i][2];
    row[pw::d] = d, row[pw::rho] = rmass[i] / (tribo::phys::pi / 6.0 * d * d * d);
    for (int c = 0; c < pw::ncol; ++c) finite &= std::isfinite(row[c]);
  }
  idx.resize(n);
  buf.resize(pw::ncol * n);
  if (finite) return;
  for (size_t p = 0; p < n; ++p)
    for (int c = 0; c < pw::ncol; ++c)
      if (!std::isfinite(buf[pw::ncol * p + c]))
        die(fmt("atom " TAGINT_FORMAT " has a non-finite position or velocity at step "
                BIGINT_FORMAT " (unstable DEM or drag?)", atom->tag[idx[p]], update->ntimestep));
}

void FixCfdCoupling::exchange() {
  if (mesh_) return exchange_mesh();
  if (direct_) return exchange_direct();
  double t0 = tc::now_s();
  double **v = atom->v;
  std::vector<int> idx;
  std::vector<double> buf;
  particle_rows(idx, buf);
  size_t n = idx.size();
  for (int c = 0; c < 3; ++c)
    if (!std::isfinite(impulse_[c])) die("the drag impulse of this rank is not finite");
  std::string h = tc::Header(tribowire::msg::particles).num(k::exchange, nexchange_).num(k::n, n)
      .num(k::step, update->ntimestep).nums(k::impulse, impulse_, 3).str();
  std::vector<tc::Frame> fr(1, tc::Frame{buf.data(), buf.size() * sizeof(double)});
  std::vector<double> spins;
  if (spin_) {
    spins.reserve(sw_::ncol * n);
    for (size_t k = 0; k < n; ++k)
      for (int c = 0; c < 3; ++c) spins.push_back(atom->omega[idx[k]][sw_::wx + c]);
    fr.push_back(tc::Frame{spins.data(), spins.size() * sizeof(double)});
  }
  std::string err;
  if (!client_->send(h, fr, err)) die(err);
  std::string rh;
  std::vector<std::string> in;
  if (!client_->recv(rh, in, timeout_, err))
    die(fmt("exchange %ld (step " BIGINT_FORMAT "): ", nexchange_, update->ntimestep) + err);
  double ex = -1, nn = -1;
  if (tc::json_string(rh, k::type) != tribowire::msg::forces || !tc::json_number(rh, k::exchange, ex) ||
      (long)ex != nexchange_ || !tc::json_number(rh, k::n, nn) || (size_t)nn != n ||
      in.size() != (spin_ ? 2u : 1u) || in[0].size() != n * fw::ncol * sizeof(double) ||
      (spin_ && in[1].size() != n * tw::ncol * sizeof(double)))
    die(fmt("exchange %ld: unexpected answer of the coupler: ", nexchange_) + rh.substr(0, 200));
  const double *f = reinterpret_cast<const double *>(in[0].data());
  for (size_t k = 0; k < n; ++k) {
    double *row = data_[idx[k]];
    for (int c = 0; c < fw::ncol; ++c) row[c] = f[fw::ncol * k + c];
    for (int c = 0; c < 3; ++c) row[C_V + c] = v[idx[k]][c];
    row[C_VALID] = 1.0;
    if (spin_) {
      const double *t = reinterpret_cast<const double *>(in[1].data()) + tw::ncol * k;
      row[C_KR] = t[tw::Kr];
      for (int c = 0; c < 3; ++c) row[C_O + c] = t[tw::Ox + c];
    }
  }
  step_coefficients(idx);
  impulse_[0] = impulse_[1] = impulse_[2] = 0.0;
  ++nexchange_;
  last_step_ = update->ntimestep;
  time_ += tc::now_s() - t0;
}

/* The drag coefficient of every step until the next exchange, per particle of the exchange. */
void FixCfdCoupling::step_coefficients(const std::vector<int> &idx) {
  double *rmass = atom->rmass;
  double dt = update->dt;
  for (int i : idx) {
    double *row = data_[i];
    double K = row[C_K];
    if (implicit_) {
      double a = K * dt / rmass[i];
      K = a > 1e-8 ? rmass[i] * (1.0 - std::exp(-a)) / dt : K * (1.0 - 0.5 * a);
    }
    row[C_KSTEP] = K;
  }
}

/* The drag of every step, F = K (u - v) + F_exp with the current velocity (implicit: K the
 * coefficient of every step) or the velocity at the exchange (explicit), on every particle of the
 * group; im: its impulse over this step, fl: the force's sum.  No branch but the group's: a row
 * that has had no exchange yet is all zeros and adds nothing. */
template <bool IMPLICIT>
void FixCfdCoupling::step_drag(double im[3], double fl[3]) {
  const int nlocal = atom->nlocal, *mask = atom->mask;
  im[0] = im[1] = im[2] = fl[0] = fl[1] = fl[2] = 0.0;
  if (nlocal == 0) return;   // the per-atom arrays may not exist yet
  const double *v = atom->v[0];
  double *f = atom->f[0];
  const double dt = update->dt;
  // local sums (the members would be stored and reloaded for every particle: f may alias them)
  double fl0 = 0.0, fl1 = 0.0, fl2 = 0.0, im0 = 0.0, im1 = 0.0, im2 = 0.0;
  for (int i = 0; i < nlocal; ++i) {
    if (!(mask[i] & groupbit)) continue;
    const double *row = data_[i];
    const double K = row[C_KSTEP];
    const double *vref = IMPLICIT ? v + 3 * i : row + C_V;
    double *fi = f + 3 * i;
    const double d0 = K * (row[C_U] - vref[0]), d1 = K * (row[C_U + 1] - vref[1]),
                 d2 = K * (row[C_U + 2] - vref[2]);
    const double t0 = d0 + row[C_F], t1 = d1 + row[C_F + 1], t2 = d2 + row[C_F + 2];
    fi[0] += t0;
    fi[1] += t1;
    fi[2] += t2;
    im0 += d0 * dt;
    im1 += d1 * dt;
    im2 += d2 * dt;
    fl0 += t0;
    fl1 += t1;
    fl2 += t2;
  }
  im[0] = im0, im[1] = im1, im[2] = im2;
  fl[0] = fl0, fl[1] = fl1, fl[2] = fl2;
}

void FixCfdCoupling::post_force(int) {
  if (update->ntimestep % nsteps_ == 0 && update->ntimestep != last_step_) {
    double c0 = cpu_now();
    exchange();
    double c = cpu_now() - c0;
    cpu_ += c;
    cpu_ex_ += c;
  }
  if (carry_pending_) {   // after read_restart: the interval's impulse starts with the carry
    for (int c = 0; c < 3; ++c) impulse_[c] += carry_[c];
    carry_pending_ = false;
  }
  bool sample = update->ntimestep % CPU_SAMPLE == 0;
  double s0 = sample ? cpu_now() : 0.0;
  // im: the half step of this step's drag impulse that velocity Verlet applies in this step
  double im[3], fl[3];
  if (implicit_)
    step_drag<true>(im, fl);
  else
    step_drag<false>(im, fl);
  const double im0 = im[0], im1 = im[1], im2 = im[2], fl0 = fl[0], fl1 = fl[1], fl2 = fl[2];
  if (spin_) {
    // drag torque K_r (O - omega), implicit as the drag: K_r_eff = I (1 - exp(-K_r dt/I)) / dt
    const int nlocal = atom->nlocal, *mask = atom->mask;
    const double *rmass = atom->rmass, *radius = atom->radius, dt = update->dt;
    for (int i = 0; i < nlocal; ++i) {
      const double *row = data_[i];
      if (!(mask[i] & groupbit) || row[C_VALID] == 0.0 || !(row[C_KR] > 0.0)) continue;
      double I = 0.4 * rmass[i] * radius[i] * radius[i];
      double a = row[C_KR] * dt / I;
      double kr = a > 1e-8 ? I * (1.0 - std::exp(-a)) / dt : row[C_KR] * (1.0 - 0.5 * a);
      for (int c = 0; c < 3; ++c) atom->torque[i][c] += kr * (row[C_O + c] - atom->omega[i][c]);
    }
  }
  // velocity Verlet applies half of this step's force now and half in the next step's
  // initial_integrate (counted there); the force of a run's setup only in the second half
  if (!in_setup_) {
    impulse_[0] += 0.5 * im0;
    impulse_[1] += 0.5 * im1;
    impulse_[2] += 0.5 * im2;
  }
  half_pending_[0] = 0.5 * im0;
  half_pending_[1] = 0.5 * im1;
  half_pending_[2] = 0.5 * im2;
  force_last_[0] = fl0;
  force_last_[1] = fl1;
  force_last_[2] = fl2;
  if (sample) cpu_ += CPU_SAMPLE * (cpu_now() - s0);
}

double FixCfdCoupling::compute_vector(int n) {
  if (n == 0) return (double)nexchange_;
  if (n >= 1 && n <= 3) {
    double s = 0.0;
    MPI_Allreduce(&force_last_[n - 1], &s, 1, MPI_DOUBLE, MPI_SUM, world);
    return s;
  }
  if (n == 4) {
    double t = 0.0;
    MPI_Allreduce(&time_, &t, 1, MPI_DOUBLE, MPI_MAX, world);
    return t;
  }
  if (n == 5) {
    double f = (double)nfetched_, s = 0.0;
    MPI_Allreduce(&f, &s, 1, MPI_DOUBLE, MPI_SUM, world);
    return s;
  }
  if (n == 6 || n == 7) {
    double t = 0.0;
    MPI_Allreduce(n == 6 ? &cpu_ : &cpu_ex_, &t, 1, MPI_DOUBLE, MPI_MAX, world);
    return t;
  }
  return 0.0;
}

void FixCfdCoupling::grow_arrays(int nmax) {
  memory->grow(data_, nmax, NCOL, "cfd/coupling:data");
  array_atom = data_;
}

void FixCfdCoupling::copy_arrays(int i, int j, int) { memcpy(data_[j], data_[i], sizeof(double) * NCOL); }

void FixCfdCoupling::set_arrays(int i) { memset(data_[i], 0, sizeof(double) * NCOL); }

int FixCfdCoupling::pack_exchange(int i, double *buf) {
  memcpy(buf, data_[i], sizeof(double) * NCOL);
  return NCOL;
}

int FixCfdCoupling::unpack_exchange(int nlocal, double *buf) {
  memcpy(data_[nlocal], buf, sizeof(double) * NCOL);
  return NCOL;
}

double FixCfdCoupling::memory_usage() { return (double)atom->nmax * NCOL * sizeof(double); }

/* Step 4 of both direct exchanges: the drag of this rank's particles (tribocoupler/physics.py,
 * one particle at a time) from the values of their stencil cells (gval[g]: the cellvalues row
 * of touched cell g), into the per-atom rows and their coefficients of every step, and the
 * particle sources of those cells (src[c]: the sources rows of CFD rank c). */
void FixCfdCoupling::drag_sources(const std::vector<int> &idx, const std::vector<double> &buf, const Touch &t,
                                  const std::vector<const double *> &gval, std::vector<std::vector<double>> &src,
                                  double pp[3], double &pabs) {
  namespace cw = tribowire::cellvalues;
  namespace sw = tribowire::sources;
  const double pi = tribo::phys::pi;
  double **v = atom->v;
  // the members as locals: the stores into the rows below may alias them for the compiler
  const double rho = rho_g_, mu = mu_g_, dmean = dmean_, g[3] = {gravity_[0], gravity_[1], gravity_[2]};
  const bool model_a = model_a_;
  const tribocpl::DragLaw law = law_;
  src.resize(ncfd_);
  for (int c = 0; c < ncfd_; ++c) {
    src[c].assign(t.cells[c].size() * sw::ncol, 0.0);
    for (size_t k = 0; k < t.cells[c].size(); ++k) src[c][sw::ncol * k + sw::cell] = (double)local_[t.cells[c][k]];
  }
  // per touched cell: its sources row
  std::vector<double *> &gsrc = gsrc_;
  gsrc.resize(t.grank.size());
  for (size_t q = 0; q < t.grank.size(); ++q) gsrc[q] = &src[t.grank[q]][sw::ncol * (size_t)t.grow[q]];
  const int *eg = t.eg.data();
  const double *ew = t.ew.data();
  for (size_t p = 0; p < idx.size(); ++p) {
    const double *row = &buf[pw::ncol * p];
    const int e0 = t.first[p], e1 = t.first[p + 1];
    const bool located = t.located[p];
    double *out = data_[idx[p]];
    double d = row[pw::d], vp = pi / 6.0 * d * d * d;
    double epsp = 0.0, u[3] = {0, 0, 0}, gp[3] = {0, 0, 0};
    for (int e = e0; e < e1; ++e) {
      const double *c = gval[eg[e]];
      double w = ew[e];
      epsp += w * c[cw::eps];
      for (int a = 0; a < 3; ++a) {
        u[a] += w * c[cw::Ux + a];
        gp[a] += w * c[cw::gx + a] * rho;
      }
    }
    if (!located) epsp = 1.0;
    double du[3], w = 0.0;
    for (int a = 0; a < 3; ++a) {
      du[a] = u[a] - row[pw::vx + a];
      w += du[a] * du[a];
    }
    w = std::sqrt(w);
    double ka = located ? tribocpl::drag_ka(law, epsp, d, rho, mu, w, dmean) : 0.0;
    double K = model_a ? ka : ka / epsp;
    double loc = located ? 1.0 : 0.0;
    const double *vi = v[idx[p]];
    out[C_K] = K;
    for (int a = 0; a < 3; ++a) {
      double buoy = -rho * vp * g[a] * loc;
      out[C_U + a] = u[a];
      out[C_F + a] = (model_a ? -vp * gp[a] * loc : 0.0) + buoy;
      out[C_V + a] = vi[a];
      double fd = K * du[a];
      pp[a] += fd;
      pabs += std::fabs(fd);
    }
    out[C_VALID] = 1.0;
    for (int e = e0; e < e1; ++e) {
      const double *c = gval[eg[e]];
      double *o = gsrc[eg[e]];
      double kw = ew[e] * K;
      o[sw::ksum] += kw;
      for (int a = 0; a < 3; ++a) {
        o[sw::kvx + a] += kw * row[pw::vx + a];
        o[sw::cx + a] += kw * (c[cw::Ux + a] - u[a]);
      }
    }
  }
  step_coefficients(idx);
}

/* Step 1 of both direct exchanges: the stencils of this rank's particles (rows of
 * particle_rows) and, per CFD rank, the cells they touch with their deposit rows. */
void FixCfdCoupling::touch_cells(const std::vector<double> &buf, Touch &t) {
  namespace dw = tribowire::deposit;
  const double pi = tribo::phys::pi;
  size_t n = buf.size() / pw::ncol;
  t.first.resize(n + 1);
  t.located.resize(n);
  t.eg.clear();
  t.ew.clear();
  t.grank.clear();
  t.grow.clear();
  t.gcell.clear();
  t.dep.resize(ncfd_);
  t.cells.resize(ncfd_);
  for (int c = 0; c < ncfd_; ++c) {
    t.dep[c].clear();
    t.cells[c].clear();
  }
  t.vp_sum = t.vp_lost = 0.0;
  t.nlost = 0;
  tribocpl::Stencil st;
  for (size_t p = 0; p < n; ++p) {
    const double *row = &buf[pw::ncol * p];
    double d = row[pw::d];
    double vp = pi / 6.0 * d * d * d;
    t.vp_sum += vp;
    tribocpl::deposit(grid_, row + pw::x, 0.5 * d, vfmodel_, st);
    t.first[p] = (int)t.eg.size();
    t.located[p] = st.located;
    if (!st.located) {
      ++t.nlost;
      t.vp_lost += vp;
    }
    for (int b = 0; b < st.m; ++b) {
      const double w = st.w[b];
      const long cell = st.cell[b];
      int q = row_[cell];
      if (q < 0) {
        const int c = owner_[cell];
        q = row_[cell] = (int)t.grank.size();
        t.grank.push_back(c);
        t.grow.push_back((int)t.cells[c].size());
        t.gcell.push_back(cell);
        t.cells[c].push_back(cell);
        t.dep[c].push_back((double)local_[cell]);
        t.dep[c].push_back(0.0);
      }
      t.dep[t.grank[q]][dw::ncol * t.grow[q] + dw::solid] += w * vp;
      t.eg.push_back(q);
      t.ew.push_back(w);
    }
  }
  t.first[n] = (int)t.eg.size();
  for (long cell : t.gcell) row_[cell] = -1;
}

/* Every CFD rank learns how many DEM ranks send to it this exchange (rank c hears it from DEM
 * rank c % P): in the header of the first message this rank sends it anyway (carry[c], the
 * key "senders"; wire.toml), else in a "senders" message of its own. */
void FixCfdCoupling::send_senders(const std::vector<int> &touch, std::vector<long> &carry) {
  std::vector<int> senders(ncfd_);
  MPI_Allreduce(const_cast<int *>(touch.data()), senders.data(), ncfd_, MPI_INT, MPI_SUM, world);
  carry.assign(ncfd_, -1);
  std::string err;
  for (int c = comm->me; c < ncfd_; c += comm->nprocs) {
    if (touch[c]) {
      carry[c] = senders[c];
      continue;
    }
    std::string h = tc::Header(tribowire::msg::senders).num(k::exchange, nexchange_).num(k::n, senders[c]).str();
    if (!client_->send_peer(c, h, std::vector<tc::Frame>(), err)) die(err);
  }
}

/* A "cellvalues" answer of CFD rank c to a request of m cells at exchange ex. */
void FixCfdCoupling::recv_values(long ex, const std::vector<size_t> &want, std::vector<std::string> &vals) {
  namespace cw = tribowire::cellvalues;
  int nwait = 0;
  for (int c = 0; c < ncfd_; ++c) nwait += want[c] ? 1 : 0;
  std::string err;
  for (int got = 0; got < nwait;) {
    std::string from, rh;
    std::vector<std::string> in;
    if (!client_->recv_peer(from, rh, in, timeout_, err))
      die(fmt("exchange %ld (step " BIGINT_FORMAT "): ", nexchange_, update->ntimestep) + err);
    int c = atoi(from.c_str());
    double e = -1, m = -1;
    if (tc::json_string(rh, k::type) != tribowire::msg::cellvalues || !tc::json_number(rh, k::exchange, e) ||
        (long)e != ex || !tc::json_number(rh, k::m, m) || c < 0 || c >= ncfd_ || !want[c] ||
        (size_t)m != want[c] || in.size() != 1 || in[0].size() != want[c] * cw::ncol * sizeof(double))
      die(fmt("exchange %ld: unexpected answer of CFD rank %d: ", nexchange_, c) + rh.substr(0, 200));
    vals[c].swap(in[0]);
    ++got;
  }
}

/* The checks of this rank to the coupler (it answers nothing; it stops the run if need be):
 * the header, built before the exchange's last messages to the CFD ranks so that all go out
 * together (each burst of sends wakes the messaging thread once), */
std::string FixCfdCoupling::checks_header(const Touch &t, size_t n, const double pp[3], double pabs, double t0,
                                          long fetched) {
  for (int c = 0; c < 3; ++c)
    if (!std::isfinite(impulse_[c])) die("the drag impulse of this rank is not finite");
  tc::Header h = checks_head(nexchange_, comm->me, n, t.nlost);
  checks_tail(h, t.vp_sum, t.vp_lost, pp, pabs, impulse_, t0);
  if (fetched >= 0) h.num(k::fetched, fetched);
  return h.str();
}

/* and its sending, then the exchange is done (its wall time with the sends).  The rows of
 * several exchanges go in one message (the first row the header, the later ones one frame each,
 * docs/wire-format.md): a send per exchange woke the messaging thread once more per interval.
 * A row waits at most checks_wait_s of wall time (and checks_rows exchanges; none after an
 * interval longer than that), and all go out at the end of a run and before the bye: the
 * coupler's check log gets the same rows in the same order, its deadlines (seconds) hold, and a
 * crash loses at most the rows of the last checks_wait_s. */
void FixCfdCoupling::send_checks(const std::string &h, double t0) {
  static const double checks_wait_s = 0.2;
  static const size_t checks_rows = 64;
  double now = tc::now_s();
  if (checks_.empty()) checks_t0_ = now;
  checks_.push_back(h);
  if (now - checks_t0_ >= checks_wait_s || checks_.size() >= checks_rows || now - exchange_t_ >= checks_wait_s)
    flush_checks();
  exchange_t_ = now;
  impulse_[0] = impulse_[1] = impulse_[2] = 0.0;
  ++nexchange_;
  last_step_ = update->ntimestep;
  time_ += tc::now_s() - t0;
}

/* The waiting checks rows to the coupler, in one message. */
bool FixCfdCoupling::send_checks_rows(std::string &err) {
  if (checks_.empty()) return true;
  std::vector<tc::Frame> fr;
  for (size_t i = 1; i < checks_.size(); ++i) fr.push_back(tc::Frame{checks_[i].data(), checks_[i].size()});
  bool ok = client_->send(checks_[0], fr, err);
  checks_.clear();
  return ok;
}

void FixCfdCoupling::flush_checks() {
  std::string err;
  if (client_ && connected_ && !send_checks_rows(err)) die(err);
}

void FixCfdCoupling::post_run() { flush_checks(); }

/* The direct data path: this rank locates its particles, sends the solid volume of the cells
 * they touch to the CFD ranks that own them, gets eps, U and grad(p) of those cells back,
 * computes the drag and sends the particle sources; the coupler only gets the checks. */
void FixCfdCoupling::exchange_direct() {
  if (overlap_) return exchange_overlap();
  namespace cw = tribowire::cellvalues;
  namespace sw = tribowire::sources;
  double t0 = tc::now_s();
  std::vector<int> &idx = idx_;
  std::vector<double> &buf = buf_;
  particle_rows(idx, buf);
  size_t n = idx.size();
  std::string err;
  // 1. stencils, and the cells touched per CFD rank
  Touch &t = touch_;
  touch_cells(buf, t);
  // 2. the senders, the deposits
  std::vector<int> touch(ncfd_);
  std::vector<size_t> want(ncfd_);
  for (int c = 0; c < ncfd_; ++c) {
    touch[c] = t.dep[c].empty() ? 0 : 1;
    want[c] = t.cells[c].size();
  }
  std::vector<long> carry;
  send_senders(touch, carry);
  for (int c = 0; c < ncfd_; ++c) {
    if (!touch[c]) continue;
    tc::Header hd = to_cfd(tribowire::msg::deposit, nexchange_, comm->me).num(k::m, t.cells[c].size());
    std::string h = carrying(hd, carry[c]);
    std::vector<tc::Frame> fr(1, tc::Frame{t.dep[c].data(), t.dep[c].size() * sizeof(double)});
    if (!client_->send_peer(c, h, fr, err)) die(err);
  }
  // 3. the cells' eps, U, grad(p)
  std::vector<std::string> vals(ncfd_);
  recv_values(nexchange_, want, vals);
  // 4. drag on the particles and the sources of their cells
  gval_.resize(t.grank.size());
  for (size_t q = 0; q < t.grank.size(); ++q)
    gval_[q] = reinterpret_cast<const double *>(vals[t.grank[q]].data()) + cw::ncol * (size_t)t.grow[q];
  std::vector<std::vector<double>> &src = src_;
  double pp[3] = {0, 0, 0}, pabs = 0.0;
  drag_sources(idx, buf, t, gval_, src, pp, pabs);
  const std::string checks = checks_header(t, n, pp, pabs, t0, -1);
  for (int c = 0; c < ncfd_; ++c) {
    if (!touch[c]) continue;
    std::string h = to_cfd(tribowire::msg::sources, nexchange_, comm->me).num(k::m, t.cells[c].size()).str();
    std::vector<tc::Frame> fr(1, tc::Frame{src[c].data(), src[c].size() * sizeof(double)});
    if (!client_->send_peer(c, h, fr, err)) die(err);
  }
  // 5. the checks
  send_checks(checks, t0);
}

/* The overlapped direct path (coupling.overlap): the drag of exchange n from the cell values
 * the CFD ranks sent at exchange n - 1 (the gas one interval earlier: explicit in time); the
 * deposit, sources and the request of the cells for exchange n + 1 go out without waiting, so
 * the CFD ranks' interval runs while this rank runs its next one.  Exchange 0 first gets the
 * values of exchange 0 ("prologue"), so it equals the synchronous path's. */
void FixCfdCoupling::exchange_overlap() {
  namespace cw = tribowire::cellvalues;
  namespace sw = tribowire::sources;
  double t0 = tc::now_s();
  std::vector<int> &idx = idx_;
  std::vector<double> &buf = buf_;
  particle_rows(idx, buf);
  size_t n = idx.size();
  std::string err;
  Touch &t = touch_;
  touch_cells(buf, t);
  // the request: the touched cells and their neighbours (a particle moves less than a cell per
  // interval), per owner; every owner of a requested cell gets an "overlap" message
  std::vector<std::vector<long>> req(ncfd_);
  {
    const long nx = grid_.n[0], ny = grid_.n[1];
    for (int c = 0; c < ncfd_; ++c)
      for (long cell : t.cells[c]) {
        long i = cell % nx, j = (cell / nx) % ny, k = cell / (nx * ny);
        for (long dk = -1; dk <= 1; ++dk)
          for (long dj = -1; dj <= 1; ++dj)
            for (long di = -1; di <= 1; ++di) {
              long q = grid_.flat(i + di, j + dj, k + dk);
              if (q < 0 || mark_[q]) continue;
              mark_[q] = 1;
              req[owner_[q]].push_back(q);
            }
      }
    for (int c = 0; c < ncfd_; ++c)
      for (long q : req[c]) mark_[q] = 0;
  }
  std::vector<int> touch(ncfd_);
  for (int c = 0; c < ncfd_; ++c) touch[c] = req[c].empty() ? 0 : 1;
  std::vector<long> carry;   // the senders' count, with the prologue or the overlap message
  send_senders(touch, carry);
  std::vector<std::vector<double>> rloc(ncfd_);
  for (int c = 0; c < ncfd_; ++c)
    for (long q : req[c]) rloc[c].push_back((double)local_[q]);
  if (nexchange_ == 0) {
    for (int c = 0; c < ncfd_; ++c) {
      if (!touch[c]) continue;
      tc::Header hd = to_cfd(tribowire::msg::prologue, nexchange_, comm->me).num(k::m, t.cells[c].size())
          .num(k::r, req[c].size());
      std::string h = carrying(hd, carry[c]);
      std::vector<tc::Frame> fr;
      fr.push_back(tc::Frame{t.dep[c].data(), t.dep[c].size() * sizeof(double)});
      fr.push_back(tc::Frame{rloc[c].data(), rloc[c].size() * sizeof(double)});
      if (!client_->send_peer(c, h, fr, err)) die(err);
    }
    asked_ = req;
  }
  // the values of the last request (the prologue's at exchange 0, else those of exchange n - 1)
  std::vector<size_t> want(ncfd_);
  for (int c = 0; c < ncfd_; ++c) want[c] = asked_[c].size();
  std::vector<std::string> vals(ncfd_);
  recv_values(nexchange_ == 0 ? 0 : nexchange_ - 1, want, vals);
  for (int c = 0; c < ncfd_; ++c)
    for (size_t k = 0; k < asked_[c].size(); ++k)
      val_[asked_[c][k]] = reinterpret_cast<const double *>(vals[c].data()) + cw::ncol * k;
  // cells not among them (a particle inserted, moved more than a cell or came from another
  // rank): fetched now, with the values of the same exchange n - 1 (so that the drag does not
  // depend on which rank asked for which cells)
  std::vector<std::vector<long>> miss(ncfd_);
  long nmiss = 0;
  for (int c = 0; c < ncfd_; ++c)
    for (long cell : t.cells[c])
      if (!val_[cell]) {
        miss[c].push_back(cell);
        ++nmiss;
      }
  std::vector<std::string> fvals(ncfd_);
  if (nmiss) {
    std::vector<size_t> fwant(ncfd_);
    for (int c = 0; c < ncfd_; ++c) {
      fwant[c] = miss[c].size();
      if (miss[c].empty()) continue;
      std::vector<double> loc;
      for (long q : miss[c]) loc.push_back((double)local_[q]);
      std::string h = to_cfd(tribowire::msg::fetch, nexchange_, comm->me).num(k::r, loc.size()).str();
      std::vector<tc::Frame> fr(1, tc::Frame{loc.data(), loc.size() * sizeof(double)});
      if (!client_->send_peer(c, h, fr, err)) die(err);
    }
    recv_values(nexchange_ - 1, fwant, fvals);
    for (int c = 0; c < ncfd_; ++c)
      for (size_t k = 0; k < miss[c].size(); ++k)
        val_[miss[c][k]] = reinterpret_cast<const double *>(fvals[c].data()) + cw::ncol * k;
  }
  nfetched_ += nmiss;
  // the drag and the sources
  gval_.resize(t.gcell.size());
  for (size_t q = 0; q < t.gcell.size(); ++q) gval_[q] = val_[t.gcell[q]];
  for (int c = 0; c < ncfd_; ++c) {
    for (long q : asked_[c]) val_[q] = nullptr;
    for (long q : miss[c]) val_[q] = nullptr;
  }
  std::vector<std::vector<double>> &src = src_;
  double pp[3] = {0, 0, 0}, pabs = 0.0;
  drag_sources(idx, buf, t, gval_, src, pp, pabs);
  const std::string checks = checks_header(t, n, pp, pabs, t0, nmiss);
  // deposit, sources and the request of exchange n, answered for exchange n + 1
  for (int c = 0; c < ncfd_; ++c) {
    if (!touch[c]) continue;
    tc::Header hd = to_cfd(tribowire::msg::overlap, nexchange_, comm->me).num(k::m, t.cells[c].size())
        .num(k::r, req[c].size());
    std::string h = carrying(hd, carry[c]);
    std::vector<tc::Frame> fr;
    fr.push_back(tc::Frame{t.dep[c].data(), t.dep[c].size() * sizeof(double)});
    fr.push_back(tc::Frame{src[c].data(), src[c].size() * sizeof(double)});
    fr.push_back(tc::Frame{rloc[c].data(), rloc[c].size() * sizeof(double)});
    if (!client_->send_peer(c, h, fr, err)) die(err);
  }
  send_checks(checks, t0);
  asked_.swap(req);
}

/* The direct data path on any mesh (locate "mesh", docs/coupling-mesh.md): this rank sends each
 * particle to the CFD ranks whose bounding box holds its centre; the rank with the cell that holds
 * it claims it and answers with the void fraction, gas velocity, pressure gradient and density at
 * the particle; this rank computes the drag and sends K back to the claimer, which puts the
 * sources into its cells.  A particle that no rank claims gets no gas force and is reported (the
 * check log's n_lost, the coupler's warning with positions); one claimed twice (a centre on a
 * face between two ranks' cells) counts for the lowest rank only (n_double).  Every rank that got
 * the particle puts the volume and the sources of the particle's sample points in its cells
 * there; the volume of sample points in no cell counts as lost (v_lost).  With the coupler's
 * near_wall, an unclaimed particle takes the gas of the nearest wall cell that a rank offers
 * (mvalues' near: the smallest distance, the lowest rank on a tie) if it is within that cell's
 * tolerance (near <= near_tol); that rank also gets the volume
 * and the sources of its sample points in no cell (msources' miss); counted as n_near. */
void FixCfdCoupling::exchange_mesh() {
  namespace mp = tribowire::mparticles;
  namespace mv = tribowire::mvalues;
  namespace ms = tribowire::msources;
  double t0 = tc::now_s();
  const double pi = tribo::phys::pi;
  double **v = atom->v;
  std::vector<int> idx;
  std::vector<double> buf;
  particle_rows(idx, buf);
  size_t n = idx.size();
  std::string err;
  // 1. the particles to the CFD ranks whose bounding box their sphere touches
  std::vector<std::vector<double>> rows(ncfd_);
  std::vector<std::vector<int>> who(ncfd_);   // particle of each row
  for (size_t p = 0; p < n; ++p) {
    const double *row = &buf[pw::ncol * p];
    for (int c = 0; c < ncfd_; ++c) {
      const double *b = &bbox_[6 * c];
      bool in = true;
      for (int a = 0; a < 3; ++a) {
        double tol = 1e-9 * (b[3 + a] - b[a]) + 0.5 * row[pw::d];
        in = in && row[pw::x + a] >= b[a] - tol && row[pw::x + a] <= b[3 + a] + tol;
      }
      if (!in) continue;
      double r[mp::ncol];
      r[mp::tag] = (double)atom->tag[idx[p]];
      for (int a = 0; a < 3; ++a) {
        r[mp::x + a] = row[pw::x + a];
        r[mp::vx + a] = row[pw::vx + a];
      }
      r[mp::d] = row[pw::d];
      rows[c].insert(rows[c].end(), r, r + mp::ncol);
      who[c].push_back((int)p);
    }
  }
  // every CFD rank learns how many DEM ranks send to it (rank c hears it from DEM rank c % P)
  std::vector<int> touch(ncfd_), senders(ncfd_);
  for (int c = 0; c < ncfd_; ++c) touch[c] = who[c].empty() ? 0 : 1;
  MPI_Allreduce(touch.data(), senders.data(), ncfd_, MPI_INT, MPI_SUM, world);
  for (int c = comm->me; c < ncfd_; c += comm->nprocs) {
    std::string h = tc::Header(tribowire::msg::senders).num(k::exchange, nexchange_).num(k::n, senders[c]).str();
    if (!client_->send_peer(c, h, std::vector<tc::Frame>(), err)) die(err);
  }
  int nwait = 0;
  for (int c = 0; c < ncfd_; ++c) {
    if (!touch[c]) continue;
    ++nwait;
    std::string h = to_cfd(tribowire::msg::mparticles, nexchange_, comm->me).num(k::m, who[c].size()).str();
    std::vector<tc::Frame> fr(1, tc::Frame{rows[c].data(), rows[c].size() * sizeof(double)});
    if (!client_->send_peer(c, h, fr, err)) die(err);
  }
  // 2. the answers: who claims each particle, and the gas at it
  std::vector<std::string> vals(ncfd_);
  for (int got = 0; got < nwait;) {
    std::string from, rh;
    std::vector<std::string> in;
    if (!client_->recv_peer(from, rh, in, timeout_, err))
      die(fmt("exchange %ld (step " BIGINT_FORMAT "): ", nexchange_, update->ntimestep) + err);
    int c = atoi(from.c_str());
    double e = -1, m = -1;
    if (tc::json_string(rh, k::type) != tribowire::msg::mvalues || !tc::json_number(rh, k::exchange, e) ||
        (long)e != nexchange_ || !tc::json_number(rh, k::m, m) || c < 0 || c >= ncfd_ ||
        (size_t)m != who[c].size() || in.size() != 1 || in[0].size() != who[c].size() * mv::ncol * sizeof(double))
      die(fmt("exchange %ld: unexpected answer of CFD rank %d: ", nexchange_, c) + rh.substr(0, 200));
    vals[c].swap(in[0]);
    ++got;
  }
  std::vector<const double *> at(n, (const double *)NULL);   // the claimer's row
  std::vector<int> claimer(n, -1);
  std::vector<double> nsamp(n, 0.0);   // sample points in a cell, all ranks
  std::vector<const double *> near_at(n, (const double *)NULL);   // the nearest wall cell's offer
  std::vector<int> near_c(n, -1);
  long ndouble = 0;
  for (int c = 0; c < ncfd_; ++c) {
    const double *val = reinterpret_cast<const double *>(vals[c].data());
    for (size_t k = 0; k < who[c].size(); ++k) {
      const double *r = val + mv::ncol * k;
      int p = who[c][k];
      nsamp[p] += r[mv::samples];
      if (r[mv::claimed] == 0.0) {
        if (r[mv::near] >= 0.0 && (!near_at[p] || r[mv::near] < near_at[p][mv::near])) {
          near_at[p] = r;
          near_c[p] = c;
        }
        continue;
      }
      if (claimer[p] >= 0) {
        ++ndouble;
        continue;
      }
      claimer[p] = c;
      at[p] = r;
    }
  }
  // a particle no rank claims takes the nearest wall cell offered (near_wall), if it is within
  // that cell's tolerance: the nearest face of all ranks decides, so the cut does not
  long nnear = 0;
  double near_max = 0.0;
  std::string near_at_s;
  std::vector<char> isnear(n, 0);
  for (size_t p = 0; p < n; ++p) {
    if (at[p] || !near_at[p] || near_at[p][mv::near] > near_at[p][mv::near_tol]) continue;
    at[p] = near_at[p];
    claimer[p] = near_c[p];
    isnear[p] = 1;
    near_max = std::max(near_max, near_at[p][mv::near]);
    append_position(near_at_s, ++nnear, &buf[pw::ncol * p]);
  }
  // 3. the drag (tribocpl::drag_ka with the local gas density) and K to the claimers
  std::vector<double> kp(n, 0.0);
  double pp[3] = {0, 0, 0}, pabs = 0.0, vp_sum = 0.0, vp_lost = 0.0;
  long nlost = 0;
  std::string lost_at;
  for (size_t p = 0; p < n; ++p) {
    const double *row = &buf[pw::ncol * p];
    double *out = data_[idx[p]];
    double d = row[pw::d], vp = pi / 6.0 * d * d * d;
    vp_sum += vp;
    if (!isnear[p]) vp_lost += vp * (1.0 - nsamp[p] / nsamples_);   // a near particle's go to its wall cell
    out[C_VALID] = 1.0;
    for (int a = 0; a < 3; ++a) out[C_V + a] = v[idx[p]][a];
    if (!at[p]) {
      append_position(lost_at, ++nlost, row);
      out[C_K] = 0.0;
      for (int a = 0; a < 3; ++a) out[C_U + a] = out[C_F + a] = 0.0;
      continue;
    }
    const double *r = at[p];
    double eps = r[mv::eps], rho = r[mv::rho], du[3], w = 0.0;
    for (int a = 0; a < 3; ++a) {
      du[a] = r[mv::Ux + a] - row[pw::vx + a];
      w += du[a] * du[a];
    }
    w = std::sqrt(w);
    double ka = tribocpl::drag_ka(law_, eps, d, rho, mu_g_, w);
    double K = model_a_ ? ka : ka / eps;
    kp[p] = K;
    out[C_K] = K;
    for (int a = 0; a < 3; ++a) {
      out[C_U + a] = r[mv::Ux + a];
      // model A: the pressure-gradient force -V_p grad(p) (disperser paper Eq. 10); buoyancy
      out[C_F + a] = (model_a_ ? -vp * r[mv::gx + a] : 0.0) - rho * vp * gravity_[a];
      double fd = K * du[a];
      pp[a] += fd;
      pabs += std::fabs(fd);
    }
  }
  step_coefficients(idx);
  for (int c = 0; c < ncfd_; ++c) {
    if (!touch[c]) continue;
    std::vector<double> src(who[c].size() * ms::ncol, 0.0);
    for (size_t k = 0; k < who[c].size(); ++k) {
      int p = who[c][k];
      if (!at[p]) continue;
      src[ms::ncol * k + ms::K] = kp[p];
      for (int a = 0; a < 3; ++a) src[ms::ncol * k + ms::ux + a] = at[p][mv::Ux + a];
      if (isnear[p] && claimer[p] == c) src[ms::ncol * k + ms::miss] = 1.0 - nsamp[p] / nsamples_;
    }
    std::string h = to_cfd(tribowire::msg::msources, nexchange_, comm->me).num(k::m, who[c].size()).str();
    std::vector<tc::Frame> fr(1, tc::Frame{src.data(), src.size() * sizeof(double)});
    if (!client_->send_peer(c, h, fr, err)) die(err);
  }
  // 4. the checks of this rank to the coupler
  for (int c = 0; c < 3; ++c)
    if (!std::isfinite(impulse_[c])) die("the drag impulse of this rank is not finite");
  time_ += tc::now_s() - t0;
  tc::Header h = checks_head(nexchange_, comm->me, n, nlost);
  h.num(k::n_double, ndouble).json(k::lost_at, "[" + lost_at + "]").num(k::n_near, nnear)
      .json(k::near_at, "[" + near_at_s + "]").num(k::near_max, near_max);
  checks_tail(h, vp_sum, vp_lost, pp, pabs, impulse_, t0);
  if (!client_->send(h.str(), std::vector<tc::Frame>(), err)) die(err);
  impulse_[0] = impulse_[1] = impulse_[2] = 0.0;
  ++nexchange_;
  last_step_ = update->ntimestep;
}

/* Global restart record: the drag impulse (3, N s, all ranks) the particles took after the last
 * exchange of the run that writes it: velocity Verlet applied half of that step's drag in its
 * final_integrate, and the next run's first interval must count it (docs/fix_cfd_coupling.md). */
void FixCfdCoupling::write_restart(FILE *fp) {
  double tot[3];
  MPI_Allreduce(impulse_, tot, 3, MPI_DOUBLE, MPI_SUM, world);
  if (comm->me != 0) return;
  int size = (int)sizeof(tot);
  fwrite(&size, sizeof(int), 1, fp);
  fwrite(tot, sizeof(double), 3, fp);
}

void FixCfdCoupling::restart(char *buf) {
  const double *rec = (const double *)buf;
  if (comm->me != 0) return;   // the coupler sums the ranks' impulses: rank 0 carries the total
  for (int c = 0; c < 3; ++c) carry_[c] = rec[c];
  carry_pending_ = true;
}
