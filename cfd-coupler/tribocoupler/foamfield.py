"""The project's one reader of ASCII OpenFOAM field files (volScalarField, volVectorField,
surfaceScalarField, ... as OpenFOAM v1912 writes them and as hand-written 0/ files have them).

    read(path)              the internalField: a Field (uniform: one row; nonuniform: one row a cell/face)
    values(path, n=None)    its rows as a list of tuples (with n: a uniform field n equal rows, a
                            nonuniform one must have n)
    array(path, ncomp, n)   its rows as an (N, ncomp) numpy array (ncomp checked if given; with n a
                            uniform field is n equal rows and a nonuniform one must have n)
    boundary(path)          {patch: Patch(type, value)} of the boundaryField (value a Field or None)
    max_diff(a, b)          max |a - b| over all components and max |a| of two files' internalFields

and of the ASCII polyMesh files (constant/polyMesh, as blockMesh and snappyHexMesh write them):

    points(path)            the points file as an (N, 3) numpy array
    faces(path)             the faces file (faceList `N ( 4(a b c d) ... )`) as a list of lists of labels
    labels(path)            a labelList file (owner, neighbour, cellLevel; also `N{l}`) as an int array
    patches(path)           the boundary file as {patch: {keyword: value}}, nFaces and startFace ints,
                            other values strings (a list such as `inGroups 1(wall)` as its text)

Field values are written `uniform V`, `nonuniform List<T> N (V V ...)`, the compact `nonuniform List<T> N{V}`
(N equal values), V a number or a parenthesised tuple of numbers.  Anything else (a binary file, a
macro `$x`, a malformed number, a count that does not match the list) is a FieldError that names the
file and the offending token; so is a polyMesh file in another form (binary, faceCompactList).
"""
import re
from pathlib import Path

_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?\Z")
_TOKEN = re.compile(r'"[^"]*"|[(){};]|[^\s(){};"]+')
_COMMENTS = re.compile(r"/\*.*?\*/|//[^\n]*", re.S)


class FieldError(ValueError):
    pass


class Field:
    """A field's values: `uniform` (one row) or not; `rows` a list of tuples of `ncomp` floats."""

    def __init__(self, uniform, rows):
        self.uniform = uniform
        self.rows = rows
        self.ncomp = len(rows[0]) if rows else 0

    def __repr__(self):
        return f"Field(uniform={self.uniform}, {len(self.rows)} rows x {self.ncomp})"


class Patch:
    def __init__(self, type_, value):
        self.type = type_
        self.value = value

    def __repr__(self):
        return f"Patch({self.type!r}, {self.value!r})"


