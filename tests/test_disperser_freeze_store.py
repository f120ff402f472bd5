"""inputs/disperser/freeze_store.py: a stored gas history held at one of its times links the
stored fields up to it and that time's fields under every later time, and replays (foamcase's
replay_check); a freeze time the store does not hold, or an existing destination, is refused."""
import sys

import pytest

from harness import ROOT

sys.path.insert(0, str(ROOT / "inputs" / "disperser"))


def hand_made_store(src):
    """A stored gas at src: constant, system, the times 0, 1, 2 ms with U, p, rho files naming
    their time's index."""
    for n in ("constant", "system"):
        (src / n).mkdir(parents=True)
    for k, name in enumerate(("0", "0.001", "0.002")):
        (src / name).mkdir()
        for f in ("U", "p", "rho"):
            (src / name / f).write_text(f"{f} {k}\n")


def test_freeze_store_holds_the_field(tmp_path):
    import freeze_store as F
    src = tmp_path / "src"
    hand_made_store(src)
    held = F.freeze(src, tmp_path / "dst", 2e-3, 5e-3)
    assert held == "0.002"
    dst = tmp_path / "dst"
    assert (dst / "0.001" / "U").read_text() == "U 1\n"
    assert [(dst / n / "p").read_text() for n in ("0.003", "0.004", "0.005")] == ["p 2\n"] * 3
    with pytest.raises(ValueError, match="T_FREEZE"):
        F.freeze(src, tmp_path / "dst2", 3e-3, 5e-3)
    with pytest.raises(ValueError, match="exists"):
        F.freeze(src, dst, 2e-3, 5e-3)
    # a freeze time between two stored times is refused, not rounded to the nearest (it was: 5e-4 s on
    # a store every 4e-5 s held 4.8e-4 s)
    with pytest.raises(ValueError, match="T_FREEZE = 0.0015 s is not one of the stored times"):
        F.freeze(src, tmp_path / "dst4", 1.5e-3, 5e-3)
    # an end between two of the store's times is rounded up: the held case covers it
    F.freeze(src, tmp_path / "dst3", 2e-3, 4.5e-3)
    assert sorted(d.name for d in (tmp_path / "dst3").iterdir() if d.name[0].isdigit())[-1] == "0.005"
    assert (tmp_path / "dst3" / "0.005" / "U").read_text() == "U 2\n"


def test_the_pages_examples_run(tmp_path):
    """The Examples of docs/disperser-freeze-store.md on hand_made_store() in the folder `src`:
    the held case has the 2 ms fields under 3, 4 and 5 ms."""
    from harness import run_page_examples
    hand_made_store(tmp_path / "src")
    (r,) = run_page_examples("disperser-freeze-store.md", "inputs/disperser/freeze_store.py src ", tmp_path)
    assert "held to 0.005 s" in r.stdout, r.stdout
    held = tmp_path / "held"
    assert [(held / n / "U").read_text() for n in ("0.001", "0.003", "0.005")] == ["U 1\n", "U 2\n", "U 2\n"]
