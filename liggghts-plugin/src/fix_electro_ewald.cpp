#include "fix_electro_ewald.h"

#include <fftw3.h>

#include <cmath>
#include <cstring>

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "memory.h"
#include "update.h"

#include "style_args.h"
#include "tribo_util.h"

using namespace LAMMPS_NS;
using tribo::fail;
using tribo::fmt;
namespace ph = tribo::phys;

static const double kCoul = 1.0 / (4.0 * ph::pi * ph::eps0);
static const double kSqrtPi = 1.7724538509055160273;

/* Coefficients of the closed-form RMS error of P3M with ik differentiation and
 * the optimal influence function (Deserno & Holm, J. Chem. Phys. 109, 7694 and
 * 7698 (1998), Eq. 23 of the second paper): for order p,
 *   dF_d = Q2 (h a)^p sqrt(a L sqrt(2 pi) sum_m C[p][m] (h a)^(2m) / N) / L^2. */
static const double kDH[8][7] = {
    {0, 0, 0, 0, 0, 0, 0},
    {2.0 / 3.0, 0, 0, 0, 0, 0, 0},
    {1.0 / 50.0, 5.0 / 294.0, 0, 0, 0, 0, 0},
    {1.0 / 588.0, 7.0 / 1440.0, 21.0 / 3872.0, 0, 0, 0, 0},
    {1.0 / 4320.0, 3.0 / 1936.0, 7601.0 / 2271360.0, 143.0 / 28800.0, 0, 0, 0},
    {1.0 / 23232.0, 7601.0 / 13628160.0, 143.0 / 69120.0, 517231.0 / 106536960.0,
     106640677.0 / 11737571328.0, 0, 0},
    {691.0 / 68140800.0, 13.0 / 57600.0, 47021.0 / 35512320.0, 9694607.0 / 2095994880.0,
     733191589.0 / 59609088000.0, 326190917.0 / 11700633600.0, 0},
    {1.0 / 345600.0, 3617.0 / 35512320.0, 745739.0 / 838397952.0, 56399353.0 / 12773376000.0,
     25091609.0 / 1560084480.0, 1755948832039.0 / 36229939200000.0,
     4887769399.0 / 37838389248.0}};

/* h(x) = erf(x) - 2 x exp(-x^2)/sqrt(pi): the part of the Coulomb force that the
 * mesh carries (times 1/r^2); a series for small x, where the two terms cancel. */
static double long_part(double x) {
  if (x > 0.5) return erf(x) - 2.0 * x * exp(-x * x) / kSqrtPi;
  double x2 = x * x, term = x, sum = 0.0, fact = 1.0;
  for (int n = 1; n <= 14; ++n) {
    term *= x2;  // x^(2n+1)
    fact *= n;
    double t = 2.0 * n * term / (fact * (2 * n + 1));
    sum += (n % 2) ? t : -t;
  }
  return 2.0 * sum / kSqrtPi;
}

static int fft_size(int n) {
  for (int m = n > 1 ? n : 1;; ++m) {
    int r = m;
    for (int f : {2, 3, 5})
      while (r % f == 0) r /= f;
    if (r == 1) return m;
  }
}

