# tests/integration/vm_lib.sh - shared by the SocketCAN tests that run natively where the host
# kernel has vcan and otherwise in the CAN test VM (tools/vm/run.sh): test_vcan_vm.sh,
# test_can_vm_run.sh, test_can_vm_inject.sh, the canopen ones. Sourced, not a test itself (as lcm_lib.sh).
# Sets: top (the repository root; the caller is cd'ed there), build (BUILD_DIR, default build),
# name (the calling script without .sh, the prefix of its messages), work (a fresh directory,
# removed at exit, with the native vcan interface if one was made), py (.venv's python, or
# python3), native_if ('' until vm_try_native makes one).
# Environment: BUILD_DIR, VCAN_FORCE_VM=1 (the VM even where the host has vcan).
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cd "$top"
build=${BUILD_DIR:-build}
name=$(basename "$0" .sh)
work=$(mktemp -d "${TMPDIR:-/tmp}/$name.XXXXXX")
native_if=''
cleanup() {
  [ -n "$native_if" ] && ip link del dev "$native_if" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "$name: FAIL: $*"; exit 1; }
# skip (a missing prerequisite: one line, exit 77; tools/run_tests.sh fails it under CI=true
# unless tests/allow-skip.txt lists the test), retry
source "$top/tests/integration/outcome_lib.sh"
py=python3; [ -x .venv/bin/python ] && py=.venv/bin/python

vm_try_native() { # vm_try_native IFNAME: status 0 with IFNAME made (type vcan), up and in
  # native_if (removed at exit) when the host kernel has vcan and VCAN_FORCE_VM is not 1; else 1
  if [ "${VCAN_FORCE_VM:-0}" != 1 ] && ip link add dev "$1" type vcan 2>/dev/null; then
    native_if=$1
    ip link set "$1" up
    return 0
  fi
  return 1
}
vm_need_vm() { # the VM's prerequisites (qemu, a kernel fetched or cached), else skip
  command -v qemu-system-x86_64 >/dev/null || skip "qemu-system-x86_64 missing (tools/setup.sh installs it)"
  tools/vm/fetch_kernel.sh >/dev/null || skip "no kernel for the VM (no network and nothing cached)"
}
vm_build_pingpong() { # vm_build_pingpong OUT: tests/msgs/link_pingpong.c static, CAN only
  # (-DLINK_NO_LCM; the link layer's sources from `make print-link-src LINK_NO_LCM=1`; libsodium
  # for the CAN tag of #auth=) into OUT, after the code generation; fails with one line
  make --no-print-directory BUILD="$build" "$build/gen/.stamp" >/dev/null || fail "code generation failed"
  # shellcheck disable=SC2046
  gcc -std=c99 -D_POSIX_C_SOURCE=200809L -D_DEFAULT_SOURCE -DLINK_NO_LCM -O2 -static -I. \
    -I"$build/gen/can" -o "$1" tests/msgs/link_pingpong.c \
    $(make --no-print-directory -s BUILD="$build" print-link-src LINK_NO_LCM=1) -lsodium -lm \
    || fail "cannot build tests/msgs/link_pingpong.c statically"
}
vm_times() { # sets boot and script_s (s) from the run log tools/vm/run.sh wrote (empty natively)
  boot=$(sed -nE 's/^vm: guest up after ([0-9.]+) s.*/\1/p' "$1" | head -1)
  script_s=$(sed -nE 's/^vm: guest script exited [0-9]+ after ([0-9.]+) s.*/\1/p' "$1" | head -1)
}
is_static() { # is_static FILE: status 0 when FILE is an ELF executable without a program
  # interpreter (linked -static). readelf is binutils' (build-essential; make doctor checks it):
  # a missing readelf is reported as that, never as "not static".
  local h
  command -v readelf >/dev/null || fail "readelf missing (apt-get install build-essential; make doctor)"
  h=$(readelf -lW "$1" 2>&1) || fail "readelf -l $1: $h"
  grep -q 'Elf file type is' <<<"$h" || fail "$1: not an ELF executable ($h)"
  ! grep -q 'Requesting program interpreter' <<<"$h"
}
canopen_host_pair() { # canopen_host_pair SCENARIO SIM_OUT CTL_OUT: host_sim serve (two CiA 402
  # drives) and the controller (their master) over canopen+slcan:// on a free local TCP port, in
  # lockstep, on the host: the reference the VM's runs are compared with; a failure is one line
  local port sp
  port=$("$py" -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
  mkdir -p "$2" "$3"
  "$build/bin/host_sim" serve --scenario "scenarios/$1.ini" --mode lockstep --duration 3600 --quiet \
    --link "canopen+slcan://tcp:127.0.0.1:$port?listen=1&wait_s=20" --out "$2" 2>"$2/sim.err" &
  sp=$!
  "$build/bin/controller" --scenario "scenarios/$1.ini" --mode lockstep --quiet \
    --link "canopen+slcan://tcp:127.0.0.1:$port?wait_s=20" --out "$3" 2>"$3/ctl.err" ||
    fail "$1 on the host over canopen+slcan: controller exit $?: $(tail -1 "$3/ctl.err")"
  sleep 0.2; kill -INT "$sp"; wait "$sp" || fail "$1 on the host over canopen+slcan: host_sim exit $?"
}
