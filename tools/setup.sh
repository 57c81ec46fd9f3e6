#!/usr/bin/env bash
# One-shot set-up for a fresh Debian 12 machine, called by `make` before anything is built.
#
#  1. Debian packages: checked with dpkg; installed with apt-get when running as root, otherwise
#     the one command to run is printed and the script exits 1.
#  2. Python: a virtual environment .venv with the pinned versions of tools/requirements.txt
#     and the tools package (robot-bench) installed editable from tools/
#     (LCM's lcm-gen, liblcm.a and headers come from the PyPI `lcm` wheel).
#  3. build/config.mk: the paths the Makefile needs (LCM prefix, Python), written last, so a
#     present config.mk means set-up finished.
#
# Idempotent and quiet when everything is present. Usage: tools/setup.sh [BUILD_DIR]
set -euo pipefail

top=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$top/build}
cd "$top"

# Every Debian package the project uses, and why.
apt_pkgs=(
  build-essential        # gcc, make, ar, readelf (binutils)
  pkg-config
  libcmocka-dev          # unit tests (tests/)
  libinih-dev            # scenario file parser (host_sim, controller)
  libsodium-dev          # authenticated LCM (crypto_auth, msgs/link/link_lcm.c, docs/security.md)
  libglib2.0-dev         # liblcm.a from the lcm wheel links against glib
  gcc-arm-none-eabi      # bare-metal Cortex-M4F cross-compile (make firmware-size)
  binutils-arm-none-eabi # arm-none-eabi-nm, arm-none-eabi-size (tools/firmware_check.sh, pil_size.py)
  libnewlib-arm-none-eabi
  qemu-system-arm        # the Cortex-M4F image on the emulated mps2-an386 board (make run-pil)
  clang                  # libFuzzer targets (make fuzz)
  libclang-rt-14-dev
  valgrind               # callgrind instruction counts (benchmarks), callgrind_annotate
  rt-tests               # cyclictest baseline (timing reports)
  iproute2               # ip: private network namespaces for LCM tests
  util-linux             # unshare, flock
  qemu-system-x86        # boots Debian's kernel to test real SocketCAN/vcan
  busybox-static         # the VM's initramfs userland
  can-utils              # candump inside the VM
  cpio                   # the VM's initramfs
  gzip
  xz-utils               # the VM kernel's modules, when compressed
  zstd
  kmod                   # modprobe, depmod: the VM's module list
  tar                    # the VM's result disk
  python3
  python3-venv
  bc                     # tests/integration/test_slcan_link.sh (wall time)
  # essential on Debian, listed so that tools/doctor.sh names only packages set-up installs
  bash
  coreutils
  libc-bin               # ldd (tools/vm/run.sh)
  mount                  # mount, umount (tests/integration/test_crash_output.sh)
  mawk
  sed
  grep
  findutils
  diffutils
  apt
  dpkg
)

missing=()
for p in "${apt_pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" -eq 0 ]; then
    echo "setup: installing Debian packages: ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  else
    echo "setup: missing Debian packages. Run this one command, then run make again:" >&2
    echo "  sudo apt-get install -y --no-install-recommends ${missing[*]}" >&2
    exit 1
  fi
fi

# Python venv with pinned packages; rebuilt when requirements.txt changes.
py=${PYTHON:-python3}
req=tools/requirements.txt
stamp=.venv/.requirements.sha256
want=$(sha256sum "$req" | cut -d' ' -f1)
if [ ! -x .venv/bin/python ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  echo "setup: creating .venv with the pinned packages of $req (first run takes about a minute)"
  rm -rf .venv
  "$py" -m venv .venv
  .venv/bin/pip install -q --disable-pip-version-check -r "$req"
  echo "$want" > "$stamp"
fi

# The tools package (tools/pyproject.toml, tools/robot_bench/): the robot-bench command, installed
# editable from this tree (pip fetches the build backend, setuptools, as for requirements.txt);
# re-installed when the venv's copy points at another tree.
rb_dir=$(.venv/bin/python -c 'import os, robot_bench; print(os.path.dirname(os.path.dirname(os.path.realpath(robot_bench.__file__))))' 2>/dev/null || true)
if [ "$rb_dir" != "$(realpath tools)" ] || [ ! -x .venv/bin/robot-bench ]; then
  echo "setup: installing the tools package (robot-bench) from tools/ into .venv (pip install -e)"
  .venv/bin/pip install -q --disable-pip-version-check --no-deps -e tools
fi

lcm_prefix=$(.venv/bin/python -c 'import lcm, os; print(os.path.dirname(os.path.dirname(lcm.__file__)))')
for f in "$lcm_prefix/bin/lcm-gen" "$lcm_prefix/lib/liblcm.a" "$lcm_prefix/include/lcm/lcm.h"; do
  [ -e "$f" ] || { echo "setup: the lcm wheel lacks $f" >&2; exit 1; }
done

mkdir -p "$build"
tmp=$(mktemp "$build/config.mk.XXXXXX")
cat > "$tmp" <<EOF
# Written by tools/setup.sh; delete to re-run set-up.
VENV_PY := $top/.venv/bin/python
LCM_PREFIX := $lcm_prefix
LCM_GEN := $lcm_prefix/bin/lcm-gen
LCM_CFLAGS := -isystem $lcm_prefix/include
# the LCM backend authenticates with libsodium (link_lcm.c): its flags ride with LCM's
SODIUM_LIBS := $(pkg-config --libs libsodium)
LCM_LIBS := $lcm_prefix/lib/liblcm.a $(pkg-config --libs glib-2.0) -lpthread $(pkg-config --libs libsodium)
INIH_CFLAGS := $(pkg-config --cflags inih)
INIH_LIBS := $(pkg-config --libs inih)
EOF
mv "$tmp" "$build/config.mk"