FixElectroEwald::FixElectroEwald(LAMMPS *lmp, int narg, char **arg)
    : FixElectroBase(lmp, narg, arg),
      acc_(0.0),
      rc_(0.0),
      order_(5),
      alpha_user_(0.0),
      images_(-1),
      kevery_(1),
      alpha_(0.0),
      err_real_(0.0),
      err_mesh_(0.0),
      ncharged_(0),
      qsum_(0.0),
      qsqsum_(0.0),
      plan_fwd_(NULL),
      plan_bwd_(NULL),
      e_local_(0.0),
      fk_(NULL),
      e_mesh_(0.0),
      e_mesh_valid_(false),
      nmesh_(0) {
  mesh_user_[0] = mesh_user_[1] = mesh_user_[2] = 0;
  mesh_[0] = mesh_[1] = mesh_[2] = 0;
  prd_[0] = prd_[1] = prd_[2] = 0.0;
  boxlo_[0] = boxlo_[1] = boxlo_[2] = 0.0;
  tribo::StyleArgs a(error, cmd_, narg, arg, 3);
  while (a.more()) {
    if (parse_common(a)) continue;
    if (a.key("accuracy")) {
      acc_ = a.positive("a positive force in N");
    } else if (a.key("cutoff")) {
      rc_ = a.positive("a positive distance in m");
    } else if (a.key("order")) {
      order_ = (int)a.integer_in(2, 7, "2..7");
    } else if (a.key("mesh")) {
      a.need(3);
      for (int d = 0; d < 3; ++d) mesh_user_[d] = (int)a.integer_in(2, 4096, "three sizes 2..4096");
    } else if (a.key("alpha")) {
      alpha_user_ = a.positive("a positive splitting parameter in 1/m");
    } else if (a.key("kspace_every")) {
      kevery_ = (int)a.integer_in(1, 2147483647L, "1..2147483647");
    } else if (a.key("images")) {
      images_ = (int)a.integer_in(0, 50, "a number of layers 0..50");
    } else {
      a.unknown();
    }
  }
  if (images_ < 0) {
    if (rc_ <= 0.0) fail(error, cmd_, "needs keyword 'cutoff RC' (m, the real-space cutoff)");
    bool given = alpha_user_ > 0.0 && mesh_user_[0] > 0;
    if (acc_ <= 0.0 && !given)
      fail(error, cmd_, "needs keyword 'accuracy ACC' (N, absolute RMS force error), or both "
                        "'alpha' and 'mesh'");
  } else if (acc_ > 0.0 || rc_ > 0.0 || mesh_user_[0] > 0 || alpha_user_ > 0.0 || kevery_ > 1) {
    fail(error, cmd_, "keyword 'images' (the direct image-box sum) takes none of 'accuracy', "
                      "'cutoff', 'mesh', 'alpha', 'kspace_every'");
  }
  if (!domain->xperiodic || !domain->yperiodic || !domain->zperiodic)
    fail(error, cmd_, "requires a periodic box in x, y and z ('boundary p p p')");
  if (domain->triclinic) fail(error, cmd_, "requires an orthogonal box");
  scalar_flag = 1;
  extscalar = 1;
  size_vector = 5;
  finish_parse();
}

FixElectroEwald::~FixElectroEwald() {
  memory->destroy(fk_);
  if (plan_fwd_) fftw_destroy_plan((fftw_plan)plan_fwd_);
  if (plan_bwd_) fftw_destroy_plan((fftw_plan)plan_bwd_);
}

double FixElectroEwald::real_error(double a) const {
  const double V = prd_[0] * prd_[1] * prd_[2];
  const double q2 = kCoul * qsqsum_;
  return 2.0 * q2 * exp(-a * a * rc_ * rc_) / sqrt((double)ncharged_ * rc_ * V);
}

double FixElectroEwald::mesh_error(double a, const int *n) const {
  const double q2 = kCoul * qsqsum_;
  double s2 = 0.0;
  for (int d = 0; d < 3; ++d) {
    const double L = prd_[d], ha = L / n[d] * a;
    double sum = 0.0;
    for (int m = 0; m < order_; ++m) sum += kDH[order_][m] * pow(ha, 2.0 * m);
    double e = q2 * pow(ha, order_) * sqrt(a * L * sqrt(2.0 * ph::pi) * sum / ncharged_) / (L * L);
    s2 += e * e;
  }
  return sqrt(s2 / 3.0);
}

