# tests/integration/lcm_lib.sh - shared by the LCM process tests (sourced, not a test itself).
# Every test re-runs itself inside a private network namespace (unshare -n) with lo up +
# multicast and the 224.0.0.0/4 route on lo: the LCM traffic can never leave loopback.
# Environment: BUILD_DIR (default build): where bin/controller, bin/host_sim, bin/harness are.
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cd "$top"
build=${BUILD_DIR:-build}
B=$build/bin
URL='lcm://udpm://239.255.76.67:7667?ttl=0'
fail() { echo "$(basename "$0"): FAIL: $*"; exit 1; }
source "$top/tests/integration/outcome_lib.sh"   # skip (exit 77), retry
in_netns() { # re-exec the calling script inside a private network namespace
  if [ "${LCM_TEST_NETNS:-}" != 1 ]; then
    command -v unshare >/dev/null || skip "unshare not available"
    LCM_TEST_NETNS=1 exec unshare -n bash -c \
      'ip link set lo up multicast on && ip route add 224.0.0.0/4 dev lo && exec bash "$0" "$@"' \
      "$0" "$@" || skip "cannot create a network namespace (needs root or user namespaces)"
  fi
  # sanity: only lo exists here
  [ "$(ip -o link show | awk -F': ' '{print $2}' | tr '\n' ' ')" = "lo " ] || fail "not in a private namespace"
}
need_bins() { # up to date with the sources (make is incremental), so all three see the same code
  local san=; case $(basename "$build") in *san*) san=SAN=1 ;; esac  # build/san, build/x-san
  make --no-print-directory BUILD="$build" $san "$B/controller" "$B/host_sim" "$B/harness" >/dev/null ||
    fail "cannot build the binaries in $build"
}
json() { # json FILE PYTHON-EXPR(d)
  "$top/.venv/bin/python" -c "import json,sys; d=json.load(open(sys.argv[1])); print($2)" "$1"
}
wall_s() { # wall_s T0_NS: seconds since T0_NS (from `date +%s%N`), as S.mmm (bash arithmetic)
  local ms=$(( ($(date +%s%N) - $1) / 1000000 ))
  printf '%d.%03d' $((ms / 1000)) $((ms % 1000))
}
