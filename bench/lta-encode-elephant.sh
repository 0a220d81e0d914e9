#!/usr/bin/env bash
# Benchmark of issue 2: lta-encode of 51 frames of the 169k-vertex elephant against the I/O
# floor, the time `cat` needs to read the input bytes plus writing as many bytes as the output
# has. Target: lta-encode within 2x of the floor on 2 cores.
#   bench/lta-encode-elephant.sh [DATA_DIR]
# Environment: RUNS (default 7), OUT_DIR (default /dev/shm if present, else $TMPDIR: where the
# outputs go; on this VM the cost of writing into the disk page cache varies by 10x between
# runs, tmpfs does not), DEVICES (default "auto cpu opencl").
# Runs are interleaved (floor, then each device, RUNS times); medians are reported.
set -euo pipefail
here=$(dirname "$0")
data=${1:-$here/../../shared/data}
bin=${SHELLSPLINE_BIN:-$here/../build/bin}
runs=${RUNS:-7}
devices=${DEVICES:-auto cpu opencl}
out_dir=${OUT_DIR:-$( [ -d /dev/shm ] && echo /dev/shm || echo "${TMPDIR:-/tmp}")}
work=$(mktemp -d)
out=$(mktemp -d "$out_dir/lta-bench.XXXXXX")
trap 'rm -rf "$work" "$out"' EXIT
export POCL_CACHE_DIR=${POCL_CACHE_DIR:-$here/../build/pocl-cache}
export SHELLSPLINE_BIN=$bin

# The input: 51 frames, keyframes at 0, 25, 50 (bench/make-elephant-stack.sh).
"$here/make-elephant-stack.sh" "$work/elephant51.fs" "$data"
"$bin/lta-encode" -q "$work/elephant51.fs" > "$out/reference.lta"
input_bytes=$(stat -c %s "$work/elephant51.fs")
output_bytes=$(stat -c %s "$out/reference.lta")
rm "$out/reference.lta"
cat "$work/elephant51.fs" > /dev/null  # in the page cache, as for every run

# seconds CMD...: wall-clock seconds of one run of CMD. The output file is removed after the
# clock stops: freeing 569 MB of tmpfs takes 0.1 s, which is neither reading nor writing (timed
# in both, it made every ratio look nearer 1).
seconds() {
  local begin end
  begin=$(date +%s.%N)
  "$@"
  end=$(date +%s.%N)
  rm -f "$out/out"
  awk -v a="$begin" -v b="$end" 'BEGIN {print b - a}'
}
floor() {
  cat "$work/elephant51.fs" > /dev/null
  # In cat's 128 KiB writes: `head -c` writes 4 KiB at a time, which took 0.48 s here against
  # 0.29 s, a floor too high by half.
  dd if=/dev/zero of="$out/out" bs=128K count="$output_bytes" iflag=count_bytes status=none
}
encode() {
  "$bin/lta-encode" -q --device "$1" "$work/elephant51.fs" > "$out/out"
}
median() { sort -g | awk '{t[NR] = $1} END {print t[int((NR + 1) / 2)]}'; }

declare -A samples
for ((r = 0; r < runs; r++)); do
  samples[floor]+="$(seconds floor) "
  for device in $devices; do samples[$device]+="$(seconds encode "$device") "; done
done
floor_median=$(tr ' ' '\n' <<< "${samples[floor]}" | grep . | median)
printf 'input %d bytes, output %d bytes, output in %s, %d runs\n' "$input_bytes" "$output_bytes" "$out_dir" "$runs"
printf '%-22s median %.3f s\n' "I/O floor (cat)" "$floor_median"
for device in $devices; do
  m=$(tr ' ' '\n' <<< "${samples[$device]}" | grep . | median)
  awk -v d="$device" -v m="$m" -v f="$floor_median" \
    'BEGIN {printf "lta-encode --device %-6s median %.3f s, %.1f frames/s, %.2fx the floor\n", d, m, 51 / m, m / f}'
done
