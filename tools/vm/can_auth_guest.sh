# Guest side (busybox sh, in the CAN test VM or natively on a host with vcan) of
# tests/integration/test_vcan_auth_vm.sh, on $IFACE:
#   - a key of 32 random bytes, mode 0600, in $D/key (a copy in $OUT/key for the host's checks);
#   - for J = 1, 2, 3, 4: candump -d -L $IFACE > $OUT/candump_jJ.log (guest_lib.sh) while
#     $D/fd_link_pingpong "socketcan://$IFACE#auth=$D/key" $EXCHANGES --joints J, paced at 1 kHz,
#     runs (its output in $OUT/pingpong_jJ.txt);
#   - the second plant: host_sim serve and controller in lockstep on $D/$SCEN.ini for 1.5 s over
#     socketcan://$IFACE (outputs in $OUT/sp), and 0.5 s in a second host_sim serve for 0.3 s
#     ($OUT/sp2);
#   - on vcan1 set to classic CAN (mtu 16): opening 2 joints with #auth= (its output in
#     $OUT/refusal.txt: the one line saying the tag needs CAN FD frames).
# $OUT/auth.env: PINGPONG_RC_J1..4, SP2_RC, SP_CTL_RC, SP_SIM_RC, REFUSAL_RC. Exit status: 0 if every
# ping-pong passed. Environment: D (default /work), OUT, IFACE, EXCHANGES, SCEN.
set -u
D=${D:-/work}
. "$(dirname "$0")/guest_lib.sh"   # dump_start, dump_stop
rc=0
(umask 077; head -c 32 /dev/urandom > "$D/key")
cp "$D/key" "$OUT/key"
: > "$OUT/auth.env"
for j in 1 2 3 4; do
  dump_start "$OUT/candump_j$j.log"
  "$D/fd_link_pingpong" "socketcan://$IFACE#auth=$D/key" "$EXCHANGES" --joints "$j" --period-us 1000 \
    > "$OUT/pingpong_j$j.txt" 2>&1
  r=$?
  cat "$OUT/pingpong_j$j.txt"
  dump_stop
  echo "PINGPONG_RC_J$j=$r" >> "$OUT/auth.env"
  [ "$r" -eq 0 ] || rc=1
done
mkdir -p "$OUT/sp" "$OUT/sp2"
"$D/host_sim" serve --scenario "$D/$SCEN.ini" --link "socketcan://$IFACE" --mode lockstep \
  --duration 1.5 --out "$OUT/sp" --quiet > "$OUT/sp_sim.txt" 2>&1 &
spid=$!
"$D/controller" --scenario "$D/$SCEN.ini" --link "socketcan://$IFACE" --mode lockstep \
  --duration 1.5 --watchdog-periods 1000 --out "$OUT/sp" --quiet > "$OUT/sp_ctl.txt" 2>&1 &
cpid=$!
sleep 0.5
"$D/host_sim" serve --scenario "$D/$SCEN.ini" --link "socketcan://$IFACE" --mode lockstep \
  --duration 0.3 --out "$OUT/sp2" --quiet > "$OUT/sp2_sim.txt" 2>&1
echo "SP2_RC=$?" >> "$OUT/auth.env"
wait "$cpid"
echo "SP_CTL_RC=$?" >> "$OUT/auth.env"
wait "$spid"
echo "SP_SIM_RC=$?" >> "$OUT/auth.env"
ip link add dev vcan1 type vcan && ip link set vcan1 mtu 16 && ip link set up vcan1
"$D/fd_link_pingpong" --open "socketcan://vcan1#auth=$D/key" 2 > "$OUT/refusal.txt" 2>&1
echo "REFUSAL_RC=$?" >> "$OUT/auth.env"
ip link del dev vcan1
exit "$rc"
