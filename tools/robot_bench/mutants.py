"""Mutation campaign (docs/mutants.md): every mutant of a list applied, one at a time, to a private
copy of the tree; the copy is rebuilt incrementally and the fast tier's CMocka binaries must fail.

  robot-bench mutants [--list FILE] [--only ID ...] [--sample N] [--keep-going] [--jobs N]
                   [--timeout S] [--pytest auto|never] [--check] [--keep-copy] [--json FILE]

The copy: the files `git ls-files -co --exclude-standard` names (tracked and untracked-but-not-
ignored, as they are in the work tree now, uncommitted changes included) in a temporary folder,
.venv a symbolic link to this tree's, and this tree's build folder copied once (timestamps kept),
so that every rebuild is incremental. Nothing in this tree is ever modified.

Per mutant: the snippet must occur exactly once in its file (else the entry is *stale*: an error of
the list, not a survivor); it is applied, `make all` rebuilds (a failed build is *stillborn*: an
error of the list); the CMocka binaries BUILD/tests/<area>/test_* run, each with a timeout, the
likeliest killers first, stopping at the first that fails (*killed*); the file is restored and
touched. The mutants that no CMocka binary kills then run pytest (tests/py without the VM files,
about two minutes: only for those, after one pytest run on the unmutated copy; --pytest never
skips it). A survivor marked `equivalent` is *equivalent*; one
marked equivalent but killed is an error of the list (the claim is wrong).

Exit status: 0 when every mutant is killed or equivalent, 1 when one survived or an entry is
stale or stillborn (or marked equivalent and killed), 2 on bad input (usage, list, baseline)."""
import fnmatch
import json
import os
import re
import shutil
import subprocess
import tomllib
import sys
import tempfile
import time
from robot_bench import options

NAME = "mutants"  # the subcommand (robot_bench/cli.py)
TOP = options.TOP


DEFAULT_LIST = "tests/mutants/mutants.toml"
KEYS_REQUIRED = ("id", "file", "class", "desc", "find", "replace")
KEYS_OPTIONAL = ("equivalent", "group")
CLASSES = ("operator", "comparison", "off-by-one", "constant", "term-removed", "logic", "sign",
           "gain")
ID_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
# build/ subfolders a `make all` does not need (sanitizer, fuzz, static, other PIL builds)
BUILD_SKIP = ("san", "fuzz", "static", "faults", "vm", "pil-an385", "pil-Os", "pil-an385-Os")


class Bad(Exception):
    """Bad input: one line, exit 2."""


def log(msg):
    print(msg, flush=True)


# ------------------------------------------------------------------------------------- the list
def load_list(path):
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except OSError as e:
        raise Bad(f"{path}: {e.strerror}")
    except tomllib.TOMLDecodeError as e:
        raise Bad(f"{path}: not valid TOML: {e}")
    extra = set(data) - {"mutant"}
    if extra:
        raise Bad(f"{path}: unknown top-level key(s) {', '.join(sorted(extra))} (only [[mutant]])")
    entries = data.get("mutant")
    if not isinstance(entries, list) or not entries:
        raise Bad(f"{path}: no [[mutant]] entries")
    seen = set()
    for n, m in enumerate(entries, 1):
        where = f"{path}: entry {n}" + (f" ({m.get('id')})" if isinstance(m.get("id"), str) else "")
        for k in KEYS_REQUIRED:
            if k not in m:
                raise Bad(f"{where}: missing key '{k}'")
        for k, v in m.items():
            if k not in KEYS_REQUIRED + KEYS_OPTIONAL:
                raise Bad(f"{where}: unknown key '{k}'")
            if not isinstance(v, str):
                raise Bad(f"{where}: '{k}' must be a string")
        if not ID_RE.match(m["id"]):
            raise Bad(f"{where}: id must be letters, digits, '.', '_', '-'")
        if m["id"] in seen:
            raise Bad(f"{where}: duplicate id")
        seen.add(m["id"])
        if m["class"] not in CLASSES:
            raise Bad(f"{where}: class '{m['class']}' is not one of {', '.join(CLASSES)}")
        if not m["find"]:
            raise Bad(f"{where}: empty 'find'")
        if m["find"] == m["replace"]:
            raise Bad(f"{where}: 'replace' equals 'find'")
        f = m["file"]
        if os.path.isabs(f) or ".." in f.split("/"):
            raise Bad(f"{where}: file must be a path inside the repository")
        if "equivalent" in m and not m["equivalent"].strip():
            raise Bad(f"{where}: 'equivalent' needs the reason")
    return entries


