/* fix cfd/coupling: the DEM side of the CFD-DEM coupling (see
 * docs/fix_cfd_coupling.md).  Every coupling interval each rank sends its own
 * particles of the group (position, velocity, diameter, density) to the
 * tribocoupler daemon and receives, per particle, the drag coefficient K, the
 * gas velocity u at the particle and the explicit force (pressure gradient,
 * buoyancy).  Between exchanges the drag is applied every step, either
 * implicitly, F = K_eff (u - v) with the current velocity and
 * K_eff = m (1 - exp(-K dt/m)) / dt (unconditionally stable), or explicitly,
 * F = K (u - v_exchange). */
#ifndef TRIBO_FIX_CFD_COUPLING_H
#define TRIBO_FIX_CFD_COUPLING_H

#include <string>
#include <vector>

#include "fix.h"

#include "coupling_physics.h"

namespace tribocoupler {
class Client;
}

namespace LAMMPS_NS {

class FixCfdCoupling : public Fix {
 public:
  FixCfdCoupling(class LAMMPS *, int, char **);
  ~FixCfdCoupling();
  int setmask();
  void init();
  void setup(int);
  void post_run();
  void initial_integrate(int);
  void post_force(int);
  double compute_vector(int);

  void grow_arrays(int);
  void copy_arrays(int, int, int);
  void set_arrays(int);
  int pack_exchange(int, double *);
  int unpack_exchange(int, double *);
  double memory_usage();
  void write_restart(FILE *);
  void restart(char *);

 private:
  void handshake();
  void exchange();
  void exchange_mesh();
  void exchange_direct();
  void exchange_overlap();
  void step_coefficients(const std::vector<int> &idx);
  // the cells this rank's particles touch in one exchange (touch_cells), reused from exchange
  // to exchange: per particle its stencil entries (first[p] .. first[p + 1] - 1: the touched
  // cell and the weight of each, packed), per touched cell its CFD rank and its row there
  struct Touch {
    std::vector<int> first;                              // per particle, + 1
    std::vector<int> eg;                                 // per entry: its touched cell
    std::vector<double> ew;                              // per entry: its weight
    std::vector<char> located;                           // per particle
    std::vector<int> grank, grow;                        // per touched cell: CFD rank, row there
    std::vector<long> gcell;                             // per touched cell: its grid cell
    std::vector<std::vector<double>> dep;                // deposit rows per CFD rank
    std::vector<std::vector<long>> cells;                // per CFD rank: the grid cell of each row
    double vp_sum, vp_lost;
    long nlost;
  };
  void touch_cells(const std::vector<double> &buf, Touch &t);
  void drag_sources(const std::vector<int> &idx, const std::vector<double> &buf, const Touch &t,
                    const std::vector<const double *> &gval, std::vector<std::vector<double>> &src,
                    double pp[3], double &pabs);
  template <bool IMPLICIT> void step_drag(double im[3], double fl[3]);
  void send_senders(const std::vector<int> &touch, std::vector<long> &carry);
  void recv_values(long ex, const std::vector<size_t> &want, std::vector<std::string> &vals);
  std::string checks_header(const Touch &t, size_t n, const double pp[3], double pabs, double t0,
                            long fetched);
  void send_checks(const std::string &h, double t0);
  bool send_checks_rows(std::string &err);
  void flush_checks();
  void particle_rows(std::vector<int> &idx, std::vector<double> &buf);
  // scratch of the direct exchanges, kept to reuse its memory: the particles' rows, their
  // stencils, the values of their touched cells, the sources per CFD rank
  std::vector<int> idx_;
  std::vector<double> buf_;
  Touch touch_;
  std::vector<const double *> gval_;
  std::vector<double *> gsrc_;
  std::vector<std::vector<double>> src_;
  [[noreturn]] void die(const std::string &msg);

  std::string cmd_, endpoint_, token_;
  bool implicit_;
  double timeout_;
  tribocoupler::Client *client_;
  bool connected_;
  long nsteps_;          // DEM steps per coupling interval
  double dt_;            // DEM time step of the handshake
  long nexchange_;       // exchanges done
  long last_step_;       // time step of the last exchange
  std::vector<std::string> checks_;  // checks rows not yet sent to the coupler (send_checks)
  double checks_t0_ = 0.0, exchange_t_ = 0.0;  // wall time of the first waiting row, of the last exchange
  double **data_;        // per atom: K, u[3], fexp[3], v_exchange[3], valid
  double impulse_[3];    // drag impulse given to this rank's particles since the last exchange
  double half_pending_[3];  // the second half (next initial_integrate) of the last step's drag impulse
  bool in_setup_;        // post_force called from setup: its force acts only in the next half step
  double carry_[3];      // read_restart: the drag impulse the particles took after the last exchange
  bool carry_pending_;   //   of the run that wrote the file (added after this run's first exchange)
  double force_last_[3]; // drag + explicit force of the last step, this rank
  double time_;          // wall time in exchanges, s
  double cpu_;           // time of this rank's own work in the fix (exchange CPU + drag loop), s
  double cpu_ex_;        // the exchanges' part of cpu_, s
  // the direct data path (the coupler's welcome says datapath "direct")
  bool direct_;
  bool spin_;            // the coupler wants spins and sends torques (--mode hit: magnus, torque)
  tribocpl::Grid grid_;
  tribocpl::DragLaw law_;
  tribocpl::VoidModel vfmodel_;
  double rho_g_, mu_g_, eps_min_, vcell_, gravity_[3];
  double dmean_ = 0.0;  // drag bvk-poly: the Sauter mean diameter of the mixture, m
  std::string model_, mode_;
  bool model_a_ = false;       // model_ == "A" (pressure-gradient force on the particles, K = K_A)
  std::vector<int> owner_;     // per grid cell: the CFD rank that owns it
  std::vector<long> local_;    // per grid cell: its index on that rank
  // per grid cell, scratch of one exchange (reset before it returns): the cell's row in its
  // owner's list (touch_cells, -1: not touched), a mark (the overlapped request), its values
  std::vector<int> row_;
  std::vector<char> mark_;
  std::vector<const double *> val_;
  int ncfd_;
  bool overlap_;                        // the overlapped direct path (welcome "overlap": 1)
  std::vector<std::vector<long>> asked_;  // per CFD rank: grid cells of the last request
  long nfetched_;                       // cells fetched at once (missing from a request)
  // locate "mesh": the CFD ranks locate the particles in their own cells (docs/coupling-mesh.md)
  bool mesh_;
  std::vector<double> bbox_;   // per CFD rank: x0 y0 z0 x1 y1 z1 of its cells
  double nsamples_;            // sample points per particle (the CFD ranks spread over them)
};

}  // namespace LAMMPS_NS

#endif
