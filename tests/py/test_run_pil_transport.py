"""robot-bench pil --transport (make run-pil TRANSPORT=...): the words the image gets, and the
refusals, each one line and status 2 (exact texts' key phrases):
  - slcan (the default): no word, the bench's own frames;
  - canopen+slcan: profile=canopen; ?rated_nm=400 adds rated_nm=400;
  - refused: MODE=systick with the profile (the image's SysTick loop takes the bench's frames),
    the replay peer with it, rated_nm outside 1..100000 or not a number, another option, another
    scheme.
"""
import subprocess
import sys

import pytest

from robot_bench import run_pil


def words(*argv):
    return run_pil.parse_args(["--scenario", "scenarios/p8_12.ini", *argv]).profile


def test_words():
    assert words() == ()
    assert words("--transport", "slcan") == ()
    assert words("--transport", "canopen+slcan") == ("profile=canopen",)
    assert words("--transport", "canopen+slcan?rated_nm=400") == ("profile=canopen", "rated_nm=400")
    assert run_pil.qemu_cmd("x.elf", 1, "r.txt", profile=("profile=canopen", "rated_nm=400"))[-3] == \
        "enable=on,target=native,arg=mode=lockstep,arg=periods=0,arg=profile=canopen,arg=rated_nm=400"


@pytest.mark.parametrize("argv,why", [
    (["--transport", "canopen+slcan", "--mode", "systick"], "lockstep only"),
    (["--transport", "canopen+slcan", "--peer", "replay"], "needs --peer host_sim"),
    (["--transport", "canopen+slcan?rated_nm=0"], "rated_nm=R, R in 1..100000"),
    (["--transport", "canopen+slcan?rated_nm=100001"], "rated_nm=R, R in 1..100000"),
    (["--transport", "canopen+slcan?rated_nm=x"], "rated_nm=R, R in 1..100000"),
    (["--transport", "canopen+slcan?nodes=1,2"], "rated_nm=R, R in 1..100000"),
    (["--transport", "socketcan://vcan0"], "slcan or canopen+slcan"),
])
def test_refusals_are_one_line(argv, why):
    r = subprocess.run([sys.executable, "-m", "robot_bench", "pil", "--scenario",
                        "scenarios/p8_12.ini", *argv], capture_output=True, text=True,
                       cwd=run_pil.TOP)
    assert r.returncode == 2 and r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and why in lines[0], r.stderr
