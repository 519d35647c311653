#!/usr/bin/env bash
# Boots the pinned Debian kernel for ARCH with INITRAMFS under qemu (TCG: there is no KVM on CI
# machines like this one) and returns the guest's verdict: 0 for "HIL-RESULT: PASS", 1 for a
# FAIL marker, 2 when the guest printed no marker (timeout, panic, qemu error). The console
# goes to stdout and, with a third argument, also to LOG.
# Usage: run-vm.sh ARCH INITRAMFS [LOG]
# env:   HIL_ICOUNT_SHIFT  guest clock: N (default 3) runs qemu with -icount shift=N,sleep=off:
#                          the guest clock advances 2^N ns per instruction executed and jumps to
#                          the next timer when the guest idles, so host load cannot stall guest
#                          time and idle waits cost no wall time; "off" gives plain TCG, where
#                          guest time is host time (README: a busy host then freezes the guest
#                          for milliseconds and a sampler can miss a pulse).
#        HIL_ICOUNT_SLEEP  on|off (default off): qemu's icount sleep option
#        HIL_KERNEL_ARGS (default "quiet"; empty shows the boot log), HIL_VM_TIMEOUT_S (default
#        240), HIL_VM_MEM (256M), HIL_QEMU_EXTRA (more qemu options)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=hil-env.sh
. "$here/hil-env.sh"

if [ $# -lt 2 ] || [ $# -gt 3 ]; then hil_die "usage: run-vm.sh ARCH INITRAMFS [LOG]"; fi
arch=$1 initramfs=$2 log=${3:-}
hil_check_arch "$arch"
[ -f "$initramfs" ] || hil_die "$initramfs: no such initramfs"
kernel="$HIL_MODULES/$arch/vmlinuz"
# The bare vmlinux (PVH entry) boots ~10 s faster under TCG than the xz-compressed bzImage.
if [ -f "$HIL_MODULES/$arch/vmlinux" ]; then kernel="$HIL_MODULES/$arch/vmlinux"; fi
[ -f "$kernel" ] || hil_die "$kernel missing: run build-kernel-modules.sh $arch"

# quiet keeps kernel messages from interleaving with the payload's JSON lines on the console.
# cryptomgr.notests: the boot-time self-tests of every crypto algorithm are ~6 s of a 12 s boot
# under TCG and test nothing this project uses.
append="panic=-1 cryptomgr.notests ${HIL_KERNEL_ARGS-quiet}"
case "$arch" in
  amd64) qemu=(qemu-system-x86_64 -M pc -cpu qemu64) console=ttyS0 ;;
  arm64) qemu=(qemu-system-aarch64 -M virt -cpu cortex-a53) console=ttyAMA0 ;;
esac
shift_n=${HIL_ICOUNT_SHIFT:-3}
if [ "$shift_n" != off ]; then
  case "$shift_n" in [0-9]|10) ;; *) hil_die "HIL_ICOUNT_SHIFT='$shift_n': expected 0..10 or off" ;; esac
  qemu+=(-icount "shift=$shift_n,sleep=${HIL_ICOUNT_SLEEP:-off}")
fi
# shellcheck disable=SC2206 # HIL_QEMU_EXTRA is a list of options by design.
qemu+=(${HIL_QEMU_EXTRA:-} -smp 1 -m "${HIL_VM_MEM:-256M}" -nographic -no-reboot -nic none
       -kernel "$kernel" -initrd "$initramfs" -append "console=$console $append")

if [ -z "$log" ]; then
  log=$(mktemp "${TMPDIR:-/tmp}/hil-console.XXXXXX")
  trap 'rm -f "$log"' EXIT
fi
rc=0
timeout -k 5 "${HIL_VM_TIMEOUT_S:-240}" "${qemu[@]}" < /dev/null 2>&1 | tr -d '\r' | tee "$log" \
  || rc=$?
# The marker may follow console noise on the same line; the first one printed is the verdict.
verdict=$(grep -o 'HIL-RESULT: [A-Z]*' "$log" | head -n 1 || true)
case "$verdict" in
  "HIL-RESULT: PASS") exit 0 ;;
  "HIL-RESULT: FAIL") exit 1 ;;
esac
echo "hil: no result marker from the $arch guest (qemu/timeout status $rc)" >&2
exit 2
