#!/usr/bin/env bash
# Benchmarks of issue 5 (docs/benchmarks.md, "Multiresolution"): shell-decimate on the 19
# cactus poses and the three elephant poses, prolongate on cactus K=20 (and elephant K=50).
#   bench/multires.sh [RUNS]        from the project root, after building; needs ../shared/data
# Medians of RUNS runs (default 10; ELEPHANT_RUNS, default 3, for the elephant) by hyperfine; data stacks go to
# build/bench-multires (never into the repository). Prolongation runs on the coarse spline path
# of the pipeline (make -f Makefile.examples multires-cactus20 ..., output in $PIPELINE_OUT,
# default example-output) where it exists, else on the coarse keyframes blended linearly.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-10}
elephant_runs=${ELEPHANT_RUNS:-3}
data=${SHELLSPLINE_SHARED_DATA:-../shared/data}
out=build/bench-multires
pipeline_out=${PIPELINE_OUT:-example-output}
export PATH="$PWD/build/bin:$PATH" POCL_CACHE_DIR="$PWD/build/pocl-cache"
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}  # spinning OpenMP threads lose on a shared machine
[ -d "$data/cactus" ] && [ -d "$data/elephant-gallop-loop1" ] || { echo "multires.sh: no shared data at $data" >&2; exit 0; }
mkdir -p "$out"
cactus=$data/cactus elephant=$data/elephant-gallop-loop1
mask=$cactus/cactusBottomMask_indices.txt

# Step 1: the keyframe stacks.
[ -s "$out/cactus19.fs" ] || fstack pack --fixed "$mask" $(for i in $(seq 0 18); do echo "$cactus/cactus$i.ply"; done) > "$out/cactus19.fs"
[ -s "$out/cactus20.fs" ] || fstack pack --at 0,10,20 --fixed "$mask" "$cactus/cactus5.ply" "$cactus/cactus0.ply" "$cactus/cactus13.ply" > "$out/cactus20.fs"
[ -s "$out/elephant50.fs" ] || fstack pack --at 0,25,50 "$elephant/1_loop1.ply" "$elephant/9_loop1.ply" "$elephant/17_loop1.ply" > "$out/elephant50.fs"

# Step 2: decimation (default device, and the CPU path).
hyperfine -N -w 2 -r "$runs" --export-json "$out/decimate-cactus.json" \
  "shell-decimate -q --vertices 1000 -o $out/c19-1000.fs $out/cactus19.fs" \
  "shell-decimate -q --device cpu --vertices 1000 -o $out/c19-1000.fs $out/cactus19.fs"
hyperfine -N -w 1 -r "$elephant_runs" --export-json "$out/decimate-elephant.json" \
  "shell-decimate -q --vertices 1000 -o $out/e-1000.fs $out/elephant50.fs" \
  "shell-decimate -q --device cpu --vertices 1000 -o $out/e-1000.fs $out/elephant50.fs"

# Step 3: coarse paths to prolongate: the pipeline's spline where it was run
# (make -f Makefile.examples multires-cactus20), else the coarse keyframes blended linearly.
coarse_path() {  # NAME FRACTION KEYS: writes $out/NAME-coarse-path.fs
  local name=$1 fraction=$2 keys=$3 made=$pipeline_out/$1/coarse-path.fs
  shell-decimate -q --fraction "$fraction" --hierarchy "$out/$name-hierarchy.txt" "$keys" -o "$out/$name-coarse.fs"
  if [ -s "$made" ]; then
    cp "$made" "$out/$name-coarse-path.fs"
    echo "multires.sh: $name: prolongating the pipeline's coarse path $made" >&2
    return
  fi
  local work; work=$(mktemp -d); fstack -q unpack "$out/$name-coarse.fs" "$work/k-%d.obj"
  mapfile -t times < <(fstack info --json "$out/$name-coarse.fs" | grep -o '"time": [0-9]*' | awk '{print $2}')
  local meshes=() t j
  for ((t = times[0]; t <= times[${#times[@]} - 1]; ++t)); do
    for ((j = 0; j + 2 < ${#times[@]} && t >= times[j + 1]; ++j)); do :; done
    awk -v s="$(awk -v t="$t" -v a="${times[j]}" -v b="${times[j + 1]}" 'BEGIN { print (t - a) / (b - a) }')" '
      FNR == NR { if ($1 == "v") { x[++n] = $2; y[n] = $3; z[n] = $4 }; next }
      $1 == "v" { ++m; printf "v %.17g %.17g %.17g\n", (1 - s) * x[m] + s * $2, (1 - s) * y[m] + s * $3, (1 - s) * z[m] + s * $4; next }
      { print }' "$work/k-${times[j]}.obj" "$work/k-${times[j + 1]}.obj" > "$work/p-$t.obj"
    meshes+=("$work/p-$t.obj")
  done
  fstack pack --not-key --at "$(seq -s, "${times[0]}" "${times[${#times[@]} - 1]}")" "${meshes[@]}" -o "$out/$name-coarse-path.fs"
  echo "multires.sh: $name: no pipeline output, prolongating the linearly blended coarse keyframes" >&2
  rm -rf "$work"
}
coarse_path cactus20 0.05 "$out/cactus20.fs"
coarse_path elephant50 0.006 "$out/elephant50.fs"

# Step 4: prolongation.
hyperfine -N -w 2 -r "$runs" --export-json "$out/prolongate-cactus.json" \
  "prolongate -q --fine $out/cactus20.fs --hierarchy $out/cactus20-hierarchy.txt -o $out/c20-fine.fs $out/cactus20-coarse-path.fs"
hyperfine -N -r "$elephant_runs" --export-json "$out/prolongate-elephant.json" \
  "prolongate -q --fine $out/elephant50.fs --hierarchy $out/elephant50-hierarchy.txt -o $out/e50-fine.fs $out/elephant50-coarse-path.fs"
/usr/bin/time -f "prolongate elephant K=50: %e s, peak %M KB" \
  prolongate --fine "$out/elephant50.fs" --hierarchy $out/elephant50-hierarchy.txt -o "$out/e50-fine.fs" "$out/elephant50-coarse-path.fs"
