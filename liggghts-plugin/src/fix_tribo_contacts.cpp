/* FixTriboBase: the contact tracker - finds every particle-particle and
 * particle-wall contact each step, follows it from first touch to separation
 * in the per-atom rows (fix_tribo_row.h), and hands one Collision per ended
 * collision to the style's model; the charge moved is applied with exact
 * conservation across ranks (reverse communication of the partner's share). */
#include "fix_tribo_base.h"

#include <cmath>
#include <cstring>
#include <immintrin.h>

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "domain.h"
#include "fix_contact_property_atom.h"
#include "fix_mesh_surface.h"
#include "fix_neighlist_mesh.h"
#include "fix_wall_gran.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "pair.h"
#include "primitive_wall.h"
#include "tri_mesh.h"
#include "update.h"

#include "event_log.h"
#include "fix_tribo_access.h"
#include "fix_tribo_row.h"
#include "tribo_util.h"

using namespace LAMMPS_NS;
using namespace tribo_row;
using tribo::fail;
using tribo::fmt;

namespace {
/* The indices k < n of the non-zero v[k], ascending, into out; returns their
 * number.  Blocks of 16 (SSE2) or 32 (AVX2, where the CPU has it) compared with
 * zero at once, the set bits of the mask walked. */
int nonzero_ints_sse2(const int *v, int n, int *out) {
  const __m128i z = _mm_setzero_si128();
  int nb = 0, k = 0;
  for (; k + 16 <= n; k += 16) {
    const __m128i *p = reinterpret_cast<const __m128i *>(v + k);
    unsigned m = (unsigned)_mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(_mm_loadu_si128(p), z))) |
                 (unsigned)_mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(_mm_loadu_si128(p + 1), z))) << 4 |
                 (unsigned)_mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(_mm_loadu_si128(p + 2), z))) << 8 |
                 (unsigned)_mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(_mm_loadu_si128(p + 3), z))) << 12;
    m ^= 0xffffu;
    for (; m; m &= m - 1) out[nb++] = k + __builtin_ctz(m);
  }
  for (; k < n; ++k)
    if (v[k]) out[nb++] = k;
  return nb;
}

__attribute__((target("avx2"))) int nonzero_ints_avx2(const int *v, int n, int *out) {
  const __m256i z = _mm256_setzero_si256();
  int nb = 0, k = 0;
  for (; k + 32 <= n; k += 32) {
    const __m256i *p = reinterpret_cast<const __m256i *>(v + k);
    unsigned m =
        (unsigned)_mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(_mm256_loadu_si256(p), z))) |
        (unsigned)_mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(_mm256_loadu_si256(p + 1), z))) << 8 |
        (unsigned)_mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(_mm256_loadu_si256(p + 2), z))) << 16 |
        (unsigned)_mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(_mm256_loadu_si256(p + 3), z))) << 24;
    m = ~m;
    for (; m; m &= m - 1) out[nb++] = k + __builtin_ctz(m);
  }
  for (; k < n; ++k)
    if (v[k]) out[nb++] = k;
  return nb;
}

int nonzero_ints(const int *v, int n, int *out) {
  static const bool avx2 = __builtin_cpu_supports("avx2");
  return avx2 ? nonzero_ints_avx2(v, n, out) : nonzero_ints_sse2(v, n, out);
}
}  // namespace

/* ---------------------------------------------------------------------- */

