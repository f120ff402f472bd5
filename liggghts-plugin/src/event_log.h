/* Per-collision event log of the charging fixes (HDF5). */
#ifndef TRIBO_EVENT_LOG_H
#define TRIBO_EVENT_LOG_H

#include <string>
#include <vector>

#include "pointers.h"

namespace tribo {

class EventLog : protected LAMMPS_NS::Pointers {
 public:
  EventLog(LAMMPS_NS::LAMMPS *lmp, const std::string &file, const std::string &cmd);
  ~EventLog();
  void init(size_t nwalls);
  /* One collision: c is FixTriboBase::Collision. */
  template <class C>
  void record(const C &c, int id_i, int id_j, double q_i, double q_j, double dq) {
    Row r = {0, 0, id_i, id_j, c.spec, c.vn, c.vt, c.delta_max, c.area, dq, q_i, q_j};
    push(r);
  }
  void end_of_step();

 private:
  struct Row {
    double time;
    long step;
    int id_i, id_j, wall;
    double vn, vt, delta_max, area, dq, q_i, q_j;
  };
  void push(Row &r);
  std::string file_, cmd_;
  std::vector<Row> rows_;
};

}  // namespace tribo

#endif
