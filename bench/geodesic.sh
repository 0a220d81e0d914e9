#!/usr/bin/env bash
# Geodesic benchmarks of issue 3 (docs/benchmarks.md): finger0 -> finger1, K = 4, base mask;
# cactus0 -> cactus5, K = 10, bottom mask; eta = 1e-3, tolerance 1e-8 of the initial gradient.
#   bench/geodesic.sh [finger|cactus] [runs]      (from the repository root, after building)
set -euo pipefail
cd "$(dirname "$0")/.."
case=${1:-finger}
runs=${2:-3}
data=../shared/data
# Passive OpenMP waiting: spinning barriers collapse on a shared, oversubscribed machine.
export PATH=$PWD/build/bin:$PATH POCL_CACHE_DIR=$PWD/build/pocl-cache OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
case $case in
  finger) fstack pack --at 0,4 --fixed $data/finger/fingerMask_indices.txt $data/finger/finger0.ply $data/finger/finger1.ply > "$work/keys.fs" ;;
  cactus) fstack pack --at 0,10 --fixed $data/cactus/cactusBottomMask_indices.txt $data/cactus/cactus0.ply $data/cactus/cactus5.ply > "$work/keys.fs" ;;
  *) echo "unknown case $case" >&2; exit 2 ;;
esac
for device in ${DEVICES:-cpu}; do
  hyperfine --runs "$runs" --export-json "$work/$device.json" \
    "geodesic --device $device --eta 1e-3 --tol 1e-8 $work/keys.fs -o $work/path.fs" >&2
  geodesic --device $device --eta 1e-3 --tol 1e-8 "$work/keys.fs" -o "$work/path.fs"
  /usr/bin/time -f "$case $device: peak RSS %M KB" geodesic -q --device $device "$work/keys.fs" -o "$work/path.fs"
done
