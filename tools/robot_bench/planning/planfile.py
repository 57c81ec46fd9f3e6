"""The plan file (docs/planning.md): what a planner found, as a scenario-style INI whose every number
is in the scenario readers' grammar (written as %.17g: a C float), so the controller's reader can
take it as it takes a scenario.

  [plan]             planner, kind (waypoints | primitives), count, coords (waypoints: the keys of
                     each waypoint, in order), length and its unit, the start and goal
  [plan.stats]       how it was found: seed, resolution, tree or roadmap size, time
  [waypoint.I]       I = 0 .. count-1: t_s and one key per coordinate
  [primitive.I]      I = 0 .. count-1: v_m_s, w_rad_s, duration_s

At most MAX_WAYPOINTS waypoints and MAX_PRIMITIVES primitives (the controller holds the plan in
static memory; docs/planning.md says why these sizes): a longer plan is refused with one line
and no file.
"""
import configparser
import math
import os

from robot_bench.errors import ToolError

MAX_WAYPOINTS = 64
MAX_PRIMITIVES = 128
MAX_COORDS = 8
PRIMITIVE_KEYS = ("v_m_s", "w_rad_s", "duration_s")


def fmt(v):
    """A number as the plan file writes it: %.17g (reads back to the same double), or a word."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ToolError(f"internal: a plan number is not finite ({v})", 1)
        return f"{v:.17g}"
    return str(v)


def check_count(kind, n):
    """Refuses (ToolError) a plan of N waypoints or primitives beyond the format's maximum."""
    limit = MAX_WAYPOINTS if kind == "waypoints" else MAX_PRIMITIVES
    if n < 1:
        raise ToolError(f"the plan has no {kind}")
    if n > limit:
        raise ToolError(f"the plan has {n} {kind}, more than the plan file's maximum of {limit} "
                        f"(docs/planning.md): refused, no plan written")


def write(path, header, stats, items, comments=()):
    """Writes the plan: HEADER ({key: value} of [plan], with kind and, for waypoints, coords),
    STATS ([plan.stats]), ITEMS (waypoints: dicts with t_s and the coords; primitives: dicts
    with PRIMITIVE_KEYS). COMMENTS: lines put at the top after '; '. The file appears whole or
    not at all (written aside, then renamed)."""
    kind = header["kind"]
    check_count(kind, len(items))
    keys = ["t_s"] + header["coords"].split() if kind == "waypoints" else list(PRIMITIVE_KEYS)
    if kind == "waypoints" and len(keys) - 1 > MAX_COORDS:
        raise ToolError(f"the plan has {len(keys) - 1} coordinates, more than {MAX_COORDS}")
    lines = [f"; {c}" for c in comments] + ["[plan]"]
    lines += [f"{k} = {fmt(v)}" for k, v in dict(header, count=len(items)).items()]
    lines += ["", "[plan.stats]"] + [f"{k} = {fmt(v)}" for k, v in stats.items()]
    section = "waypoint" if kind == "waypoints" else "primitive"
    for i, item in enumerate(items):
        lines += ["", f"[{section}.{i}]"] + [f"{k} = {fmt(float(item[k]))}" for k in keys]
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w", encoding="ascii") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(tmp, path)


def read(path):
    """The plan at PATH: ({[plan] words}, {[plan.stats] words}, [items as {key: float}])."""
    cp = configparser.ConfigParser(inline_comment_prefixes=(";",), interpolation=None)
    cp.optionxform = str
    cp.read(path, encoding="ascii")
    head = dict(cp["plan"])
    section = "waypoint" if head["kind"] == "waypoints" else "primitive"
    items = [{k: float(v) for k, v in cp[f"{section}.{i}"].items()}
             for i in range(int(head["count"]))]
    return head, dict(cp["plan.stats"]), items
