"""Every style of the plugin is found from its name: `fix a/b` has its code in
liggghts-plugin/src/fix_a_b.cpp, its test in tests/test_fix_a_b.py and its page in
docs/fix_a_b.md; `pair_style gran model m` has tests/test_pair_gran_m.py and docs/pair_gran_m.md."""
import subprocess

from harness import DRIVER, ROOT


def styles():
    out = subprocess.run([DRIVER, "--list-styles"], capture_output=True, text=True, timeout=60, check=True).stdout
    names = []
    for line in out.splitlines():
        tok = line.split()
        if tok[:1] == ["fix"]:
            names.append(("fix_" + tok[1].replace("/", "_"), True))
        elif tok[:3] == ["pair_style", "gran", "model"]:
            names.append(("pair_gran_" + tok[3], False))
    return names


def test_every_style_has_its_code_test_and_page():
    found = styles()
    assert len(found) >= 10, found
    missing = []
    for stem, is_fix in found:
        paths = [ROOT / "tests" / f"test_{stem}.py", ROOT / "docs" / f"{stem}.md"]
        if is_fix:
            paths.append(ROOT / "liggghts-plugin" / "src" / f"{stem}.cpp")
        missing += [str(p.relative_to(ROOT)) for p in paths if not p.exists()]
    assert not missing, missing


def test_every_style_page_and_test_names_a_style():
    """The other way: docs/fix_*.md, docs/pair_gran_*.md, tests/test_fix_*.py and tests/test_pair_gran_*.py
    each belong to a style of the driver (no page or test under a stale or misspelt name)."""
    stems = {stem for stem, _ in styles()}
    pages = [p for pat in ("fix_*.md", "pair_*.md") for p in (ROOT / "docs").glob(pat)]
    tests = [p for pat in ("test_fix_*.py", "test_pair_*.py") for p in (ROOT / "tests").glob(pat)]
    stray = [str(p.relative_to(ROOT)) for p in pages if p.stem not in stems]
    stray += [str(p.relative_to(ROOT)) for p in tests if p.stem[len("test_"):] not in stems]
    assert len(pages) == len(stems) and not stray, stray