void FixElectroEwald::init_style() {
  e_mesh_valid_ = false;
  nmesh_ = 0;
  for (int d = 0; d < 3; ++d) {
    prd_[d] = domain->prd[d];
    boxlo_[d] = domain->boxlo[d];
  }
  double loc[3] = {0.0, 0.0, 0.0}, glob[3];
  double qabs = 0.0, qabs_all = 0.0;
  for (int i = 0; i < atom->nlocal; ++i)
    if (atom->q[i] != 0.0 && (atom->mask[i] & groupbit)) {
      loc[0] += 1.0;
      loc[1] += atom->q[i];
      loc[2] += atom->q[i] * atom->q[i];
      qabs += fabs(atom->q[i]);
    }
  MPI_Allreduce(loc, glob, 3, MPI_DOUBLE, MPI_SUM, world);
  MPI_Allreduce(&qabs, &qabs_all, 1, MPI_DOUBLE, MPI_SUM, world);
  ncharged_ = (long)glob[0];
  qsum_ = glob[1];
  qsqsum_ = glob[2];
  const bool me0 = comm->me == 0;
  if (ncharged_ > 0 && fabs(qsum_) > 1e-9 * qabs_all && me0) {
    std::string m =
        images_ < 0
            ? fmt("%s: the box carries a net charge of %g C: the forces are those of the periodic "
                  "system with a uniform neutralising background",
                  cmd_.c_str(), qsum_)
            : fmt("%s: the box carries a net charge of %g C: the sum over %d layers of image "
                  "boxes differs from the periodic limit by a surface term linear in position "
                  "(see the docs)",
                  cmd_.c_str(), qsum_, images_);
    error->warning(FLERR, m.c_str());
  }
  if (images_ >= 0) {
    if (me0) {
      std::string m = fmt("%s: direct sum over %d^3 image boxes (%d layers), %ld charges\n",
                          cmd_.c_str(), 2 * images_ + 1, images_, ncharged_);
      if (screen) fputs(m.c_str(), screen);
      if (logfile) fputs(m.c_str(), logfile);
    }
    return;
  }
  choose_parameters();
  build_influence();
}

void FixElectroEwald::choose_parameters() {
  const bool me0 = comm->me == 0;
  // half of the squared error each, with a margin of 20 %: the estimates hold for
  // uncorrelated charges; for like charges they came out up to 7 % low (tests)
  const double target = 0.8 * acc_ / sqrt(2.0);
  if (ncharged_ == 0) {
    alpha_ = alpha_user_ > 0.0 ? alpha_user_ : 3.0 / rc_;
    for (int d = 0; d < 3; ++d) mesh_[d] = mesh_user_[d] > 0 ? mesh_user_[d] : 2 * order_;
    err_real_ = err_mesh_ = 0.0;
  } else {
    if (alpha_user_ > 0.0) {
      alpha_ = alpha_user_;
    } else {
      const double V = prd_[0] * prd_[1] * prd_[2];
      const double arg = target * sqrt((double)ncharged_ * rc_ * V) / (2.0 * kCoul * qsqsum_);
      alpha_ = arg < 1.0 ? sqrt(-log(arg)) / rc_ : 1.0 / rc_;
    }
    if (mesh_user_[0] > 0) {
      for (int d = 0; d < 3; ++d) mesh_[d] = mesh_user_[d];
    } else {
      double h = 4.0 / alpha_;
      for (int it = 0;; ++it) {
        for (int d = 0; d < 3; ++d)
          mesh_[d] = fft_size(std::max(2 * order_, (int)ceil(prd_[d] / h)));
        if (mesh_error(alpha_, mesh_) <= target) break;
        if (mesh_[0] > 1024 || mesh_[1] > 1024 || mesh_[2] > 1024)
          fail(error, cmd_,
               fmt("accuracy %g N needs a mesh above 1024 points per axis with cutoff %g m and "
                   "order %d: raise 'cutoff' or 'order', or give 'mesh'",
                   acc_, rc_, order_));
        h *= 0.95;
      }
    }
    err_real_ = real_error(alpha_);
    err_mesh_ = mesh_error(alpha_, mesh_);
  }
  if (me0) {
    std::string m = fmt(
        "%s: P3M order %d, mesh %d x %d x %d, alpha %.6g 1/m, cutoff %g m (alpha*cutoff %.3f); "
        "estimated RMS force error %.3g N (real %.3g N, mesh %.3g N)%s for %ld charges\n",
        cmd_.c_str(), order_, mesh_[0], mesh_[1], mesh_[2], alpha_, rc_, alpha_ * rc_,
        sqrt(err_real_ * err_real_ + err_mesh_ * err_mesh_), err_real_, err_mesh_,
        acc_ > 0.0 ? fmt(", requested %.3g N", acc_).c_str() : "", ncharged_);
    if (screen) fputs(m.c_str(), screen);
    if (logfile) fputs(m.c_str(), logfile);
  }
}

