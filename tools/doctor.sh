#!/usr/bin/env bash
# `make doctor`: is every external command that the Makefile's targets, tools/ and tests/ call
# present? One line per missing command, naming the Debian package that provides it (every package
# named here is in tools/setup.sh's list, which installs them); then one summary line.
#   tools/doctor.sh [--quiet]     --quiet: print nothing when all is present
# Also checks what is not a command but fails like one: busybox must be the static build (the VM's
# initramfs copies it alone), python3 must have the venv module, and the .venv of tools/setup.sh.
# Exit status: 0 all present, 1 something missing.
set -uo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
quiet=0
case ${1:-} in
  --quiet) quiet=1 ;;
  --version) echo "doctor (robot-bench) $(git -C "$top" describe --always --dirty 2>/dev/null || echo unknown)"; exit 0 ;;
  "") ;;
  *) echo "doctor: unknown argument '$1' (usage: tools/doctor.sh [--quiet])" >&2; exit 2 ;;
esac
export PATH=$PATH:/usr/sbin:/sbin   # modprobe, depmod

# command  Debian package  what uses it
tools=(
  "gcc              build-essential     every build"
  "make             build-essential     every build"
  "ar               build-essential     the static libraries (Makefile archive)"
  "readelf          build-essential     static-binary checks of the CAN VM tests (binutils)"
  "nm               build-essential     tests/py/test_bench.py (the laws libfw.a links; binutils)"
  "pkg-config       pkg-config          glib and inih flags (tools/setup.sh)"
  "bash             bash                every script; the Makefile's SHELL"
  "arm-none-eabi-gcc gcc-arm-none-eabi  make firmware-size (Cortex-M4F cross-compile), make pil-image"
  "arm-none-eabi-nm binutils-arm-none-eabi tools/firmware_check.sh (heap/stdio/.data symbols)"
  "arm-none-eabi-size binutils-arm-none-eabi make firmware-size, robot-bench pil-size"
  "qemu-system-arm  qemu-system-arm     make run-pil, tests/integration/test_pil_*.sh, tests/py/test_pil_client.py, make bench"
  "clang            clang               make fuzz, tests/integration/test_fuzz_short.sh"
  "valgrind         valgrind            make bench-sim, make bench-check (callgrind)"
  "callgrind_annotate valgrind          robot-bench bench, robot-bench bench-check (inclusive costs)"
  "cyclictest       rt-tests            make run's baseline, make timing, make report"
  "ip               iproute2            private network namespaces for LCM tests, make run"
  "unshare          util-linux          private network namespaces for LCM tests, make run"
  "flock            util-linux          tools/vm/fetch_kernel.sh (one download at a time)"
  "qemu-system-x86_64 qemu-system-x86   the CAN test VM (tools/vm/run.sh)"
  "ldd              libc-bin            tools/vm/run.sh (the shared libraries copied into the VM)"
  "truncate         coreutils           tools/vm/run.sh (the VM's result disk)"
  "sha256sum        coreutils           tools/setup.sh, tools/vm/run.sh (initramfs cache key)"
  "mount            mount               tests/integration/test_crash_output.sh (a tmpfs in a mount namespace)"
  "umount           mount               tests/integration/test_crash_output.sh"
  "busybox          busybox-static      the VM's initramfs userland"
  "candump          can-utils           candump logs in the VM"
  "cansend          can-utils           the VM's initramfs"
  "cangen           can-utils           the VM's initramfs"
  "cpio             cpio                the VM's initramfs"
  "gzip             gzip                the VM's initramfs"
  "xz               xz-utils            the VM kernel's compressed modules"
  "zstd             zstd                the VM kernel's compressed modules"
  "modprobe         kmod                the VM's module list"
  "depmod           kmod                tools/vm/fetch_kernel.sh"
  "apt-cache        apt                 tools/vm/fetch_kernel.sh (the kernel package)"
  "apt-get          apt                 tools/setup.sh, tools/vm/fetch_kernel.sh (apt-get download)"
  "dpkg             dpkg                tools/vm/fetch_kernel.sh (dpkg -x)"
  "dpkg-query       dpkg                tools/setup.sh (which packages are installed)"
  "tar              tar                 the VM's result disk"
  "python3          python3             tools/ and tests/py (through .venv)"
  "timeout          coreutils           tools/run_tests.sh"
  "awk              mawk                tools/ and tests/ scripts"
  "sed              sed                 tools/ and tests/ scripts"
  "grep             grep                tools/ and tests/ scripts"
  "find             findutils           the Makefile, tools/ scripts"
  "cmp              diffutils           tests/integration/test_lcm_cmd_inject.sh"
  "od               coreutils           tests/integration/test_bad_input.sh"
  "paste            coreutils           tools/run_tests.sh"
  "bc               bc                  tests/integration/test_slcan_link.sh (wall time)"
)
# Not required: git (tools/robot_bench/version.py and the Makefile's version header fall back to VERSION or
# "unknown" without it). Inside the CAN test VM the commands are busybox's (busybox-static above).

missing=0
say() { [ "$quiet" -eq 1 ] || echo "$@"; }
miss() { echo "doctor: $1" >&2; missing=$((missing + 1)); }
for row in "${tools[@]}"; do
  read -r cmd pkg why <<<"$row"
  command -v "$cmd" >/dev/null 2>&1 || miss "$cmd missing: apt-get install $pkg ($why)"
done
if command -v busybox >/dev/null 2>&1 && command -v readelf >/dev/null 2>&1 &&
   readelf -lW "$(command -v busybox)" 2>/dev/null | grep -q 'Requesting program interpreter'; then
  miss "busybox is dynamically linked: apt-get install busybox-static (the VM's initramfs copies it alone)"
fi
if command -v python3 >/dev/null 2>&1 && ! python3 -c 'import ensurepip, venv' 2>/dev/null; then
  miss "python3 has no venv module: apt-get install python3-venv (tools/setup.sh creates .venv)"
fi
if command -v pkg-config >/dev/null 2>&1 && ! pkg-config --exists libsodium; then
  miss "libsodium missing: apt-get install libsodium-dev (authenticated LCM, msgs/link/link_lcm.c)"
fi
if [ ! -x "$top/.venv/bin/python" ]; then
  miss ".venv missing: run make (tools/setup.sh creates it with tools/requirements.txt)"
elif ! "$top/.venv/bin/python" -c 'import lcm, os, sys
sys.exit(not all(os.access(os.path.join(lcm.LCM_BIN_DIR, b), os.X_OK) for b in ("lcm-gen", "lcm-logger")))' 2>/dev/null; then
  miss "the .venv's lcm wheel lacks lcm-gen or lcm-logger (make run LCMLOG=1): rm -rf .venv; make (tools/setup.sh)"
fi

n=${#tools[@]}
if [ "$missing" -eq 0 ]; then
  say "doctor: all $n commands present, busybox static, .venv ready"
  exit 0
fi
echo "doctor: $missing missing (as root: bash tools/setup.sh installs every package it names)" >&2
exit 1
