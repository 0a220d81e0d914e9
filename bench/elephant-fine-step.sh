#!/usr/bin/env bash
# Issue 4's elephant step: the fine level of Makefile.examples' multires-elephant50 (its
# prolongation and fine spline, made first where missing) reconstructed as in the pipeline,
# FRAMES_AT_ONCE frames at once. Prints lta-reconstruct's summary (ms per step: the frames'
# solve time over their Gauss-Newton steps), the wall time and the peak memory.
#   bench/elephant-fine-step.sh
# Environment: BIN (default build/bin), DATA (default ../shared/data), OUT (default
# /tmp/shellspline-bench: the pipeline's folder), FRAMES_AT_ONCE (default 1; 2 is the default
# of lta-reconstruct on two cores).
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-build/bin}
DATA=${DATA:-../shared/data}
OUT=${OUT:-/tmp/shellspline-bench}
FRAMES_AT_ONCE=${FRAMES_AT_ONCE:-1}
[ -d "$DATA/elephant-gallop-loop1" ] || { echo "no shared data in $DATA: nothing to measure" >&2; exit 0; }
dir=$OUT/elephant50
make -s -f Makefile.examples BIN="$BIN" DATA="$DATA" OUT="$OUT" "$dir/prolongated.fs" "$dir/fine-spline.lta"
out=$(mktemp "$dir/fine-step.XXXXXX.fs")
trap 'rm -f "$out" "$out.err"' EXIT
status=0
/usr/bin/time -f "wall %e s, user %U s, peak %M KB" "$BIN/lta-reconstruct" \
  --frames-at-once "$FRAMES_AT_ONCE" --init "$dir/prolongated.fs" --init-as candidate \
  "$dir/fine-spline.lta" -o "$out" 2> "$out.err" || status=$?
# Exit 4 names frames that did not converge (most of the elephant's stall on folds): a result.
[ "$status" = 0 ] || [ "$status" = 4 ] || { cat "$out.err" >&2; exit "$status"; }
grep -h "reconstructed\|^wall" "$out.err" | sed 's/^lta-reconstruct: //'
