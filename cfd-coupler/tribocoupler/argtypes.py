"""Strict numbers on the command lines (argparse types): the one parser of numbers for the
project's commands (the coupler daemon, run-coupled.py and cfd-coupler/tools/, the HIT gas,
tribopost's command line, the scripts of inputs/ and bench/).  It lives in the coupler's
package, which imports nothing of the rest of the project, so everything else may import it
(tribopost appends cfd-coupler/ to its path for it) and the coupler never imports tribopost.

    ap.add_argument("--time", type=finite)                 # any finite float
    ap.add_argument("--n", type=integer)                   # any integer
    ap.add_argument("--dr", type=number(float, 0, True))  # a float > 0
    ap.add_argument("--n", type=number(int, 4))           # an integer >= 4

A value that is not a number (``1e``, ``2x``), not finite (``nan``, ``inf``) or out of range is
an argparse error: ``PROG: error: argument --time: not a finite number: 'nan'``, exit status 2.
"""
import argparse
import math


def number(kind=float, lo=None, strict=False):
    """An argparse type: `kind` (float or int) of the text, finite, >= lo (> lo if strict)."""
    def parse(text):
        try:
            v = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a{'n integer' if kind is int else ' number'}: {text!r}")
        if isinstance(v, float) and not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
        if lo is not None and (v <= lo if strict else v < lo):
            raise argparse.ArgumentTypeError(f"{text} must be {'>' if strict else '>='} {lo}")
        return v
    parse.__name__ = kind.__name__       # argparse names the type in its messages
    return parse


finite = number(float)
integer = number(int)