/* Hockney-Eastwood optimal influence function for ik differentiation:
 * G(k) = D(k).sum_m U^2(k_m) R(k_m) / (|D(k)|^2 (sum_m U^2(k_m))^2), R(k) = 4 pi k
 * exp(-k^2/(4 a^2)) / k^2 (the reference force of Ewald's splitting), U the Fourier
 * transform of the assignment function, k_m = k + 2 pi m / h. */
void FixElectroEwald::build_influence() {
  const int nx = mesh_[0], ny = mesh_[1], nz = mesh_[2], nzh = nz / 2 + 1;
  const size_t nreal = (size_t)nx * ny * nz, nhalf = (size_t)nx * ny * nzh;
  rho_.assign(nreal, 0.0);
  for (int d = 0; d < 3; ++d) field_[d].assign(nreal, 0.0);
  rhok_.assign(nhalf, 0.0);
  work_.assign(nhalf, 0.0);
  green_.assign(nhalf, 0.0);
  const int p = order_, nb = 2;
  std::vector<double> kv[3], s2[3];
  for (int d = 0; d < 3; ++d) {
    const int n = mesh_[d];
    const int nk = d == 2 ? nzh : n;
    kv[d].resize(nk);
    dk_[d].resize(nk);
    s2[d].resize(nk);
    const double h = prd_[d] / n;
    for (int i = 0; i < nk; ++i) {
      const int m = i <= n / 2 ? i : i - n;
      kv[d][i] = 2.0 * ph::pi * m / prd_[d];
      dk_[d][i] = (n % 2 == 0 && i == n / 2) ? 0.0 : kv[d][i];
      // sum over all aliases of U^2 along this axis
      double s = 0.0, x0 = 0.5 * kv[d][i] * h;
      for (int j = -60; j <= 60; ++j) {
        double x = x0 + ph::pi * j;
        s += x == 0.0 ? 1.0 : pow(sin(x) / x, 2 * p);
      }
      s2[d][i] = s;
    }
  }
  // per axis and alias a: the k_m component and U^2 exp(-k_m^2/(4 alpha^2)), which factor by axis
  const double a4 = 0.25 / (alpha_ * alpha_);
  const int na = 2 * nb + 1;
  std::vector<double> km[3], we[3];
  for (int d = 0; d < 3; ++d) {
    const int nk = (int)kv[d].size();
    km[d].resize((size_t)nk * na);
    we[d].resize((size_t)nk * na);
    for (int i = 0; i < nk; ++i)
      for (int a = -nb; a <= nb; ++a) {
        const double k = kv[d][i] + 2.0 * ph::pi * mesh_[d] * a / prd_[d];
        const double u = 0.5 * k * prd_[d] / mesh_[d];
        const double w = u == 0.0 ? 1.0 : pow(sin(u) / u, 2 * p);
        km[d][(size_t)i * na + a + nb] = k;
        we[d][(size_t)i * na + a + nb] = w * exp(-k * k * a4);
      }
  }
  for (int ix = 0; ix < nx; ++ix)
    for (int iy = 0; iy < ny; ++iy)
      for (int iz = 0; iz < nzh; ++iz) {
        const double D[3] = {dk_[0][ix], dk_[1][iy], dk_[2][iz]};
        const double dsq = D[0] * D[0] + D[1] * D[1] + D[2] * D[2];
        const size_t idx = ((size_t)ix * ny + iy) * nzh + iz;
        if (dsq == 0.0) continue;
        const double *kx = &km[0][(size_t)ix * na], *ky = &km[1][(size_t)iy * na];
        const double *kz = &km[2][(size_t)iz * na];
        const double *wx = &we[0][(size_t)ix * na], *wy = &we[1][(size_t)iy * na];
        const double *wz = &we[2][(size_t)iz * na];
        double num = 0.0;
        for (int ax = 0; ax < na; ++ax)
          for (int ay = 0; ay < na; ++ay) {
            const double wxy = wx[ax] * wy[ay], kxy = kx[ax] * kx[ax] + ky[ay] * ky[ay];
            const double dxy = D[0] * kx[ax] + D[1] * ky[ay];
            for (int az = 0; az < na; ++az)
              num += wxy * wz[az] * (dxy + D[2] * kz[az]) / (kxy + kz[az] * kz[az]);
          }
        const double den = s2[0][ix] * s2[1][iy] * s2[2][iz];
        green_[idx] = 4.0 * ph::pi * num / (dsq * den * den);
      }
  if (plan_fwd_) fftw_destroy_plan((fftw_plan)plan_fwd_);
  if (plan_bwd_) fftw_destroy_plan((fftw_plan)plan_bwd_);
  plan_fwd_ = fftw_plan_dft_r2c_3d(nx, ny, nz, rho_.data(),
                                   reinterpret_cast<fftw_complex *>(rhok_.data()),
                                   FFTW_ESTIMATE | FFTW_UNALIGNED);
  plan_bwd_ = fftw_plan_dft_c2r_3d(nx, ny, nz, reinterpret_cast<fftw_complex *>(work_.data()),
                                   field_[0].data(), FFTW_ESTIMATE | FFTW_UNALIGNED);
}

