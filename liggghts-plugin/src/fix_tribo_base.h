/* FixTriboBase: the one collision detector of the project.
 *
 * It finds every particle-particle and particle-wall collision (primitive
 * walls and STL mesh walls of `fix wall/gran`), follows each one from first
 * touch to separation, and hands exactly one Collision record per collision to
 * the charging model of the derived style (condenser, saturation area, ...).
 * The model returns the charge moved; the detector does the bookkeeping that is
 * the same for every model: per-atom contact state that migrates and restarts,
 * exact charge conservation across MPI ranks (the transfer of a pair is
 * computed once, by the rank that owns the atom with the lower ID, and the
 * partner's share is reverse-communicated), charge given to each wall, event
 * counters and global outputs.  No charging physics lives here.
 *
 * One job per file: fix_tribo_base.cpp (the fix: life cycle, outputs, per-atom
 * rows, restart, communication), fix_tribo_contacts.cpp (the contact tracker),
 * fix_tribo_materials.cpp (materials, Hertz area), fix_tribo_keywords.cpp (the
 * shared keywords, read with tribo::StyleArgs), fix_tribo_row.h (the per-atom
 * row layout). */
#ifndef TRIBO_FIX_TRIBO_BASE_H
#define TRIBO_FIX_TRIBO_BASE_H

#include <string>
#include <vector>

#include "fix.h"

namespace LAMMPS_NS {
class PrimitiveWall;
class FixMeshSurface;
class FixWallGran;
class FixPropertyGlobal;
class Pair;
class FixContactPropertyAtom;
}  // namespace LAMMPS_NS

namespace tribo {
class EventLog;
class StyleArgs;
}

namespace LAMMPS_NS {

class FixTriboBase : public Fix {
 public:
  /* nextra: model columns of the per-atom array (after n_pw, n_pp). */
  FixTriboBase(class LAMMPS *, int narg, char **arg, int nextra);
  virtual ~FixTriboBase();

  int setmask();
  void init();
  void setup(int);
  void pre_force(int);
  void post_force(int);
  void post_run();
  double compute_vector(int);

  void grow_arrays(int);
  void copy_arrays(int, int, int);
  void set_arrays(int);
  int pack_exchange(int, double *);
  int unpack_exchange(int, double *);
  int pack_restart(int, double *);
  void unpack_restart(int, int);
  int size_restart(int);
  int maxsize_restart();
  void write_restart(FILE *);
  void restart(char *);

  int pack_comm(int, int *, double *, int, int *);
  void unpack_comm(int, int, double *);
  int pack_reverse_comm(int, int, double *);
  void unpack_reverse_comm(int, int *, double *);

  double memory_usage();

 protected:
  /* One collision, from first touch to separation. */
  struct Collision {
    int i;             // local index of the owner atom (lower ID for pairs)
    int j;             // partner atom (local or ghost index); -1 for a wall
    int wall;          // index into walls_ (-1 for a pair)
    int spec;          // index into wall_specs_ (-1 for a pair)
    double delta_max;  // maximum normal overlap during the collision, m
    double vn;         // normal approach speed at first touch, m/s
    double vt;         // tangential relative speed at first touch, m/s
    double r_i, r_j;   // radii, m (r_j = 0 for a wall: 1/r_j^2 terms vanish)
    double r_eq;       // (1/r_i + 1/r_j)^-1, m (r_i for a wall)
    double m_eq;       // kg (m_i for a wall)
    double area;       // contact area S_m used by the model, m^2
  };

  enum AreaMode { AREA_OVERLAP, AREA_HERTZ };

  // --- the model interface -------------------------------------------------
  /* Called at the end of init(), materials and walls known. */
  virtual void init_model() {}
  /* Charge moved from the owner i to the partner (particle j or the wall), C.
   * May add model quantities to acc_i / acc_j (the model's accumulator
   * columns; the detector keeps the charge and the collision counts itself).
   * acc_j is NULL for a wall. */
  virtual double collide(const Collision &c, double *acc_i, double *acc_j) = 0;
  /* Applies the accumulated model quantities of one step to local atom i. */
  virtual void apply_extra(int, const double *) {}
  /* What a wall needs for this model: a work function (condenser) or signs. */
  virtual bool wall_needs_phi() const { return true; }
  virtual const char *wall_hint() const { return "phi VALUE (eV)"; }
  /* Model state for the global restart record. */
  virtual void pack_model_restart(std::vector<double> &) {}
  virtual void unpack_model_restart(const double *, int) {}
  /* Per-atom columns of the model: state()[i][col_extra(k)]. */
  int col_extra(int k) const { return 2 + k; }

