#!/usr/bin/env bash
# Guest instructions per frame of the aarch64 build of the estimator core, under qemu-user, for
# comparing changes (n = 1000, m = 2, 640x480 masks, the default EstimatorConfig).
#
# qemu-user-static 7.2 (Debian 12) is built without TCG plugin support (no -plugin, no libinsn.so),
# so this counts from qemu's own logs: `-d in_asm` gives the guest instructions of every translated
# block, `-d exec,nochain` logs every execution of a block; their product summed is the number of
# guest instructions executed. Two runs of `bench_estimator --count-frames F` differ only by the
# extra estimates; the difference divided by the extra frames is the per-frame count, set-up excluded.
#
#   scripts/count-instructions-aarch64.sh [BUILD_DIR]   (default build/aarch64, the preset's)
#   F1, F2: frame counts of the two runs (default 2 and 6)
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
  qemu-aarch64-static -L / -d in_asm,exec,nochain "$bench" --count-frames "$1" 2>&1 >/dev/null |
    /usr/bin/python3 -c '
import re, sys
sizes = {}      # guest pc of a block -> its instruction count
pc = None
total = 0
insn = re.compile(r"^0x([0-9a-f]+):\s")
trace = re.compile(r"^Trace \d+: 0x[0-9a-f]+ \[[0-9a-f]+/([0-9a-f]+)/")
for line in sys.stdin:
    if line.startswith("Trace"):
        m = trace.match(line)
        if m:
            total += sizes.get(int(m.group(1), 16), 0)
        pc = None
    elif line.startswith("IN:"):
        pc = -1
    elif pc is not None:
        m = insn.match(line)
        if m:
            if pc == -1:
                pc = int(m.group(1), 16)
                sizes[pc] = 0
            sizes[pc] += 1
        elif not line.strip():
            pc = None
print(total)
'
}
c1=$(count "$f1")
c2=$(count "$f2")
per_frame=$(( (c2 - c1) / (f2 - f1) ))
printf '{"target": "aarch64", "n": 1000, "m": 2, "frames": [%d, %d], "instructions": [%d, %d], "instructions_per_frame": %d}\n' \
  "$f1" "$f2" "$c1" "$c2" "$per_frame"
