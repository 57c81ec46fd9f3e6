# Guest side (busybox sh, in the CAN test VM or natively on a host with vcan) of
# tests/integration/test_canopen_py_vm.sh: python canopen 2.4.1 (BaseNode402 with the shipped EDS)
# as the master of `host_sim serve --link canopen+socketcan://$IFACE` (two CiA 402 drives) over real
# SocketCAN, by running tests/py/test_canopen_drive.py with CANOPEN_SOCKETCAN=$IFACE: the tests of
# the drives over the bus (start-up and every object by SDO, torque and feedback with the candump
# log decoded by the DBC, RPDO deadline, heartbeat loss, bad input, quick stop and fault reset),
# not the two file checks (the EDS against bin/co_eds, the DBC against the EDS: no bus in them).
# Layout: $TOP/tests/py (the test and conftest.py), $TOP/msgs/canopen (EDS, DBC),
# $TOP/scenarios/p8_12.ini, $TOP/build/bin/host_sim (static); $PY the Python root (bin/python3,
# lib/python311.zip: tools/vm/py_bundle.py), unset natively (then .venv's python).
# Output: $OUT/pytest.log and $OUT/job.env (pytest's status). Exit status: pytest's.
set -u
TOP=${TOP:-/work}
cd "$TOP/tests/py" || exit 1
if [ -n "${PY:-}" ]; then
  export PYTHONHOME=$PY PYTHONDONTWRITEBYTECODE=1
  python=$PY/bin/python3
else
  python=$TOP/.venv/bin/python
fi
mkdir -p "$OUT"
CANOPEN_SOCKETCAN=$IFACE "$python" -m pytest -q -rs -p no:cacheprovider --basetemp="$OUT/pt" \
  -k 'not test_eds_is_the_tables and not test_dbc_is_generated' -s test_canopen_drive.py \
  > "$OUT/pytest.log" 2>&1
rc=$?
tail -40 "$OUT/pytest.log"
echo "pytest_rc=$rc" > "$OUT/job.env"
exit "$rc"
