#!/usr/bin/env bash
# Builds the `fuzz` preset (clang-14, libFuzzer + ASan + UBSan) and runs each firmware fuzz target
# for FUZZ_SECONDS (default 60). Exits non-zero on any crash, leak or sanitizer report.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${FUZZ_SECONDS:-60}"
cmake --preset fuzz >/dev/null
cmake --build --preset fuzz --target fuzz_blob fuzz_preprocess fuzz_seed_blob
bin=build/fuzz/tests/fuzz
corpus=build/fuzz/fuzz-corpus
mkdir -p "$corpus/blob" "$corpus/preprocess"
"$bin/fuzz_seed_blob" "$corpus/blob/seed.blob" "$corpus/blob/seed_limb.blob"
# One 200x160 frame with a filled box, as a preprocess seed: m=1, threshold 1, then the sizes.
printf '\x00\x01\xc8\x00\xa0\x00\x00\x00\x00\x00\x00\xff\xff\x00' > "$corpus/preprocess/seed.bin"
status=0
for target in blob preprocess; do
  echo "== fuzz_$target for ${seconds}s"
  "$bin/fuzz_$target" -max_total_time="$seconds" -max_len=65536 -rss_limit_mb=2048 \
    -artifact_prefix="build/fuzz/fuzz_${target}-" "$corpus/$target" 2>&1 | tail -n 5 || status=1
done
exit $status