  // --- keywords (fix_tribo_keywords.cpp) -------------------------------------
  /* Parses a keyword common to every charging fix at the cursor of the
   * style's keyword loop; false (nothing consumed) if it is not a common one. */
  bool parse_common(tribo::StyleArgs &a);
  /* Checks after parsing; sets the size of the global vector. */
  void finish_parse();

  // --- material helpers --------------------------------------------------------
  double youngs(int type);
  double poisson(int type);
  double e_eq(int type_i, int type_j);
  /* Hertz maximum contact area for a normal impact speed vn (Eq. 20 of the
   * disperser paper; for a wall m_eq = m_i and r_eq = r_i). */
  static double hertz_area(double r_eq, double m_eq, double e_eq, double vn);
  int wall_type(int w) const;
  int ntypes() const;
  /* Mean radius and density of the particles of each type (allreduced); zero
   * where a type has no particles yet. */
  void type_means(std::vector<double> &radius, std::vector<double> &density);

  std::string cmd_;           // "fix <ID> <style>" for messages
  int nextra_;                // model columns of the per-atom array
  int acc_cols_;              // accumulator columns: dq, n_pp increments, model columns
  AreaMode area_mode_;
  bool pair_charging_;
  bool pair_charging_set_;
  int max_contacts_;
  std::string log_file_;
  double vref_;

  struct WallSpec {
    std::string id;
    bool off;
    double phi;           // work function, eV (0: not given)
    std::vector<int> sign;  // sign of the charge each particle type acquires here (area model)
    double charge;        // charge received by this wall so far, C (proc 0 holds the restart value)
  };
  std::vector<WallSpec> wall_specs_;

  struct Wall {
    int spec;
    int type;
    class PrimitiveWall *prim;
    class FixMeshSurface *mesh;
    class FixWallGran *fwg;
  };
  std::vector<Wall> walls_;

  class Pair *pair_;
  class FixPropertyGlobal *fp_youngs_, *fp_poisson_;

  double **state_;       // per-atom row, see row layout in the .cpp
  double **acc_;         // per-atom (local + ghost) accumulators of one step
  int nmax_acc_;
  int row_len_;
  double nevent_pp_, nevent_pw_;   // events counted on this rank (plus restart offset on rank 0)
  std::vector<double> wall_q_local_;
  tribo::EventLog *log_;
  int comm_mode_;        // what pack_comm / pack_reverse_comm move
  std::vector<int> active_;   // local atoms with open contacts (rebuilt at reneighboring)
  std::vector<int> touched_;  // atoms (local or ghost) whose accumulators are non-zero
  int nlocal_active_;         // nlocal when active_ was rebuilt
  bool active_valid_;
  double time_;              // wall time spent in the detector this run, s
  long ncalls_;
  int log_every_;
  bool log_append_;
  bool detect_pair_style_;    // pair contacts from the pair style's contact list (else a distance pass)
  class FixContactPropertyAtom *pair_contacts_;  // the pair style's touching partners, or NULL
  std::vector<int> busy_;     // atoms (local and ghost) with partners in the store this step
  int nbusy_;                 // entries of busy_
  bool busy_valid_;           // busy_ lists every atom with partners after this step's pair loop
  bool own_reset_;            // this fix resets the store's partner counts (pre_force)
  std::vector<std::vector<int> > wall_cand_;  // per wall: the atoms (primitive) or (atom, triangle)
                                              // pairs (mesh) that can touch before the next build
  bool wall_cand_valid_;
  double detect_skin_;        // skin of the candidate pairs, in units of the smallest radius
  double skin_c_;             // m
  bool cand_valid_;
  std::vector<int> cand_;     // candidate pairs (i, j) of the last pass
  std::vector<double> xb_;    // positions (local + ghost) at the last pass
  long npasses_;

 private:
  void detect_and_charge();
  void detect_pairs();
  void detect_pairs_from_pair_style();
  double wall_gap(int w, int i, int t);
  void touch_pair(int i, int j, double dx, double dy, double dz, double rsq, double radsum);
  void mark_contact(int owner, double key, double delta, double vn, double vt);
  void process_ended(int i);
  void make_collision(int i, const double *entry, Collision &c, int &j);
  void ensure_acc();
  void rebuild_active();
  void resolve_walls();
  void parse_wall(tribo::StyleArgs &a);
  void request_pair_contacts();
  void take_over_reset();
  void give_back_reset();
};

}  // namespace LAMMPS_NS

#endif
