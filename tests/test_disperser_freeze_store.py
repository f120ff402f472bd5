"""inputs/disperser/freeze_store.py: a stored gas history held at one of its times links the
stored fields up to it and that time's fields under every later time, and replays (foamcase's
replay_check); a freeze time the store does not hold, or an existing destination, is refused."""
import sys

import pytest

from harness import ROOT

sys.path.insert(0, str(ROOT / "inputs" / "disperser"))
def test_freeze_store_holds_the_field(tmp_path):
    import freeze_store as F
    src = tmp_path / "src"
    for n in ("constant", "system"):
        (src / n).mkdir(parents=True)
    for k, name in enumerate(("0", "0.001", "0.002")):
        (src / name).mkdir()
        for f in ("U", "p", "rho"):
            (src / name / f).write_text(f"{f} {k}\n")
    held = F.freeze(src, tmp_path / "dst", 2e-3, 5e-3)
    assert held == "0.002"
    dst = tmp_path / "dst"
    assert (dst / "0.001" / "U").read_text() == "U 1\n"
    assert [(dst / n / "p").read_text() for n in ("0.003", "0.004", "0.005")] == ["p 2\n"] * 3
    with pytest.raises(ValueError, match="T_FREEZE"):
        F.freeze(src, tmp_path / "dst2", 3e-3, 5e-3)
    with pytest.raises(ValueError, match="exists"):
        F.freeze(src, dst, 2e-3, 5e-3)
