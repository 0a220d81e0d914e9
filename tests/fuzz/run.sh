#!/usr/bin/env bash
# Fuzzes the frame-stack reader: builds tests/fuzz with clang (libFuzzer, ASan, UBSan) in
# build-fuzz/ (the reader's sources only), seeds a corpus with stacks from the main build's
# `fstack generate` and lta-encode (build/bin, built when missing), and runs the
# fuzzer for SECONDS (default 60) on JOBS processes (default 1).
#   tests/fuzz/run.sh              # the bounded run CI does
#   tests/fuzz/run.sh 3600 2       # an hour on two cores; the corpus grows in build-fuzz/corpus
# Crashes are written to build-fuzz/crashes/; rerun one with
#   build-fuzz/tests/fuzz/fuzz_stack_reader build-fuzz/crashes/crash-...
set -euo pipefail
cd "$(dirname "$0")/../.."
seconds=${1:-60}
jobs=${2:-1}
build=build-fuzz

mkdir -p "$build"
log=$build/fuzz-build.log
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSHELLSPLINE_FUZZ=ON \
  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ > "$log" || { cat "$log" >&2; exit 1; }
cmake --build "$build" -j2 --target fuzz_stack_reader >> "$log" 2>&1 ||
  { tail -50 "$log" >&2; exit 1; }
# The seeds come from the main build's tools (built there when missing): under the fuzzing
# flags they would need the whole library compiled once more.
bin=build/bin
if [ ! -x "$bin/fstack" ] || [ ! -x "$bin/lta-encode" ]; then
  { cmake -S . -B build && cmake --build build -j2 --target fstack lta-encode; } >> "$log" 2>&1 ||
    { tail -50 "$log" >&2; exit 1; }
fi

# Seeds: each synthetic set, single frames of them, lta stacks, and a tiny tetrahedron.
seeds=$build/seeds
mkdir -p "$seeds" "$build/corpus" "$build/crashes"
export POCL_CACHE_DIR=$PWD/$build/pocl-cache ASAN_OPTIONS=detect_leaks=0
for set in ellipsoids hexagon bar; do
  "$bin/fstack" generate "$set" > "$seeds/$set.fs"
  "$bin/fstack" select -q 0 "$seeds/$set.fs" > "$seeds/$set-first.fs"
done
"$bin/lta-encode" -q --device cpu "$seeds/hexagon-first.fs" > "$seeds/hexagon-first.lta"
printf 'v 1 1 1\nv 1 -1 -1\nv -1 1 -1\nv -1 -1 1\nf 1 2 3\nf 1 4 2\nf 1 3 4\nf 2 4 3\n' > "$build/tet.obj"
"$bin/fstack" pack -q --at 0,3 "$build/tet.obj" "$build/tet.obj" > "$seeds/tetrahedron.fs"
"$bin/lta-encode" -q --device cpu "$seeds/tetrahedron.fs" > "$seeds/tetrahedron.lta"

echo "fuzz: ${seconds}s on $jobs job(s)" >&2
if [ "$jobs" -gt 1 ]; then
  parallel_flags=(-jobs="$jobs" -workers="$jobs")
else
  parallel_flags=()
fi
"$build/tests/fuzz/fuzz_stack_reader" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
  -max_len=65536 -print_final_stats=1 -artifact_prefix="$build/crashes/" "${parallel_flags[@]}" \
  "$build/corpus" "$seeds"
