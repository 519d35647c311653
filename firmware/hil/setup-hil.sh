#!/usr/bin/env bash
# Host prerequisites of the HIL tests, on top of scripts/setup-debian.sh (which installs the same
# packages; this script is the HIL tests' own check so that a partial machine gets a clear
# message or, as root, the missing packages). Then builds/caches the pinned kernel and modules.
# Usage: setup-hil.sh [ARCH...]   (default: amd64 arm64)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=hil-env.sh
. "$here/hil-env.sh"

arches=("$@")
[ "${#arches[@]}" -gt 0 ] || arches=(amd64 arm64)
for a in "${arches[@]}"; do hil_check_arch "$a"; done

need=(busybox-static cpio kmod file xz-utils python3 build-essential libgpiod-dev)
for a in "${arches[@]}"; do
  case "$a" in
    amd64) need+=(qemu-system-x86) ;;
    arm64) need+=(qemu-system-arm crossbuild-essential-arm64 libgpiod-dev:arm64) ;;
  esac
done

missing=()
for p in "${need[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if [ "${#missing[@]}" -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ]; then
    hil_die "missing host packages: ${missing[*]} (run scripts/setup-debian.sh, or this script as root)"
  fi
  for a in "${arches[@]}"; do
    if [ "$a" = arm64 ] && ! dpkg --print-foreign-architectures | grep -qx arm64; then
      dpkg --add-architecture arm64
    fi
  done
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q
  # --no-remove: a foreign-arch package must never remove host packages.
  apt-get install -y -q --no-install-recommends --no-remove "${missing[@]}"
fi

mkdir -p "$HIL_CACHE" 2>/dev/null || hil_die "cannot create cache $HIL_CACHE (set MOCAP_HIL_CACHE)"
"$here/build-kernel-modules.sh" "${arches[@]}"
