"""`make run AUTH=1` (robot-bench run --auth 1): every message authenticated under a key made
for the run (docs/wire.md "Authentication"), over LCM and over CAN (TRANSPORT=slcan: the
authenticated CAN FD frames, docs/wire.md "Authentication (CAN FD)").

One short real-time run of the main job (1 s, Problem 8.11, no cyclictest baseline), as
`make run DURATION=1 AUTH=1 BASELINE=0` starts it (inside a private network namespace as root,
as test_run_lcm_log.py). Checks, all EXACT:
  - both processes ran over the URL with #auth=RUN/auth.key (timing-meta.json's link URL) and
    the key file is gone afterwards (a key for one run);
  - no message was refused for its tag (bad_mac 0 on both sides: one key, nobody else on the
    namespace) and the run is complete (exit 0 asserted by main_job; more than half the
    cycles of 1 s ran: the same floor as test_run_lcm_log.py);
  - the same over slcan:// (TRANSPORT=slcan, the simulator listening on a local TCP port): the URL
    ends with #auth=RUN/auth.key, the key is gone afterwards, bad_mac 0 on both sides, the run
    complete;
  - AUTH=1 with a CANopen transport is one line and exit 2 (the profile's frames carry no tag).
Runtime ~7 s.
"""
import json
import os
import subprocess
import sys

from conftest import TOP

DURATION_S = 1.0


def load(run_dir, name):
    with open(os.path.join(run_dir, name)) as f:
        return json.load(f)


def test_auth_run_is_clean(main_job):
    out = main_job(DURATION_S, "--auth", "1")
    meta = json.dumps(load(out, "timing-meta.json"))
    assert "#auth=" + os.path.join(out, "auth.key") in meta, meta[:400]
    assert not os.path.exists(os.path.join(out, "auth.key"))
    c, s = load(out, "controller-stats.json"), load(out, "sim-stats.json")
    assert c["link"]["bad_mac"] == 0 and s["link_security"]["bad_mac"] == 0, (c["link"], s["link_security"])
    assert c["cycles"] > 0.5 * DURATION_S * 1000


def test_auth_run_over_slcan_is_clean(main_job):
    out = main_job(DURATION_S, "--auth", "1", "--transport", "slcan")
    meta = json.dumps(load(out, "timing-meta.json"))
    assert "slcan://" in meta and "#auth=" + os.path.join(out, "auth.key") in meta, meta[:400]
    assert not os.path.exists(os.path.join(out, "auth.key"))
    c, s = load(out, "controller-stats.json"), load(out, "sim-stats.json")
    assert c["link"]["bad_mac"] == 0 and s["link_security"]["bad_mac"] == 0, (c["link"], s["link_security"])
    assert c["link"]["received"] > 0.5 * DURATION_S * 1000 and c["fault_bits"] == 0, c["link"]


def test_auth_refuses_canopen():
    r = subprocess.run([sys.executable, "-m", "robot_bench", "run", "--transport", "canopen+slcan",
                        "--auth", "1"], cwd=TOP, capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "AUTH=1 authenticates lcm://, socketcan:// and slcan:// links" in r.stderr, r.stderr
