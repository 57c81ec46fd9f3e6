# tests/integration/outcome_lib.sh - the skip and retry conventions of the integration scripts.
# Sourced (by lcm_lib.sh, vm_lib.sh, pil_lib.sh and the scripts that use no lib), not a test itself.
#   skip REASON...   the script cannot run here: prints the one line "<name>: SKIP: REASON" and
#                    exits 77 (automake's "skipped" status). tools/run_tests.sh counts it as
#                    skipped and lists the reason; under CI=true that fails the run unless
#                    tests/allow-skip.txt lists the script. 77 is not 0, so a caller that only
#                    looks at the exit status never takes a skip for a pass.
#   retry REASON...  called before each attempt after the first that the script needs: prints the
#                    one line "<name>: RETRY: REASON", REASON saying why the previous attempt
#                    failed. tools/run_tests.sh counts these lines and lists them; under CI=true a
#                    script that needed one fails the run unless tests/allow-retry.txt lists it.
# <name> is the script's file name without .sh. A script must not print "<name>: SKIP:" and exit
# 0: tools/run_tests.sh counts that as a failure.
skip() { echo "$(basename "$0" .sh): SKIP: $*"; exit 77; }
retry() { echo "$(basename "$0" .sh): RETRY: $*"; }
