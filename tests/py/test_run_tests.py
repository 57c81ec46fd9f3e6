"""tools/run_tests.sh counts what did not run: passed, failed, skipped and retried, each apart.

A synthetic tree in tmp_path (RUN_TESTS_ROOT) with one test of each kind the runner knows:
  - a "CMocka binary" (a shell script printing CMocka 1.1.5's output verbatim: 2 cases OK, 1
    skipped) for the source tests/unit/test_fake.c;
  - tests/py/test_sample.py: 1 passing test, 1 skipped with a reason;
  - tests/integration/test_ok.sh (exit 0), test_skips.sh (its SKIP line, exit 77) and
    test_retries.sh (one RETRY line, then exit 0).
Expected, by construction: 2 + 1 + 1 + 1 = 5 passed (the retried script passes), 0 failed,
1 + 1 + 1 = 3 skipped, 1 retried. Under CI=true with empty allow-lists each of the 3 skips and
the retried script is a failure instead (4 passed, 4 failed, 0 skipped, exit 1); with all four
allow-listed the result is the one outside CI (exit 0). Every count is exact: the tree is fixed.
"""
import os
import subprocess
import textwrap

TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
RUNNER = os.path.join(TOP, "tools", "run_tests.sh")

CMOCKA_OUT = """\
[==========] Running 3 test(s).
[ RUN      ] case_a
[       OK ] case_a
[ RUN      ] case_b
[       OK ] case_b
[ RUN      ] case_skipped
[  SKIPPED ] case_skipped
[==========] 3 test(s) run.
[  PASSED  ] 2 test(s).
[  SKIPPED ] 1 test(s), listed below:
[  SKIPPED ] case_skipped

 1 SKIPPED TEST(S)
"""

SKIP_IDS = ["tests/unit/test_fake::case_skipped", "tests/py/test_sample.py::test_skipped",
            "tests/integration/test_skips.sh"]
RETRY_ID = "tests/integration/test_retries.sh"


def write(path, text, mode=0o644):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        f.write(textwrap.dedent(text))
    os.chmod(path, mode)


def make_tree(tmp_path, scripts=None):
    root, build = tmp_path / "tree", tmp_path / "build"
    write(str(root / "tests/unit/test_fake.c"), "/* stands for a CMocka test source */\n")
    write(str(build / "tests/unit/test_fake"),
          "#!/bin/sh\ncat <<'EOF'\n" + CMOCKA_OUT + "EOF\nexit 0\n", 0o755)
    write(str(root / "tests/py/test_sample.py"), """\
        import pytest
        def test_passes():
            assert True
        def test_skipped():
            pytest.skip("no frob on this machine")
        """)
    if scripts is None:
        scripts = {
            "test_ok.sh": "echo 'test_ok: PASS'\nexit 0\n",
            "test_skips.sh": "echo 'test_skips: SKIP: no widget here'\nexit 77\n",
            "test_retries.sh": "echo 'attempt 1: figures'\n"
                               "echo 'test_retries: RETRY: attempt 1 of 2 failed: too slow'\n"
                               "echo 'test_retries: PASS'\nexit 0\n",
        }
    for name, body in scripts.items():
        write(str(root / "tests/integration" / name), "#!/usr/bin/env bash\n" + body, 0o755)
    return root, build


def run(root, build, ci, tier=None, san=None):
    env = {k: v for k, v in os.environ.items() if k != "CI"}
    if ci:
        env["CI"] = "true"
    env["RUN_TESTS_ROOT"] = str(root)
    builds = [str(build)] + ([str(san)] if san else [])
    r = subprocess.run(["bash", RUNNER] + ([tier] if tier else []) + builds, capture_output=True,
                       text=True, env=env, timeout=300)
    return r.returncode, r.stdout.splitlines()


def section(lines, head):
    """The indented lines after the line starting with `head` (the runner's lists)."""
    i = next(k for k, ln in enumerate(lines) if ln.startswith(head))
    out = []
    for ln in lines[i + 1:]:
        if not ln.startswith("  "):
            break
        out.append(ln.strip())
    return lines[i], out


def test_counts_outside_ci(tmp_path):
    root, build = make_tree(tmp_path)
    rc, lines = run(root, build, ci=False)
    # the last line alone, in the shape CI parses; counts exact (see the module docstring)
    assert lines[-1] == "tests: 5 passed, 0 failed, 3 skipped", lines[-20:]
    # outside CI a skip or a retry is reported, never a failure: exit 0
    assert rc == 0, lines[-20:]
    # the retried count and its one entry are the lines right before the summary, with the reason
    assert lines[-3:-1] == ["retried: 1", f"  {RETRY_ID}: attempt 1 of 2 failed: too slow"]
    head, skipped = section(lines, "skipped:")
    assert head == "skipped: 3"
    # one entry per skipped case, each with its id and its own reason (the CMocka one names the
    # build dir it ran from, as a binary runs once per build dir)
    assert f"{SKIP_IDS[0]} [{build}]: CMocka skip()" in skipped
    assert f"{SKIP_IDS[1]}: no frob on this machine" in skipped
    assert f"{SKIP_IDS[2]}: no widget here" in skipped
    assert len(skipped) == 3  # the 3 entries above and nothing else
    # nothing failed, so there is no failing list
    assert not any(ln.startswith("failing:") for ln in lines)


