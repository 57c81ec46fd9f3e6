"""The committed plans the bench plays (scenarios/plans/*.plan, named by scenarios/*_play.ini's
[plan] file; docs/planning.md "Playing a plan").

Bounds and why:
  - each committed plan is what its planner writes today for the workspace and seed its header
    names (the workspace's own [planner] seed), byte for byte but for the `time_s` line (wall
    time): the plans are committed so that a fresh clone runs the scenarios without Python, and
    this test is what keeps them from going stale after a planner or workspace change
    (regenerate: the command in the failure message);
  - every *_play.ini names an existing plan, and the plans it names are exactly the committed
    ones (no orphan plan file).
"""
import configparser
import os
import re

import pytest

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
PLANS = {  # plan file -> (subcommand, workspace)
    "p12_7.plan": ("plan-prm", "scenarios/planning/p12_7.ini"),
    "p12_8.plan": ("plan-rrt", "scenarios/planning/p12_8.ini"),
    "p11_13.plan": ("plan-parking", "scenarios/planning/p11_13.ini"),
}


def strip(text):
    return re.sub(r"(?m)^time_s = .*$", "", text)


@pytest.mark.parametrize("name", sorted(PLANS))
def test_committed_plan_is_the_planners(plan_cli, tmp_path, name):
    sub, ws = PLANS[name]
    out = tmp_path / name
    r = plan_cli(sub, ws, "--out", out, "--no-plot", "--quiet")
    assert r.returncode == 0, r.stderr
    committed = os.path.join(TOP, "scenarios", "plans", name)
    with open(committed) as f:
        want = f.read()
    assert strip(out.read_text()) == strip(want), (
        f"{committed} is stale: regenerate with `robot-bench {sub} {ws} --out {committed} "
        f"--no-plot`")


def test_play_scenarios_name_the_committed_plans():
    named = set()
    for f in sorted(os.listdir(os.path.join(TOP, "scenarios"))):
        if not f.endswith(".ini"):
            continue
        c = configparser.ConfigParser(inline_comment_prefixes=(";", "#"), strict=False)
        c.read(os.path.join(TOP, "scenarios", f))
        if c.has_option("plan", "file"):
            path = os.path.normpath(os.path.join(TOP, "scenarios", c.get("plan", "file")))
            assert os.path.isfile(path), f"{f}: [plan] file {path} does not exist"
            named.add(os.path.basename(path))
    assert named == set(PLANS)
    assert set(os.listdir(os.path.join(TOP, "scenarios", "plans"))) == set(PLANS)
