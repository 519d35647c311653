#!/usr/bin/env bash
# Installs every Debian 12 package this project needs, host and cross. Idempotent: packages that
# are already installed are skipped, and apt is not touched when nothing is missing.
set -euo pipefail

host_packages=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev libembree-dev libopenexr-dev python3-imath libspectra-dev libsuitesparse-dev doctest-dev
  libtinygltf-dev nlohmann-json3-dev libstb-dev libtomlplusplus-dev libcli11-dev libbenchmark-dev
  libgpiod-dev gpiod
  crossbuild-essential-arm64 crossbuild-essential-armhf qemu-user-static
  clang-14 libclang-rt-14-dev
  python3-numpy python3-scipy python3-sklearn python3-matplotlib libopenblas0-pthread
  qemu-system-x86 qemu-system-arm busybox-static cpio kmod
  python3-liblo blender chromium
)
cross_packages=(
  libgpiod-dev:arm64 pkgconf:arm64 libgpiod-dev:armhf pkgconf:armhf
)

sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi

missing() {
  local p
  for p in "$@"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
      printf '%s\n' "$p"
    fi
  done
}

need_arch=0
for a in arm64 armhf; do
  if ! dpkg --print-foreign-architectures | grep -qx "$a"; then
    "${sudo_cmd[@]}" dpkg --add-architecture "$a"
    need_arch=1
  fi
done

mapfile -t todo_host < <(missing "${host_packages[@]}")
mapfile -t todo_cross < <(missing "${cross_packages[@]}")
# mocap-view's Node packages (view/package-lock.json), installed again only when the lock changed.
# The machine's Node.js and npm serve when present (a packaged nodejs that bundles npm conflicts
# with Debian's npm); Debian's are installed otherwise.
view_packages() {
  if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
    echo "setup: installing nodejs npm"
    "${sudo_cmd[@]}" apt-get update -q
    DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends nodejs npm
  fi
  if ! cmp -s view/package-lock.json view/node_modules/.mocap-installed-lock; then
    echo "setup: npm ci in view/"
    (cd view && npm ci --no-audit --no-fund --loglevel=error && cp package-lock.json node_modules/.mocap-installed-lock)
  fi
}
cd "$(dirname "$0")/.."

if [ "${#todo_host[@]}" -eq 0 ] && [ "${#todo_cross[@]}" -eq 0 ] && [ "$need_arch" -eq 0 ]; then
  view_packages
  echo "setup: all packages present"
  exit 0
fi

export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -q
if [ "${#todo_host[@]}" -gt 0 ]; then
  echo "setup: installing ${todo_host[*]}"
  "${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends "${todo_host[@]}"
fi
if [ "${#todo_cross[@]}" -gt 0 ]; then
  echo "setup: installing ${todo_cross[*]}"
  # --no-remove: multiarch must never remove host packages to satisfy a foreign one.
  "${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends --no-remove "${todo_cross[@]}"
fi
view_packages
echo "setup: done"
