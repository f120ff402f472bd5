"""One constructor keyword loop for all styles: tribo::StyleArgs (liggghts-plugin/src/style_args.h).

Two checks:
- structural: no fix_*.cpp has a keyword loop of its own (keyword dispatch by strcmp on arg[...]
  or on a `kw` token, an `iarg < narg` loop, the old tribo::need_args / unknown_keyword /
  parse_double / parse_long / parse_yesno called directly, or positional arg[3..] reads).
  A behavioural test cannot see this: a hand-written loop can give the same messages today and
  drift tomorrow (a looser number parse, a different layout), which is what the one helper is
  there to prevent.  An exemption (EXEMPT) fails as soon as it is no longer needed.
- behavioural: every fix style the driver lists (--list-styles) refuses an unknown keyword and
  a non-number value with the one message layout, naming command, keyword and value, and
  exits non-zero (1 rank)."""
import re
import subprocess

import pytest

from harness import DRIVER, ROOT, materials, run

SRC = ROOT / "liggghts-plugin" / "src"

# files with a keyword loop of their own, and why (remove an entry once the file uses StyleArgs)
EXEMPT = {}

# a keyword loop of one's own, in code with comments and string literals blanked out
OWN_LOOP = [
    (re.compile(r"\bstrn?cmp\s*\(\s*(arg\s*\[|kw\b)"), "keyword dispatch by strcmp on arg[...] or kw"),
    (re.compile(r"\biarg\s*<\s*narg\b"), "a loop over arg[iarg]"),
    (re.compile(r"\b(need_args|unknown_keyword|parse_double|parse_long|parse_yesno)\s*\(\s*error\b"),
     "the old tribo_util keyword helpers called directly"),
    (re.compile(r"\barg\s*\[\s*([3-9]|\d\d+|iarg)"), "a value read from arg[3..] directly"),
]


def code_only(text):
    """The C++ text with comments and string/char literals replaced by spaces (lines kept)."""
    pat = re.compile(r'//[^\n]*|/\*.*?\*/|"(?:\\.|[^"\\\n])*"|\'(?:\\.|[^\'\\\n])*\'', re.S)
    return pat.sub(lambda m: re.sub(r"[^\n]", " ", m.group(0)), text)


def own_loop(path):
    """(line number, what, line) for every sign of a keyword loop outside StyleArgs."""
    text = path.read_text()
    code = code_only(text).splitlines()
    lines = text.splitlines()
    return [(n + 1, what, lines[n].strip()) for n, c in enumerate(code)
            for pat, what in OWN_LOOP if pat.search(c)]


def style_files():
    return sorted(p for p in SRC.glob("fix_*.cpp"))


def test_no_style_has_a_keyword_loop_of_its_own():
    files = style_files()
    assert len(files) >= 10
    bad = {p.name: own_loop(p) for p in files if p.name not in EXEMPT}
    bad = {k: v for k, v in bad.items() if v}
    assert not bad, "keyword loops outside tribo::StyleArgs (use style_args.h):\n" + "\n".join(
        f"  {f}:{n}: {what}: {line}" for f, hits in bad.items() for n, what, line in hits)


@pytest.mark.parametrize("name", sorted(EXEMPT))
def test_exemptions_are_still_needed(name):
    """An exempt file still has its own loop (this also shows the check finds one); once it uses
    StyleArgs, drop it from EXEMPT so the check covers it."""
    assert own_loop(SRC / name), f"{name} has no keyword loop of its own any more: remove it from EXEMPT"


def test_the_check_sees_the_old_forms():
    old = '''
  int iarg = 3;
  while (iarg < narg) {
    if (!strcmp(arg[iarg], "cutoff")) {   // "strcmp(kw" in a comment does not count
      tribo::need_args(error, cmd_, "cutoff", iarg, 1, narg);
      rc_ = tribo::parse_double(error, cmd_, "cutoff", arg[iarg + 1]);
'''
    whats = {w for pat, w in OWN_LOOP for line in code_only(old).splitlines() if pat.search(line)}
    assert whats == {w for _, w in OWN_LOOP}
    new = '''
  tribo::StyleArgs a(error, cmd_, narg, arg, 3);
  while (a.more()) {
    if (a.key("cutoff")) rc_ = a.positive("a positive distance in m");  // strcmp(arg[iarg]
    else if (!strcmp(a.peek(), "radii")) a.word();
    else a.unknown();
'''
    assert not [1 for pat, _ in OWN_LOOP for line in code_only(new).splitlines() if pat.search(line)]


# ---- behaviour: the one message layout, for every listed fix style ------------------------------

# values before the keywords (positional arguments), if a style has any
POSITIONAL = {"species/impulse": "1 2"}
# a keyword of each style that takes a number: the number parse of StyleArgs names it
NUMERIC = {"tribo/condenser": "vref", "tribo/area": "vref", "electro/coulomb": "every",
           "electro/ewald": "every", "electro/plates": "every", "cfd/coupling": "timeout",
           "duct/inlet": "diameter", "species/impulse": None, "drag/bvk": "viscosity",
           "lubrication": "hmax", "drag/disperser": "viscosity"}

SCENE = """atom_style hybrid granular charge
atom_modify map array
boundary p p p
newton off
communicate single vel yes
units si
hard_particles yes
region reg block -1e-3 1e-3 -1e-3 1e-3 -1e-3 1e-3 units box
create_box 2 reg
neighbor 1e-5 bin
""" + materials([7e10, 7e10], [0.3, 0.3]) + """
pair_style gran model hertz tangential history
pair_coeff * *
timestep 1e-9
fix x all {style} {args}
run 0
"""


def fix_styles():
    out = subprocess.run([str(DRIVER), "--list-styles"], stdout=subprocess.PIPE, text=True, timeout=30)
    return [l.split()[1] for l in out.stdout.splitlines() if l.startswith("fix ")]


def refused(tmp_path, style, args, msg):
    out = run(SCENE.format(style=style, args=args), tmp_path, timeout=60)
    assert out.returncode != 0
    head = f"fix x {style}: "
    assert any(head in line and re.search(msg, line[line.index(head):]) for line in out.stdout.splitlines()), \
        out.stdout[-2000:]


def test_every_listed_style_is_in_the_tables():
    styles = fix_styles()
    assert len(styles) >= 10
    assert set(styles) == set(NUMERIC), "a new fix style: add a numeric keyword of it to NUMERIC"


@pytest.mark.parametrize("style", sorted(NUMERIC))
def test_unknown_keyword_one_layout(tmp_path, style):
    refused(tmp_path, style, f"{POSITIONAL.get(style, '')} zzz_bogus 1.5",
            re.escape("unknown keyword 'zzz_bogus' (followed by '1.5')"))


@pytest.mark.parametrize("style", sorted(NUMERIC))
def test_non_number_one_layout(tmp_path, style):
    kw = NUMERIC[style]
    if kw is None:  # species/impulse: no keywords; its second positional value
        refused(tmp_path, style, "1 1.5x", re.escape("keyword 'TYPE_B' expects an integer, got '1.5x'"))
    else:
        refused(tmp_path, style, f"{POSITIONAL.get(style, '')} {kw} 1.5x",
                re.escape(f"keyword '{kw}' expects ") + "(a finite number|an integer)" + re.escape(", got '1.5x'"))
