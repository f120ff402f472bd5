#include "fix_electro_coulomb.h"

#include <cmath>
#include <cstring>

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix_mesh_surface.h"
#include "fix_wall_gran.h"
#include "modify.h"
#include "primitive_wall.h"
#include "tri_mesh.h"

#include "electro/coulomb.h"
#include "style_args.h"
#include "tribo_util.h"

using namespace LAMMPS_NS;
using tribo::fail;
using tribo::fmt;
namespace el = tribo::electro;

FixElectroCoulomb::FixElectroCoulomb(LAMMPS *lmp, int narg, char **arg)
    : FixElectroBase(lmp, narg, arg), rc_user_(0.0), rc_radii_(0.0), rc_(0.0) {
  tribo::StyleArgs a(error, cmd_, narg, arg, 3);
  while (a.more()) {
    if (parse_common(a)) continue;
    if (a.key("cutoff")) {
      a.need(1);
      if (!strcmp(a.peek(), "radii")) {
        a.word();
        a.name("cutoff radii");
        rc_radii_ = a.at_least(1.0, "a factor >= 1");
      } else {
        rc_user_ = a.positive("a positive distance in m");
      }
    } else if (a.key("image")) {
      image_ids_.push_back(a.word());
    } else {
      a.unknown();
    }
  }
  if (rc_user_ <= 0.0 && rc_radii_ <= 0.0)
    fail(error, cmd_, "needs keyword 'cutoff RC' (m) or 'cutoff radii F'");
  finish_parse();
}

void FixElectroCoulomb::init_style() {
  images_.clear();
  meshes_.clear();
  for (size_t k = 0; k < image_ids_.size(); ++k) {
    const char *id = image_ids_[k].c_str();
    int n = modify->find_fix(id);
    if (n >= 0 && !strncmp(modify->fix[n]->style, "mesh/surface", 12)) {
      meshes_.push_back(static_cast<FixMeshSurface *>(modify->fix[n]));
      continue;
    }
    if (n < 0 || strcmp(modify->fix[n]->style, "wall/gran") != 0)
      fail(error, cmd_, fmt("keyword 'image' names '%s', which is no fix wall/gran and no "
                            "fix mesh/surface", id));
    FixWallGran *w = static_cast<FixWallGran *>(modify->fix[n]);
    if (w->is_mesh_wall()) {  // a mesh wall: all its meshes
      for (int m = 0; m < w->n_meshes(); ++m) meshes_.push_back(w->mesh_list()[m]);
      continue;
    }
    PrimitiveWall *pw = w->primitiveWall();
    // the primitives are planes (axis -1) and cylinders (axis 0..2)
    if (!pw || pw->axis() >= 0)
      fail(error, cmd_, fmt("keyword 'image' (value '%s'): of the primitive walls only planes "
                            "(xplane, yplane, zplane) have images here; give a mesh for other shapes",
                            id));
    images_.push_back(pw);
  }
  // cutoff radii: set at each evaluation by update_cutoff()
  rc_ = rc_radii_ > 0.0 ? 0.0 : rc_user_;
}

/* The triangles of the image meshes, gathered from all ranks (LIGGGHTS distributes a
 * mesh's triangles over the sub-domains; the image of a particle may be on a triangle
 * another rank owns), binned once per run: the meshes must not move. */
void FixElectroCoulomb::setup(int vflag) {
  if (!meshes_.empty()) {
    std::vector<double> mine;
    long nglobal = 0;
    for (size_t m = 0; m < meshes_.size(); ++m) {
      TriMesh *tm = meshes_[m]->triMesh();
      if (tm->isMoving())
        fail(error, cmd_, fmt("keyword 'image' (value '%s'): the mesh moves; mesh images need "
                              "static meshes", meshes_[m]->id));
      nglobal += tm->sizeGlobal();
      for (int t = 0; t < tm->sizeLocal(); ++t)
        for (int j = 0; j < 3; ++j) {
          double x[3];
          tm->node(t, j, x);
          mine.insert(mine.end(), x, x + 3);
        }
    }
    int nmine = (int)mine.size(), nprocs = comm->nprocs;
    std::vector<int> counts(nprocs), displs(nprocs, 0);
    MPI_Allgather(&nmine, 1, MPI_INT, counts.data(), 1, MPI_INT, world);
    for (int p = 1; p < nprocs; ++p) displs[p] = displs[p - 1] + counts[p - 1];
    std::vector<double> all((size_t)(displs[nprocs - 1] + counts[nprocs - 1]));
    MPI_Allgatherv(mine.data(), nmine, MPI_DOUBLE, all.data(), counts.data(), displs.data(),
                   MPI_DOUBLE, world);
    if ((long)(all.size() / 9) != nglobal)
      fail(error, cmd_, fmt("keyword 'image': gathered %ld triangles of the meshes, expected %ld",
                            (long)(all.size() / 9), nglobal));
    grid_.build(all);
  }
  FixElectroBase::setup(vflag);
}

/* cutoff radii F: no pair reaches further than F (r_i + r_j) <= 2 F r_max over
 * the charged particles of this evaluation, which is how far sources are sent
 * to other ranks; particles inserted or charged later are included. */