void FixTriboBase::resolve_walls() {
  walls_.clear();
  std::vector<int> used(wall_specs_.size(), 0);
  for (int k = 0; k < modify->nfix; ++k) {
    Fix *f = modify->fix[k];
    if (strcmp(f->style, "wall/gran") != 0) continue;
    FixWallGran *fwg = static_cast<FixWallGran *>(f);
    if (!fwg->is_mesh_wall()) {
      int spec = -1;
      for (size_t s = 0; s < wall_specs_.size(); ++s)
        if (wall_specs_[s].id == f->id) spec = (int)s;
      if (spec < 0)
        fail(error, cmd_,
             fmt("wall '%s' has no charging parameters: add 'wall %s %s' or 'wall %s off'",
                 f->id, f->id, wall_hint(), f->id));
      used[spec] = 1;
      Wall w = {spec, fwg->atom_type_wall(), fwg->primitiveWall(), NULL, fwg};
      walls_.push_back(w);
    } else {
      for (int m = 0; m < fwg->n_meshes(); ++m) {
        FixMeshSurface *mesh = fwg->mesh_list()[m];
        int spec = -1;
        for (size_t s = 0; s < wall_specs_.size(); ++s)
          if (wall_specs_[s].id == mesh->id || wall_specs_[s].id == f->id) spec = (int)s;
        if (spec < 0)
          fail(error, cmd_,
               fmt("mesh wall '%s' (of fix %s) has no charging parameters: add 'wall %s %s' "
                   "or 'wall %s off'",
                   mesh->id, f->id, mesh->id, wall_hint(), mesh->id));
        used[spec] = 1;
        Wall w = {spec, mesh->atomTypeWall(), NULL, mesh, fwg};
        walls_.push_back(w);
      }
    }
  }
  for (size_t s = 0; s < wall_specs_.size(); ++s) {
    const WallSpec &ws = wall_specs_[s];
    bool complete = ws.off || (wall_needs_phi() ? ws.phi > 0 : !ws.sign.empty());
    if (!complete)
      fail(error, cmd_,
           fmt("keyword 'wall %s' needs '%s' for this style", ws.id.c_str(), wall_hint()));
  }
  for (size_t s = 0; s < wall_specs_.size(); ++s)
    if (!used[s])
      fail(error, cmd_,
           fmt("keyword 'wall' names '%s', which is no fix wall/gran and no mesh of one",
               wall_specs_[s].id.c_str()));
}

/* ---------------------------------------------------------------------- */

/* The accumulators are zero between steps: only the entries in touched_ are
 * ever set, and they are cleared after use, so a step without collisions
 * costs no pass over all atoms. */
void FixTriboBase::ensure_acc() {
  int need = atom->nmax;
  if (need > nmax_acc_) {
    memory->destroy(acc_);
    nmax_acc_ = need;
    memory->create(acc_, nmax_acc_, acc_cols_, "tribo:acc");
    memset(&acc_[0][0], 0, sizeof(double) * nmax_acc_ * acc_cols_);
  }
}

/* Atoms are created, deleted, migrated and sorted only where neighbour lists
 * are rebuilt: there (and only there) rows are checked against their atom and
 * the list of atoms with open contacts is rebuilt. */
void FixTriboBase::rebuild_active() {
  const int nlocal = atom->nlocal;
  int *tag = atom->tag;
  active_.clear();
  for (int i = 0; i < nlocal; ++i) {
    if (state_[i][HDR - 2] != (double)tag[i]) set_arrays(i);
    if (state_[i][HDR - 1] > 0) active_.push_back(i);
  }
  nlocal_active_ = nlocal;
  active_valid_ = true;
}

void FixTriboBase::mark_contact(int owner, double key, double delta, double vn, double vt) {
  double *row = state_[owner];
  int nc = (int)row[HDR - 1];
  double *e = row + HDR;
  for (int k = 0; k < nc; ++k, e += E)
    if (e[K_KEY] == key) {
      if (delta > e[K_DMAX]) e[K_DMAX] = delta;
      e[K_LAST] = (double)update->ntimestep;
      return;
    }
  if (nc == 0) active_.push_back(owner);
  if (nc >= max_contacts_)
    tribo::fail_one(error, cmd_,
                    fmt("atom %d has more than %d simultaneous contacts: raise keyword "
                        "'max_contacts' (value %d)",
                        atom->tag[owner], max_contacts_, max_contacts_));
  e = row + HDR + E * nc;
  e[K_KEY] = key;
  e[K_DMAX] = delta;
  e[K_VN] = vn;
  e[K_VT] = vt;
  e[K_LAST] = (double)update->ntimestep;
  row[HDR - 1] = nc + 1;
}

void FixTriboBase::make_collision(int i, const double *e, Collision &c, int &j) {
  double key = e[K_KEY];
  c.i = i;
  c.delta_max = e[K_DMAX];
  c.vn = e[K_VN];
  c.vt = e[K_VT];
  c.r_i = atom->radius[i];
  double mi = atom->rmass[i];
  if (key < 0) {
    c.wall = (int)(-key) - 1;
    c.spec = walls_[c.wall].spec;
    c.j = j = -1;
    c.r_j = 0.0;
    c.r_eq = c.r_i;
    c.m_eq = mi;
  } else {
    c.wall = c.spec = -1;
    j = atom->map((int)key);
    c.j = j;
    if (j < 0) return;
    c.r_j = atom->radius[j];
    c.r_eq = c.r_i * c.r_j / (c.r_i + c.r_j);
    double mj = atom->rmass[j];
    c.m_eq = mi * mj / (mi + mj);
  }
  if (area_mode_ == AREA_OVERLAP) {
    c.area = tribo::phys::pi * c.r_eq * c.delta_max;
  } else {
    int ti = atom->type[i];
    int tj = c.wall >= 0 ? walls_[c.wall].type : atom->type[j];
    c.area = hertz_area(c.r_eq, c.m_eq, e_eq(ti, tj), c.vn);
  }
}

