#!/usr/bin/env bash
# Builds everything and runs every test: host release (all parts), the firmware for aarch64 and
# armhf under qemu-user, and a short libFuzzer run of each fuzz target. Stops at the first failure.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc)

bash scripts/setup-debian.sh

for preset in release aarch64 armhf; do
  echo "== ${preset}: configure, build, test"
  cmake --preset "${preset}" >/dev/null
  cmake --build --preset "${preset}" -j "${jobs}"
  ctest --preset "${preset}" -j "${jobs}"
done

echo "== fuzz: short libFuzzer runs"
bash scripts/fuzz-smoke.sh
