#!/usr/bin/env bash
# Benchmark of issue 2: fstack pack of the 19 cactus poses (../shared/data/cactus, PLY) into
# a stack, then fstack unpack of that stack to 19 PLY files. Target: under 0.5 s together.
# Prints the median of RUNS (default 11) runs, each timed as a whole.
# Usage: bench/cactus-pack-unpack.sh [DATA_DIR]
set -euo pipefail
data=${1:-$(dirname "$0")/../../shared/data}/cactus
bin=${SHELLSPLINE_BIN:-$(dirname "$0")/../build/bin}
runs=${RUNS:-11}
[ -d "$data" ] || { echo "$0: $data is missing" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
poses=()
for i in $(seq 0 18); do poses+=("$data/cactus$i.ply"); done

times=()
for ((r = 0; r < runs; r++)); do
  rm -rf "$work/out" && mkdir "$work/out"
  begin=$(date +%s.%N)
  "$bin/fstack" pack -q "${poses[@]}" > "$work/cactus.fs"
  "$bin/fstack" unpack -q "$work/cactus.fs" "$work/out/cactus-%02d.ply"
  end=$(date +%s.%N)
  times+=("$(awk -v a="$begin" -v b="$end" 'BEGIN {print b - a}')")
done
median=$(printf '%s\n' "${times[@]}" | sort -g | awk '{t[NR] = $1} END {print t[int((NR + 1) / 2)]}')
printf 'pack + unpack of 19 cactus poses: median %.3f s of %d runs (target < 0.5 s)\n' "$median" "$runs"
