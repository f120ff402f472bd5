"""SI units of LIGGGHTS dump columns and of the event-log fields.

LIGGGHTS is assumed to run with ``units si``; every value in a dump is then in
SI units and the map below is exact.  Columns that are not in the map get
``"unknown"``, except the two per-particle impact counters of a charging fix
(``f_<fixid>[1]``: particle-wall impacts, ``f_<fixid>[2]``: particle-particle
impacts), which are counts (unit ``"1"``).
"""
import re

UNKNOWN = "unknown"

_COLUMN_UNITS = {}
for _names, _unit in [
    (("id", "type", "mol", "proc", "procp1", "ix", "iy", "iz", "xs", "ys", "zs",
      "xsu", "ysu", "zsu", "element", "count"), "1"),
    (("x", "y", "z", "xu", "yu", "zu", "radius", "diameter"), "m"),
    (("vx", "vy", "vz"), "m/s"),
    (("fx", "fy", "fz"), "N"),
    (("omegax", "omegay", "omegaz", "wx", "wy", "wz"), "rad/s"),
    (("angmomx", "angmomy", "angmomz"), "kg m^2/s"),
    (("tqx", "tqy", "tqz"), "N m"),
    (("mass",), "kg"),
    (("density",), "kg/m^3"),
    (("q",), "C"),
    (("step",), "1"),
    (("time",), "s"),
]:
    for _n in _names:
        _COLUMN_UNITS[_n] = _unit

_FIX_COLUMN = re.compile(r"^f_(?P<fix>[A-Za-z0-9_\-]+)\[(?P<col>\d+)\]$")


def impact_fixes(columns):
    """IDs of fixes whose per-atom columns 1 and 2 (the impact counters) are both in `columns`."""
    found = {}
    for c in columns:
        m = _FIX_COLUMN.match(c)
        if m:
            found.setdefault(m.group("fix"), set()).add(int(m.group("col")))
    return sorted(f for f, cols in found.items() if {1, 2} <= cols)


def impact_columns(columns, fix=None):
    """(wall_column, pair_column) of the charging fix's impact counters.

    With `fix` None the fix is found from the column names: exactly one fix
    must have both ``f_<id>[1]`` and ``f_<id>[2]`` in the dump.
    """
    columns = list(columns)
    if fix is None:
        fixes = impact_fixes(columns)
        if not fixes:
            raise ValueError("no impact counters in the dump: expected columns f_<fixid>[1] "
                             "(particle-wall impacts) and f_<fixid>[2] (particle-particle impacts); "
                             f"columns are {' '.join(columns)}")
        if len(fixes) > 1:
            raise ValueError(f"several fixes have columns [1] and [2] ({', '.join(fixes)}): "
                             "name the charging fix with --fix ID")
        fix = fixes[0]
    pw, pp = f"f_{fix}[1]", f"f_{fix}[2]"
    for c in (pw, pp):
        if c not in columns:
            raise ValueError(f"column {c} (fix '{fix}') is not in the dump; columns are {' '.join(columns)}")
    return pw, pp


def column_unit(name, impact_fix=None, columns=None):
    """SI unit string of dump column `name` (``"unknown"`` when not known).

    `impact_fix`: ID of the charging fix whose columns [1], [2] are impact
    counts; if None it is detected from `columns` (when given).
    """
    if name in _COLUMN_UNITS:
        return _COLUMN_UNITS[name]
    m = _FIX_COLUMN.match(name)
    if m and m.group("col") in ("1", "2"):
        fixes = [impact_fix] if impact_fix is not None else (
            impact_fixes(columns) if columns is not None else [])
        if len(fixes) == 1 and m.group("fix") == fixes[0]:
            return "1"
    return UNKNOWN


def column_units(columns, impact_fix=None):
    """Dict column -> unit for a whole ATOMS header."""
    columns = list(columns)
    return {c: column_unit(c, impact_fix, columns) for c in columns}


INTEGER_COLUMNS = {"id", "type", "mol", "proc", "procp1", "ix", "iy", "iz", "element"}
