#!/usr/bin/env bash
# same-frames.sh A B: succeeds when stacks A and B have bit-identical frames (same times, key
# flags and frame checksums from fstack info --json); their provenance may differ.
set -euo pipefail
frames() { fstack info --json "$1" | grep '"index"' | sed 's/, "extent".*//'; }
if ! diff <(frames "$1") <(frames "$2") > /dev/null; then
  echo "same-frames.sh: the frames of $1 and $2 differ" >&2
  exit 1
fi
