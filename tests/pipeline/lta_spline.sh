# The LΘA pipeline: generate | lta-encode | spline-solve | lta-reconstruct passes through the
# keyframes and gives valid meshes; boundary conditions, references, determinism, failures.
source "$(dirname "$0")/lib.sh"

# field NAME FILE: the number after NAME on the POSI line of lta-diff's output.
field() {
  awk -v name="$1" '$1 == "POSI" { for (i = 2; i < NF; ++i) if ($i == name) print $(i + 1) }' "$2"
}

# Step 1: the bar, natural conditions, straight through a pipe.
fstack generate bar | lta-encode | spline-solve | lta-reconstruct > spline.fs 2> reconstruct.err
fstack info spline.fs | grep -q "frames: 21 (3 keyframes)" || fail "the spline does not have 21 frames, 3 keys"
grep -q "reconstructed 21 frames" reconstruct.err || fail "no reconstruction summary"
# Each of the three keyframes factorizes its preconditioner once, and the total counts them.
grep -q "factorizations (3 at keyframes)" reconstruct.err || { cat reconstruct.err >&2; fail "keyframe factorizations not counted"; }
fstack generate bar > keys.fs
# Keyframes come back exactly.
lta-diff keys.fs spline.fs > keys.diff
[ "$(field max_abs keys.diff)" = "0.000000e+00" ] || { cat keys.diff >&2; fail "keyframes changed"; }
# Every frame is a valid mesh: no degenerate face, no face flipped from one frame to the next.
lta-diff --offset 1 spline.fs spline.fs > steps.diff
[ "$(field flipped steps.diff)" = 0 ] && [ "$(field degenerate steps.diff)" = 0 ] ||
  { cat steps.diff >&2; fail "flipped or degenerate faces between frames"; }
lta-encode spline.fs > /dev/null  # rejects degenerate shells

# Step 2: the same output at any thread count, CPU path and kernels alike.
lta-encode keys.fs > keys.lta
spline-solve keys.lta > spline.lta
for device in cpu auto; do
  OMP_NUM_THREADS=1 lta-reconstruct -q --device "$device" spline.lta > one.fs
  OMP_NUM_THREADS=2 lta-reconstruct -q --device "$device" spline.lta > two.fs
  cmp -s one.fs two.fs || fail "output depends on the thread count ($device)"
done
# One frame at a time (the other core lent to the solves): the same frames, bit for bit (the
# header records the command, so the frames' checksums are compared).
lta-reconstruct -q --frames-at-once 1 spline.lta > one-at-once.fs
[ "$(fstack info one-at-once.fs | grep POSI)" = "$(fstack info two.fs | grep POSI)" ] ||
  fail "output depends on --frames-at-once"
expect_error 2 "frames-at-once" lta-reconstruct --frames-at-once 0 spline.lta -o zero.fs
expect_no_file zero.fs

# Step 3: Hermite conditions keep the four shells at 0, 1, 19, 20 and need keyframes there.
expect_error 3 "Hermite conditions need keyframes" spline-solve --bc hermite keys.lta -o hermite.lta
expect_no_file hermite.lta
fstack unpack spline.fs 'frame-%02d.obj' 2> /dev/null
fstack pack --at 0,1,10,19,20 frame-00.obj frame-01.obj frame-10.obj frame-19.obj frame-20.obj > hermite-keys.fs
lta-encode hermite-keys.fs | spline-solve --bc hermite > hermite.lta
fstack info hermite.lta | grep -q "frames: 21 (5 keyframes)" || fail "Hermite spline frames"
lta-reconstruct -q hermite.lta > hermite.fs
lta-diff hermite-keys.fs hermite.fs > hermite.diff
[ "$(field max_abs hermite.diff)" = "0.000000e+00" ] || fail "Hermite keyframes changed"

# Step 4: periodic conditions (the hexagon's period 12 from its header) close up.
fstack generate hexagon | lta-encode | spline-solve > periodic.lta
fstack info periodic.lta | grep -q "frames: 12 (3 keyframes)" || fail "periodic spline frames"
fstack info periodic.lta | grep -q "period: 12" || fail "periodic spline lost its period"
expect_error 3 "outside the period" spline-solve --bc periodic --period 6 periodic.lta -o bad.lta
# Every keyframe has frames on both sides (cyclically), each side a task of its own, the left
# one waiting for the right one's frames: the same bits at any thread count.
for threads in 1 2 3; do
  OMP_NUM_THREADS=$threads lta-reconstruct -q periodic.lta > "periodic-$threads.fs"
done
cmp -s periodic-1.fs periodic-2.fs && cmp -s periodic-1.fs periodic-3.fs ||
  fail "the periodic reconstruction depends on the thread count"

# Step 5: per-frame reference shells reach lta-reconstruct through the header.
spline-solve --reference spline.fs keys.lta > referenced.lta
grep -aq "^lta-reference stack [0-9a-f]\{16\} spline.fs" referenced.lta || fail "no reference record"
expect_error 2 "pass them with --reference" lta-reconstruct referenced.lta -o referenced.fs
expect_no_file referenced.fs
expect_error 3 "is not the reference stack" lta-reconstruct --reference hermite.fs referenced.lta -o referenced.fs
lta-reconstruct -q --reference spline.fs referenced.lta > referenced.fs
expect_error 3 "constant reference" lta-reconstruct --reference spline.fs spline.lta -o wrong.fs
expect_error 3 "frame times do not match" spline-solve --reference hermite-keys.fs keys.lta -o wrong.lta

# Step 6: usage and input errors.
expect_error 2 "only positions stacks" spline-solve --sigma 1 keys.lta -o x.lta
expect_error 2 "only LΘA" spline-solve --reference keys.fs keys.fs -o x.fs
expect_error 3 "takes a 'lta' stack" lta-reconstruct keys.fs -o x.fs
expect_error 2 "periodic spline needs a positive --period" spline-solve --bc periodic keys.lta -o x.lta
expect_error 2 "bc" spline-solve --bc clamped keys.lta -o x.lta

# Step 7: keyframes of one repeated shell give that shell at every frame.
fstack pack --at 0,5,9 frame-10.obj frame-10.obj frame-10.obj > same.fs
lta-encode same.fs | spline-solve | lta-reconstruct -q > same-spline.fs
fstack select 0 same.fs > shell.fs
for t in 1 2 3 4 6 7 8; do
  lta-diff --offset "$t" shell.fs same-spline.fs > same.diff
  [ "$(field max_abs same.diff)" = "0.000000e+00" ] || { cat same.diff >&2; fail "frame $t is not the repeated shell"; }
done
