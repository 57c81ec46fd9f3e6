"""A scenario file as the main job and its report read it: the numbers through `host_sim values`
(the C readers' own grammar), the words through configparser, the --set overrides over both."""
import configparser
import subprocess

from robot_bench.errors import die


# The numbers run.py needs: {name: (SECTION.KEY, default when the file does not set it)}; the
# defaults are the readers' (docs/scenario-format.md).
SCENARIO_NUMBERS = {
    "period_s": ("sim.period_s", 0.001), "duration_s": ("sim.duration_s", 1.0),
    "plane_angle_rad": ("controller.interaction.plane_angle_rad", 0.0),
    "p0_x_m": ("controller.interaction.p0_x_m", 0.0),
    "p0_y_m": ("controller.interaction.p0_y_m", 0.0),
    "path_len_m": ("controller.interaction.path_len_m", 0.0),
    "y_off_m": ("controller.interaction.y_off_m", 0.0),
    "f_d_n": ("controller.interaction.f_d_n", 0.0),
    # the operational-space laws' tip reference (8.15, 8.16): its end point
    "op_p0_x_m": ("controller.op.p0_x_m", 0.0), "op_p0_y_m": ("controller.op.p0_y_m", 0.0),
    "op_p1_x_m": ("controller.op.p1_x_m", 0.0), "op_p1_y_m": ("controller.op.p1_y_m", 0.0),
    # the visual servos (Chapter 10): the object's pose in the base frame and the desired
    # relative pose x_d,o (the camera is the end effector's frame: docs/camera.md)
    **{f"obj_{i}": (f"camera.obj_{k}", 0.0) for i, k in enumerate(
        ("x_m", "y_m", "z_m", "phi_rad"))},
    **{f"x_do_{i}": (f"controller.vis.x_do_{i + 1}", 0.0) for i in range(4)},
}


def set_args(sets):
    """The programs' arguments for the overrides: --set S for each."""
    return [x for s in sets for x in ("--set", s)]


def scenario_numbers(sim_bin, path, keys, sets=()):
    """The numbers of keys (SECTION.KEY) in the scenario file, None where the file does not set
    one, as `host_sim values` reads them: the scenario readers' own grammar (a C float, pi, A*pi,
    pi/B, A*pi/B; msgs/host/scenario_file.h), so the tools cannot read a value differently.
    A value that is not a number: one line, exit 2."""
    r = subprocess.run([sim_bin, "values", "--scenario", path] + set_args(sets) + list(keys),
                       capture_output=True, text=True, errors="replace")
    lines = r.stdout.split()
    if r.returncode != 0 or len(lines) != len(keys):
        die(f"bad scenario: {(r.stderr.strip().splitlines() or ['host_sim values failed'])[0]}")
    return [None if v == "-" else float(v) for v in lines]


def scenario_info(path, sim_bin, sets=()):
    """What the run and its summary need from the INI: plant kind, period, the controller.
    Numbers come from sim_bin (`host_sim values`), the words from configparser; the overrides
    (SECTION.KEY=VALUE, already checked by the readers) over both, split as the readers split
    them (msgs/host/scenario_file.h)."""
    cp = configparser.ConfigParser(inline_comment_prefixes=(";", "#"), strict=False)
    cp.read(path)
    for s in sets:
        sec_key, _, value = s.partition("=")
        sec, _, key = sec_key.rpartition(".")
        if not cp.has_section(sec.strip()):
            cp.add_section(sec.strip())
        cp.set(sec.strip(), key.strip(), value.strip())
    g = lambda sec, key, dflt: cp.get(sec, key, fallback=dflt).strip()
    got = scenario_numbers(sim_bin, path, [k for k, _ in SCENARIO_NUMBERS.values()], sets)
    num = {name: dflt if v is None else v
           for (name, (_, dflt)), v in zip(SCENARIO_NUMBERS.items(), got)}
    info = {"kind": g("plant", "kind", "arm2"), "drive": g("plant", "drive", "torque"),
            "plane": g("plant", "plane", "false").lower() in ("true", "1"),
            "period_s": num["period_s"], "duration_s": num["duration_s"],
            "has_controller": cp.has_section("controller"), "overrides": list(sets),
            "watchdog_periods": g("controller", "watchdog_periods", ""),
            "ctl": g("controller", "kind", "zero"),
            "joints": {"1": [1], "2": [2], "1,2": [1, 2], "both": [1, 2], "1,2,3": [1, 2, 3],
                       "1,2,3,4": [1, 2, 3, 4]}.get(
                g("controller", "joints", "none").replace(" ", ""), [])}
    info["plane_angle_rad"] = num["plane_angle_rad"]
    info["p0_m"] = (num["p0_x_m"], num["p0_y_m"])
    for k in ("path_len_m", "y_off_m", "f_d_n"):
        info[k] = num[k]
    # where the operational-space laws' tip reference ends (hold: p0; line: p1; an arc's end is
    # not computed here: None)
    path = g("controller.op", "path", "hold")
    info["op_tip_end_m"] = ((num["op_p0_x_m"], num["op_p0_y_m"]) if path == "hold" else
                            (num["op_p1_x_m"], num["op_p1_y_m"]) if path == "line" else None)
    info["obj_pose"] = [num[f"obj_{i}"] for i in range(4)]
    info["x_do"] = [num[f"x_do_{i}"] for i in range(4)]
    return info


def kind_label(info):
    k = info["kind"]
    if k == "arm2":
        k += f" ({info['drive']} drive{', plane' if info['plane'] else ''})"
    return k