void FixTriboBase::process_ended(int i) {
  double *row = state_[i];
  int nc = (int)row[HDR - 1];
  double now = (double)update->ntimestep;
  int k = 0;
  while (k < nc) {
    double *e = row + HDR + E * k;
    if (e[K_LAST] >= now) {
      ++k;
      continue;
    }
    Collision c;
    int j;
    make_collision(i, e, c, j);
    if (c.wall >= 0) {
      row[0] += 1.0;
      nevent_pw_ += 1.0;
      double qi = atom->q[i];
      touched_.push_back(i);
      double dq = wall_specs_[c.spec].off ? 0.0 : collide(c, acc_[i] + 2, NULL);
      acc_[i][0] -= dq;
      wall_q_local_[c.spec] += dq;
      if (log_) log_->record(c, atom->tag[i], -1, qi, 0.0, dq);
    } else if (j >= 0) {
      nevent_pp_ += 1.0;
      touched_.push_back(i);
      touched_.push_back(j);
      acc_[i][1] += 1.0;
      acc_[j][1] += 1.0;
      double qi = atom->q[i], qj = atom->q[j];
      double dq = collide(c, acc_[i] + 2, acc_[j] + 2);
      acc_[i][0] -= dq;
      acc_[j][0] += dq;
      if (log_) log_->record(c, atom->tag[i], atom->tag[j], qi, qj, dq);
    }
    // a partner that left the domain (j < 0) ends the contact without charge
    // remove entry k: move the last one here
    --nc;
    if (k != nc) memcpy(e, row + HDR + E * nc, sizeof(double) * E);
  }
  row[HDR - 1] = nc;
}

/* A pair of the neighbour list found overlapping: follow the contact (once,
 * by the rank that owns the atom of lower ID). */
inline void FixTriboBase::touch_pair(int i, int j, double dx, double dy, double dz, double rsq,
                                     double radsum) {
  int *tag = atom->tag, *mask = atom->mask;
  double **v = atom->v;
  if (!(mask[i] & groupbit) || !(mask[j] & groupbit) || tag[i] == tag[j]) return;
  const int owner = tag[i] < tag[j] ? i : j;
  if (owner >= atom->nlocal) return;  // the other rank follows this contact
  const int other = owner == i ? j : i;
  const double r = sqrt(rsq);
  const double rinv = r > 0 ? 1.0 / r : 0.0;
  double n[3] = {dx * rinv, dy * rinv, dz * rinv};  // unit normal from j to i
  if (owner != i) n[0] = -n[0], n[1] = -n[1], n[2] = -n[2];
  double vr[3] = {v[owner][0] - v[other][0], v[owner][1] - v[other][1],
                  v[owner][2] - v[other][2]};
  double vn = -(vr[0] * n[0] + vr[1] * n[1] + vr[2] * n[2]);  // > 0 approaching
  double vt2 = vr[0] * vr[0] + vr[1] * vr[1] + vr[2] * vr[2] - vn * vn;
  mark_contact(owner, (double)tag[other], radsum - r, vn, vt2 > 0 ? sqrt(vt2) : 0.0);
}

/* Pair contacts without a distance pass over the whole neighbour list each
 * step: a pass over the list (at neighbour-list builds, and whenever an atom
 * has moved more than skin_c since the last pass) keeps the pairs closer than
 * 2 skin_c to touching; between passes only those can touch (a pair further
 * apart needs one of its atoms to move more than skin_c, which triggers a
 * pass first).  Exact: no contact is missed or found late. */
