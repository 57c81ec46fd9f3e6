"""The bare-metal image's record channel (UART1, firmware/port/mps2_an386/main.c: I, R, S lines)
-> ctl.csv (the Linux controller's columns and formats, firmware/port/linux/ctl_files.c: joints 3
and 4 and the CLIK's task-space columns when the I line says joints=N, N > 2) and
pil-stats.json; optionally compared with a replay script (tools/pil/pil_replay.c).

    robot-bench pil-records REC [--out DIR] [--compare SCRIPT] [--json OUT]

--compare: the image's u of every cycle against the harness app's (P lines, same period): counts
of bit-identical commands, the largest |du| and |du| / max(|u|, 1), the largest |u|, the first
period that differs and its |du|. Printed as one line, in the JSON with --json.
A truncated last line (the run stopped mid-record) is ignored. Exit 0, 1 when REC has no cycle.
Library use: parse(path) -> (info, records, stats).
"""
import json
import math
import os
import struct
import sys
from robot_bench import options

NAME = "pil-records"  # the subcommand (robot_bench/cli.py)

U32_NO_SEQ = 0xFFFFFFFF
TASK_MAX = 4  # APP_TASK_MAX (firmware/app/app.h)


def f32(hexbits):
    return struct.unpack("<f", struct.pack("<I", int(hexbits, 16)))[0]


def record_words(nj):
    """Words of an R line for nj joints (main.c: two for 1 and 2, then the task-space view of
    APP_TASK_MAX x 3 floats, the distance and the status beyond two)."""
    n = max(nj, 2)
    return 1 + 6 + 5 * n + (3 * TASK_MAX + 2 if n > 2 else 0) + 1


def parse_record(w, nj):
    """One R line's words -> a record dict (per joint lists of max(nj, 2) entries)."""
    n = max(nj, 2)
    v = w[1:]
    arr = lambda a: [f32(x) for x in v[6 + a * n:6 + (a + 1) * n]]  # noqa: E731
    r = {"period": int(v[0], 16), "cmd_seq": int(v[1], 16), "state_seq": int(v[2], 16),
         "missed": int(v[3], 16), "fault": int(v[4], 16), "flags": int(v[5], 16),
         "q_d": arr(0), "q": arr(1), "qd": arr(2), "u": arr(3),
         "u_bits": [int(x, 16) for x in v[6 + 3 * n:6 + 4 * n]],
         "mode": [int(x, 16) for x in v[6 + 4 * n:6 + 5 * n]], "clocks": int(v[-1], 16)}
    if n > 2:
        t = v[6 + 5 * n:-1]
        r["task"] = [f32(x) for x in t[:3 * TASK_MAX + 1]] + [int(t[-1], 16)]
    return r


def parse(path):
    info, recs, stats = {}, [], {}
    with open(path, "rb") as f:
        data = f.read().decode("ascii", "replace")
    lines = data.split("\n")
    if not data.endswith("\n"):
        lines = lines[:-1]  # the last line was cut
    for ln in lines:
        w = ln.split()
        if not w:
            continue
        if w[0] == "I":
            info.update(kv.split("=", 1) for kv in w[1:] if "=" in kv)
        elif w[0] in ("S", "M"):  # M: the meter's parts (meter=1), counters as S
            stats.update((k, int(v)) for k, v in (kv.split("=", 1) for kv in w[1:] if "=" in kv))
        elif w[0] == "R" and len(w) == record_words(int(info.get("joints", 2))):
            recs.append(parse_record(w, int(info.get("joints", 2))))
    return info, recs, stats


def g9(x):
    return "%.9g" % x


def ctl_header(n):
    """ctl.csv's header for a record of n (>= 2) joints: firmware/port/linux/ctl_files.c's."""
    h = ("t_s,q_d1_rad,q_d2_rad,qm1_rad,qm2_rad,qd1_rad_s,qd2_rad_s,u1,u2,mode1,mode2,fault,"
         "cycle,state_seq,fresh,missed")
    h += "".join(f",q_d{j}_rad,qm{j}_rad,qd{j}_rad_s,u{j},mode{j}" for j in range(3, n + 1))
    if n > 2:
        h += "".join(f",{c}{i}" for c in ("x_d", "x_c", "e_c") for i in range(1, TASK_MAX + 1))
        h += ",dist_c_m,clik_status"
    return h + "\n"


