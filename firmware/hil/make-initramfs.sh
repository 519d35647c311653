#!/usr/bin/env bash
# Packs the HIL guest: busybox (static, for ARCH), the three modules of the pinned kernel, the
# guest init and helper library, and PAYLOAD_DIR copied to /payload (it must hold an executable
# run.sh plus whatever static ARCH binaries and data it uses -- e.g. mocapd, a blob, frames).
# Writes an uncompressed newc cpio to OUT (the kernel unpacks it faster than a gzip under TCG).
# Usage: make-initramfs.sh ARCH PAYLOAD_DIR OUT
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=hil-env.sh
. "$here/hil-env.sh"

[ $# -eq 3 ] || hil_die "usage: make-initramfs.sh ARCH PAYLOAD_DIR OUT"
arch=$1 payload=$2 out=$3
hil_check_arch "$arch"
[ -x "$payload/run.sh" ] || hil_die "$payload/run.sh: missing or not executable"

"$here/build-kernel-modules.sh" "$arch" > /dev/null
mods="$HIL_MODULES/$arch"

busybox_for() { # ARCH -> path of a static busybox for it
  if [ "$1" = amd64 ]; then
    echo /bin/busybox  # busybox-static on the (amd64) host
    return
  fi
  local dir="$HIL_CACHE/busybox-$1"
  if [ ! -x "$dir/bin/busybox" ]; then
    mkdir -p "$HIL_CACHE/debs"
    local deb
    deb=$(compgen -G "$HIL_CACHE/debs/busybox-static_*_$1.deb" | head -n 1 || true)
    if [ -z "$deb" ]; then
      # stdout is this function's result: apt's progress goes to stderr.
      local partial="$HIL_CACHE/debs/partial.$$"
      rm -rf "$partial" && mkdir -p "$partial"
      (cd "$partial" && apt-get download -q "busybox-static:$1" 2>&1 \
        | grep -v '^W: Download is performed unsandboxed' >&2) \
        || hil_die "apt-get download busybox-static:$1 failed"
      mv "$partial"/*.deb "$HIL_CACHE/debs/" && rm -rf "$partial"
      deb=$(compgen -G "$HIL_CACHE/debs/busybox-static_*_$1.deb" | head -n 1)
    fi
    rm -rf "$dir" && mkdir -p "$dir"
    dpkg -x "$deb" "$dir"
  fi
  echo "$dir/bin/busybox"
}

busybox=$(busybox_for "$arch")
file -L "$busybox" | grep -q 'statically linked' || hil_die "$busybox is not statically linked"

stage=$(mktemp -d "${TMPDIR:-/tmp}/hil-initramfs.XXXXXX")
trap 'rm -rf "$stage"' EXIT
mkdir -p "$stage"/{bin,dev,proc,sys,tmp,run,hil,lib/modules/hil,payload}
cp "$busybox" "$stage/bin/busybox"
cp "$mods/configfs.ko" "$mods/irq_sim.ko" "$mods/gpio-sim.ko" "$stage/lib/modules/hil/"
install -m 0755 "$here/guest/init" "$stage/init"
cp "$here/guest/lib.sh" "$stage/hil/lib.sh"
printf 'HIL_ARCH=%s\nHIL_KERNEL_ABI=%s\n' "$arch" "$HIL_KERNEL_ABI" > "$stage/hil/build.env"
cp -a "$payload/." "$stage/payload/"
# With /dev/console in the image the kernel hands init a console before devtmpfs is mounted, so
# even a failing first line of init is visible. Without mknod rights init redirects by itself.
mknod -m 600 "$stage/dev/console" c 5 1 2>/dev/null || true

mkdir -p "$(dirname "$out")"
(cd "$stage" && find . -mindepth 1 | LC_ALL=C sort | cpio -o -H newc --quiet -R 0:0) > "$out.tmp"
mv "$out.tmp" "$out"
echo "hil: $out ($(du -h "$out" | cut -f1), $arch)"
