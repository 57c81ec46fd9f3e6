"""A planner's workspace file: INI in the scenario files' style (docs/planning.md), read against a
schema. The line syntax and every number go through `host_sim values` (the one grammar of the
scenario readers, msgs/host/scenario_file.h: a C float, pi, A*pi, pi/B, A*pi/B), the words and
integers through configparser. A section or key the schema does not know, a missing key, a value
of the wrong kind or out of range: ToolError with one line, `FILE:LINE: [section] key: expected
..., got '...'`, as the scenario readers word it."""
import configparser
import os
import re

import numpy as np

from robot_bench.errors import ToolError
from robot_bench.planning import geometry
from robot_bench.scenario import scenario_numbers

NUMBER, INT, WORD = "number", "integer", "word"
REQUIRED = object()


def _line_index(path):
    """{(section, key): line} and {section: line} of the file, 1-based (the first occurrence),
    and {section: line} of the sections given a second time."""
    keys, secs, sec, again = {}, {}, None, {}
    with open(path, encoding="utf-8", errors="replace") as f:
        for n, line in enumerate(f, 1):
            s = line.strip()
            m = re.match(r"\[([^\]]*)\]", s)
            if m:
                sec = m.group(1).strip()
                if sec in secs:
                    again.setdefault(sec, n)
                secs.setdefault(sec, n)
            elif s and s[0] not in ";#" and sec is not None and not line[0].isspace():
                k = re.split(r"[=:]", s, maxsplit=1)[0].strip()
                keys.setdefault((sec, k), n)
    return keys, secs, again


def _numbers(sim_bin, path, keys):
    """scenario_numbers, its error line without the words of a run's scenario."""
    try:
        return scenario_numbers(sim_bin, path, keys)
    except ToolError as e:
        raise ToolError(re.sub(r"^bad scenario: (host_sim values: )?", "", e.msg)) from None


class Workspace:
    """The file at PATH read against SCHEMA, {section: {key: NUMBER | INT | WORD}}; a section
    name ending in ".*" stands for every section with that prefix (obstacle.*: obstacle.wall,
    ...). SIM_BIN is build/bin/host_sim."""

    def __init__(self, path, sim_bin, schema):
        if not os.path.isfile(path):
            raise ToolError(f"{path}: no such workspace file")
        if not os.access(sim_bin, os.X_OK):
            raise ToolError(f"{sim_bin}: not built (make {sim_bin}: it reads the file's numbers)")
        self.path, self.schema = path, schema
        self.lines, self.sec_lines, again = _line_index(path)
        self.cp = configparser.ConfigParser(inline_comment_prefixes=(";",), strict=False,
                                            interpolation=None, default_section="\x00")
        self.cp.optionxform = str
        try:
            self.cp.read(path, encoding="utf-8")
        except configparser.Error as e:
            _numbers(sim_bin, path, ["x.y"])  # the C reader's line if it also refuses
            raise ToolError(f"{path}: {str(e).splitlines()[0]}") from None
        numeric = []
        for sec in self.cp.sections():
            kinds = self._section_schema(sec)
            if sec in again and "." in sec and sec.split(".")[0] + ".*" in schema:
                raise ToolError(f"{path}:{again[sec]}: [{sec}]: expected a name not used "
                                f"before (one section per {sec.split('.')[0]}), got it again")
            for key in self.cp[sec]:
                if key not in kinds:
                    self.fail(sec, key, f"a key of [{sec}] ({', '.join(kinds)})", "unknown key")
                if kinds[key] == NUMBER:
                    numeric.append(f"{sec}.{key}")
        got = _numbers(sim_bin, path, numeric) if numeric else []
        self.numbers = dict(zip(numeric, got))

    def _section_schema(self, sec):
        if sec in self.schema:
            return self.schema[sec]
        for name, kinds in self.schema.items():
            if name.endswith(".*") and sec.startswith(name[:-1]) and len(sec) > len(name) - 1:
                return kinds
        known = ", ".join(f"[{s}]" for s in self.schema)
        raise ToolError(f"{self.path}:{self.sec_lines.get(sec, 0)}: [{sec}]: expected one of "
                        f"the sections {known}, got '[{sec}]'")

    def fail(self, sec, key, expected, got=None):
        """Raises the one-line error of key SEC.KEY: expected EXPECTED, got its text (or GOT)."""
        line = self.lines.get((sec, key), self.sec_lines.get(sec, 0))
        text = got if got is not None else self.cp.get(sec, key, fallback="")
        raise ToolError(f"{self.path}:{line}: [{sec}] {key}: expected {expected}, got '{text}'")

    def sections(self, prefix):
        """The names of the sections PREFIX.NAME, in file order."""
        return [s for s in self.cp.sections() if s.startswith(prefix + ".")]

    def has(self, sec, key):
        return self.cp.has_option(sec, key)

    def _missing(self, sec, key, default, what):
        if default is REQUIRED:
            line = self.sec_lines.get(sec, 0)
            raise ToolError(f"{self.path}:{line}: [{sec}] {key}: expected {what}, got nothing "
                            f"(the key is required)")
        return default

    def number(self, sec, key, default=REQUIRED, lo=None, hi=None, lo_open=False):
        """The number SEC.KEY, within [lo, hi] ((lo, hi] with lo_open)."""
        if not self.has(sec, key):
            return self._missing(sec, key, default, "a number")
        v = self.numbers[f"{sec}.{key}"]
        low_bad = lo is not None and (v <= lo if lo_open else v < lo)
        if low_bad or (hi is not None and v > hi):
            rng = f"{'(' if lo_open else '['}{lo if lo is not None else '-inf'}, " \
                  f"{hi if hi is not None else 'inf'}]"
            self.fail(sec, key, f"a number in {rng}")
        return v

    def integer(self, sec, key, default=REQUIRED, lo=None, hi=None):
        """The decimal integer SEC.KEY, within [lo, hi]."""
        if not self.has(sec, key):
            return self._missing(sec, key, default, "an integer")
        text = self.cp.get(sec, key).strip()
        rng = f" in [{lo}, {hi if hi is not None else 'inf'}]" if lo is not None else ""
        if not re.fullmatch(r"[+-]?\d{1,18}", text):
            self.fail(sec, key, f"a decimal integer{rng}")
        v = int(text)
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            self.fail(sec, key, f"an integer{rng}")
        return v

    def word(self, sec, key, default=REQUIRED, choices=None):
        """The word SEC.KEY, one of CHOICES when given."""
        if not self.has(sec, key):
            return self._missing(sec, key, default, "a word" if not choices else
                                 " or ".join(choices))
        v = self.cp.get(sec, key).strip()
        if choices is not None and v not in choices:
            self.fail(sec, key, " or ".join(choices))
        return v


