"""robot-bench: the one command of the host tools, in the shape of cantools / python-can: one entry
point, one module per subcommand (each with main(argv) -> exit status), the shared options in
robot_bench/options.py and one error exit (robot_bench/errors.py): a failure is one line on
stderr and a non-zero status, never a traceback.

usage: robot-bench SUBCOMMAND [OPTIONS...]     (robot-bench SUBCOMMAND --help: its options)
"""
import importlib
import sys

from robot_bench.errors import ToolError
from robot_bench.options import COMMAND
from robot_bench.version import version

# subcommand -> (module of robot_bench, one-line summary); `make help` prints this table
SUBCOMMANDS = {
    "run": ("run", "the main job: simulator + controller over a link, report in out/<run>/ (make run)"),
    "run-report": ("run_report", "a run folder's report.md: control result first, then timing"),
    "timing-report": ("timing_report", "the timing report of a run folder, cyclictest baseline (make report, make timing)"),
    "mcap": ("run_mcap", "a run folder as RUN/run.mcap for Foxglove / PlotJuggler (make mcap)"),
    "sweep": ("sweep", "gain sweep over a grid or random samples, pool or Dask (make sweep)"),
    "plots": ("plots", "the manual's figures from run logs, or every scenario (make plots)"),
    "faults": ("faults", "the fault-injection campaign (make faults)"),
    "bench": ("bench", "the benchmark suite (make bench)"),
    "plan-parking": ("plan_parking", "Problem 11.13: unicycle parking by Cartesian polynomials -> plan of primitives"),
    "plan-prm": ("plan_prm", "Problem 12.7: PRM for a planar manipulator -> plan of joint waypoints"),
    "plan-rrt": ("plan_rrt", "Problem 12.8: RRT for a unicycle with motion primitives -> plan of primitives"),
    "plan-wavefront": ("plan_wavefront", "Problem 12.13: wavefront navigation function on a grid -> plan of cells"),
    "plan-bench": ("plan_bench", "our planners against OMPL's PRM and RRT on 12.7 and 12.8 (make bench)"),
    "bench-check": ("bench_check", "instruction counts against tools/bench-baseline.json (make bench-check, bench-baseline)"),
    "mutants": ("mutants", "the mutation campaign of tests/mutants/mutants.toml (make mutants, mutants-sample)"),
    "torques": ("torques", "Problem 7.7: joint torques of the two-link arm along a trajectory with a tip force"),
    "conformance-doc": ("conformance_doc", "docs/conformance.md's measured figures from the tests' output"),
    "pil": ("run_pil", "processor in the loop: the firmware image in QEMU against a peer (make run-pil)"),
    "pil-size": ("pil_size", "the PIL images' flash, RAM and stack figures (make pil-size)"),
    "pil-client": ("pil_client", "the independent SLCAN client of the PIL image"),
    "pil-peer": ("pil_peer", "the replay peer of a PIL run"),
    "pil-records": ("pil_records", "decode a PIL run's records, compare with a script"),
    "can-vm-check": ("can_vm_check", "the checks of a CAN VM run folder (bus decode, CRC, counters, load)"),
    "can-decode": ("can_decode", "decode and check a candump -L log against msgs/robot.dbc"),
    "can-busload": ("can_busload", "bus-load figures of a candump -L log"),
    "canopen-dbc": ("canopen_dbc", "the DBC of the CANopen drives' profile, from their EDS (msgs/canopen/)"),
    "fd-dbc": ("fd_dbc", "the CAN FD database of the N-joint messages (msgs/robot_fd.dbc)"),
    "gen-fuzz-corpus": ("gen_fuzz_corpus", "write the fuzzers' seed corpus"),
    "gen-fixq-consts": ("gen_fixq_consts", "print the exact constants of firmware/core/fixq.h"),
    "gen-sincos-tab": ("gen_sincos_tab", "print host_sim/sincos_tab.h"),
    "xoshiro-ref": ("xoshiro_ref", "print the reference outputs of the xoshiro generator"),
}


def usage():
    w = max(len(n) for n in SUBCOMMANDS)
    lines = [f"usage: {COMMAND} SUBCOMMAND [OPTIONS...]   ({COMMAND} SUBCOMMAND --help: its options)",
             "", "subcommands:"]
    lines += [f"  {n:<{w}}  {s}" for n, (_, s) in SUBCOMMANDS.items()]
    return "\n".join(lines)


def dispatch(name, argv):
    """Runs subcommand NAME with ARGV: its exit status. A ToolError (robot_bench/errors.py) or any
    other failure is one line on stderr, prefixed with the module's LABEL (default `robot-bench
    NAME`): never a traceback."""
    label = f"{COMMAND} {name}"
    try:
        module = importlib.import_module(f"robot_bench.{SUBCOMMANDS[name][0]}")
        label = getattr(module, "LABEL", label)
        return module.main(argv) or 0
    except ToolError as e:
        print(f"{label}: {e.msg}", file=sys.stderr)
        return e.code
    except KeyboardInterrupt:
        print(f"{label}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 1
    except ImportError as e:
        print(f"{label}: a Python package is missing ({e}; tools/setup.sh installs them)",
              file=sys.stderr)
        return 2
    except Exception as e:  # noqa: BLE001 - the one exit: one line, never a traceback
        print(f"{label}: internal error: {type(e).__name__}: {e}", file=sys.stderr)
        return 1


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(usage())
        return 0 if argv else 2
    if argv[0] == "--version":
        print(version(COMMAND))
        return 0
    if argv[0] not in SUBCOMMANDS:
        print(f"{COMMAND}: error: unknown subcommand '{argv[0]}' ({COMMAND} --help: the list)",
              file=sys.stderr)
        return 2
    return dispatch(argv[0], argv[1:])

if __name__ == "__main__":
    sys.exit(main())
