#!/usr/bin/env bash
# CTest `blender` (label blender): mocapd records a short clip as BVH (with its JSON lines), Debian's
# Blender imports it headless and check_bvh_import.py compares the two. Exit 77 (CTest's skip)
# with the reason when Blender is not installed.
# usage: test_blender_bvh.sh MOCAPD FIXTURE WORK_DIR
set -euo pipefail
mocapd=$1 fixture=$2 work=$3
here=$(cd "${0%/*}" && pwd)

if ! command -v blender >/dev/null 2>&1; then
  echo "SKIP: blender is not installed (bash scripts/setup-debian.sh installs Debian's blender package)"
  exit 77
fi
rm -rf "$work"
"$fixture" "$work" 12
"$mocapd" --blob "$work/model.blob" --camera "files:$work/frames" --filter off --bvh "$work/motion.bvh" \
  > "$work/poses.jsonl"
blender -b --factory-startup --python-exit-code 1 --python "$here/check_bvh_import.py" -- \
  "$work/motion.bvh" "$work/poses.jsonl" 2>&1 | grep -E "check_bvh_import|Error|Traceback|^  " || true
# grep's filter hides Blender's banner; the verdict is Blender's exit code.
exit "${PIPESTATUS[0]}"