/* Weights of the centred cardinal B-spline of order p at the p mesh points
 * g[0..p-1] around u (in mesh units): W(u - g). */
void FixElectroEwald::weights(double u, int n, int *g, double *w) const {
  const int p = order_;
  const double s = u + 0.5 * p;
  const double fl = floor(s), t = s - fl;
  // M_p(t + j), j = 0..p-1, by the recursion of the cardinal B-splines
  double m[8] = {1.0, 0, 0, 0, 0, 0, 0, 0};
  for (int k = 2; k <= p; ++k) {
    for (int j = k - 1; j >= 0; --j) {
      double x = t + j;
      m[j] = (x * m[j] + (k - x) * (j > 0 ? m[j - 1] : 0.0)) / (k - 1);
    }
  }
  const long base = (long)fl;
  for (int j = 0; j < p; ++j) {
    long gi = (base - j) % n;
    if (gi < 0) gi += n;
    g[j] = (int)gi;
    w[j] = m[j];
  }
}

void FixElectroEwald::mesh_forces() {
  const int ns = nlocal_src();
  const int nx = mesh_[0], ny = mesh_[1], nz = mesh_[2], nzh = nz / 2 + 1, p = order_;
  const size_t nreal = rho_.size();
  std::fill(rho_.begin(), rho_.end(), 0.0);
  std::vector<int> gi(3 * 8 * (size_t)ns);
  std::vector<double> wi(3 * 8 * (size_t)ns);
  double qsum = 0.0, qsq = 0.0;
  for (int k = 0; k < ns; ++k) {
    const double *s = src(k);
    int *g = &gi[24 * (size_t)k];
    double *w = &wi[24 * (size_t)k];
    for (int d = 0; d < 3; ++d)
      weights((s[d] - boxlo_[d]) * mesh_[d] / prd_[d], mesh_[d], g + 8 * d, w + 8 * d);
    const double q = s[3];
    qsum += q;
    qsq += q * q;
    for (int a = 0; a < p; ++a)
      for (int b = 0; b < p; ++b) {
        const double wab = q * w[a] * w[8 + b];
        double *row = &rho_[((size_t)g[a] * ny + g[8 + b]) * nz];
        for (int c = 0; c < p; ++c) row[g[16 + c]] += wab * w[16 + c];
      }
  }
  MPI_Allreduce(MPI_IN_PLACE, rho_.data(), (int)nreal, MPI_DOUBLE, MPI_SUM, world);
  double qtot = 0.0;
  MPI_Allreduce(&qsum, &qtot, 1, MPI_DOUBLE, MPI_SUM, world);
  fftw_execute_dft_r2c((fftw_plan)plan_fwd_, rho_.data(),
                       reinterpret_cast<fftw_complex *>(rhok_.data()));
  const double V = prd_[0] * prd_[1] * prd_[2];
  // energy (1/(2V)) sum_k G |Q(k)|^2 over the whole k space (the half mesh counted twice
  // except the planes kz = 0 and kz = Nyquist)
  double erec = 0.0;
  for (int ix = 0; ix < nx; ++ix)
    for (int iy = 0; iy < ny; ++iy)
      for (int iz = 0; iz < nzh; ++iz) {
        const size_t idx = ((size_t)ix * ny + iy) * nzh + iz;
        const double wgt = (iz == 0 || (nz % 2 == 0 && iz == nz / 2)) ? 1.0 : 2.0;
        erec += wgt * green_[idx] * std::norm(rhok_[idx]);
      }
  erec *= kCoul / (2.0 * V);
  for (int d = 0; d < 3; ++d) {
    // E(k) = -i D(k) G(k) Q(k)
    for (int ix = 0; ix < nx; ++ix)
      for (int iy = 0; iy < ny; ++iy)
        for (int iz = 0; iz < nzh; ++iz) {
          const size_t idx = ((size_t)ix * ny + iy) * nzh + iz;
          const double dd = d == 0 ? dk_[0][ix] : (d == 1 ? dk_[1][iy] : dk_[2][iz]);
          const double gk = green_[idx] * dd / V;
          work_[idx] = std::complex<double>(gk * rhok_[idx].imag(), -gk * rhok_[idx].real());
        }
    fftw_execute_dft_c2r((fftw_plan)plan_bwd_, reinterpret_cast<fftw_complex *>(work_.data()),
                         field_[d].data());
  }
  flong_.assign(3 * (size_t)ns, 0.0);
  for (int k = 0; k < ns; ++k) {
    const int *g = &gi[24 * (size_t)k];
    const double *w = &wi[24 * (size_t)k];
    double e[3] = {0.0, 0.0, 0.0};
    for (int a = 0; a < p; ++a)
      for (int b = 0; b < p; ++b) {
        const double wab = w[a] * w[8 + b];
        const size_t row = ((size_t)g[a] * ny + g[8 + b]) * nz;
        for (int c = 0; c < p; ++c) {
          const double ww = wab * w[16 + c];
          const size_t idx = row + g[16 + c];
          e[0] += ww * field_[0][idx];
          e[1] += ww * field_[1][idx];
          e[2] += ww * field_[2][idx];
        }
      }
    const double kq = kCoul * src(k)[3];
    for (int d = 0; d < 3; ++d) flong_[3 * k + d] = kq * e[d];
  }
  // this rank's energy: its charges' self energy; the mesh energy and the
  // neutralising background's once (rank 0)
  e_local_ -= kCoul * alpha_ / kSqrtPi * qsq;
  if (comm->me == 0)
    e_local_ += erec - kCoul * ph::pi * qtot * qtot / (2.0 * V * alpha_ * alpha_);
}

