#!/usr/bin/env bash
# Benchmarks of issue 4 (LΘA splines) on the shared keyframe sets, conventions of
# ../shared/data/README.md. Prints one line per measurement: median wall time of RUNS runs,
# user time, peak memory, and the reconstruction's own summary line.
#   bench/lta_benchmarks.sh [cactus20|cactus170|elephant ...]   (default: cactus20 cactus170)
# Environment: BIN (default build/bin), DATA (default ../shared/data), RUNS (default 5),
# WORK (default a temporary folder), DEVICE (default auto), ELEPHANT_FRAMES (default 0:12:
# the keyframe at 0 and the frames it reconstructs; "all" for the whole K=50 spline).
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-build/bin}
DATA=${DATA:-../shared/data}
RUNS=${RUNS:-5}
DEVICE=${DEVICE:-auto}
export PATH="$(cd "$BIN" && pwd):$PATH"
export POCL_CACHE_DIR=${POCL_CACHE_DIR:-$PWD/build/pocl-cache}
WORK=${WORK:-$(mktemp -d)}
mkdir -p "$WORK"
[ -d "$DATA/cactus" ] || { echo "no shared data in $DATA: nothing to measure" >&2; exit 0; }

# measure NAME CMD...: RUNS runs of CMD (stdout to $WORK/NAME.out, stderr kept of the last),
# printing the median wall time, the median user time and the largest peak RSS.
measure() {
  local name=$1
  shift
  local walls=() users=() peak=0
  for _ in $(seq 1 "$RUNS"); do
    /usr/bin/time -f "%e %U %M" -o "$WORK/$name.time" "$@" > "$WORK/$name.out" 2> "$WORK/$name.err" || true
    read -r wall user rss < <(tail -1 "$WORK/$name.time")
    walls+=("$wall")
    users+=("$user")
    [ "$rss" -gt "$peak" ] && peak=$rss
  done
  local median_wall median_user
  median_wall=$(printf '%s\n' "${walls[@]}" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}')
  median_user=$(printf '%s\n' "${users[@]}" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}')
  printf '%-28s median %7.3f s wall, %7.3f s user, peak %6.0f MB over %d runs | %s\n' "$name" \
    "$median_wall" "$median_user" "$((peak / 1024))" "$RUNS" \
    "$(grep -h 'reconstructed\|spline:' "$WORK/$name.err" | tail -1 | sed 's/^[a-z-]*: //')"
}

cactus_keys() {  # cactus_keys OUT.fs POSE...: poses at 0, 10, 20, ... with the bottom fixed
  local out=$1
  shift
  local files=() times=() t=0
  for pose in "$@"; do
    files+=("$DATA/cactus/cactus$pose.ply")
    times+=("$t")
    t=$((t + 10))
  done
  fstack pack --at "$(IFS=,; echo "${times[*]}")" --fixed "$DATA/cactus/cactusBottomMask_indices.txt" \
    "${files[@]}" > "$out"
}

sets=("$@")
[ ${#sets[@]} -gt 0 ] || sets=(cactus20 cactus170)
for set in "${sets[@]}"; do
  case $set in
    cactus20)
      cactus_keys "$WORK/c20.fs" 5 0 13
      lta-encode "$WORK/c20.fs" > "$WORK/c20.lta"
      measure cactus20-spline-solve spline-solve --device "$DEVICE" --eta 1e-3 -o "$WORK/c20-spline.lta" "$WORK/c20.lta"
      measure cactus20-lta-reconstruct lta-reconstruct --device "$DEVICE" -o "$WORK/c20.out.fs" "$WORK/c20-spline.lta"
      ;;
    cactus170)
      cactus_keys "$WORK/c170.fs" $(seq 0 17)
      lta-encode "$WORK/c170.fs" > "$WORK/c170.lta"
      measure cactus170-spline-and-reconstruct bash -c \
        "spline-solve --device $DEVICE --eta 1e-3 '$WORK/c170.lta' | lta-reconstruct --device $DEVICE > '$WORK/c170.out.fs'"
      ;;
    elephant)
      E=$DATA/elephant-gallop-loop1
      fstack pack --at 0,25,50 "$E/1_loop1.ply" "$E/9_loop1.ply" "$E/17_loop1.ply" > "$WORK/elephant.fs"
      lta-encode "$WORK/elephant.fs" | spline-solve --eta 1e-3 > "$WORK/elephant-spline.lta"
      frames=${ELEPHANT_FRAMES:-0:12}
      if [ "$frames" = all ]; then
        cp "$WORK/elephant-spline.lta" "$WORK/elephant-part.lta"
      else
        fstack select --times "$frames" "$WORK/elephant-spline.lta" > "$WORK/elephant-part.lta"
      fi
      RUNS=1 measure elephant-lta-reconstruct lta-reconstruct --device "$DEVICE" -o "$WORK/elephant.out.fs" \
        "$WORK/elephant-part.lta"
      ;;
    *) echo "unknown benchmark '$set'" >&2; exit 2 ;;
  esac
done