void FixTriboBase::detect_pairs() {
  const int nall = atom->nlocal + atom->nghost;
  const double *xx = atom->x[0];  // LAMMPS per-atom arrays are contiguous
  const double *radius = atom->radius;
  bool pass = !cand_valid_ || neighbor->ago == 0 || (int)xb_.size() != 3 * nall;
  if (!pass) {
    const double lim = skin_c_ * skin_c_;
    for (int k = 0; k < 3 * nall; k += 3) {
      const double dx = xx[k] - xb_[k], dy = xx[k + 1] - xb_[k + 1], dz = xx[k + 2] - xb_[k + 2];
      if (dx * dx + dy * dy + dz * dz > lim) {
        pass = true;
        break;
      }
    }
  }
  if (pass) {
    NeighList *list = pair_->list;
    const int inum = list->inum;
    if (skin_c_ <= 0.0) {
      double rmin = 1e300;
      for (int k = 0; k < atom->nlocal; ++k) rmin = fmin(rmin, radius[k]);
      double rall = rmin;
      MPI_Allreduce(&rmin, &rall, 1, MPI_DOUBLE, MPI_MIN, world);
      skin_c_ = rall < 1e300 ? detect_skin_ * rall : 0.0;
      if (skin_c_ <= 0.0) skin_c_ = 1e-30;
    }
    cand_.clear();
    for (int ii = 0; ii < inum; ++ii) {
      const int i = list->ilist[ii];
      const double xi = xx[3 * i], yi = xx[3 * i + 1], zi = xx[3 * i + 2], ri = radius[i];
      const int *jlist = list->firstneigh[i];
      const int jnum = list->numneigh[i];
      for (int jj = 0; jj < jnum; ++jj) {
        const int j = jlist[jj] & NEIGHMASK;
        const double dx = xi - xx[3 * j], dy = yi - xx[3 * j + 1], dz = zi - xx[3 * j + 2];
        const double rsq = dx * dx + dy * dy + dz * dz;
        const double radsum = ri + radius[j];
        const double reach = radsum + 2.0 * skin_c_;
        if (rsq >= reach * reach) continue;
        cand_.push_back(i);
        cand_.push_back(j);
        if (rsq < radsum * radsum) touch_pair(i, j, dx, dy, dz, rsq, radsum);
      }
    }
    xb_.assign(xx, xx + 3 * nall);
    cand_valid_ = true;
    ++npasses_;
    return;
  }
  for (size_t c = 0; c < cand_.size(); c += 2) {
    const int i = cand_[c], j = cand_[c + 1];
    const double dx = xx[3 * i] - xx[3 * j], dy = xx[3 * i + 1] - xx[3 * j + 1],
                 dz = xx[3 * i + 2] - xx[3 * j + 2];
    const double rsq = dx * dx + dy * dy + dz * dz;
    const double radsum = radius[i] + radius[j];
    if (rsq < radsum * radsum) touch_pair(i, j, dx, dy, dz, rsq, radsum);
  }
}

/* The store clears all atoms' partner counts in its pre_force every step
 * (FixContactPropertyAtom::clear, a memset over local and ghost atoms) and,
 * after a neighbour-list build, also lays out its pages.  Between builds this
 * fix knows every atom with partners (busy_, from the scan of the previous
 * step's store), so it can zero just those: the store is then the same for
 * every reader at every point of the step.  Only if this fix's pre_force runs
 * before the store's (fixes run in the order they were defined; the pair style
 * defines the store at its first init, after this fix). */
void FixTriboBase::take_over_reset() {
  own_reset_ = false;
  busy_valid_ = false;
  if (!pair_contacts_) return;
  tribo_access::reset_each_step(pair_contacts_) = true;
  int mine = -1, store = -1;
  for (int k = 0; k < modify->nfix; ++k) {
    if (modify->fix[k] == this) mine = k;
    if (modify->fix[k] == pair_contacts_) store = k;
  }
  own_reset_ = mine >= 0 && store > mine;
}

void FixTriboBase::pre_force(int) {
  if (!own_reset_) return;
  const bool full = !busy_valid_ || neighbor->ago == 0;
  tribo_access::reset_each_step(pair_contacts_) = full;
  if (!full) {
    int *np = tribo_access::npartner_rw(pair_contacts_);
    const int *bz = busy_.data();
    for (int b = 0; b < nbusy_; ++b) np[bz[b]] = 0;
  }
  busy_valid_ = false;
}

/* The store resets itself again (e.g. in a minimisation, or after this fix is gone). */
void FixTriboBase::give_back_reset() {
  if (own_reset_ && pair_contacts_) tribo_access::reset_each_step(pair_contacts_) = true;
  busy_valid_ = false;
}