/* The turbulence paper's Eq. 2.13: every charge of the box and of its (2N+1)^3 - 1
 * image boxes acts on each own charge (its own images excepted, as in the paper;
 * their forces cancel in pairs); contact clamping as in the real-space part. */
void FixElectroEwald::image_forces() {
  const int ns = nlocal_src(), np = comm->nprocs;
  std::vector<int> cnt(np), disp(np);
  int mine = 5 * ns;
  MPI_Allgather(&mine, 1, MPI_INT, cnt.data(), 1, MPI_INT, world);
  int tot = 0;
  for (int r = 0; r < np; ++r) {
    disp[r] = tot;
    tot += cnt[r];
  }
  std::vector<double> all(tot > 0 ? tot : 1);
  MPI_Allgatherv(ns ? src(0) : NULL, mine, MPI_DOUBLE, all.data(), cnt.data(), disp.data(),
                 MPI_DOUBLE, world);
  const int nall = tot / 5, self0 = disp[comm->me] / 5, N = images_;
  flong_.assign(3 * (size_t)ns, 0.0);
  for (int k = 0; k < ns; ++k) {
    const double *xi = src(k);
    double f[3] = {0.0, 0.0, 0.0}, e = 0.0;
    for (int j = 0; j < nall; ++j) {
      if (j == self0 + k) continue;
      const double *xj = &all[5 * (size_t)j];
      const double kq = kCoul * xi[3] * xj[3], reff = xi[4] + xj[4];
      for (int a = -N; a <= N; ++a)
        for (int b = -N; b <= N; ++b)
          for (int c = -N; c <= N; ++c) {
            const double d0 = xi[0] - xj[0] - a * prd_[0], d1 = xi[1] - xj[1] - b * prd_[1],
                         d2 = xi[2] - xj[2] - c * prd_[2];
            const double rsq = d0 * d0 + d1 * d1 + d2 * d2;
            if (rsq == 0.0) continue;
            const double r = sqrt(rsq);
            double s, u;
            if (r >= reff) {
              s = kq / (rsq * r);
              u = kq / r;
            } else {
              s = kq / (reff * reff * r);
              u = kq * (2.0 * reff - r) / (reff * reff);
            }
            f[0] += s * d0;
            f[1] += s * d1;
            f[2] += s * d2;
            e += 0.5 * u;
          }
    }
    for (int d = 0; d < 3; ++d) flong_[3 * k + d] = f[d];
    e_local_ += e;
  }
}

