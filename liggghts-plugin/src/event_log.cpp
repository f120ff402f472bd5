#include "event_log.h"

#include "error.h"
#include "tribo_util.h"
#include "update.h"

namespace tribo {

EventLog::EventLog(LAMMPS_NS::LAMMPS *lmp, const std::string &file, const std::string &cmd)
    : Pointers(lmp), file_(file), cmd_(cmd) {
  fail(error, cmd_, fmt("keyword 'log' (value '%s') is not available yet", file.c_str()));
}
EventLog::~EventLog() {}
void EventLog::init(size_t) {}
void EventLog::push(Row &r) {
  r.time = update->atime + (update->ntimestep - update->atimestep) * update->dt;
  r.step = (long)update->ntimestep;
  rows_.push_back(r);
}
void EventLog::end_of_step() {}

}  // namespace tribo