def ctl_row(k, r):
    """One ctl.csv row of a record, in the Linux controller's formats."""
    n = len(r["u"])
    seq = -1 if r["state_seq"] == U32_NO_SEQ else r["state_seq"]
    f = (["%.6g" % (r["period"] * 1e-3)] + [g9(r[a][j]) for a in ("q_d", "q", "qd", "u") for j in (0, 1)]
         + [str(r["mode"][0]), str(r["mode"][1]), str(r["fault"]), str(k), str(seq),
            str(r["flags"] & 1), str(r["missed"])])
    for j in range(2, n):
        f += [g9(r["q_d"][j]), g9(r["q"][j]), g9(r["qd"][j]), g9(r["u"][j]), str(r["mode"][j])]
    if n > 2:
        f += [g9(x) for x in r["task"][:-1]] + [str(r["task"][-1])]
    return ",".join(f) + "\n"


def write_ctl_csv(recs, path):
    with open(path, "w") as f:
        f.write(ctl_header(len(recs[0]["u"]) if recs else 2))
        for k, r in enumerate(recs):
            f.write(ctl_row(k, r))


def compare(recs, script):
    ref = {}
    with open(script) as f:
        for ln in f:
            if ln.startswith("P "):
                w = ln.split()
                n = (len(w) - 2) // 2  # P k u... m... (tools/pil/pil_replay.c)
                ref[int(w[1])] = ([int(x, 16) for x in w[2:2 + n]], [int(x) for x in w[2 + n:]])
    n = same = 0
    max_du = max_rel = max_u = 0.0
    first = first_du = None
    for r in recs:
        e = ref.get(r["period"])
        if e is None:
            continue
        n += 1
        n_j = len(e[0])
        ok = r["u_bits"][:n_j] == e[0] and r["mode"][:n_j] == e[1]
        same += ok
        for j in range(n_j):
            ue = f32("%08x" % e[0][j])
            du = abs(r["u"][j] - ue)
            max_u = max(max_u, abs(ue)) if math.isfinite(ue) else max_u
            if not ok and first is None:
                first, first_du = r["period"], du
            if math.isfinite(du):
                max_du = max(max_du, du)
                max_rel = max(max_rel, du / max(abs(ue), 1.0))
            else:
                max_du = max_rel = math.inf
    return {"compared": n, "identical": same, "max_abs_du": max_du, "max_rel_du": max_rel,
            "max_abs_u": max_u, "first_diff_period": first, "first_diff_du": first_du}


def main(argv=None):
    ap = options.parser(NAME, description=__doc__.splitlines()[0])
    ap.add_argument("rec")
    ap.add_argument("--out")
    ap.add_argument("--compare")
    ap.add_argument("--json")
    a = ap.parse_args(argv)
    info, recs, stats = parse(a.rec)
    if not recs:
        print(f"pil_records: no cycle record in {a.rec}", file=sys.stderr)
        return 1
    res = {"info": info, "stats": stats, "cycles_recorded": len(recs)}
    if recs:
        res["clocks_mean"] = sum(r["clocks"] for r in recs) / len(recs)
    if a.out:
        os.makedirs(a.out, exist_ok=True)
        write_ctl_csv(recs, os.path.join(a.out, "ctl.csv"))
        with open(os.path.join(a.out, "pil-stats.json"), "w") as f:
            json.dump(res, f, indent=1)
    if a.compare:
        c = compare(recs, a.compare)
        res["compare"] = c
        print(f"pil_records: {c['identical']}/{c['compared']} commands bit-identical, max |du| "
              f"{c['max_abs_du']:.3g} (max |u| {c['max_abs_u']:.3g}), first difference at period "
              f"{c['first_diff_period']} (|du| {c['first_diff_du']})")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(res, f, indent=1)
    return 0

