#!/usr/bin/env bash
# Builds everything and runs every test: host release (all parts), the firmware for aarch64 and
# armhf under qemu-user, and a short libFuzzer run of each fuzz target. Stops at the first failure.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc)

bash scripts/setup-debian.sh

passed=0
failed=0
for preset in release aarch64 armhf; do
  echo "== ${preset}: configure, build, test"
  cmake --preset "${preset}" >/dev/null
  cmake --build --preset "${preset}" -j "${jobs}"
  log="build/${preset}/ctest-summary.log"
  ctest --preset "${preset}" -j "${jobs}" | tee "${log}"
  # "100% tests passed, 0 tests failed out of 98"
  read -r bad total < <(sed -nE 's/.* ([0-9]+) tests failed out of ([0-9]+)$/\1 \2/p' "${log}" | tail -n 1)
  passed=$((passed + total - bad))
  failed=$((failed + bad))
done

echo "== fuzz: short libFuzzer runs"
bash scripts/fuzz-smoke.sh

echo "all suites (release, aarch64, armhf; fuzz runs clean): ${passed} passed, ${failed} failed"
