"""The reader of a solver log's CPU time (cfd-coupler/tribocoupler/foamlog.py) on a log in the layout
OpenFOAM v1912's solvers write (`Time = T` before a step's output, `ExecutionTime = X s  ClockTime =
Y s` after it; a step's solver lines between them; the lines copied from a triboRhoGasFoam log): the
CPU after a time, after the last step, none without steps, an error for a time the log does not
reach."""
import sys

import pytest

from harness import ROOT

sys.path.insert(0, str(ROOT / "cfd-coupler"))
from tribocoupler import foamlog  # noqa: E402

LOG = """Starting time loop

Courant Number mean: 0.1 max: 3.9
Time = 2e-06

smoothSolver:  Solving for Ux, Initial residual = 1, Final residual = 1e-07, No Iterations 3
ExecutionTime = 0.98999999999999999 s  ClockTime = 1 s

Time = 4e-06

ExecutionTime = 1.6399999999999999 s  ClockTime = 2 s

Time = 6e-06

ExecutionTime = 2.27 s  ClockTime = 3 s

End
"""


def test_cpu_at_a_time_and_at_the_end():
    assert foamlog.execution_times(LOG) == [(2e-6, 0.99), (4e-6, 1.64), (6e-6, 2.27)]
    assert foamlog.solver_cpu(LOG) == 2.27
    assert foamlog.solver_cpu(LOG, 4e-6) == 1.64          # the step that reaches 4 us
    assert foamlog.solver_cpu(LOG, 3e-6) == 1.64          # between two steps: the later one
    assert foamlog.solver_cpu(LOG, 4e-6 * (1 - 1e-12)) == 1.64
    assert foamlog.solver_cpu("Starting time loop\nEnd\n") is None
    with pytest.raises(ValueError, match="does not reach 1e-05 s .*6e-06"):
        foamlog.solver_cpu(LOG, 1e-5)



def test_last_time_of_a_failed_run():
    """Where a solver got to: the last step it began, also when it failed inside it (no
    ExecutionTime after it); 0 without a step."""
    assert foamlog.last_time(LOG) == 6e-6
    failed = LOG.split("End")[0] + "Time = 8e-06\n\n[0] --> FOAM FATAL ERROR: \n[0] Negative initial temperature\n"
    assert foamlog.last_time(failed) == 8e-6 and foamlog.solver_cpu(failed) == 2.27
    assert foamlog.last_time("Starting time loop\n") == 0.0
