#!/usr/bin/env python3
"""Expected receiver counts of a LOCKSTEP run with send-side fault injection (msgs/link/link_inject.h),
from an independent model of the protocol, and the check of one run directory against it.

Used by tests/integration/test_lcm_cmd_inject.sh (LCM: one unit per message, the seq window) and
test_can_vm_inject.sh (the command frames over CAN: no seq at the link, seq_window=False).

The model (written from the documented rules, not from the C code):
  Freshness window of the LCM link (msgs/seq_guard.h, judged after the CRC and before the
    counter): a message whose seq is older than the newest seq the link has seen is
    wrong_sequence and leaves the counter's reference alone (a reordered or delayed message
    never re-synchronises the counter); the same seq (a lockstep resend) goes on to the counter.
  E2E receiver (msgs/e2e.h, Profile 1 as used by LCM): counter mod 15, max delta 3; wrong_crc and
    repeated leave the reference; ok / ok_some_lost take the new counter; a counter outside the
    window is wrong_sequence and becomes the candidate (the reference stays); a later counter
    1..3 after the candidate and outside the reference's window re-synchronises on it
    (ok_some_lost), checked before "repeated".
  Lockstep (firmware/port/linux/main.c, host_sim/serve.c): the sender's message k carries seq k;
    the receiver applies a usable message with a seq newer than the newest applied and answers it;
    a usable message with an OLDER seq is stale (counted, never applied, never answered: serve's
    commands_stale, the controller's stale_states); if a message brings no answer, the other side
    re-sends the same seq with the next counter (a lockstep resend; on the state side the
    controller re-sends the command and serve answers the repeat with the same state again).
  Injection: one event on the message with counter 0 (events are isolated by the cooldown):
    corrupt -> delivered with a bad CRC; drop -> not delivered; repeat -> delivered twice;
    reorder -> delivered after the next message (delay with D = 1); delay -> delivered after the
    D-th newer message.
"""
import json
import sys
from collections import Counter

# Profile 1's counter (msgs/e2e.h), as LCM uses it. For D = 1..3 (the VM run's command delay) a
# modulus of 16 (Profile 2) gives the same classes; for larger D pass the link's modulus here.
MOD, MAX_DELTA = 15, 3
CLASSES = ("ok", "initial", "repeated", "wrong_sequence", "wrong_crc", "ok_some_lost")
KINDS = ("corrupt", "drop", "repeat", "reorder", "delay")


def classify(rx, crc_ok, ctr):
    if not crc_ok:
        return "wrong_crc"
    d = (ctr - rx["last"]) % MOD
    if 1 <= d <= MAX_DELTA:
        rx["last"], rx["cand"] = ctr, None
        return "ok" if d == 1 else "ok_some_lost"
    cand = rx.get("cand")
    if cand is not None and 1 <= (ctr - cand) % MOD <= MAX_DELTA:
        rx["last"], rx["cand"] = ctr, None
        return "ok_some_lost"
    if d == 0:
        return "repeated"
    rx["cand"] = ctr
    return "wrong_sequence"


def one_event(kind, delay, seq_window=True):
    """Classes at the receiver (ok excluded), resends and stale messages of ONE event.
    seq_window: the LCM link's freshness window judges seq before the counter (CAN frames have
    no seq at the link: False there)."""
    rx = {"last": MOD - 1}           # the message before the event had counter -1
    cls, resends, stale = Counter(), 0, 0
    newest = -1                      # newest seq applied
    seq, ctr, held, since = 0, 0, None, 0
    need = {"reorder": 1, "delay": delay}.get(kind, 0)

    link_newest = -1                 # newest seq the link's freshness window has seen

    def deliver(s, c, crc_ok=True):
        nonlocal newest, stale, link_newest
        if seq_window and crc_ok and s < link_newest:
            cls["wrong_sequence"] += 1
            return None
        if crc_ok:
            link_newest = max(link_newest, s)
        st = classify(rx, crc_ok, c)
        cls[st] += 1
        if st in ("ok", "ok_some_lost", "initial"):
            if s > newest:
                newest = s
                return s             # applied and answered
            if s < newest:
                stale += 1
        return None

    while seq < need + 4 or held is not None:
        answered = False
        if ctr == 0:
            if kind == "corrupt":
                deliver(seq, ctr, crc_ok=False)
            elif kind == "repeat":
                answered = deliver(seq, ctr) == seq
                deliver(seq, ctr)
            elif kind in ("reorder", "delay"):
                held = (seq, ctr)
            # drop: nothing delivered
        else:
            answered = deliver(seq, ctr) == seq
            if held is not None:
                since += 1
                if since >= need:
                    deliver(*held)
                    held = None
        ctr += 1
        if answered:
            seq += 1
        else:
            resends += 1
    cls.pop("ok", None)
    return cls, resends, stale


