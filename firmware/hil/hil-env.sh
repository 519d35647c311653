# shellcheck shell=bash disable=SC2034  # sourced: the variables are used by the scripts
# Sourced by every HIL script: the one place where the Debian kernel is pinned.
# Debian keeps superseded kernels downloadable by exact version on the security mirror, so a pin
# keeps CI reproducible; when the pinned one disappears, bump both lines together (ABI and the
# source package version that built it: `apt-cache policy linux-image-<abi>-amd64-unsigned`).
HIL_KERNEL_ABI=6.1.0-59
HIL_KERNEL_VERSION=6.1.195-1
HIL_KBUILD=linux-kbuild-6.1

# Downloads, extracted packages and built modules live outside the repo so that a second run
# costs seconds and `git clean` never throws them away.
HIL_CACHE=${MOCAP_HIL_CACHE:-/var/cache/lle-mocap-hil}
HIL_ROOT="$HIL_CACHE/$HIL_KERNEL_ABI/root"
HIL_MODULES="$HIL_CACHE/$HIL_KERNEL_ABI/modules"

hil_die() { echo "hil: $*" >&2; exit 1; }

hil_check_arch() {
  case "$1" in
    amd64|arm64) ;;
    *) hil_die "unknown ARCH '$1' (expected amd64 or arm64)" ;;
  esac
}
