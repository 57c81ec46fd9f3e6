#!/usr/bin/env bash
# Runs a guest script inside a throw-away QEMU VM (Debian's kernel, TCG) that has real SocketCAN:
# can, can-raw, can-dev and vcan loaded and vcan0 up. For hosts whose kernel has no CAN support.
# Full description, timing and examples: docs/vcan-vm.md.
#
#   tools/vm/run.sh --script GUEST_SCRIPT --out HOSTDIR [--file HOSTPATH[:GUESTPATH]]...
#                   [--timeout S] [--mem 512M] [--smp N] [--module NAME]... [--env NAME=VALUE]...
#                   [--out-size 64M]
#
#   --file      copies a host file or directory into the guest, at GUESTPATH (absolute) or, by
#               default, /work/<basename>. Dynamic ELF files get their shared libraries (ldd) too,
#               but static binaries (gcc -static) are the simple, robust choice. HOSTPATH must not
#               contain ':'.
#   --script    a host shell script run in the guest as `sh /vm/script` (tools/vm/guest_lib.sh beside
#               it as /vm/guest_lib.sh), cwd /work, with busybox,
#               candump/cansend/cangen, iproute2's ip and the --env variables; OUT=/out and VM=1.
#               Whatever it writes under $OUT comes back to HOSTDIR.
#   --out       host directory (created) that receives the guest's $OUT and console.log.
#   --timeout   seconds for the whole VM run, boot included (default 120); on expiry qemu is killed.
#   --mem/--smp guest memory (default 512M) and vCPUs (default 1).
#   --module    extra kernel module to load (dependencies resolved), e.g. can-bcm, can-gw, vxcan.
#   --env       variable exported to the guest script (value must not contain a newline).
#   --out-size  size of the result disk (default 64M; sparse on the host).
#
# Results come back on a second virtual disk, not through the console: the guest writes $OUT as a
# plain tar stream onto the raw virtio disk /dev/vda (no filesystem, no extra modules), and the
# host extracts it with tar. The console (ttyS0, streamed here prefixed with "  | " and saved to
# HOSTDIR/console.log) only carries the script's output and @@VM: progress markers.
#
# Exit status: the guest script's exit status; 124 if the timeout expired; 125 if the VM did not
# produce a result (setup failure in the guest, kernel panic, unreadable result disk); 2 on usage
# errors. Environment: ROBOT_BENCH_CACHE (default ~/.cache/robot-bench) holds the kernel and the
# cached base initramfs; VM_KERNEL_PKG picks a kernel package (see fetch_kernel.sh).
set -euo pipefail
export PATH=$PATH:/usr/sbin:/sbin

here=$(cd "$(dirname "$0")" && pwd)
usage() { sed -n '6,9p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
die() { echo "vm: $1" >&2; exit "${2:-125}"; }

files=() modules=() envs=()
script='' out='' timeout_s=120 mem=512M smp=1 out_size=64M
while [ $# -gt 0 ]; do
  case $1 in
    --file) files+=("${2:?}"); shift 2 ;;
    --script) script=${2:?}; shift 2 ;;
    --out) out=${2:?}; shift 2 ;;
    --timeout) timeout_s=${2:?}; shift 2 ;;
    --mem) mem=${2:?}; shift 2 ;;
    --smp) smp=${2:?}; shift 2 ;;
    --module) modules+=("${2:?}"); shift 2 ;;
    --env) envs+=("${2:?}"); shift 2 ;;
    --out-size) out_size=${2:?}; shift 2 ;;
    -h|--help) usage ;;
    *) echo "vm: unknown argument $1" >&2; usage ;;
  esac
done
[ -n "$script" ] && [ -n "$out" ] || usage
[ -f "$script" ] || die "no such guest script: $script" 2
[[ $timeout_s =~ ^[0-9]+$ ]] || die "--timeout wants whole seconds, got $timeout_s" 2
for t in qemu-system-x86_64 busybox candump cpio gzip modprobe; do
  command -v "$t" >/dev/null || die "$t not found (Debian packages: see tools/setup.sh)" 2
done

kvars=$("$here/fetch_kernel.sh") || die "could not fetch a kernel (see the message above)"
eval "$kvars"
cache=${ROBOT_BENCH_CACHE:-$HOME/.cache/robot-bench}