/* Pair contacts from the pair style's force loop of this step: it lists, for
 * every atom (local and ghost), the IDs of the partners it has a force with -
 * every pair of its neighbour list closer than the sum of the radii (and, for
 * a cohesion model, pairs with a force across a gap, which the distance check
 * drops).  Exact as the distance pass: the same pairs, the same positions.
 * Cost: O(local atoms) integer reads plus O(contacts), no distance pass. */
void FixTriboBase::detect_pairs_from_pair_style() {
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  const int *tag = atom->tag;
  const double *xx = atom->x[0];
  const double *radius = atom->radius;
  FixContactPropertyAtom *pc = pair_contacts_;
  // the atoms with partners (local and ghost: all of them are reset next step)
  if ((int)busy_.size() < nall) busy_.resize(nall);
  nbusy_ = nonzero_ints(tribo_access::npartner(pc), nall, busy_.data());
  busy_valid_ = true;
  const bool periodic = domain->xperiodic || domain->yperiodic || domain->zperiodic;
  for (int b = 0; b < nbusy_; ++b) {
    const int i = busy_[b];
    if (i >= nlocal) break;  // busy_ is in ascending order: ghosts only from here on
    const int n = pc->get_npartners(i);
    for (int p = 0; p < n; ++p) {
      const int t = pc->partner(i, p);
      if (t <= tag[i]) continue;  // owned by the partner, whose own list names i
      int j = atom->map(t);
      if (j < 0) continue;
      if (periodic) j = domain->closest_image(i, j);  // else an atom has one copy per rank
      const double dx = xx[3 * i] - xx[3 * j], dy = xx[3 * i + 1] - xx[3 * j + 1],
                   dz = xx[3 * i + 2] - xx[3 * j + 2];
      const double rsq = dx * dx + dy * dy + dz * dz;
      const double radsum = radius[i] + radius[j];
      if (rsq < radsum * radsum) touch_pair(i, j, dx, dy, dz, rsq, radsum);
    }
  }
}

/* Gap between local atom i and wall w (triangle t of a mesh, -1 for a
 * primitive wall), m; a contact (gap < 0) is followed. */
inline double FixTriboBase::wall_gap(int w, int i, int t) {
  double **x = atom->x, **v = atom->v;
  const double *radius = atom->radius;
  double delta[3];
  double gap;
  if (t < 0) {
    gap = walls_[w].prim->resolveContact(x[i], radius[i], delta);
  } else {
    int barysign;
    gap = walls_[w].mesh->triMesh()->resolveTriSphereContact(i, t, radius[i], x[i], delta,
                                                              barysign);
  }
  if (gap >= 0.0) return gap;
  double d = sqrt(delta[0] * delta[0] + delta[1] * delta[1] + delta[2] * delta[2]);
  double vn = d > 0 ? (v[i][0] * delta[0] + v[i][1] * delta[1] + v[i][2] * delta[2]) / d : 0;
  double vt2 = v[i][0] * v[i][0] + v[i][1] * v[i][1] + v[i][2] * v[i][2] - vn * vn;
  mark_contact(i, -(double)(w + 1), -gap, vn, vt2 > 0 ? sqrt(vt2) : 0.0);
  return gap;
}

