/*
 * msgs/host/version.h - the version text of the C programs' --version (bin/controller, bin/host_sim,
 * bin/harness), worded as the Python tools' (tools/robot_bench/version.py): "PROG (robot-bench) VERSION".
 *
 * VERSION is the build's: the Makefile writes $(BUILD)/gen/version/bench_version.h
 * (`#define BENCH_VERSION "..."`, from `git describe --always --dirty`, or the VERSION file of
 * a release tarball, else "unknown"), rewriting it only when the text changes so that it does
 * not force rebuilds, and names it with -DBENCH_VERSION_FILE="bench_version.h". A build without
 * it (tools/fuzz.sh) reads "unknown".
 */
#ifndef MSGS_HOST_VERSION_H
#define MSGS_HOST_VERSION_H

#ifdef BENCH_VERSION_FILE
#include BENCH_VERSION_FILE
#endif
#ifndef BENCH_VERSION
#define BENCH_VERSION "unknown"
#endif

/* The --version line of program prog (a string literal), '\n' included. */
#define BENCH_VERSION_LINE(prog) prog " (robot-bench) " BENCH_VERSION "\n"

#endif /* MSGS_HOST_VERSION_H */