void FixElectroCoulomb::update_cutoff(const ChargedStats &st) {
  if (st.any) rc_ = rc_radii_ * 2.0 * st.rmax;
}

/* Eq. 17: F_i = q_i q_j / (4 pi eps0 r^2) e_ji, by electro/coulomb.h (the kernel
 * the unit tests test).  Inside the contact distance r_i + r_j (overlapping
 * particles) the force is evaluated at the contact distance along the line of
 * centres: finite, continuous, never NaN.  Force on source ki from source kj;
 * false beyond the cutoff. */
bool FixElectroCoulomb::pair(int ki, int kj, double F[3]) const {
  const double *xi = src(ki), *xj = src(kj);
  return pair_of(xi, xj, xi[4] + xj[4], xi[3], xj[3], F);
}

/* The force on charge qi at xi from qj at xj, rsum the sum of their radii; false beyond the
 * cutoff (the pair rule of pair() and pair_at()). */
bool FixElectroCoulomb::pair_of(const double *xi, const double *xj, double rsum, double qi, double qj,
                                double F[3]) const {
  const double dx = xi[0] - xj[0], dy = xi[1] - xj[1], dz = xi[2] - xj[2];
  const double rsq = dx * dx + dy * dy + dz * dz;
  const double rc = rc_radii_ > 0.0 ? rc_radii_ * rsum : rc_;
  if (rsq >= rc * rc || rsq == 0.0) return false;
  el::coulomb_pair(qi, qj, dx, dy, dz, rsum, F);
  return true;
}

/* refresh incremental: the pair() force of unit charges at xi and xj (radii ri, rj). */
bool FixElectroCoulomb::pair_at(const double *xi, double ri, const double *xj, double rj, double *gi, double *gj) {
  if (!pair_of(xi, xj, ri + rj, 1.0, 1.0, gi)) return false;
  for (int k = 0; k < 3; ++k) gj[k] = -gi[k];
  return true;
}

void FixElectroCoulomb::pair_force(int, int ki, int kj, double *f) {
  double F[3];
  if (!pair(ki, kj, F)) return;
  for (int k = 0; k < 3; ++k) f[k] += F[k];
}

void FixElectroCoulomb::pair_force_both(int ki, int kj, double *fi, double *fj) {
  double F[3];
  if (!pair(ki, kj, F)) return;
  for (int k = 0; k < 3; ++k) {
    fi[k] += F[k];
    fj[k] -= F[k];
  }
}

/* The listed pairs with the kernel of pair() inlined (the same force per pair,
 * electro/coulomb.h); RADII: the cutoff F (r_i + r_j) of each pair. */
