#!/usr/bin/env bash
# Builds gpio-sim and irq_sim as out-of-tree modules for the pinned Debian kernel (hil-env.sh),
# for amd64 and arm64, and collects per arch: vmlinuz (amd64 also its bare vmlinux), configfs.ko,
# irq_sim.ko, gpio-sim.ko in $HIL_MODULES/<arch>/. Debian builds its kernels without CONFIG_GPIO_SIM/CONFIG_IRQ_SIM, so
# both come from linux-source of the same version. Idempotent: each step leaves a stamp and is
# skipped when its outputs exist; a second run takes well under a second.
# Usage: build-kernel-modules.sh [ARCH...]   (default: amd64 arm64)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=hil-env.sh
. "$here/hil-env.sh"

arches=("$@")
[ "${#arches[@]}" -gt 0 ] || arches=(amd64 arm64)
for a in "${arches[@]}"; do hil_check_arch "$a"; done

abi=$HIL_KERNEL_ABI
ver=$HIL_KERNEL_VERSION
debs="$HIL_CACHE/debs"
mkdir -p "$debs" "$HIL_ROOT" "$HIL_MODULES"
# Two test runs (two build trees, two people) may share the cache: one builds, the other waits.
exec 9> "$HIL_CACHE/.lock"
flock 9

# Package name (with :arch where it is foreign) -> downloaded by exact version.
want=("linux-headers-$abi-common" "$HIL_KBUILD" "linux-source-6.1")
for a in "${arches[@]}"; do
  want+=("linux-image-$abi-$a-unsigned:$a" "linux-headers-$abi-$a:$a")
done

deb_file() { # name[:arch] -> path of its downloaded .deb (empty when absent)
  local name=${1%%:*}
  compgen -G "$debs/${name}_${ver}_*.deb" | head -n 1 || true
}

fetch=()
for p in "${want[@]}"; do
  [ -n "$(deb_file "$p")" ] || fetch+=("$p=$ver")
