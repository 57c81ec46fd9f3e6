#!/usr/bin/env bash
# sanitizer: yes (tools/run_tests.sh runs it again with the ASan + UBSan binaries)
# Corrupted, dropped, repeated and reordered frames are detected and counted.
# `host_sim serve --inject corrupt:0.01,drop:0.01,repeat:0.01,reorder:0.01 --inject-seed 7 --duration 4`
# (real time over LCM; the simulator encodes the states itself and owns the E2E counter, see
# host_sim/serve.h) against `controller --duration 4.5`. Events are isolated (4 clean states
# after each), start with the first command and stop 50 periods before the simulator's end, so
# each has exactly one classification at the receiver (LCM max counter delta 3, docs/wire.md):
#   corrupt -> wrong_crc + ok_some_lost, drop -> ok_some_lost, repeat -> repeated,
#   reorder -> ok_some_lost (newer first) + wrong_sequence (the older: its seq is behind, so the
#   link's freshness window drops it before the counter, whose reference stays on the newer).
# Checks, all EXACT (loopback loses nothing; a natural loss would show as an extra
# ok_some_lost and fail the test, which is what we want to know):
#   controller e2e.wrong_crc == corrupt, e2e.repeated == repeat, e2e.wrong_sequence == reorder,
#   e2e.ok_some_lost == drop + corrupt + reorder, link.stale_seq == reorder, link.rejected == corrupt + repeat + reorder,
#   sum of every e2e class == messages published by the simulator;
#   and every kind was injected at least 5 times (so the test cannot pass with injection inert).
# The controller runs with --watchdog-periods 1000: a dropped or rejected state must not fault it.
set -euo pipefail
source "$(dirname "$0")/lcm_lib.sh"
in_netns "$@"
need_bins
work=$(mktemp -d "${TMPDIR:-/tmp}/lcm_inj.XXXXXX"); trap 'rm -rf "$work"' EXIT
s=scenarios/p8_11_gains_b.ini
"$B/controller" --scenario "$s" --link "$URL" --duration 4.5 --watchdog-periods 1000 --out "$work" --quiet &
cp=$!
sleep 0.05
"$B/host_sim" serve --scenario "$s" --link "$URL" --out "$work" --duration 4 --quiet \
  --inject corrupt:0.01,drop:0.01,repeat:0.01,reorder:0.01 --inject-seed 7 || fail "host_sim serve exit $?"
wait $cp || fail "controller exit $?"
"$top/.venv/bin/python" - "$work" <<'PY'
import json, sys
w = sys.argv[1]
c = json.load(open(f"{w}/controller-stats.json")); s = json.load(open(f"{w}/sim-stats.json"))
e = c["link"]["e2e"]; i = s["inject"]
print(f"injected: corrupt {i['corrupt']}, drop {i['drop']}, repeat {i['repeat']}, reorder {i['reorder']}, "
      f"published {i['published']}")
print(f"controller E2E: {e}, rejected {c['link']['rejected']}")
exp = {"wrong_crc": i["corrupt"], "repeated": i["repeat"], "wrong_sequence": i["reorder"],
       "ok_some_lost": i["drop"] + i["corrupt"] + i["reorder"]}
bad = [f"{k}: {e[k]} != {v}" for k, v in exp.items() if e[k] != v]
if c["link"]["stale_seq"] != i["reorder"]:
    bad.append(f"stale_seq {c['link']['stale_seq']} != reorder {i['reorder']}")
if c["link"]["rejected"] != i["corrupt"] + i["repeat"] + i["reorder"]:
    bad.append("rejected count")
if sum(e.values()) != i["published"]:
    bad.append(f"classified {sum(e.values())} != published {i['published']}")
for k in ("corrupt", "drop", "repeat", "reorder"):
    if i[k] < 5: bad.append(f"only {i[k]} {k} events")
if bad:
    print("FAIL: " + "; ".join(bad)); sys.exit(1)
PY
echo "test_lcm_inject: PASS"