class _Tokens:
    def __init__(self, path, text):
        self.path = path
        self.toks = _TOKEN.findall(_COMMENTS.sub(" ", text))
        self.i = 0

    def error(self, what):
        tok = self.toks[self.i] if self.i < len(self.toks) else "end of file"
        return FieldError(f"{self.path}: {what}, found '{tok}' (token {self.i})")

    def next(self):
        if self.i >= len(self.toks):
            raise self.error("unexpected end of file")
        self.i += 1
        return self.toks[self.i - 1]

    def peek(self):
        return self.toks[self.i] if self.i < len(self.toks) else None

    def expect(self, tok):
        if self.peek() != tok:
            raise self.error(f"expected '{tok}'")
        self.i += 1

    def number(self):
        t = self.peek()
        if t is None or not _NUMBER.match(t):
            raise self.error("expected a number")
        self.i += 1
        return float(t)

    def value(self):
        """A number or a parenthesised tuple of numbers, as a tuple."""
        if self.peek() != "(":
            return (self.number(),)
        self.i += 1
        out = []
        while self.peek() != ")":
            out.append(self.number())
        self.i += 1
        if not out:
            raise self.error("empty tuple")
        return tuple(out)

    def skip_block(self):
        """Past the balanced { } or ( ) block that starts here."""
        open_ = self.next()
        close = {"{": "}", "(": ")"}[open_]
        depth = 1
        while depth:
            t = self.next()
            if t == open_:
                depth += 1
            elif t == close:
                depth -= 1

    def field(self):
        """`uniform V` | `nonuniform List<T> N ( V ... )` | `nonuniform List<T> N{V}` and the ';'."""
        kind = self.next()
        if kind == "uniform":
            f = Field(True, [self.value()])
        elif kind == "nonuniform":
            lt = self.next()
            if not re.fullmatch(r"List<\w+>", lt):
                raise FieldError(f"{self.path}: expected List<type> after nonuniform, found '{lt}'")
            nt = self.next()
            if not nt.isdigit():
                self.i -= 1
                raise self.error("expected the list's size")
            n = int(nt)
            if self.peek() == "{":          # N{V}: N equal values
                self.i += 1
                v = self.value()
                self.expect("}")
                rows = [v] * n
            else:
                self.expect("(")
                rows = self._rows(n)
            if len({len(r) for r in rows}) > 1:
                raise FieldError(f"{self.path}: rows of different lengths in a List")
            f = Field(False, rows)
        else:
            self.i -= 1
            raise self.error("expected 'uniform' or 'nonuniform'")
        self.expect(";")
        return f

    def _rows(self, n):
        """The n values of a list and its ')': one slice of the tokens checked at once (a field of
        a million cells is read in seconds), else value by value for the error's token."""
        toks, i = self.toks, self.i
        w = 1
        if n and toks[i] == "(":
            try:
                w = toks.index(")", i) - i - 1
            except ValueError:
                raise self.error("unclosed tuple") from None
        step = w + 2 if n and toks[i] == "(" else 1
        block = toks[i:i + n * step]
        nums = block if step == 1 else [x for k in range(1, w + 1) for x in block[k::step]]
        if (w > 0 and len(block) == n * step and toks[i + n * step:i + n * step + 1] == [")"]
                and (step == 1 or (all(x == "(" for x in block[0::step])
                                   and all(x == ")" for x in block[step - 1::step])))
                and all(map(_NUMBER.match, nums))):
            if step == 1:
                rows = [(float(x),) for x in block]
            else:
                cols = [map(float, block[k::step]) for k in range(1, w + 1)]
                rows = list(zip(*cols))
            self.i = i + n * step + 1
            return rows
        rows = []
        while self.peek() != ")":
            rows.append(self.value())
            if len({len(rows[0]), len(rows[-1])}) > 1:
                raise FieldError(f"{self.path}: rows of different lengths in a List (row {len(rows) - 1})")
        self.i += 1
        if len(rows) != n:
            raise FieldError(f"{self.path}: List of size {n} has {len(rows)} values")
        return rows

    def find_top(self, key):
        """Move past the top-level keyword `key` (not inside a { } block); False if absent."""
        self.i = 0
        depth = 0
        while self.i < len(self.toks):
            t = self.toks[self.i]
            self.i += 1
            if t == "{":
                depth += 1
            elif t == "}":
                depth -= 1
            elif depth == 0 and t == key:
                return True
        return False


def _tokens(path):
    text = Path(path).read_text()
    if re.search(r"\bformat\s+binary\s*;", _COMMENTS.sub(" ", text)):
        raise FieldError(f"{path}: format binary: only ascii field files are read")
    return _Tokens(path, text)


def read(path):
    """The internalField of the field file `path`."""
    t = _tokens(path)
    if not t.find_top("internalField"):
        raise FieldError(f"{path}: no internalField")
    return t.field()


def values(path, n=None):
    """The internalField's rows (tuples); with `n` a uniform field is `n` equal rows and a
    nonuniform one must have `n` rows."""
    return _sized(read(path), path, n)


def _sized(f, path, n):
    if n is None:
        return f.rows
    if f.uniform:
        return f.rows * n
    if len(f.rows) != n:
        raise FieldError(f"{path}: internalField has {len(f.rows)} values, expected {n}")
    return f.rows


def array(path, ncomp=None, n=None):
    """The internalField as an (N, ncomp) float array: a uniform field one row, or `n` rows if `n` is
    given (then a nonuniform field must have `n` rows)."""
    import numpy as np
    f = read(path)
    if ncomp is not None and f.ncomp != ncomp:
        raise FieldError(f"{path}: internalField has {f.ncomp} components, expected {ncomp}")
    rows = _sized(f, path, n)
    return np.array(rows, dtype=float).reshape(len(rows), f.ncomp)


def boundary(path):
    """{patch name: Patch(type, value)} of the boundaryField; value is None for a patch without one."""
    t = _tokens(path)
    if not t.find_top("boundaryField"):
        raise FieldError(f"{path}: no boundaryField")
    t.expect("{")
    out = {}
    while t.peek() != "}":
        name = t.next()
        if name.startswith("#"):           # #includeEtc "caseDicts/setConstraintTypes"
            t.next()
            continue
        if name in ("{", "}", "(", ")", ";"):
            t.i -= 1
            raise t.error("expected a patch name")
        t.expect("{")
        type_, value = None, None
        while t.peek() != "}":
            key = t.next()
            if key == "type":
                type_ = t.next()
                t.expect(";")
            elif key == "value":
                value = t.field()
            elif t.peek() in ("{", "("):    # a sub-dictionary or list of another keyword
                t.skip_block()
                if t.peek() == ";":
                    t.i += 1
            else:                           # key v1 v2 ... ;
                while t.next() != ";":
                    pass
        t.i += 1
        out[name.strip('"')] = Patch(type_, value)
    return out


