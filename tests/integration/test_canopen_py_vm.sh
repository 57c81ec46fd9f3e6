#!/usr/bin/env bash
# tier: long (48 s: a VM boot; the same python canopen bus tests run over SLCAN in make test,
# tests/py/test_canopen_drive.py)
# python canopen as the master of the simulated CiA 402 drives over REAL SocketCAN: the tests of
# tests/py/test_canopen_drive.py (python canopen 2.4.1's BaseNode402 with the shipped EDS, over
# SLCAN-over-TCP in `make test-unit`) run again with CANOPEN_SOCKETCAN=vcan0, that is python-can's
# socketcan interface and `host_sim serve --link canopen+socketcan://vcan0` (static, CAN-only:
# `make static-can`), natively where the host kernel has vcan, else in the QEMU/TCG VM (one boot;
# tools/vm/run.sh, docs/vcan-vm.md). The VM has no Python: tools/vm/py_bundle.py packs the
# interpreter running this script, the modules the test loads (standard library, pytest, canopen,
# python-can, cantools, robot_bench) into a 4 MB zip and the extension modules; guest side
# tools/vm/canopen_py_guest.sh. python-can sends its periodic SYNC and RPDOs (the enable phase) through
# the broadcast manager: the VM loads can-bcm.
# Checks: every bound is the test file's own, each stated in its docstring (per-cycle counts exact
# in lockstep, the RPDO deadline to the cycle, the heartbeat's EMCY no sooner than its consumer
# time, every object of the EDS read and written by SDO, the candump log decoded whole with the
# DBC and its bus load exact); here: pytest exits 0 with 7 passed, none skipped or failed.
# Figures printed: VM boot time, guest script time, the tests' own figures (start-up time to
# operation enabled, bus load, positions).
# Environment: BUILD_DIR (default build), VCAN_FORCE_VM=1 (the VM even where the host has vcan),
# VM_TIMEOUT (default 900 s). A missing prerequisite is a skip (vm_lib.sh: one line, exit 77).
set -euo pipefail
. "$(dirname "$0")/vm_lib.sh"
make --no-print-directory BUILD="$build" static-can >"$work/build.log" 2>&1 ||
  { tail -20 "$work/build.log"; fail "make static-can failed"; }
sim=$build/static/bin/host_sim
is_static "$sim" || fail "$sim is not static (it has a program interpreter)"
want=7  # the tests of test_canopen_drive.py that use the bus (all but the two file checks)
out=$work/out
mkdir -p "$out"
if vm_try_native vcanpy; then
  echo "$name: host kernel has vcan: running natively on $native_if"
  root=$work/root
  mkdir -p "$root/tests/py" "$root/build/bin" "$root/msgs" "$root/scenarios"
  cp tests/py/test_canopen_drive.py tests/py/conftest.py "$root/tests/py/"
  cp -r msgs/canopen "$root/msgs/"; cp scenarios/p8_12.ini "$root/scenarios/"; cp "$sim" "$root/build/bin/"
  ln -s "$top/.venv" "$root/.venv"
  TOP=$root IFACE=$native_if OUT=$out PYTHONPATH=$top/tools sh tools/vm/canopen_py_guest.sh \
    >"$work/run.log" 2>&1 || { cat "$work/run.log"; fail "pytest failed natively"; }
else
  vm_need_vm
  PYTHONPATH=$top/tools "$py" tools/vm/py_bundle.py "$work/py" --path tests/py --root tools \
    --pytest tests/py/test_canopen_drive.py can.interfaces.socketcan cantools canopen \
    >"$work/bundle.log" 2>&1 || { tail -5 "$work/bundle.log"; fail "tools/vm/py_bundle.py failed"; }
  tail -1 "$work/bundle.log"
  files=()
  while IFS=: read -r src dst; do files+=(--file "$src:/work/py/$dst"); done < "$work/py/files"
  for f in tests/py/test_canopen_drive.py tests/py/conftest.py msgs/canopen/robot_drive.eds \
           msgs/canopen/robot_drive.dbc scenarios/p8_12.ini; do
    files+=(--file "$f:/work/$f")
  done
  set +e
  tools/vm/run.sh "${files[@]}" --file "$sim:/work/build/bin/host_sim" \
    --script tools/vm/canopen_py_guest.sh --out "$out" --timeout "${VM_TIMEOUT:-900}" \
    --module can-bcm --mem 768M --out-size 256M --env PY=/work/py --env IFACE=vcan0 \
    >"$work/run.log" 2>&1
  rc=$?
  set -e
  [ "$rc" -eq 0 ] || { tail -40 "$work/run.log"; fail "guest script exited $rc"; }
  vm_times "$work/run.log"
  echo "$name: VM boot ${boot:-?} s, guest script ${script_s:-?} s"
fi
grep -E '^canopen:' "$out/pytest.log" || true
summary=$(tail -1 "$out/pytest.log")
echo "$name: pytest: $summary"
[[ $summary =~ ^=*\ *$want\ passed,\ 2\ deselected\ in ]] || fail "want $want passed, 2 deselected, nothing else: $summary"
echo "$name: PASS"
