"""robot-bench host tools, one package: `robot-bench SUBCOMMAND ...` (robot_bench/cli.py) or
`python -m robot_bench SUBCOMMAND ...`. Every subcommand is one module with main(argv) -> status;
the options they share (--build, --version) are robot_bench/options.py, the one error exit is
robot_bench/errors.py."""