def max_diff(path_a, path_b):
    """max |a - b| over every component of the two internalFields (a uniform one broadcast to the
    other's size) and max |a|."""
    a, b = read(path_a).rows, read(path_b).rows
    if len(a) == 1 and len(b) > 1:
        a = a * len(b)
    if len(b) == 1 and len(a) > 1:
        b = b * len(a)
    if len(a) != len(b):
        raise FieldError(f"{path_a} and {path_b}: sizes {len(a)} and {len(b)} differ")
    dmax = max(abs(x - y) for va, vb in zip(a, b) for x, y in zip(va, vb))
    amax = max(abs(x) for va in a for x in va)
    return dmax, amax


# --- polyMesh files: a FoamFile header, then one top-level list `N ( ... )` ------------------------

def _top_list(path, also=None):
    """The tokens of the polyMesh file `path`, moved past its FoamFile header, its list size N and
    the list's '(' (or `also`, another opening the caller reads); and N."""
    t = _tokens(path)
    if t.peek() == "FoamFile":
        t.i += 1
        if t.peek() != "{":
            raise t.error("expected '{' after FoamFile")
        t.skip_block()
    nt = t.next()
    if not nt.isdigit():
        t.i -= 1
        raise t.error("expected the list's size")
    if also is None or t.peek() != also:
        t.expect("(")
    else:
        t.i += 1
    return t, int(nt)


def _end_list(t):
    if t.peek() is not None:
        raise t.error("expected the end of the file after the list")


def points(path):
    """The points of a polyMesh points file as an (N, 3) float array (m)."""
    import numpy as np
    t, n = _top_list(path)
    rows = t._rows(n)
    if n and len(rows[0]) != 3:
        raise FieldError(f"{path}: points have {len(rows[0])} components, expected 3")
    _end_list(t)
    return np.array(rows, dtype=float).reshape(n, 3)


def faces(path):
    """The faces of a polyMesh faces file (a faceList, each face `K(l1 ... lK)`) as lists of labels."""
    t, n = _top_list(path)
    if "faceCompactList" in t.toks[:t.i]:
        raise FieldError(f"{path}: a faceCompactList: only faceList files are read")
    out = []
    for _ in range(n):
        kt = t.next()
        if not kt.isdigit():
            t.i -= 1
            raise t.error(f"expected the size of face {len(out)}")
        t.expect("(")
        labels = t.toks[t.i:t.i + int(kt)]
        if not all(x.isdigit() for x in labels) or len(labels) != int(kt):
            t.i += next((k for k, x in enumerate(labels) if not x.isdigit()), len(labels))
            raise t.error(f"expected {kt} labels of face {len(out)}")
        t.i += int(kt)
        t.expect(")")
        out.append([int(x) for x in labels])
    t.expect(")")
    _end_list(t)
    return out


def patches(path):
    """{patch: {keyword: value}} of a polyMesh boundary file; nFaces and startFace are ints (and
    must be there), other values the text of their tokens."""
    t, n = _top_list(path)
    out = {}
    for _ in range(n):
        name = t.next()
        if name in ("{", "}", "(", ")", ";"):
            t.i -= 1
            raise t.error("expected a patch name")
        t.expect("{")
        entry = {}
        while t.peek() != "}":
            key = t.next()
            words = []
            depth = 0
            while depth or t.peek() != ";":
                w = t.next()
                depth += (w in ("(", "{")) - (w in (")", "}"))
                words.append(w)
            t.i += 1
            entry[key] = "".join(w if not k or w in "()" or words[k - 1] == "(" else " " + w
                                 for k, w in enumerate(words))
        t.i += 1
        for key in ("nFaces", "startFace"):
            if not entry.get(key, "").isdigit():
                raise FieldError(f"{path}: patch '{name}': {key} must be a label, found "
                                 f"'{entry.get(key, 'nothing')}'")
            entry[key] = int(entry[key])
        out[name.strip('"')] = entry
    t.expect(")")
    _end_list(t)
    return out


def labels(path):
    """A polyMesh labelList file (owner, neighbour, cellLevel, ...: `N ( l ... )` or the compact
    `N{l}` of N equal labels) as an int numpy array."""
    import numpy as np
    t, n = _top_list(path, "{")
    if t.toks[t.i - 1] == "{":
        v = t.next()
        if not v.isdigit():
            t.i -= 1
            raise t.error("expected a label")
        t.expect("}")
        _end_list(t)
        return np.full(n, int(v), dtype=int)
    block = t.toks[t.i:t.i + n]
    bad = next((k for k, x in enumerate(block) if not x.isdigit()), None)
    if bad is not None or len(block) != n:
        t.i += len(block) if bad is None else bad
        raise t.error(f"expected {n} labels")
    t.i += n
    t.expect(")")
    _end_list(t)
    return np.array(block, dtype=int)
