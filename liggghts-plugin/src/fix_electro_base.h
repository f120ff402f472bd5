/* FixElectroBase: what every electrostatics style shares.
 *
 * Charged particles only (an uncharged particle costs nothing): the sources
 * are the charged local particles plus the charged particles of other ranks
 * and periodic images that may come within the cutoff of this rank's charged
 * particles (an exchange of its own: LIGGGHTS' ghost atoms would have to reach
 * the whole cutoff, and its neighbour bins span the ghost region, which
 * explodes for cutoffs of several millimetres).  A Verlet list of source
 * pairs closer than the cutoff plus a skin is kept across evaluations (a half
 * list for the pairs of own sources, Newton's third law; a pair with a source
 * of another rank is summed on each side) and rebuilt, with the set of
 * sources each rank sends, only when some charged particle moved more than
 * skin/2 since the build, the set of charged particles of a rank changed
 * (insertion, deletion, charging from or to zero, exchange between ranks),
 * the cutoff grew or the periodic box changed; in between, each evaluation
 * only re-sends the positions and charges of the same sources.  The derived
 * style gives the force of each listed pair within its cutoff and each
 * particle's own part (images).  Forces are recomputed every `every` steps and
 * held in between (multiple time stepping); they are added to atom->f at
 * post_force.  The result does not depend on the number of ranks. */
#ifndef TRIBO_FIX_ELECTRO_BASE_H
#define TRIBO_FIX_ELECTRO_BASE_H

#include <string>
#include <unordered_map>
#include <vector>

#include "fix.h"

namespace tribo { class StyleArgs; }

namespace LAMMPS_NS {

class FixElectroBase : public Fix {
 public:
  FixElectroBase(class LAMMPS *, int narg, char **arg);
  virtual ~FixElectroBase();
  int setmask();
  void init();
  void setup(int);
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
  int size_restart(int) { return 1 + kHeld; }
  int maxsize_restart() { return 1 + kHeld; }
  double memory_usage();

 protected:
  /* The keywords every electro style shares (every N, refresh none|charge|incremental, skin D|auto): if
   * the current token of a is one, consumes it with its values and returns true. */
  bool parse_common(tribo::StyleArgs &a);
  void finish_parse();
  /* Restart: the doubles of this base's block after the count in atom->extra of local atom
   * nlocal (8; 5 in files written before `refresh incremental`, 4 before `refresh`); styles that append their own values
   * (extra_restart() of them) read them after it. */
  int base_restart_len(int nlocal, int nth) const;
  virtual int extra_restart() const { return 0; }