done
if [ "${#fetch[@]}" -gt 0 ]; then
  echo "hil: downloading ${fetch[*]}"
  # Into a scratch dir first, so that an interrupted download never leaves a truncated .deb
  # under the name that marks it as present.
  partial="$debs/partial.$$"
  rm -rf "$partial" && mkdir -p "$partial"
  (cd "$partial" && apt-get download -q "${fetch[@]}" 2>&1 | grep -v '^W: Download is performed unsandboxed' ) \
    || hil_die "apt-get download failed (is kernel $abi = $ver still on the mirror? see hil-env.sh)"
  mv "$partial"/*.deb "$debs/"
  rm -rf "$partial"
  for p in "${fetch[@]}"; do
    [ -n "$(deb_file "${p%%=*}")" ] || hil_die "apt-get download gave no .deb for $p"
  done
fi

# Everything is extracted into one private root, so the headers' relative links
# (scripts -> ../../lib/linux-kbuild-6.1/scripts) resolve to the extracted kbuild without
# installing it on the host.
for p in "${want[@]}"; do
  [ "$p" = linux-source-6.1 ] && continue
  stamp="$HIL_ROOT/.x-${p%%:*}"
  if [ ! -e "$stamp" ]; then
    case "$p" in
      linux-image-*)  # of ~4000 files only the kernel and configfs are used
        a=${p##*:}
        dpkg --fsys-tarfile "$(deb_file "$p")" | tar -x -C "$HIL_ROOT" "./boot/vmlinuz-$abi-$a" \
          "./lib/modules/$abi-$a/kernel/fs/configfs/configfs.ko" ;;
      *) dpkg -x "$(deb_file "$p")" "$HIL_ROOT" ;;
    esac
    touch "$stamp"
  fi
done
# The per-arch headers Makefile includes the common one by absolute path.
for a in "${arches[@]}"; do
  mk="$HIL_ROOT/usr/src/linux-headers-$abi-$a/Makefile"
  sed -i "s|^include /usr/src/|include $HIL_ROOT/usr/src/|" "$mk"
done

# Only three files of the source tarball are needed; extracting them takes ~10 s once.
src="$HIL_CACHE/$abi/src"
if [ ! -e "$src/.done" ]; then
  rm -rf "$src" && mkdir -p "$src"
  dpkg --fsys-tarfile "$(deb_file linux-source-6.1)" \
    | tar -xO ./usr/src/linux-source-6.1.tar.xz \
    | tar -xJ -C "$src" --strip-components=1 \
        linux-source-6.1/drivers/gpio/gpio-sim.c linux-source-6.1/drivers/gpio/gpiolib.h \
        linux-source-6.1/kernel/irq/irq_sim.c
  touch "$src/.done"
fi

for a in "${arches[@]}"; do
  out="$HIL_MODULES/$a"
  if [ -e "$out/.done" ]; then continue; fi
  kdir="$HIL_ROOT/usr/src/linux-headers-$abi-$a"
  build="$HIL_CACHE/$abi/build-$a"
  rm -rf "$build" "$out" && mkdir -p "$build" "$out"
  cp "$src/drivers/gpio/gpio-sim.c" "$src/drivers/gpio/gpiolib.h" "$build/"
  # irq_sim is built-in-only upstream: as a module it needs a licence (else its GPL exports are
  # refused), and irq_to_desc() is not exported, so dispatch through generic_handle_irq().
  sed -e 's/handle_simple_irq(irq_to_desc(irqnum));/generic_handle_irq(irqnum);/' \
    "$src/kernel/irq/irq_sim.c" > "$build/irq_sim.c"
  grep -q 'generic_handle_irq(irqnum);' "$build/irq_sim.c" \
    || hil_die "irq_sim.c: the handle_simple_irq(irq_to_desc()) call to patch was not found"
  printf '\n#include <linux/module.h>\nMODULE_LICENSE("GPL");\nMODULE_DESCRIPTION("Interrupt simulator (out of tree, for gpio-sim)");\n' \
    >> "$build/irq_sim.c"
  printf 'obj-m := irq_sim.o gpio-sim.o\n' > "$build/Kbuild"
  make_args=(-C "$kdir" M="$build" modules)
  if [ "$a" = arm64 ]; then make_args+=(ARCH=arm64 CROSS_COMPILE=aarch64-linux-gnu-); fi
  echo "hil: building gpio-sim and irq_sim for $a"
  make -s -j"$(nproc)" "${make_args[@]}" > "$build/make.log" 2>&1 \
    || { tail -n 30 "$build/make.log" >&2; hil_die "module build for $a failed (log: $build/make.log)"; }
  cp "$build/gpio-sim.ko" "$build/irq_sim.ko" "$out/"
  cp "$HIL_ROOT/lib/modules/$abi-$a/kernel/fs/configfs/configfs.ko" "$out/"
  # Debug info is 80% of a built module and only bloats the initramfs (configfs.ko keeps its
  # Debian signature: it is copied untouched).
  strip_tool="strip"
  if [ "$a" = arm64 ]; then strip_tool=aarch64-linux-gnu-strip; fi
  "$strip_tool" --strip-debug "$out/gpio-sim.ko" "$out/irq_sim.ko"
  cp "$HIL_ROOT/boot/vmlinuz-$abi-$a" "$out/vmlinuz"
  touch "$out/.done"
done
# amd64: qemu boots the bare ELF vmlinux through its PVH entry (Debian sets CONFIG_PVH), which
# skips the bzImage's xz decompressor -- ~10 s of a VM run under TCG.
for a in "${arches[@]}"; do
  out="$HIL_MODULES/$a"
  if [ "$a" != amd64 ] || [ -f "$out/vmlinux" ]; then continue; fi
  offset=$(grep -abo $'\xfd7zXZ\x00' "$out/vmlinuz" | head -n 1 | cut -d: -f1)
  [ -n "$offset" ] || hil_die "$out/vmlinuz: no xz payload (is CONFIG_KERNEL_XZ still set?)"
  tail -c +$((offset + 1)) "$out/vmlinuz" | xz -dc --single-stream > "$out/vmlinux.tmp" 2>/dev/null \
    || true  # the bzImage trailer after the xz stream makes xz complain; the ELF check decides
  file "$out/vmlinux.tmp" | grep -q 'ELF 64-bit LSB executable, x86-64' \
    || hil_die "$out/vmlinuz: the xz payload is not an x86-64 ELF vmlinux"
  mv "$out/vmlinux.tmp" "$out/vmlinux"
done
for a in "${arches[@]}"; do echo "hil: $a kernel and modules in $HIL_MODULES/$a"; done
