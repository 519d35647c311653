#!/usr/bin/env bash
# Guest instructions per frame of the aarch64 build of the estimator core, under qemu-user, for
# comparing changes (n = 1000, m = 2, 640x480 masks, the default EstimatorConfig).
#
# qemu-user-static 7.2 (Debian 12) is built without TCG plugin support (no -plugin, no libinsn.so),
# so this counts with `-singlestep -d nochain,exec`: one "Trace" log line per executed guest
# instruction. Two runs of `bench_estimator --count-frames F` differ only by the extra estimates;
# their difference divided by the extra frames is the per-frame count, set-up excluded.
#
#   scripts/count-instructions-aarch64.sh [BUILD_DIR]   (default build/aarch64, the preset's)
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build/aarch64}"
bench="$build/tests/bench/bench_estimator"
if [ ! -x "$bench" ]; then
  cmake --preset aarch64 >/dev/null
  cmake --build --preset aarch64 --target bench_estimator
  bench=build/aarch64/tests/bench/bench_estimator
fi
f1="${F1:-2}"
f2="${F2:-6}"
count() {
  qemu-aarch64-static -L / -singlestep -d nochain,exec "$bench" --count-frames "$1" 2>&1 >/dev/null | grep -c '^Trace'
}
c1=$(count "$f1")
c2=$(count "$f2")
per_frame=$(( (c2 - c1) / (f2 - f1) ))
printf '{"target": "aarch64", "n": 1000, "m": 2, "frames": [%d, %d], "instructions": [%d, %d], "instructions_per_frame": %d}\n' \
  "$f1" "$f2" "$c1" "$c2" "$per_frame"