def test_ci_fails_on_a_skip_or_retry_not_allow_listed(tmp_path):
    root, build = make_tree(tmp_path)
    rc, lines = run(root, build, ci=True)
    # each of the 3 skips and the retried (then passing) script counts as failed instead: 5 - 1
    # passed, 0 + 3 + 1 failed, 3 - 3 skipped; the run fails
    assert lines[-1] == "tests: 4 passed, 4 failed, 0 skipped", lines[-20:]
    assert rc != 0
    _, failing = section(lines, "failing:")
    # every one is named, with the allow-list that would have accepted it
    assert len(failing) == 4, failing
    for tid in SKIP_IDS:
        assert any(f.startswith(tid) and "not in tests/allow-skip.txt" in f for f in failing), (tid, failing)
    assert any(f.startswith(RETRY_ID) and "not in tests/allow-retry.txt" in f for f in failing), failing
    # the retry is still listed with its reason, right before the summary
    assert lines[-3:-1] == ["retried: 1", f"  {RETRY_ID}: attempt 1 of 2 failed: too slow"]


def test_ci_passes_when_allow_listed(tmp_path):
    root, build = make_tree(tmp_path)
    # exact ids for two skips, a shell pattern for the third (both forms are accepted)
    write(str(root / "tests/allow-skip.txt"),
          "# comment lines are ignored\n"
          f"{SKIP_IDS[0]}  the synthetic CMocka case skips by design\n"
          f"{SKIP_IDS[1]}  the synthetic pytest test skips by design\n"
          "tests/integration/test_sk*.sh  the synthetic script skips by design\n")
    write(str(root / "tests/allow-retry.txt"), f"{RETRY_ID}  the synthetic script retries by design\n")
    rc, lines = run(root, build, ci=True)
    # allow-listed: counted exactly as outside CI, and the run passes
    assert lines[-1] == "tests: 5 passed, 0 failed, 3 skipped", lines[-20:]
    assert rc == 0, lines[-20:]
    _, skipped = section(lines, "skipped:")
    # under CI each accepted skip says it was allow-listed
    assert len(skipped) == 3 and all(s.endswith("(allow-listed)") for s in skipped), skipped


def test_skip_line_with_exit_0_and_an_entry_without_reason_fail(tmp_path):
    # a script that prints its SKIP line but exits 0 broke the convention (it would count as
    # passed): a failure; an allow-list entry without a reason is a failure too (each entry must
    # say why), even outside CI
    root, build = make_tree(tmp_path, scripts={
        "test_lies.sh": "echo 'test_lies: SKIP: pretends to have run'\nexit 0\n"})
    write(str(root / "tests/allow-retry.txt"), "tests/integration/test_lies.sh\n")
    rc, lines = run(root, build, ci=False)
    # 2 CMocka + 1 pytest passed; 2 failed (the script, the entry); 1 CMocka + 1 pytest skipped
    assert lines[-1] == "tests: 3 passed, 2 failed, 2 skipped", lines[-20:]
    assert rc != 0
    _, failing = section(lines, "failing:")
    assert any("test_lies.sh" in f and "exited 0" in f for f in failing), failing
    assert any("allow-retry.txt:1:" in f and "no reason" in f for f in failing), failing


def test_long_tier_is_left_out_by_name_and_run_by_long(tmp_path):
    # a script marked "# tier: long" is not run by the default run (make test), which names it,
    # and is the only thing the --long run (make test-long) runs: each script runs in exactly one
    # of the two, so CI, which calls both, runs every one
    root, build = make_tree(tmp_path, scripts={
        "test_ok.sh": "echo 'test_ok: PASS'\nexit 0\n",
        "test_slow.sh": "# tier: long\necho 'test_slow: RAN'\nexit 0\n"})
    rc, lines = run(root, build, ci=True)
    # 2 CMocka + 1 pytest + test_ok passed; the CMocka and pytest skips are not allow-listed
    assert lines[-1] == "tests: 4 passed, 2 failed, 0 skipped", lines[-20:]
    assert not any("test_slow: RAN" in ln for ln in lines)
    assert any(ln.startswith("not in this tier") and "tests/integration/test_slow.sh" in ln
               for ln in lines), lines[-20:]
    rc, lines = run(root, build, ci=True, tier="--long")
    # only the long script: no CMocka, no pytest, no test_ok
    assert lines[-1] == "tests: 1 passed, 0 failed, 0 skipped", lines[-20:]
    assert rc == 0
    assert any("test_slow: RAN" in ln for ln in lines)
    assert not any("test_ok: PASS" in ln for ln in lines)


def test_sanitizer_long_runs_its_plain_pass_in_make_test_and_its_sanitized_one_in_long(tmp_path):
    # "# sanitizer: long": the plain pass (first build dir) in the default run, the sanitized
    # pass (second build dir) only in --long; "# sanitizer: yes" keeps both passes in the default
    # run. Each pass prints the build dir it got, so every pass is seen exactly where it ran.
    body = 'echo "$(basename "$0" .sh): RAN in $(basename "$BUILD_DIR")"\nexit 0\n'
    root, build = make_tree(tmp_path, scripts={
        "test_both.sh": "# sanitizer: yes\n" + body,
        "test_split.sh": "# sanitizer: long\n" + body})
    san = tmp_path / "san"
    san.mkdir()
    rc, lines = run(root, build, ci=False, san=san)
    ran = sorted(ln for ln in lines if ": RAN in " in ln)
    assert ran == ["test_both: RAN in build", "test_both: RAN in san", "test_split: RAN in build"], ran
    assert any(ln.startswith("not in this tier") and "sanitized passes of tests/integration/test_split.sh"
               in ln for ln in lines), lines[-20:]
    rc, lines = run(root, build, ci=False, tier="--long", san=san)
    ran = sorted(ln for ln in lines if ": RAN in " in ln)
    assert ran == ["test_split: RAN in san"], ran
    assert lines[-1] == "tests: 1 passed, 0 failed, 0 skipped", lines[-20:]
