#include "style_registry.h"

#include <map>
#include <string>
#include <vector>

#include "lammps.h"
#include "modify.h"
#include "force.h"
#include "fix.h"

#include "fix_cfd_coupling.h"
#include "fix_drag_bvk.h"
#include "fix_drag_disperser.h"
#include "fix_duct_inlet.h"
#include "fix_electro_coulomb.h"
#include "fix_electro_ewald.h"
#include "fix_electro_plates.h"
#include "fix_lubrication.h"
#include "fix_species_impulse.h"
#include "fix_tribo_area.h"
#include "fix_tribo_condenser.h"
#include "jkr_register.h"

using namespace LAMMPS_NS;

namespace {

typedef Fix *(*FixFactory)(LAMMPS *, int, char **);
typedef std::map<std::string, FixFactory> FixMap;

// ---- explicit-instantiation access idiom -------------------------------
template <typename Tag, typename Tag::type Member>
struct Grant {
  friend typename Tag::type member_of(Tag) { return Member; }
};
struct ModifyFixMapTag {
  typedef FixMap *Modify::*type;
  friend type member_of(ModifyFixMapTag);
};
template struct Grant<ModifyFixMapTag, &Modify::fix_map>;
// -------------------------------------------------------------------------

template <typename T>
Fix *make_fix(LAMMPS *lmp, int narg, char **arg) { return new T(lmp, narg, arg); }

// every fix style of the plugin: its name and its class (one list, for registration and -h)
const struct {
  const char *name;
  FixFactory make;
} kFixes[] = {
    {"tribo/condenser", &make_fix<FixTriboCondenser>}, {"tribo/area", &make_fix<FixTriboArea>},
    {"electro/coulomb", &make_fix<FixElectroCoulomb>}, {"electro/ewald", &make_fix<FixElectroEwald>},
    {"electro/plates", &make_fix<FixElectroPlates>},   {"cfd/coupling", &make_fix<FixCfdCoupling>},
    {"duct/inlet", &make_fix<FixDuctInlet>},           {"species/impulse", &make_fix<FixSpeciesImpulse>},
    {"drag/bvk", &make_fix<FixDragBvk>},               {"lubrication", &make_fix<FixLubrication>},
    {"drag/disperser", &make_fix<FixDragDisperser>},
};
const size_t kNFixes = sizeof(kFixes) / sizeof(kFixes[0]);

}  // namespace

namespace tribo {

const char *const *fix_style_names() {
  static std::vector<const char *> names;
  if (names.empty()) {
    for (size_t k = 0; k < kNFixes; ++k) names.push_back(kFixes[k].name);
    names.push_back(0);
  }
  return names.data();
}

void register_styles(LAMMPS *lmp) {
  FixMap *fixes = lmp->modify->*member_of(ModifyFixMapTag());
  for (size_t k = 0; k < kNFixes; ++k) (*fixes)[kFixes[k].name] = kFixes[k].make;
  // contact models live in the library's factories (singletons), not in lmp
  register_jkr_models();
}

}  // namespace tribo