mkdir -p "$out"
out=$(cd "$out" && pwd)
work=$(mktemp -d "${TMPDIR:-/tmp}/vm-run.XXXXXX")
qpid=''
cleanup() {
  [ -n "$qpid" ] && kill "$qpid" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
trap 'exit 143' TERM INT HUP   # so that cleanup (kill qemu, remove $work) runs on a signal too

# copy_with_libs SRC DESTROOT GUESTPATH: the file, and for a dynamic ELF its ldd closure.
copy_with_libs() {
  local src=$1 root=$2 dst=$3 lib
  mkdir -p "$root$(dirname "$dst")"
  cp -a "$src" "$root$dst"
  [ -f "$src" ] || return 0
  # ldd prints "name => /path (addr)" and the interpreter as "/lib64/ld-linux... (addr)".
  for lib in $(ldd "$src" 2>/dev/null | awk '$2 == "=>" && $3 ~ /^\// {print $3} $1 ~ /^\// {print $1}'); do
    [ -e "$root$lib" ] && continue
    mkdir -p "$root$(dirname "$lib")"
    cp -L "$lib" "$root$lib"
  done
}

# ------------------------------------------------------------- base initramfs (cached)
# Modules in insmod order, duplicates removed: CAN and vcan, virtio disk for the results, extras.
want_mods=(can can-raw vcan virtio_pci virtio_blk "${modules[@]}")
modlist=$(modprobe -d "${VM_MODULES%/lib/modules/*}" -S "$VM_KVER" --show-depends -a "${want_mods[@]}" \
          | awk '$1 == "insmod" && !seen[$2]++ {print $2}') || die "unknown module in: ${want_mods[*]}" 2
tools=(/usr/bin/candump /usr/bin/cansend /usr/bin/cangen /sbin/ip)
key=$( { echo "$VM_KVER $VM_PKG_VERSION"; echo "$modlist"; cat "$here/init.sh" "$0";
         sha256sum "$(command -v busybox)" "${tools[@]}"; } | sha256sum | cut -c1-16)
base="$cache/initramfs/base-$key.cpio.gz"
if [ ! -s "$base" ]; then
  echo "vm: building base initramfs ($VM_KVER, $(echo "$modlist" | wc -l) modules)"
  root="$work/base"
  mkdir -p "$root/bin" "$root/etc/vm" "$root/lib/modules"
  cp "$(command -v busybox)" "$root/bin/busybox"
  case $(ldd "$root/bin/busybox" 2>&1 || true) in
    *"not a dynamic"*) ;;
    *) die "busybox must be static (Debian package busybox-static)" 2 ;;
  esac
  install -m 755 "$here/init.sh" "$root/init"
  : > "$root/etc/vm/modules"
  while read -r m; do
    [ -n "$m" ] || continue
    g=/lib/modules/$VM_KVER/${m#"$VM_MODULES"/}
    case $m in
      *.ko.xz) mkdir -p "$root$(dirname "$g")"; xz -dc "$m" > "$root${g%.xz}"; g=${g%.xz} ;;
      *.ko.zst) mkdir -p "$root$(dirname "$g")"; zstd -qdc "$m" > "$root${g%.zst}"; g=${g%.zst} ;;
      *) mkdir -p "$root$(dirname "$g")"; cp "$m" "$root$g" ;;
    esac
    echo "$g" >> "$root/etc/vm/modules"
  done <<< "$modlist"
  # iproute2's ip, because busybox's cannot be relied on for `type vcan` across versions. In
  # /usr/local/bin, which comes first in the guest's PATH, ahead of the busybox applets.
  for t in "${tools[@]}"; do copy_with_libs "$t" "$root" "/usr/local/bin/$(basename "$t")"; done
  mkdir -p "$cache/initramfs"
  (cd "$root" && find . -mindepth 1 | LC_ALL=C sort | cpio -o -H newc -R 0:0 --quiet | gzip -1) \
    > "$base.tmp.$$"
  mv "$base.tmp.$$" "$base"
  # Old bases (another kernel, an edited run.sh/init.sh) are rebuilt in a second if needed again.
  find "$cache/initramfs" -name 'base-*.cpio.gz' ! -newer "$base" ! -name "$(basename "$base")" \
    -mmin +60 -delete 2>/dev/null || true
fi

# ------------------------------------------------------------- per-run initramfs: files + script
root="$work/user"
mkdir -p "$root/vm" "$root/work" "$root/out"
cp "$script" "$root/vm/script"
cp "$here/guest_lib.sh" "$root/vm/guest_lib.sh"   # the guest scripts' shared functions
: > "$root/vm/env"
for e in "${envs[@]}"; do
  [[ $e =~ ^[A-Za-z_][A-Za-z0-9_]*= ]] || die "--env wants NAME=VALUE, got $e" 2
  printf '%s=%q\n' "${e%%=*}" "${e#*=}" >> "$root/vm/env"
