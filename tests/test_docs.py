"""Every runnable example of the docs (```liggghts blocks) runs with the real
driver, and every style page has the fixed sections."""
import re
from pathlib import Path

import pytest

from harness import ROOT, run

DOCS = sorted((ROOT / "docs").glob("*.md"))
SECTIONS = ["Syntax", "Examples", "Description", "Output", "Restart", "Restrictions", "Related"]
# every page documents a style, tool, scene or format and has the fixed sections, but for these
# notes of measurements and design (no syntax of their own)
NOTES = ("electro-accuracy.md", "electro-plate-kernels.md", "disperser-studies.md")
STYLE_PAGES = [p for p in DOCS if p.name not in NOTES]


def blocks():
    for page in DOCS:
        for n, b in enumerate(re.findall(r"```liggghts\n(.*?)```", page.read_text(), re.S)):
            yield pytest.param(b, id=f"{page.stem}-{n}")


@pytest.mark.parametrize("script", list(blocks()))
def test_doc_example_runs(tmp_path, script):
    out = run(script, tmp_path, timeout=120)
    assert out.returncode == 0, out.stdout[-3000:]
    assert "ERROR" not in out.stdout


@pytest.mark.parametrize("page", STYLE_PAGES, ids=[p.stem for p in STYLE_PAGES])
def test_style_page_sections(page):
    heads = re.findall(r"^## (\w+)", page.read_text(), re.M)
    assert heads == SECTIONS, heads


def test_the_notes_are_pages():
    assert all((ROOT / "docs" / n).exists() for n in NOTES)