  /* The style's physics. cutoff() is known after init_style() and, for styles
   * whose cutoff follows the particles, after update_cutoff(). */
  virtual void init_style() {}
  virtual double cutoff() const = 0;
  /* Global extremes over the charged particles of the group at one evaluation
   * (the same on every rank; any = false: none charged, the extremes undefined). */
  struct ChargedStats {
    double qmax, rmax, mmin;  // largest |q| (C) and radius (m), smallest mass (kg)
    double n, qsum;           // number of charged particles and the sum of their |q| (C)
    bool any;
  };
  /* Styles whose cutoff depends on the charged particles return true; they get
   * update_cutoff() at each evaluation, before the sources are gathered (one
   * global reduction per evaluation, none for the other styles). */
  virtual bool dynamic_cutoff() const { return false; }
  virtual void update_cutoff(const ChargedStats &) {}
  /* Which coordinates the cutoff and the cells use: all three (free space) or
   * the two parallel to plates (axis = the normal). */
  virtual int plate_axis() const { return -1; }
  /* Called once per evaluation after the sources are known (src(k): x, y, z,
   * q, radius; the first nlocal_src() are this rank's particles, source k
   * being the charged local atom own_atom(k): the order of the own sources is
   * kept from one list build to the next, it is not that of the local atoms). */
  virtual void prepare_sources() {}
  /* Force on local atom i (source ki) from source kj != ki, added to f
   * (images of i across periodic boundaries are other sources). */
  virtual void pair_force(int i, int ki, int kj, double *f) = 0;
  /* Styles whose pair forces follow from one evaluation for both partners
   * return true and implement pair_force_both: each pair of this rank's own
   * sources is then evaluated once (forces on ki and kj added to fi and fj). */
  virtual bool symmetric_pairs() const { return false; }
  virtual void pair_force_both(int ki, int kj, double *fi, double *fj) { (void)ki; (void)kj; (void)fi; (void)fj; }
  /* The sum over the listed pairs: the default calls pair_force_both (own
   * pairs, symmetric styles) and pair_force for every pair of the list; styles
   * override it with an inlined loop of the same pairs (the order of a
   * source's partners is that of the list, the sum identical). */
  virtual void compute_pairs();
  const double *src(int k) const { return &src_[5 * k]; }
  int own_atom(int k) const { return own_[k]; }
  int nsources() const { return (int)(src_.size() / 5); }
  int nlocal_src() const { return nlocal_src_; }
  /* Force on local atom i (source k) from its own images (and walls), added to f. */
  virtual void self_force(int i, int k, double *f) { (void)i; (void)k; (void)f; }
  /* Called at the end of each evaluation, the forces of the own sources complete in
   * fstore_ (collective: every rank calls it). */
  virtual void finish_evaluation() {}
  /* refresh incremental: styles whose forces are sums of pair terms q_i q_j G(x_i, x_j) within
   * cutoff() plus a self term q_i^2 S(x_i) return true and give them for arbitrary positions:
   * pair_at the forces on i and on j for unit charges (false beyond the cutoff, as the full
   * evaluation decides), self_at the self force of charge q at x added to f. */
  virtual bool incremental_supported() const { return false; }
  virtual bool pair_at(const double *xi, double ri, const double *xj, double rj, double *gi, double *gj) {
    (void)xi; (void)ri; (void)xj; (void)rj; (void)gi; (void)gj;
    return false;
  }
  virtual void self_at(const double *x, double r, double q, double *f) { (void)x; (void)r; (void)q; (void)f; }
  /* The next evaluation builds a new pair list (e.g. after the cutoff shrank). */
  void request_rebuild() { rebuild_ = true; }

  std::string cmd_;
  int every_;              // steps between evaluations
  bool refresh_charge_;    // refresh charge|incremental: also update when a charge changed since the last one
  bool incremental_;       // refresh incremental: only the changed charges' terms (update_changed)
  long nrefresh_;          // evaluations of this run due to changed charges
  long ninc_, nchanged_;   // incremental updates of this run and the changed charges they handled
  double rc_eval_;         // the cutoff of the last evaluation (< 0: none in this process)
  // held force of each atom, N (columns 0-2), step of the last evaluation (3), the charge (4) and
  // the position (5-7) its held terms were computed with
  static const int kHeld = 8;
  double **fstore_;
  double time_, cpu_;       // wall and CPU time of this run's evaluations (setup's excluded), s
  long nevals_, npairs_;
  double rc_lo_, rc_hi_;   // smallest and largest cutoff of this run's evaluations, m
  bigint last_eval_;
  double skin_user_;       // m; < 0: automatic
  long nbuilds_;           // list builds in this run
  long npairs_list_;       // pairs in the list (own pairs counted for both partners)
  // the pair list: partners of own source k are nbr_[first_[k] .. first_[k + 1] - 1]; an own
  // partner j < nlocal_src() is listed only with j > k by symmetric styles (once per pair)
  std::vector<int> first_, nbr_;

 private:
  void evaluate();
  bool charges_changed();
  bool update_changed();
  double skin(double rc) const;
  bool list_valid(const std::vector<int> &charged, double rc);
  void sort_own(double reach);
  void choose_sends(double reach);
  void send_sources();
  void build_list(double reach);
  // sources: x, y, z, q, radius (5 doubles each); the first nlocal_src_ are
  // this rank's own charged particles, source k the local atom own_[k]
  std::vector<double> src_;
  int nlocal_src_;
  std::vector<int> own_;
  // at the last list build: tags, positions of the own sources, slot of each tag,
  // the cutoff and list radius, the periodic lengths
  std::vector<int> tag_;
  std::vector<double> xbuild_;
  std::unordered_map<int, int> slot_of_;
  double rc_built_, skin_built_, prd_built_[3];
  bool rebuild_;           // forced at the next evaluation (setup)
  // what is sent to each rank at each evaluation: own source and periodic shift
  std::vector<std::vector<int> > send_;  // per rank: (slot, sx, sy, sz) quadruples
  std::vector<int> scount_, rcount_, sdisp_, rdisp_;
  std::vector<double> sbuf_;
};

}  // namespace LAMMPS_NS

#endif