def select(entries, only, sample):
    if only:
        ids = {m["id"] for m in entries}
        unknown = [i for i in only if i not in ids]
        if unknown:
            raise Bad(f"--only: no mutant with id {', '.join(unknown)}")
        entries = [m for m in entries if m["id"] in set(only)]
    if sample is not None:
        if sample < 1:
            raise Bad("--sample: N must be at least 1")
        n = len(entries)
        if sample < n:  # deterministic: N entries evenly spread over the list (every n/N-th)
            entries = [entries[(i * n) // sample] for i in range(sample)]
    return entries


def occurrences(root, m):
    path = os.path.join(root, m["file"])
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except OSError:
        return None, -1
    return text, text.count(m["find"])


# ------------------------------------------------------------------------------------- the copy
def make_copy(build, keep):
    try:
        r = subprocess.run(["git", "-C", TOP, "ls-files", "-z", "-co", "--exclude-standard"],
                           capture_output=True, check=True)
    except (OSError, subprocess.CalledProcessError):
        raise Bad(f"{TOP} is not a git work tree (git ls-files failed)")
    work = tempfile.mkdtemp(prefix="mutants-")
    for rel in r.stdout.decode().split("\0"):
        src = os.path.join(TOP, rel)
        if not rel or not os.path.lexists(src) or os.path.isdir(src):
            continue  # deleted in the work tree, or a submodule
        dst = os.path.join(work, rel)
        os.makedirs(os.path.dirname(dst), exist_ok=True)
        shutil.copy2(src, dst, follow_symlinks=False)
    venv = os.path.join(TOP, ".venv")
    if os.path.isdir(venv):
        os.symlink(venv, os.path.join(work, ".venv"))
    src_build = os.path.join(TOP, build)
    if os.path.isdir(src_build):
        shutil.copytree(src_build, os.path.join(work, build), symlinks=True,
                        ignore=lambda d, names: [n for n in names if d == src_build and n in BUILD_SKIP])
        # the copy has no .git: the version header keeps this tree's text through VERSION, so the
        # first rebuild does not relink everything for a new --version string
        vh = os.path.join(src_build, "gen", "version", "bench_version.h")
        try:
            with open(vh) as f:
                v = re.search(r'BENCH_VERSION "([^"]*)"', f.read())
            if v:
                with open(os.path.join(work, "VERSION"), "w") as f:
                    f.write(v.group(1) + "\n")
        except OSError:
            pass
    if keep:
        log(f"mutants: private copy in {work} (kept)")
    return work


def build(work, build_dir, jobs):
    r = subprocess.run(["make", "--no-print-directory", f"-j{jobs}", f"BUILD={build_dir}", "all"],
                       cwd=work, capture_output=True, text=True, timeout=1800)
    return r.returncode == 0, r.stdout + r.stderr


def first_error(text):
    for line in text.splitlines():
        if "error" in line:
            return line.strip()[:160]
    lines = [l for l in text.splitlines() if l.strip()]
    return lines[-1][:160] if lines else "(no output)"


def test_names(work):
    names = []
    tests = os.path.join(work, "tests")
    for area in sorted(os.listdir(tests)):
        d = os.path.join(tests, area)
        if os.path.isdir(d):
            names += [f"{area}/{f[:-2]}" for f in sorted(os.listdir(d))
                      if f.startswith("test_") and f.endswith(".c")]
    return names


def order_tests(work, names, durations, m, killers):
    """The likeliest killers first: the binaries that killed a mutant of the same file, then the
    tests whose source names the mutated file (path, or its header), then those whose name shares
    the file's first word, then the rest, fastest first."""
    f = m["file"]
    stem = os.path.splitext(os.path.basename(f))[0]
    word = stem.split("_")[0]
    header = os.path.splitext(f)[0] + ".h"
    score = {}
    for n in names:
        s = 0
        try:
            with open(os.path.join(work, "tests", n + ".c"), encoding="utf-8") as fh:
                src = fh.read()
        except OSError:
            src = ""
        if f in src or header in src or (f.endswith(".ini") and os.path.basename(f) in src):
            s += 2
        if word in os.path.basename(n):
            s += 1
        if n in killers.get(f, ()):
            s += 4
        score[n] = s
    return sorted(names, key=lambda n: (-score[n], durations.get(n, 0.0), n))


def run_group(argv, cwd, timeout, env=None):
    """Runs argv in its own process group; on timeout the whole group (the test and whatever it
    started) is killed. Returns the exit status, or None on timeout."""
    p = subprocess.Popen(argv, cwd=cwd, env=env, stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        return p.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        try:
            os.killpg(p.pid, 9)
        except ProcessLookupError:
            pass
        p.wait()
        return None
    except BaseException:
        try:
            os.killpg(p.pid, 9)
        except ProcessLookupError:
            pass
        p.wait()
        raise


def run_binary(work, build_dir, name, timeout):
    path = os.path.join(work, build_dir, "tests", name)
    if not os.access(path, os.X_OK):
        return "missing"
    rc = run_group([path], work, timeout)
    return "timeout" if rc is None else ("pass" if rc == 0 else "fail")


def run_pytest(work, build_dir):
    env = dict(os.environ, BUILD_DIR=build_dir)
    py = os.path.join(TOP, ".venv", "bin", "python")
    rc = run_group([py if os.path.exists(py) else sys.executable, "-m", "pytest", "-q", "-x",
                    "-p", "no:cacheprovider", "--ignore-glob=*vm*.py", "."],
                   os.path.join(work, "tests", "py"), 3600, env)
    return "timeout" if rc is None else ("pass" if rc == 0 else "fail")


# ------------------------------------------------------------------------------------- main
def main(argv=None):
    ap = options.parser(
        NAME, description="Mutation campaign over firmware/, host_sim/, msgs/ and scenarios/ "
                    "(docs/mutants.md), run in a private copy of the tree.")
    ap.add_argument("--list", default=DEFAULT_LIST,
                    help=f"the mutant list (TOML, [[mutant]] entries; default {DEFAULT_LIST})")
    ap.add_argument("--only", nargs="+", metavar="ID", help="run only these mutants")
    ap.add_argument("--sample", type=int, metavar="N",
                    help="run N mutants evenly spread over the list (deterministic)")
    ap.add_argument("--group", metavar="NAME",
                    help="run only the mutants of this group (e.g. conformance)")
    ap.add_argument("--tests", nargs="+", metavar="GLOB",
                    help="only the CMocka binaries matching these globs (e.g. 'loop/test_conf_*')")
    ap.add_argument("--keep-going", action="store_true",
                    help="go on past a stale or stillborn entry (default: stop at the first)")
    ap.add_argument("--jobs", type=int, default=2, metavar="N", help="make -jN (default 2)")
    options.add_build(ap, metavar="DIR",
                      help="build folder, copied from this tree (default build)")
    ap.add_argument("--timeout", type=float, default=0.0, metavar="S",
                    help="per test binary (default: 10 x its unmutated time, at least 20 s)")
    ap.add_argument("--pytest", choices=("auto", "never"), default="auto",
                    help="auto (default): pytest for mutants no CMocka binary kills; never")
    ap.add_argument("--check", action="store_true",
                    help="only check the list: every snippet occurs exactly once (no build)")
    ap.add_argument("--keep-copy", action="store_true", help="do not delete the private copy")
    ap.add_argument("--json", metavar="FILE", help="also write the results as JSON")
    a = ap.parse_args(argv)
    try:
        return campaign(a)
    except Bad as e:
        print(f"mutants: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("mutants: interrupted", file=sys.stderr)
        return 130


def campaign(a):
    if a.jobs < 1 or a.jobs > 2:
        raise Bad("--jobs: N must be 1 or 2 (the machine's two cores are shared)")
    if a.timeout < 0:
        raise Bad("--timeout: S must be positive")
    if os.path.isabs(a.build) or ".." in a.build.split("/") or not a.build.strip("/"):
        raise Bad("--build: a folder inside the repository, such as build")
    entries = load_list(a.list)
    if a.group is not None:
        entries = [m for m in entries if m.get("group") == a.group]
        if not entries:
            raise Bad(f"--group: no mutant in group '{a.group}'")
    entries = select(entries, a.only, a.sample)

    # Stale entries are found up front, in this tree (the copy is the same files).
    stale = []
    for m in entries:
        _, n = occurrences(TOP, m)
        if n != 1:
            why = "file not found" if n < 0 else f"snippet occurs {n} times, not once"
            stale.append((m["id"], f"{m['file']}: {why}"))
    for i, why in stale:
        log(f"mutants: stale entry {i}: {why}")
    if a.check:
        log(f"mutants: {len(entries) - len(stale)} of {len(entries)} entries apply "
            f"(snippet found exactly once)")
        return 1 if stale else 0
    if stale and not a.keep_going:
        log("mutants: the list is stale (fix the entries above, or --keep-going)")
        return 1
    stale_ids = {i for i, _ in stale}

    t_start = time.monotonic()
    work = make_copy(a.build, a.keep_copy)
    results = []
    try:
        log(f"mutants: {len(entries)} mutant(s) from {a.list}; baseline build and tests in the copy")
        ok, out = build(work, a.build, a.jobs)
        if not ok:
            raise Bad(f"baseline: make all fails without a mutation: {first_error(out)}")
        names = test_names(work)
        if a.tests:
            names = [n for n in names if any(fnmatch.fnmatchcase(n, g) for g in a.tests)]
            if not names:
                raise Bad("--tests: no CMocka binary matches " + " ".join(a.tests))
        durations = {}
        for n in names:
            t0 = time.monotonic()
            st = run_binary(work, a.build, n, 600)
            durations[n] = time.monotonic() - t0
            if st != "pass":
                raise Bad(f"baseline: tests/{n} {'fails' if st == 'fail' else 'is ' + st} "
                          f"without a mutation")
        log(f"mutants: baseline: {len(names)} CMocka binaries pass in "
            f"{sum(durations.values()):.1f} s")
        killers = {}
        for k, m in enumerate(entries, 1):
            r = run_one(a, work, names, durations, killers, m, m["id"] in stale_ids)
            results.append(r)
            tag = f"[{k:>{len(str(len(entries)))}}/{len(entries)}] {m['id']:<24}"
            log(f"{tag} {r['text']} ({r['seconds']:.1f} s)")
            if r["status"] in ("stillborn",) and not a.keep_going:
                log("mutants: stopped at a stillborn mutant (fix the entry, or --keep-going)")
                break
        survivors = [i for i, r in enumerate(results) if r["status"] == "survived"]
        if survivors and a.pytest == "auto":
            pytest_phase(a, work, names, durations, killers, entries, results, survivors)
    finally:
        if not a.keep_copy:
            shutil.rmtree(work, ignore_errors=True)
    return summary(a, entries, results, time.monotonic() - t_start)


def run_one(a, work, names, durations, killers, m, is_stale, pytest_now=False):
    t0 = time.monotonic()
    r = {"id": m["id"], "file": m["file"], "class": m["class"], "group": m.get("group", ""),
         "equivalent": m.get("equivalent", "")}

    def done(status, text, by=""):
        r.update(status=status, text=text, by=by, seconds=time.monotonic() - t0)
        return r

    if is_stale:
        return done("stale", "STALE (snippet not found exactly once)")
    path = os.path.join(work, m["file"])
    text, n = occurrences(work, m)
    if n != 1:
        return done("stale", "STALE (snippet not found exactly once in the copy)")
    st = os.stat(path)
    try:
        with open(path, "w", encoding="utf-8") as f:
            f.write(text.replace(m["find"], m["replace"], 1))
        ok, out = build(work, a.build, a.jobs)
        if not ok:
            return done("stillborn", f"STILLBORN (does not build: {first_error(out)})")
        killer = None
        for n_ in order_tests(work, names, durations, m, killers):
            timeout = a.timeout or max(20.0, 10.0 * durations.get(n_, 1.0))
            res = run_binary(work, a.build, n_, timeout)
            if res != "pass":
                killer = n_ + (" (timeout)" if res == "timeout" else "")
                killers.setdefault(m["file"], [])
                if n_ not in killers[m["file"]]:
                    killers[m["file"]].insert(0, n_)
                break
        if killer is None and pytest_now:
            res = run_pytest(work, a.build)
            if res != "pass":
                killer = "pytest tests/py" + (" (timeout)" if res == "timeout" else "")
    finally:
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)
        os.chmod(path, st.st_mode)
        os.utime(path, None)  # newer than the mutant's objects: the next build recompiles it
    if killer is not None:
        if m.get("equivalent"):
            return done("wrong-equivalent", f"KILLED by {killer}, but marked equivalent", killer)
        return done("killed", f"killed by {killer}", killer)
    if m.get("equivalent"):
        return done("equivalent", "equivalent (survives, reason in the list)")
    grp = f" [group {m['group']}]" if m.get("group") else ""
    return done("survived", f"SURVIVED{grp}")


def pytest_phase(a, work, names, durations, killers, entries, results, survivors):
    """pytest (minutes) for the mutants every CMocka binary let through, after a baseline run of
    pytest on the unmutated copy (a pytest that fails anyway kills nothing)."""
    log(f"mutants: {len(survivors)} CMocka survivor(s): pytest tests/py (baseline first)")
    ok, out = build(work, a.build, a.jobs)
    t0 = time.monotonic()
    base = run_pytest(work, a.build) if ok else "fail"
    if base != "pass":
        log(f"mutants: pytest {'fails' if base == 'fail' else 'times out'} without a mutation: "
            f"not used ({time.monotonic() - t0:.0f} s)")
        return
    log(f"mutants: pytest baseline passes ({time.monotonic() - t0:.0f} s)")
    by_id = {m["id"]: m for m in entries}
    for i in survivors:
        m = by_id[results[i]["id"]]
        r = run_one(a, work, [], durations, killers, m, False, pytest_now=True)
        results[i] = r
        log(f"[pytest] {m['id']:<24} {r['text']} ({r['seconds']:.1f} s)")


def summary(a, entries, results, seconds):
    count = {}
    for r in results:
        count[r["status"]] = count.get(r["status"], 0) + 1
    n = len(entries)
    killed, equiv, surv = count.get("killed", 0), count.get("equivalent", 0), count.get("survived", 0)
    bad = {k: count.get(k, 0) for k in ("stillborn", "stale", "wrong-equivalent")}
    not_run = n - len(results)
    pct = 100.0 * (killed + equiv) / n if n else 0.0
    extra = "".join(f", {v} {k}" for k, v in bad.items() if v)
    extra += f", {not_run} not run" if not_run else ""
    for r in results:
        if r["status"] == "survived":
            log(f"mutants: survivor {r['id']} ({r['file']})" +
                (f" [group {r['group']}]" if r["group"] else ""))
    log(f"mutants: {killed} killed, {equiv} equivalent, {surv} survived of {n}{extra} "
        f"({pct:.0f} % killed or explained) in {seconds:.0f} s")
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"results": results, "seconds": seconds}, f, indent=1)
    return 0 if killed + equiv == n else 1

