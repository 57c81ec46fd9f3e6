#!/usr/bin/env bash
# Command/state ping-pong over lcm:// through the link layer (tests/msgs/link_pingpong.c), inside
# private network namespaces so no packet can leave loopback:
#  1. a namespace with lo up, multicast on and a 224.0.0.0/4 route: 2000 exchanges must all be
#     E2E ok with the right contents, plus the repeated/corrupted fault injection; prints RTT
#     p50/p99 (no bound on RTT: this is a shared 2-core host, the figure is reported, not judged);
#     then 500 exchanges for each other joint count (1, 3, 4: joint_cmd_n_t / joint_state_n_t),
#     every field and every E2E status checked the same way;
#  2. a namespace with lo up but no multicast route: opening must fail with exit 2 and a message
#     naming both commands that fix it;
#  3. an unknown URL scheme and socketcan:// on this kernel fail with exit 2 and a clear message.
# Uses BUILD_DIR (set by tools/run_tests.sh) or build/.
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
cd "$top"
B=${BUILD_DIR:-build}
make --no-print-directory -s BUILD="$B" "$B/gen/.stamp" >/dev/null
cfg() { sed -n "s/^$1 := //p" build/config.mk; }
bin="$B/tests/msgs/link_pingpong"
mkdir -p "$(dirname "$bin")"
# shellcheck disable=SC2046
gcc -std=c99 -D_POSIX_C_SOURCE=200809L -D_DEFAULT_SOURCE -O2 -g -Wall -Wextra -Werror \
    -I. -I"$B/gen/lcm" -I"$B/gen/can" $(cfg LCM_CFLAGS) \
    tests/msgs/link_pingpong.c $(make --no-print-directory -s BUILD="$B" print-link-src) \
    -o "$bin" $(cfg LCM_LIBS) -lm

url='lcm://udpm://239.255.76.67:7667?ttl=0'
echo "--- ping-pong over $url (private netns with a loopback multicast route)"
unshare -n bash -c "ip link set lo up multicast on && ip route add 224.0.0.0/4 dev lo && '$bin' '$url' 2000"

# Every other joint count (link_open_joints; joint_cmd_n_t / joint_state_n_t on the same channels):
# 500 exchanges each, every field checked by the ping-pong, every state E2E ok.
for j in 1 3 4; do
  echo "--- ping-pong over $url, $j joints"
  unshare -n bash -c "ip link set lo up multicast on && ip route add 224.0.0.0/4 dev lo && '$bin' '$url' 500 --joints $j"
done

echo "--- no multicast route"
set +e
out=$(unshare -n bash -c "ip link set lo up && '$bin' --open '$url'" 2>/dev/null); rc=$?
set -e
echo "$out"
[ "$rc" -eq 2 ] || { echo "FAIL: exit $rc, want 2"; exit 1; }
grep -qF 'ip link set lo multicast on' <<<"$out" || { echo "FAIL: first command missing"; exit 1; }
grep -qF 'ip route add 224.0.0.0/4 dev lo' <<<"$out" || { echo "FAIL: second command missing"; exit 1; }

echo "--- unknown scheme and socketcan on this kernel"
set +e
out=$("$bin" --open 'tcp://x'); rc=$?
set -e
echo "$out"; [ "$rc" -eq 2 ] && grep -q 'unknown URL scheme' <<<"$out" || { echo FAIL; exit 1; }
set +e
out=$("$bin" --open 'socketcan://vcan0'); rc=$?
set -e
echo "$out"
[ "$rc" -eq 2 ] || { echo "FAIL: socketcan open exit $rc, want 2"; exit 1; }
if ! grep -q PF_CAN /proc/net/protocols 2>/dev/null && ! grep -qw CAN /proc/net/protocols 2>/dev/null; then
  grep -qF 'socketcan: this kernel has no CAN support (AF_CAN: Address family not supported' <<<"$out" \
    || { echo "FAIL: wrong message for a kernel without CAN"; exit 1; }
fi
echo "test_link_lcm: PASS"
