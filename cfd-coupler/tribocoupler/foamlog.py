"""The CPU time an OpenFOAM solver reports in its log: the `ExecutionTime = X s` line it writes after
each time step (`Time = T`), read by the benches and the scene tools that weigh a gas's cost; and the
last step a (failed) solver began."""
import re

_LINE = re.compile(r"^Time = ([0-9.eE+-]+)\s*$|^ExecutionTime = ([0-9.eE+-]+) s", re.M)


def execution_times(text):
    """[(time of the step or None, the solver's CPU s after it)] of a solver log's text, in order."""
    out, t = [], None
    for m in _LINE.finditer(text):
        if m.group(1) is not None:
            t = float(m.group(1))
        else:
            out.append((t, float(m.group(2))))
    return out


def solver_cpu(text, t=None):
    """The solver's CPU (s) after the first step that reaches time t (s), or after its last step (t
    None; None if the log has no step).  ValueError if the log does not reach t."""
    steps = execution_times(text)
    if t is None:
        return steps[-1][1] if steps else None
    for time, cpu in steps:
        if time is not None and time >= t * (1 - 1e-9):
            return cpu
    raise ValueError(f"the solver log does not reach {t:g} s (its last step: "
                     f"{steps[-1][0] if steps else 'none'})")


def last_time(text):
    """The time (s) of the last `Time = T` step a solver log began (0.0 without one): where a solver
    that failed got to."""
    times = [float(m.group(1)) for m in _LINE.finditer(text) if m.group(1) is not None]
    return times[-1] if times else 0.0
