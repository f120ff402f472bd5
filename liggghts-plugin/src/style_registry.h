/* Registration of the project's styles in the stock LIGGGHTS 3.8 library.
 *
 * LIGGGHTS keeps its style factories in maps: Force::pair_map is public,
 * Modify::fix_map and Modify::compute_map are private.  The private ones are
 * reached with the explicit-instantiation access idiom (access checking does
 * not apply to the template arguments of an explicit instantiation), so the
 * stock library is used unchanged. */
#ifndef TRIBO_STYLE_REGISTRY_H
#define TRIBO_STYLE_REGISTRY_H

namespace LAMMPS_NS { class LAMMPS; }

namespace tribo {
/* Adds every style of the plugin to an existing LIGGGHTS instance.
 * Must be called after the LAMMPS constructor and before any input is read. */
void register_styles(LAMMPS_NS::LAMMPS *lmp);
/* Names of the registered fix styles, NULL-terminated (for -h listings). */
const char *const *fix_style_names();
}

#endif
