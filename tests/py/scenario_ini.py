"""The shipped scenario files as the python tests read them (configparser, keys case-kept), and a
scenario number in the readers' grammar (docs/scenario-format.md "Numbers"): the tests check the
files' numbers against their own copies of the manual's."""
import configparser
import math
import os

from conftest import TOP

SCEN = os.path.join(TOP, "scenarios")


def value(text):
    """A scenario number: a float, pi, A*pi, pi/B or A*pi/B (docs/scenario-format.md)."""
    t = text.split(";")[0].strip()
    if "pi" not in t:
        return float(t)
    a, _, b = t.partition("pi")
    a = a.rstrip("*") or "1"
    a = -1.0 if a == "-" else float(a)
    return a * math.pi / (float(b.lstrip("/")) if b else 1.0)


def load(name):
    """scenarios/NAME.ini, parsed."""
    c = configparser.ConfigParser(inline_comment_prefixes=(";",), strict=False)
    c.optionxform = str
    c.read(os.path.join(SCEN, name + ".ini"))
    return c