done
for f in "${files[@]}"; do
  src=${f%%:*}; dst=/work/$(basename "$src")
  [[ $f == *:* ]] && dst=${f#*:}
  [[ $dst == /* ]] || die "GUESTPATH must be absolute: $f" 2
  [ -e "$src" ] || die "no such file: $src" 2
  copy_with_libs "$src" "$root" "$dst"
done
(cd "$root" && find . -mindepth 1 | LC_ALL=C sort | cpio -o -H newc -R 0:0 --quiet | gzip -1) \
  > "$work/user.cpio.gz"
# The kernel unpacks concatenated compressed cpio archives in order, the later one on top.
cat "$base" "$work/user.cpio.gz" > "$work/initrd.gz"
truncate -s "$out_size" "$work/result.img"

# ------------------------------------------------------------- boot
flavour="PREEMPT_RT"; [ "$VM_FLAVOUR" = rt ] || flavour="no PREEMPT_RT"
echo "vm: booting kernel $VM_KVER ($flavour) under TCG, ${mem} RAM, $smp vCPU, timeout ${timeout_s} s ..."
console="$out/console.log"
: > "$console"
t_boot=$EPOCHREALTIME
# TCG: /dev/kvm exists on some hosts but a KVM guest hangs there at boot (docs/vcan-vm.md).
timeout -k 5 "$timeout_s" qemu-system-x86_64 -accel tcg -m "$mem" -smp "$smp" \
  -nodefaults -no-user-config -nographic -no-reboot -serial stdio -monitor none ${VM_QEMU_EXTRA:-} \
  -kernel "$VM_KERNEL" -initrd "$work/initrd.gz" -append "console=ttyS0 quiet panic=-1" \
  -drive "file=$work/result.img,format=raw,if=virtio" </dev/null >"$console" 2>&1 &
qpid=$!
# Stream the console as it grows; note the host time the guest script starts.
# SeaBIOS's terminal escapes are stripped from the stream (console.log keeps them).
# (sed -u: unbuffered, so the markers are seen, and timed, when the guest prints them.)
tail -s 0.1 -f --pid="$qpid" -n +1 "$console" 2>/dev/null | \
  sed -u -E $'s/\r//g; s/\x1b(\\[[?0-9;]*[a-zA-Z]|c)//g' | while IFS= read -r line; do
  case $line in
    @@VM:SCRIPT-START*) echo "$EPOCHREALTIME" > "$work/t_start"
                        echo "vm: guest up after $(awk -v a="$t_boot" -v b="$EPOCHREALTIME" \
                             'BEGIN{printf "%.1f", b - a}') s, ${line#@@VM:SCRIPT-START }" ;;
    @@VM:*) ;;
    *) printf '  | %s\n' "$line" ;;
  esac
done
set +e
wait "$qpid"; qrc=$?
set -e
qpid=''
t_end=$EPOCHREALTIME
clean=$(tr -d '\r' < "$console")
if [ "$qrc" -eq 124 ] || [ "$qrc" -eq 137 ]; then
  die "TIMEOUT: qemu killed after ${timeout_s} s (guest script did not finish); console: $console" 124
fi
[ "$qrc" -eq 0 ] || die "qemu failed with status $qrc; console: $console"
if fail=$(grep -m1 '^@@VM:SETUP-FAIL' <<< "$clean"); then
  die "guest set-up failed: ${fail#@@VM:SETUP-FAIL }; console: $console"
fi
end=$(grep -m1 '^@@VM:SCRIPT-END' <<< "$clean") || \
  die "guest script never finished (kernel panic or init died?); console: $console"
grep -q '^@@VM:OUT-OK' <<< "$clean" || die "guest could not write its results; console: $console"
tar -xf "$work/result.img" -C "$out" || die "result disk unreadable"
rc=$(cat "$out/.vm_exit_status" 2>/dev/null) || die "result disk has no .vm_exit_status"
rm -f "$out/.vm_exit_status"
[ "$rc" = "$(sed -E 's/.*rc=([0-9]+).*/\1/' <<< "$end")" ] || die "exit status mismatch: disk $rc, console $end"
secs=$(sed -E 's/.*secs=([0-9.]+).*/\1/' <<< "$end")
total=$(awk -v a="$t_boot" -v b="$t_end" 'BEGIN{printf "%.1f", b - a}')
boot=$(awk -v a="$t_boot" -v b="$(cat "$work/t_start" 2>/dev/null || echo "$t_end")" 'BEGIN{printf "%.1f", b - a}')
echo "vm: guest script exited $rc after $secs s (boot $boot s, whole VM $total s); results in $out"
exit "$rc"
