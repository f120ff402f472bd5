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
  void post_force(int);
  double compute_vector(int);

  void grow_arrays(int);
  void copy_arrays(int, int, int);
  void set_arrays(int);
  int pack_exchange(int, double *);
  int unpack_exchange(int, double *);
  double memory_usage();

 private:
  void handshake();
  void exchange();
  void exchange_direct();
  void exchange_mesh();
  void particle_rows(std::vector<int> &idx, std::vector<double> &buf);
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
  double **data_;        // per atom: K, u[3], fexp[3], v_exchange[3], valid
  double impulse_[3];    // drag impulse given to this rank's particles since the last exchange
  double force_last_[3]; // drag + explicit force of the last step, this rank
  double time_;          // wall time in exchanges, s
  // the direct data path (the coupler's welcome says datapath "direct")
  bool direct_;
  tribocpl::Grid grid_;
  tribocpl::DragLaw law_;
  tribocpl::VoidModel vfmodel_;
  double rho_g_, mu_g_, eps_min_, vcell_, gravity_[3];
  std::string model_, mode_;
  std::vector<int> owner_;     // per grid cell: the CFD rank that owns it
  std::vector<long> local_;    // per grid cell: its index on that rank
  int ncfd_;
  // locate "mesh": the CFD ranks locate the particles in their own cells (docs/coupling-mesh.md)
  bool mesh_;
  std::vector<double> bbox_;   // per CFD rank: x0 y0 z0 x1 y1 z1 of its cells
  double nsamples_;            // sample points per particle (the CFD ranks spread over them)
};

}  // namespace LAMMPS_NS

#endif
