#!/bin/sh
# The scikit-learn speed comparison at training size (not a test; the n = 300 agreement check is
# the CTest offline.sklearn_peer_small). Prints the peer script's JSON for each n.
# Usage: tests/bench/bench_lle_sklearn.sh BUILD_DIR [n ...]   (default n: 2000 5000)
set -eu
build=${1:?usage: bench_lle_sklearn.sh BUILD_DIR [n ...]}
shift
[ $# -gt 0 ] || set -- 2000 5000
here=$(cd "$(dirname "$0")/../.." && pwd)
for n in "$@"; do
  dir=$(mktemp -d)
  /usr/bin/python3 "$here/offline/peer/sklearn_peer.py" --export "$build/offline/mocap-peer-export" --n "$n" --dir "$dir"
  rm -rf "$dir"
done