void FixElectroEwald::prepare_sources() {
  e_local_ = 0.0;
  const int nlocal = atom->nlocal;
  kof_.assign(nlocal, -1);
  for (int k = 0; k < nlocal_src(); ++k) kof_[own_atom(k)] = k;
  bool changed = false;
  for (int d = 0; d < 3; ++d)
    if (domain->prd[d] != prd_[d] || domain->boxlo[d] != boxlo_[d]) changed = true;
  if (changed) {
    for (int d = 0; d < 3; ++d) {
      prd_[d] = domain->prd[d];
      boxlo_[d] = domain->boxlo[d];
    }
    if (images_ < 0) build_influence();
  }
  if (images_ >= 0) {
    image_forces();
    return;
  }
  // the mesh part: recomputed at the steps that are multiples of every * kspace_every,
  // held in between (also across a restart); recomputed off schedule if any charged atom
  // has none held for this period (new, newly charged) or the box changed
  const bigint period = (bigint)every_ * kevery_, now = update->ntimestep;
  const double due = (double)(now - now % period);
  int stale = (now % period == 0 || changed) ? 1 : 0;
  for (int i = 0; i < nlocal && !stale; ++i)
    if (kof_[i] >= 0 && fk_[i][3] != due) stale = 1;
  int any = 0;
  MPI_Allreduce(&stale, &any, 1, MPI_INT, MPI_MAX, world);
  if (any || !e_mesh_valid_) {
    mesh_forces();  // sets flong_ and adds its energy to e_local_
    ++nmesh_;
    e_mesh_ = e_local_;
    e_mesh_valid_ = true;
  } else {
    e_local_ = e_mesh_;
  }
  if (any) {
    for (int i = 0; i < nlocal; ++i)
      if (kof_[i] >= 0) {
        for (int d = 0; d < 3; ++d) fk_[i][d] = flong_[3 * kof_[i] + d];
        fk_[i][3] = due;
      }
  } else {
    flong_.assign(3 * (size_t)nlocal_src(), 0.0);
    for (int i = 0; i < nlocal; ++i)
      if (kof_[i] >= 0)
        for (int d = 0; d < 3; ++d) flong_[3 * kof_[i] + d] = fk_[i][d];
  }
}

void FixElectroEwald::grow_arrays(int nmax) {
  FixElectroBase::grow_arrays(nmax);
  memory->grow(fk_, nmax, 4, "electro/ewald:fk");
}

void FixElectroEwald::copy_arrays(int i, int j, int delflag) {
  FixElectroBase::copy_arrays(i, j, delflag);
  memcpy(fk_[j], fk_[i], 4 * sizeof(double));
}

void FixElectroEwald::set_arrays(int i) {
  FixElectroBase::set_arrays(i);
  fk_[i][0] = fk_[i][1] = fk_[i][2] = 0.0;
  fk_[i][3] = -1.0;
}

