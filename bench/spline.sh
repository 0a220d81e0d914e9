#!/usr/bin/env bash
# Benchmarks of issue 6 (docs/benchmarks.md, "Nonlinear spline"), spline-solve end to end
# (piecewise geodesic included) on positions stacks:
#   ellipsoids   fstack generate ellipsoids (486 vertices, keys at 0, 6, 12), eta 0.1
#   sphere       unitSphere1, defX, defY (162 vertices) at 0, 3, 6, eta 0.01
#   cactus10     cactus5, cactus0 (rest), cactus13 at 0, 5, 10, bottom mask, eta 1e-3 (Fig. 4)
#   cactus20     the same at 0, 10, 20
#   bench/spline.sh [CASE...] (default: all)   from the repository root, after building
# Environment: RUNS (default 5; the cactus cases run once), DEVICE (default auto), DATA
# (default ../shared/data). Prints hyperfine's summary, then one run's report line (F_K,
# iterations) and its peak memory.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
export PATH="$root/build/bin:$PATH" POCL_CACHE_DIR="${POCL_CACHE_DIR:-$root/build/pocl-cache}"
export OMP_WAIT_POLICY=passive
data=${DATA:-$root/../shared/data}
runs=${RUNS:-5}
device=${DEVICE:-auto}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cactus=$data/cactus
cases=("$@")
[ ${#cases[@]} -gt 0 ] || cases=(ellipsoids sphere cactus10 cactus20)
for name in "${cases[@]}"; do
  eta=1e-3 n=$runs
  case $name in
    ellipsoids) fstack generate ellipsoids > "$work/keys.fs"; eta=0.1 ;;
    sphere) fstack pack --at 0,3,6 "$data/sphere/unitSphere1.ply" "$data/sphere/unitSphere1_defX.ply" \
              "$data/sphere/unitSphere1_defY.ply" > "$work/keys.fs"; eta=0.01 ;;
    cactus10 | cactus20)
      step=${name#cactus}; step=$((step / 2))
      fstack pack --at 0,$step,$((2 * step)) --fixed "$cactus/cactusBottomMask_indices.txt" \
        "$cactus/cactus5.ply" "$cactus/cactus0.ply" "$cactus/cactus13.ply" > "$work/keys.fs"
      n=1 ;;
    *) echo "bench/spline.sh: unknown case $name" >&2; exit 2 ;;
  esac
  command="spline-solve --device $device --eta $eta $work/keys.fs -o $work/spline.fs"
  if [ "$n" -gt 1 ]; then
    hyperfine --runs "$n" "$command" >&2
  fi
  /usr/bin/time -f "$name: %e s wall, %U s user, peak RSS %M KB" $command 2>&1 | grep -v "piecewise geodesic" >&2
done
