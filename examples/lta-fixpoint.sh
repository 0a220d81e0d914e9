#!/usr/bin/env bash
# The fixpoint variant of the LΘA spline (paper, section 9, Fig. 9): solve the spline,
# reconstruct it, and solve again with the reconstruction as the reference shells, over and
# over; print per iteration the largest change (over the frames, l2 norm) of the shells s and
# of the spline's lengths L, angles Theta and areas A.
#   examples/lta-fixpoint.sh KEYS.lta OUTDIR [ITERATIONS [spline-solve options...]]
# Iteration 0 uses the constant reference (the first keyframe). Needs the tools on PATH;
# RECONSTRUCT_OPTIONS (e.g. "--tol 1e-10") go to every lta-reconstruct.
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: $0 KEYS.lta OUTDIR [ITERATIONS [spline-solve options...]]" >&2
  exit 2
fi
keys=$1
out=$2
iterations=${3:-8}
shift $(($# < 3 ? $# : 3))
mkdir -p "$out"

# change BLOCK A B: the largest l2 change of BLOCK between stacks A and B.
change() {
  lta-diff "$2" "$3" | awk -v block="$1" '$1 == block { print $3 }'
}

spline-solve -q "$@" -o "$out/spline-0.lta" "$keys"
read -r -a reconstruct_options <<< "${RECONSTRUCT_OPTIONS:-}"
lta-reconstruct -q "${reconstruct_options[@]}" -o "$out/shells-0.fs" "$out/spline-0.lta"
printf '%9s %16s %16s %16s %16s\n' iteration 'max |ds|' 'max |dL|' 'max |dTheta|' 'max |dA|'
for j in $(seq 1 "$iterations"); do
  previous=$((j - 1))
  spline-solve -q "$@" --reference "$out/shells-$previous.fs" -o "$out/spline-$j.lta" "$keys"
  lta-reconstruct -q "${reconstruct_options[@]}" --reference "$out/shells-$previous.fs" -o "$out/shells-$j.fs" "$out/spline-$j.lta"
  printf '%9d %16s %16s %16s %16s\n' "$j" \
    "$(change POSI "$out/shells-$previous.fs" "$out/shells-$j.fs")" \
    "$(change LENG "$out/spline-$previous.lta" "$out/spline-$j.lta")" \
    "$(change ANGL "$out/spline-$previous.lta" "$out/spline-$j.lta")" \
    "$(change AREA "$out/spline-$previous.lta" "$out/spline-$j.lta")"
done
