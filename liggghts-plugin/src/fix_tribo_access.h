/* Access to members of LIGGGHTS classes that the charging detector needs and
 * the library keeps non-public (explicit-instantiation access idiom: an
 * explicit template instantiation may name private members).  Read only, but
 * for the per-step reset of the pair style's contact store, which the detector
 * may take over (FixTriboBase::pre_force).
 * Internal to liggghts-plugin/src/fix_tribo_*.cpp. */
#ifndef TRIBO_FIX_TRIBO_ACCESS_H
#define TRIBO_FIX_TRIBO_ACCESS_H

#include "fix_contact_history.h"
#include "fix_contact_property_atom.h"
#include "primitive_wall.h"

namespace tribo_access {

template <typename Tag, typename Tag::type Member>
struct Grant {
  friend typename Tag::type member_of(Tag) { return Member; }
};

// FixContactHistory::npartner_: number of partners of each atom
struct NPartnerTag {
  typedef int *LAMMPS_NS::FixContactHistory::*type;
  friend type member_of(NPartnerTag);
};
template struct Grant<NPartnerTag, &LAMMPS_NS::FixContactHistory::npartner_>;

// PrimitiveWall::wType and ::param: the kind of primitive wall and its parameters
struct WallTypeTag {
  typedef LAMMPS_NS::PRIMITIVE_WALL_DEFINITIONS::WallType LAMMPS_NS::PrimitiveWall::*type;
  friend type member_of(WallTypeTag);
};
template struct Grant<WallTypeTag, &LAMMPS_NS::PrimitiveWall::wType>;
struct WallParamTag {
  typedef double *LAMMPS_NS::PrimitiveWall::*type;
  friend type member_of(WallParamTag);
};
template struct Grant<WallParamTag, &LAMMPS_NS::PrimitiveWall::param>;

// FixContactPropertyAtom::reset_each_ts_: whether its pre_force clears the store
struct ResetTag {
  typedef bool LAMMPS_NS::FixContactPropertyAtom::*type;
  friend type member_of(ResetTag);
};
template struct Grant<ResetTag, &LAMMPS_NS::FixContactPropertyAtom::reset_each_ts_>;

inline const int *npartner(LAMMPS_NS::FixContactHistory *f) { return f->*member_of(NPartnerTag()); }
/* The partner counts, writable: only for the reset FixTriboBase::pre_force takes over. */
inline int *npartner_rw(LAMMPS_NS::FixContactHistory *f) { return f->*member_of(NPartnerTag()); }
inline bool &reset_each_step(LAMMPS_NS::FixContactPropertyAtom *f) { return f->*member_of(ResetTag()); }
/* Axis (0, 1, 2) of a plane wall and its position; -1 for other primitives. */
inline int plane_axis(LAMMPS_NS::PrimitiveWall *w, double &pos) {
  const int t = (int)(w->*member_of(WallTypeTag()));
  if (t != LAMMPS_NS::PRIMITIVE_WALL_DEFINITIONS::XPLANE &&
      t != LAMMPS_NS::PRIMITIVE_WALL_DEFINITIONS::YPLANE &&
      t != LAMMPS_NS::PRIMITIVE_WALL_DEFINITIONS::ZPLANE)
    return -1;
  pos = (w->*member_of(WallParamTag()))[0];
  return t - LAMMPS_NS::PRIMITIVE_WALL_DEFINITIONS::XPLANE;
}

}  // namespace tribo_access

#endif
