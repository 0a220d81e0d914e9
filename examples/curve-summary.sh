#!/usr/bin/env bash
# curve-summary.sh LABEL ENERGY_TSV AXES_TSV MIDDLE: one row of a figure's numbers table for one
# curve: E_K and F_K (the last row of shell-energy's table, E_sum and F_sum), the half axes at
# frame MIDDLE (half-axes.py's table), and the jump of the half axes' velocity there,
# K |a(m+1) - 2 a(m) + a(m-1)| over (a_x, a_y, a_z) (K = the last frame time, time step 1/K):
# a corner of the curve at the middle keyframe shows as a jump far above its neighbours'
# (jump_max_elsewhere, the largest such value at any other interior frame).
# With LABEL "-" it prints the header line instead.
set -euo pipefail
if [ "$1" = - ]; then
  printf 'curve\tE_K\tF_K\ta_x(m)\ta_y(m)\ta_z(m)\tjump(m)\tjump_max_elsewhere\n'
  exit 0
fi
label=$1 energy=$2 axes=$3 middle=$4
read -r e_k f_k < <(LC_ALL=C awk -F'\t' 'NR > 1 { e = $6; f = $7 } END { print e, f }' "$energy")
LC_ALL=C awk -F'\t' -v label="$label" -v e_k="$e_k" -v f_k="$f_k" -v m="$middle" '
  NR > 1 { k[++n] = $1; x[n] = $2; y[n] = $3; z[n] = $4 }
  END {
    K = k[n] - k[1]
    other = 0
    for (i = 2; i < n; ++i) {
      dx = x[i + 1] - 2 * x[i] + x[i - 1]; dy = y[i + 1] - 2 * y[i] + y[i - 1]
      dz = z[i + 1] - 2 * z[i] + z[i - 1]
      jump = K * sqrt(dx * dx + dy * dy + dz * dz)
      if (k[i] == m) { at = jump; mid = i } else if (jump > other) other = jump
    }
    if (!mid) { print "curve-summary.sh: no interior frame " m > "/dev/stderr"; exit 3 }
    printf "%s\t%.6g\t%.6g\t%.4f\t%.4f\t%.4f\t%.4f\t%.4f\n", label, e_k, f_k, x[mid], y[mid], z[mid], at, other
  }' "$axes"
