"""The bare-metal image's record channel (UART1, firmware/port/mps2_an386/main.c: I, R, S lines)
-> ctl.csv (the Linux controller's columns and formats, firmware/port/linux/ctl_run.h) and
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


def f32(hexbits):
    return struct.unpack("<f", struct.pack("<I", int(hexbits, 16)))[0]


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
        elif w[0] == "S":
            stats.update((k, int(v)) for k, v in (kv.split("=", 1) for kv in w[1:] if "=" in kv))
        elif w[0] == "R" and len(w) == 18:
            v = w[1:]
            recs.append({
                "period": int(v[0], 16), "cmd_seq": int(v[1], 16), "state_seq": int(v[2], 16),
                "missed": int(v[3], 16), "fault": int(v[4], 16), "flags": int(v[5], 16),
                "q_d": [f32(v[6]), f32(v[7])], "q": [f32(v[8]), f32(v[9])],
                "qd": [f32(v[10]), f32(v[11])], "u": [f32(v[12]), f32(v[13])],
                "u_bits": [int(v[12], 16), int(v[13], 16)],
                "mode": [int(v[14], 16), int(v[15], 16)], "clocks": int(v[16], 16)})
    return info, recs, stats


def g9(x):
    return "%.9g" % x


def write_ctl_csv(recs, path):
    with open(path, "w") as f:
        f.write("t_s,q_d1_rad,q_d2_rad,qm1_rad,qm2_rad,qd1_rad_s,qd2_rad_s,u1,u2,mode1,mode2,fault,"
                "cycle,state_seq,fresh,missed\n")
        for k, r in enumerate(recs):
            seq = -1 if r["state_seq"] == U32_NO_SEQ else r["state_seq"]
            f.write(",".join(["%.6g" % (r["period"] * 1e-3)] + [g9(x) for x in r["q_d"] + r["q"] + r["qd"] + r["u"]]
                             + [str(r["mode"][0]), str(r["mode"][1]), str(r["fault"]), str(k), str(seq),
                                str(r["flags"] & 1), str(r["missed"])]) + "\n")


def compare(recs, script):
    ref = {}
    with open(script) as f:
        for ln in f:
            if ln.startswith("P "):
                w = ln.split()
                ref[int(w[1])] = (int(w[2], 16), int(w[3], 16), int(w[4]), int(w[5]))
    n = same = 0
    max_du = max_rel = max_u = 0.0
    first = first_du = None
    for r in recs:
        e = ref.get(r["period"])
        if e is None:
            continue
        n += 1
        ok = r["u_bits"] == [e[0], e[1]] and r["mode"] == [e[2], e[3]]
        same += ok
        for j in range(2):
            ue = f32("%08x" % e[j])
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

