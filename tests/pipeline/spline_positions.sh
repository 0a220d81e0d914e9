# The nonlinear spline on positions stacks: spline-solve keeps the keyframes bit for bit, lowers
# F_K below the piecewise geodesic's, closes periodic splines, starts from --init, exits 4 with
# its best spline written, and rejects what does not fit (exit 3, no output).
examples="$(cd "$(dirname "$0")/../../examples" && pwd)"
source "$(dirname "$0")/lib.sh"

# f_total FILE: F_K, the last row's F_sum in shell-energy's table.
f_total() {
  tail -n 1 "$1" | cut -f 7
}

# Step 1: a coarse bar with keyframes at 0, 4, 8, rigid motions fixed by moments (no mask).
fstack generate bar | shell-decimate -q --vertices 100 > decimated.fs
fstack unpack decimated.fs 'key-%d.obj'
fstack pack --at 0,4,8 key-0.obj key-10.obj key-20.obj > keys.fs

# Step 2: natural spline: every frame, keyframes untouched, F_K below the geodesic's.
spline-solve keys.fs > spline.fs 2> spline.err
fstack info spline.fs | grep -q "frames: 9 (3 keyframes)" || fail "the spline does not have 9 frames, 3 keys"
fstack select --keys : spline.fs > spline-keys.fs
"$examples/same-frames.sh" keys.fs spline-keys.fs || fail "keyframes changed"
geodesic -q keys.fs > geodesic.fs
shell-energy -q spline.fs > spline.tsv
shell-energy -q geodesic.fs > geodesic.tsv
awk -v s="$(f_total spline.tsv)" -v g="$(f_total geodesic.tsv)" \
  'BEGIN { exit !(s < 0.5 * g) }' || fail "F_K of the spline is not clearly below the geodesic's"

# Step 3: periodic: the period's every frame, keyframes untouched.
spline-solve --bc periodic --period 12 keys.fs > periodic.fs
fstack info periodic.fs | grep -q "frames: 12 (3 keyframes)" || fail "the periodic spline does not have 12 frames"
fstack select --keys : periodic.fs > periodic-keys.fs
"$examples/same-frames.sh" keys.fs periodic-keys.fs || fail "periodic keyframes changed"

# Step 4: from --init (the LΘA spline), the same spline to the tolerance.
lta-encode keys.fs | spline-solve | lta-reconstruct -q > lta.fs
spline-solve -q --init lta.fs keys.fs > from-lta.fs
fstack diff --rigid --tol 1e-4 spline.fs from-lta.fs > init.diff || fail "the spline from --init differs"

# Step 5: not converged: exit 4, the best spline written, the gradient norm named.
expect_error 4 "not converged.*gradient norm" spline-solve --max-iter 1 keys.fs -o short.fs
fstack info short.fs | grep -q "frames: 9 (3 keyframes)" || fail "no best spline written at exit 4"

# Step 6: bad input: exit 3 (or 2 for usage), no output.
fstack generate bar > bar.fs
expect_error 3 "mesh differs" spline-solve --init bar.fs keys.fs -o bad.fs
expect_no_file bad.fs
expect_error 3 "has no frame at time" spline-solve --init keys.fs keys.fs -o bad.fs
expect_no_file bad.fs
expect_error 2 "optimizer" spline-solve --optimizer steepest keys.fs -o bad.fs
expect_no_file bad.fs