template <bool RADII>
void FixElectroCoulomb::sum_pairs() {
  const int nown = nlocal_src();
  const double F = rc_radii_, rc2 = rc_ * rc_;
  const int *nb = nbr_.data();
  const double *s = src(0);
  // the forces on the own sources, contiguous (not through the atoms' rows), added at the end
  facc_.assign(3 * (size_t)nown, 0.0);
  double *fa = facc_.data();
  const __m128d vF = _mm_set1_pd(F), vrc2 = _mm_set1_pd(rc2), zero = _mm_setzero_pd();
  for (int k = 0; k < nown; ++k) {
    const double *xi = s + 5 * k;
    const double xk = xi[0], yk = xi[1], zk = xi[2], kq = el::kCoulomb * xi[3], rk = xi[4];
    const __m128d vx = _mm_set1_pd(xk), vy = _mm_set1_pd(yk), vz = _mm_set1_pd(zk);
    const __m128d vkq = _mm_set1_pd(kq), vrk = _mm_set1_pd(rk);
    __m128d fxv = zero, fyv = zero, fzv = zero;
    int n = first_[k];
    const int end = first_[k + 1];
    // two pairs at a time: the same force per pair as the scalar loop below
    for (; n + 1 < end; n += 2) {
      const int j0 = nb[n], j1 = nb[n + 1];
      const double *a = s + 5 * j0, *b = s + 5 * j1;
      const __m128d dx = _mm_sub_pd(vx, _mm_set_pd(b[0], a[0]));
      const __m128d dy = _mm_sub_pd(vy, _mm_set_pd(b[1], a[1]));
      const __m128d dz = _mm_sub_pd(vz, _mm_set_pd(b[2], a[2]));
      const __m128d rsq = _mm_add_pd(_mm_add_pd(_mm_mul_pd(dx, dx), _mm_mul_pd(dy, dy)), _mm_mul_pd(dz, dz));
      const __m128d rsum = _mm_add_pd(vrk, _mm_set_pd(b[4], a[4]));
      __m128d lim = vrc2;
      if (RADII) {
        const __m128d rc = _mm_mul_pd(vF, rsum);
        lim = _mm_mul_pd(rc, rc);
      }
      // within the cutoff and not coincident (false for NaN: no force)
      const __m128d in = _mm_and_pd(_mm_cmplt_pd(rsq, lim), _mm_cmpgt_pd(rsq, zero));
      if (_mm_movemask_pd(in) == 0) continue;
      const __m128d c = el::coulomb_scale2(vkq, _mm_set_pd(b[3], a[3]), rsq, rsum);
      const __m128d fxx = _mm_and_pd(_mm_mul_pd(c, dx), in);
      const __m128d fyy = _mm_and_pd(_mm_mul_pd(c, dy), in);
      const __m128d fzz = _mm_and_pd(_mm_mul_pd(c, dz), in);
      fxv = _mm_add_pd(fxv, fxx);
      fyv = _mm_add_pd(fyv, fyy);
      fzv = _mm_add_pd(fzv, fzz);
      double ox[2], oy[2], oz[2];
      _mm_storeu_pd(ox, fxx);
      _mm_storeu_pd(oy, fyy);
      _mm_storeu_pd(oz, fzz);
      if (j0 < nown) {
        double *fj = fa + 3 * j0;
        fj[0] -= ox[0];
        fj[1] -= oy[0];
        fj[2] -= oz[0];
      }
      if (j1 < nown) {
        double *fj = fa + 3 * j1;
        fj[0] -= ox[1];
        fj[1] -= oy[1];
        fj[2] -= oz[1];
      }
    }
    double lx[2], ly[2], lz[2];
    _mm_storeu_pd(lx, fxv);
    _mm_storeu_pd(ly, fyv);
    _mm_storeu_pd(lz, fzv);
    double fx = lx[0] + lx[1], fy = ly[0] + ly[1], fz = lz[0] + lz[1];
    for (; n < end; ++n) {
      const int j = nb[n];
      const double *xj = s + 5 * j;
      const double dx = xk - xj[0], dy = yk - xj[1], dz = zk - xj[2];
      const double rsq = dx * dx + dy * dy + dz * dz;
      const double rsum = rk + xj[4];
      double lim = rc2;
      if (RADII) {
        const double rc = F * rsum;
        lim = rc * rc;
      }
      // beyond the cutoff, coincident, or not finite: no force
      if (!(rsq < lim) || !(rsq > 0.0)) continue;
      const double c = el::coulomb_scale(kq, xj[3], rsq, rsum);
      const double fxx = c * dx, fyy = c * dy, fzz = c * dz;
      fx += fxx;
      fy += fyy;
      fz += fzz;
      if (j < nown) {
        double *fj = fa + 3 * j;
        fj[0] -= fxx;
        fj[1] -= fyy;
        fj[2] -= fzz;
      }
    }
    fa[3 * k] += fx;
    fa[3 * k + 1] += fy;
    fa[3 * k + 2] += fz;
  }
  for (int k = 0; k < nown; ++k) {
    double *fi = fstore_[own_atom(k)];
    fi[0] += fa[3 * k];
    fi[1] += fa[3 * k + 1];
    fi[2] += fa[3 * k + 2];
  }
}

void FixElectroCoulomb::compute_pairs() {
  if (nlocal_src() == 0) return;
  if (rc_radii_ > 0.0)
    sum_pairs<true>();
  else
    sum_pairs<false>();
}

/* Eq. 18: the image in a grounded plane pulls with q^2/(4 pi eps0 (2d)^2);
 * d is clamped at the radius (a particle touching or overlapping the wall).
 * Within reach as a pair of the particle and its image: 2 d < RC, or with
 * cutoff radii F, 2 d < F (r + r).  Each plane wall has its image; the image
 * meshes together have one, in the nearest point of their triangles (the
 * nearest wall), with d the distance to it and the force along the line to it. */
void FixElectroCoulomb::self_force(int i, int, double *f) { self_at(atom->x[i], atom->radius[i], atom->q[i], f); }

/* The image force of self_force for charge q of radius r at x (refresh incremental too). */
void FixElectroCoulomb::self_at(const double *x, double r, double q, double *f) {
  double xi[3] = {x[0], x[1], x[2]};
  // the particle and its image: the pair rule, 2 d < RC or 2 d < F (r + r)
  const double reach = 0.5 * (rc_radii_ > 0.0 ? 2.0 * rc_radii_ * r : rc_);
  for (size_t k = 0; k < images_.size(); ++k) {
    double delta[3] = {0.0, 0.0, 0.0};
    images_[k]->resolveContact(xi, 0.0, delta);
    const double d = sqrt(delta[0] * delta[0] + delta[1] * delta[1] + delta[2] * delta[2]);
    if (d == 0.0 || d >= reach) continue;
    // |F| = q^2 / (4 pi eps0 (2 max(d, r))^2) toward the plane (delta points to it)
    const double s = -el::single_plane_image_force(q, d, r) / d;
    f[0] += s * delta[0];
    f[1] += s * delta[1];
    f[2] += s * delta[2];
  }
  if (grid_.size()) {
    double p[3];
    const double d = grid_.nearest(xi, reach, p);
    if (d > 0.0) {
      const double s = -el::single_plane_image_force(q, d, r) / d;
      for (int k = 0; k < 3; ++k) f[k] += s * (p[k] - xi[k]);
    }
  }
}