void FixTriboBase::detect_and_charge() {
  const int nlocal = atom->nlocal;
  int *mask = atom->mask;

  const bool rebuilt = !active_valid_ || neighbor->ago == 0 || nlocal != nlocal_active_;
  if (rebuilt) {
    rebuild_active();
    // new ghost atoms: their model columns are needed by pair collisions
    if (nextra_) comm->forward_comm_fix(this);
  }
  ensure_acc();

  // ---- particle-particle contacts ------------------------------------------
  if (pair_charging_ && pair_contacts_)
    detect_pairs_from_pair_style();
  else if (pair_charging_ && pair_ && pair_->list)
    detect_pairs();

  // ---- particle-wall contacts --------------------------------------------
  // Between two neighbour-list builds no atom moves more than half the skin
  // (LIGGGHTS rebuilds before one does, with 'neigh_modify delay 0 every 1
  // check yes'): at a build every neighbour of a wall is checked, and those
  // closer than half the skin are the only ones that can touch a static wall
  // until the next build.  Otherwise every neighbour is checked every step.
  const bool build = !wall_cand_valid_ || neighbor->ago == 0 || rebuilt;
  const bool bounded = detect_pair_style_ && neighbor->dist_check && neighbor->every == 1 &&
                       neighbor->delay == 0;
  const double reach = 0.5 * neighbor->skin * 1.001;  // (a margin for round-off)
  if (wall_cand_.size() != walls_.size()) wall_cand_.assign(walls_.size(), std::vector<int>());
  for (size_t w = 0; w < walls_.size(); ++w) {
    const Wall &wl = walls_[w];
    const bool cand = bounded && !wl.fwg->is_moving() && !(wl.mesh && wl.mesh->triMesh()->isMoving());
    std::vector<int> &cl_w = wall_cand_[w];
    if (cand && !build) {
      double pos;
      const int axis = wl.prim ? tribo_access::plane_axis(wl.prim, pos) : -1;
      const int *c = cl_w.data();
      const int nc = (int)cl_w.size();
      if (axis >= 0) {
        // a plane: the gap of PrimitiveWall::resolveContact, |x - pos| - r < 0, inline
        // (|x - pos| < r: the same test); the contact itself goes through resolveContact.
        // Four candidates per branch: nearly none touches.
        const double *xa = atom->x[0] + axis, *rad = atom->radius;
        int k = 0;
        for (; k + 4 <= nc; k += 4) {
          const int i0 = c[k], i1 = c[k + 1], i2 = c[k + 2], i3 = c[k + 3];
          const bool t0 = fabs(xa[3 * i0] - pos) < rad[i0], t1 = fabs(xa[3 * i1] - pos) < rad[i1],
                     t2 = fabs(xa[3 * i2] - pos) < rad[i2], t3 = fabs(xa[3 * i3] - pos) < rad[i3];
          if (!(t0 | t1 | t2 | t3)) continue;
          if (t0) wall_gap(w, i0, -1);
          if (t1) wall_gap(w, i1, -1);
          if (t2) wall_gap(w, i2, -1);
          if (t3) wall_gap(w, i3, -1);
        }
        for (; k < nc; ++k)
          if (fabs(xa[3 * c[k]] - pos) < rad[c[k]]) wall_gap(w, c[k], -1);
      } else if (wl.prim) {
        for (int k = 0; k < nc; ++k) wall_gap(w, c[k], -1);
      } else {
        for (int k = 0; k < nc; k += 2) wall_gap(w, c[k], c[k + 1]);
      }
      continue;
    }
    cl_w.clear();
    if (wl.prim) {
      int *nb;
      int n = wl.prim->getNeighbors(nb);
      for (int k = 0; k < n; ++k) {
        const int i = nb[k];
        if (i >= nlocal || !(mask[i] & groupbit)) continue;
        if (wall_gap(w, i, -1) < reach && cand) cl_w.push_back(i);
      }
    } else {
      TriMesh *mesh = wl.mesh->triMesh();
      FixNeighlistMesh *nl = wl.mesh->meshNeighlist();
      if (!nl) continue;
      const int ntri = mesh->sizeLocal() + mesh->sizeGhost();
      for (int t = 0; t < ntri; ++t) {
        const std::vector<int> &cl = nl->get_contact_list(t);
        for (size_t k = 0; k < cl.size(); ++k) {
          const int i = cl[k];
          if (i >= nlocal || !(mask[i] & groupbit)) continue;
          if (wall_gap(w, i, t) < reach && cand) cl_w.push_back(i), cl_w.push_back(t);
        }
      }
    }
  }
  wall_cand_valid_ = true;

  // ---- collisions that ended this step: one charge transfer each ----------
  size_t keep = 0;
  for (size_t a = 0; a < active_.size(); ++a) {
    const int i = active_[a];
    process_ended(i);
    if (state_[i][HDR - 1] > 0) active_[keep++] = i;
  }
  active_.resize(keep);

  // partner shares computed on other ranks (or for periodic images) come home
  comm->reverse_comm_fix(this);
  double *q = atom->q;
  for (size_t t = 0; t < touched_.size(); ++t) {
    const int i = touched_[t];
    double *acc = acc_[i];
    if (i < nlocal) {
      q[i] += acc[0];
      state_[i][1] += acc[1];
      if (nextra_) apply_extra(i, acc + 2);
    }
    for (int c = 0; c < acc_cols_; ++c) acc[c] = 0.0;
  }
  touched_.clear();
  comm->forward_comm_fix(this);
  if (log_) log_->end_of_step();
}