MAX_POLYGON_VERTICES = 16
OBSTACLE_KEYS = dict({"kind": WORD, "x_m": NUMBER, "y_m": NUMBER, "r_m": NUMBER},
                     **{f"{c}{i}_m": NUMBER for i in range(1, MAX_POLYGON_VERTICES + 1)
                        for c in "xy"})
BOUNDS_KEYS = {k: NUMBER for k in ("x_min_m", "x_max_m", "y_min_m", "y_max_m")}


def _obstacle(ws, sec):
    """(name, kind, data) of section [obstacle.NAME]."""
    kind = ws.word(sec, "kind", choices=("circle", "segment", "polygon"))
    want = {"circle": ("x_m", "y_m", "r_m"), "segment": ("x1_m", "y1_m", "x2_m", "y2_m")}
    if kind == "polygon":
        k = 0
        while ws.has(sec, f"x{k + 1}_m") or ws.has(sec, f"y{k + 1}_m"):
            k += 1
        want["polygon"] = tuple(f"{c}{i}_m" for i in range(1, k + 1) for c in "xy")
    for key in ws.cp[sec]:
        if key != "kind" and key not in want[kind]:
            ws.fail(sec, key, f"a key of a {kind} ({', '.join(want[kind])})", "a key it does not take")
    vals = [ws.number(sec, key, lo=0.0, lo_open=True) if key == "r_m" else ws.number(sec, key)
            for key in want[kind]]
    if kind == "circle":
        return sec[len("obstacle."):], kind, vals
    if kind == "segment":
        if vals[:2] == vals[2:]:
            ws.fail(sec, "x2_m", "a segment of nonzero length", f"{vals[2]:g}")
        return sec[len("obstacle."):], kind, vals
    poly = np.array(vals, float).reshape(-1, 2)
    why = geometry.polygon_problem(poly)
    if why:
        line = ws.sec_lines.get(sec, 0)
        raise ToolError(f"{ws.path}:{line}: [{sec}]: {why}")
    return sec[len("obstacle."):], kind, poly


def obstacles(ws):
    """The file's [obstacle.NAME] sections as geometry.Obstacles."""
    return geometry.Obstacles([_obstacle(ws, s) for s in ws.sections("obstacle")])


def bounds(ws, sec="workspace"):
    """[x_min, x_max, y_min, y_max] of [workspace], each min below its max."""
    b = [ws.number(sec, k) for k in BOUNDS_KEYS]
    for lo, hi in ((0, 1), (2, 3)):
        if b[lo] >= b[hi]:
            ws.fail(sec, list(BOUNDS_KEYS)[hi], f"a number > {b[lo]:g}")
    return b