def expected(inject, delay, seq_window=True):
    """Totals over the injected counts of one side (the 'inject' object of a stats file)."""
    cls, resends, stale = Counter(), 0, 0
    for k in KINDS:
        n = inject.get(k, 0)
        c, r, s = one_event(k, delay, seq_window)
        for key, v in c.items():
            cls[key] += n * v
        resends += n * r
        stale += n * s
    return cls, resends, stale


def check(run_dir, min_events):
    c = json.load(open(f"{run_dir}/controller-stats.json"))
    s = json.load(open(f"{run_dir}/sim-stats.json"))
    ci, si = c["inject"], s["inject"]
    bad = []
    sides = []
    if ci["enabled"]:
        sides.append(("commands", ci, s["link"], s["commands_stale"], "sim commands_stale"))
    if si["enabled"]:
        sides.append(("states", si, c["link"], c["stale_states"], "controller stale_states"))
    resends_total, state_resends = 0, 0
    for name, inj, rx_link, stale_got, stale_name in sides:
        cls, resends, stale = expected(inj, inj["delay_msgs"])
        resends_total += resends
        if name == "states":
            state_resends = resends
        e = rx_link["e2e"]
        got = {k: e[k] for k in CLASSES if k != "ok"}
        want = {k: cls.get(k, 0) + (1 if k == "initial" else 0) for k in CLASSES if k != "ok"}
        print(f"{name}: injected " + ", ".join(f"{k} {inj[k]}" for k in KINDS) +
              f" (D = {inj['delay_msgs']}, published {inj['published']})")
        print(f"  receiver E2E {got}, expected {want}; stale {stale_got} (expected {stale})")
        for k in want:  # exact: lockstep over loopback is deterministic and loses nothing
            if got[k] != want[k]:
                bad.append(f"{name}: e2e {k} {got[k]} != {want[k]}")
        rej = sum(want[k] for k in ("repeated", "wrong_sequence", "wrong_crc"))
        if rx_link["rejected"] != rej:
            bad.append(f"{name}: rejected {rx_link['rejected']} != {rej}")
        if sum(e.values()) != inj["published"]:  # every unit sent was classified once
            bad.append(f"{name}: classified {sum(e.values())} != published {inj['published']}")
        if stale_got != stale:
            bad.append(f"{name}: {stale_name} {stale_got} != {stale}")
        for k in KINDS:  # the test cannot pass with injection inert
            if inj[k] < min_events:
                bad.append(f"{name}: only {inj[k]} {k} events (want >= {min_events})")
    if c["lockstep_resends"] != resends_total:
        bad.append(f"controller lockstep_resends {c['lockstep_resends']} != {resends_total}")
    # serve answers a re-sent command it has applied (its answer was lost) with the same state
    if s["commands_repeated"] != state_resends:
        bad.append(f"sim commands_repeated {s['commands_repeated']} != {state_resends}")
    if c["watchdog_events"] != 0 or c["fault_bits"] != 0:
        bad.append(f"controller watchdog {c['watchdog_events']}, fault bits {c['fault_bits']}")
    return bad


if __name__ == "__main__":
    if len(sys.argv) == 2 and sys.argv[1] == "--table":
        for d in (3, 12, 13, 14, 15):
            for k in KINDS:
                print(d, k, *one_event(k, d))
        sys.exit(0)
    problems = check(sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 3)
    if problems:
        print("FAIL: " + "; ".join(problems))
        sys.exit(1)
    print("model: every count as expected")
