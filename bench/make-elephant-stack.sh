#!/usr/bin/env bash
# Builds the 51-frame positions stack of the lta-encode benchmark from the three elephant
# gallop poses (../shared/data/elephant-gallop-loop1): keyframes 1, 9, 17 at times 0, 25, 50
# and, in between, the poses repeated in turn (frames that are not keyframes, as a spline's
# in-betweens would be). Usage: bench/make-elephant-stack.sh OUT.fs [DATA_DIR]
set -euo pipefail
out=${1:?usage: $0 OUT.fs [DATA_DIR]}
data=${2:-$(dirname "$0")/../../shared/data}/elephant-gallop-loop1
bin=${SHELLSPLINE_BIN:-$(dirname "$0")/../build/bin}
[ -d "$data" ] || { echo "$0: $data is missing" >&2; exit 1; }
poses=("$data/1_loop1.ply" "$data/9_loop1.ply" "$data/17_loop1.ply")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# pack_range FIRST LAST KEY: the poses for times FIRST..LAST, in turn, as one stack.
pack_range() {
  local times=() files=() t
  for ((t = $1; t <= $2; t++)); do
    times+=("$t")
    files+=("${poses[t % 3]}")
  done
  "$bin/fstack" pack -q $3 --at "$(IFS=,; echo "${times[*]}")" "${files[@]}" > "$tmp/$1.fs"
}
pack_range 0 0 ""
pack_range 1 24 --not-key
pack_range 25 25 ""
pack_range 26 49 --not-key
pack_range 50 50 ""
"$bin/fstack" cat -q "$tmp"/{0,1,25,26,50}.fs > "$out"
