"""python -m robot_bench SUBCOMMAND ... (the same as the robot-bench command)."""
import sys

from robot_bench.cli import main

sys.exit(main())