int FixElectroEwald::pack_exchange(int i, double *buf) {
  int n = FixElectroBase::pack_exchange(i, buf);
  memcpy(buf + n, fk_[i], 4 * sizeof(double));
  return n + 4;
}

int FixElectroEwald::unpack_exchange(int nlocal, double *buf) {
  int n = FixElectroBase::unpack_exchange(nlocal, buf);
  memcpy(fk_[nlocal], buf + n, 4 * sizeof(double));
  return n + 4;
}

int FixElectroEwald::pack_restart(int i, double *buf) {
  int n = FixElectroBase::pack_restart(i, buf);
  memcpy(buf + n, fk_[i], 4 * sizeof(double));
  buf[0] = n + 4;
  return n + 4;
}

void FixElectroEwald::unpack_restart(int nlocal, int nth) {
  FixElectroBase::unpack_restart(nlocal, nth);
  double **extra = atom->extra;
  int m = 0;
  for (int k = 0; k < nth; ++k) m += static_cast<int>(extra[nlocal][m]);
  memcpy(fk_[nlocal], &extra[nlocal][m + 1 + base_restart_len(nlocal, nth)], 4 * sizeof(double));
}

double FixElectroEwald::memory_usage() {
  return FixElectroBase::memory_usage() + (double)atom->nmax * 4 * sizeof(double) +
         sizeof(double) * (rho_.size() * 4 + rhok_.size() * 4 + green_.size());
}

/* Real-space Ewald force on source ki from kj: f_i = s (x_i - x_j), e the pair
 * energy.  Overlapping particles (r < r_i + r_j): the bare Coulomb part is taken
 * at the contact distance (as fix electro/coulomb does), the smooth part the mesh
 * carries at r, so that the total pair force is the clamped Coulomb force plus
 * the periodic images. */
bool FixElectroEwald::pair_scale(int ki, int kj, double d[3], double &s, double &e) const {
  if (images_ >= 0) return false;
  const double *xi = src(ki), *xj = src(kj);
  d[0] = xi[0] - xj[0];
  d[1] = xi[1] - xj[1];
  d[2] = xi[2] - xj[2];
  const double rsq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
  if (rsq >= rc_ * rc_ || rsq == 0.0) return false;
  const double r = sqrt(rsq), x = alpha_ * r, reff = xi[4] + xj[4];
  const double kq = kCoul * xi[3] * xj[3];
  if (r >= reff) {
    const double ec = erfc(x);
    s = kq * (ec / r + 2.0 * alpha_ / kSqrtPi * exp(-x * x)) / rsq;
    e = kq * ec / r;
  } else {
    s = kq * (1.0 / (reff * reff) - long_part(x) / rsq) / r;
    e = kq * ((2.0 * reff - r) / (reff * reff) - erf(x) / r);
  }
  return true;
}

void FixElectroEwald::pair_force(int, int ki, int kj, double *f) {
  double d[3], s, e;
  if (!pair_scale(ki, kj, d, s, e)) return;
  for (int k = 0; k < 3; ++k) f[k] += s * d[k];
  e_local_ += 0.5 * e;
}

void FixElectroEwald::pair_force_both(int ki, int kj, double *fi, double *fj) {
  double d[3], s, e;
  if (!pair_scale(ki, kj, d, s, e)) return;
  for (int k = 0; k < 3; ++k) {
    fi[k] += s * d[k];
    fj[k] -= s * d[k];
  }
  e_local_ += e;
}

void FixElectroEwald::self_force(int, int k, double *f) {
  for (int d = 0; d < 3; ++d) f[d] += flong_[3 * k + d];
}

double FixElectroEwald::compute_scalar() {
  double all = 0.0;
  MPI_Allreduce(&e_local_, &all, 1, MPI_DOUBLE, MPI_SUM, world);
  return all;
}

double FixElectroEwald::compute_vector(int n) {
  if (n < 2) return FixElectroBase::compute_vector(n);
  if (n == 2) return sqrt(err_real_ * err_real_ + err_mesh_ * err_mesh_);
  if (n == 3) return alpha_;
  return (double)nmesh_;
}
