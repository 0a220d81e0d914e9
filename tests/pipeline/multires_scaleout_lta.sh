# Scale-out of lta-reconstruct, the other frame-parallel stage: split over frame ranges with
# fstack select (the initial guesses too), run by GNU parallel, joined with fstack cat, it must
# give frames bit-identical to a single run (issue 5). The fine level of the pipeline runs it
# with a per-frame initial guess (the prolongation), as here.
examples="$(cd "$(dirname "$0")/../../examples" && pwd)"
source "$(dirname "$0")/lib.sh"

# coarse.fs (h.txt) and blended.fs, the initial guesses.
decimated_bar_with_blend

# Step 1: the constant reference (the keyframe at time 0): pieces that do not hold it take it
# from the unsplit spline with --reference.
lta-encode coarse.fs > coarse-keys.lta
spline-solve coarse-keys.lta > coarse-spline.lta
grep -aq "^lta-reference first 0 [0-9a-f]\{16\}$" coarse-spline.lta || fail "no constant reference record"
lta-reconstruct -q --init blended.fs coarse-spline.lta > single.fs
"$examples/frame-parallel.sh" -j 2 -n 4 coarse-spline.lta split.fs -- \
  lta-reconstruct -q --reference coarse-spline.lta --init @blended.fs
"$examples/same-frames.sh" single.fs split.fs
fstack info split.fs | grep -q "frames: 21" || fail "the joined stack lost frames"
# The encoded keyframes hold the reference too.
fstack select --times 11:20 coarse-spline.lta > piece.lta
fstack select --times 11:20 blended.fs > piece-init.fs
fstack select --times 11:20 single.fs > piece-single.fs
lta-reconstruct -q --reference coarse-keys.lta --init piece-init.fs piece.lta > piece.fs
"$examples/same-frames.sh" piece-single.fs piece.fs

# Step 2: a piece without the reference keyframe and without --reference fails, writing
# nothing; so does a reference of other lengths and areas, or a positions stack.
fstack select --times 1:9 coarse-spline.lta > early.lta
fstack select --times 1:9 blended.fs > early-init.fs
expect_error 3 "constant reference, the keyframe at time 0, is not in this stack.*--reference" \
  lta-reconstruct --init early-init.fs early.lta -o early.fs
expect_no_file early.fs
expect_error 3 "holds no frame at time 0" lta-reconstruct --reference piece.lta --init early-init.fs early.lta -o early.fs
expect_no_file early.fs
expect_error 3 "not a positions stack" lta-reconstruct --reference coarse.fs --init early-init.fs early.lta -o early.fs
fstack pack --at 0 c-10.obj | lta-encode > wrong-keys.lta
expect_error 3 "is not the spline's constant reference.*lengths and areas differ" \
  lta-reconstruct --reference wrong-keys.lta --init early-init.fs early.lta -o early.fs
expect_no_file early.fs

# Step 3: a per-frame reference (the geodesic between the coarse keyframes): the pieces take the
# matching reference frames (@ref.fs), each checked against the hash the spline recorded for
# its time.
geodesic -q coarse.fs > ref.fs
spline-solve --reference ref.fs coarse-keys.lta > ref-spline.lta
grep -aq "^lta-reference-frames 0:[0-9a-f]\{16\} 1:" ref-spline.lta || fail "no per-frame reference hashes"
lta-reconstruct -q --reference ref.fs --init blended.fs ref-spline.lta > ref-single.fs
"$examples/frame-parallel.sh" -j 2 -n 3 ref-spline.lta ref-split.fs -- \
  lta-reconstruct -q --reference @ref.fs --init @blended.fs
"$examples/same-frames.sh" ref-single.fs ref-split.fs

# Step 4: a wrong reference frame in a piece is rejected (here the blended guess at those times).
fstack select --times 11:20 ref-spline.lta > ref-piece.lta
expect_error 3 "is not the reference stack the spline was solved with.*time 11 differs" \
  lta-reconstruct --reference piece-init.fs --init piece-init.fs ref-piece.lta -o ref-piece.fs
expect_no_file ref-piece.fs

# Step 5: pieces whose frames do not converge (exit 4, best shells written): -a 4 joins them
# like the single run, which exits 4 with the same frames; without it the split fails and
# writes nothing.
expect_exit 4 lta-reconstruct -q --max-iter 1 --init blended.fs coarse-spline.lta -o tired-single.fs
"$examples/frame-parallel.sh" -j 2 -n 3 -a 4 coarse-spline.lta tired-split.fs -- \
  lta-reconstruct -q --max-iter 1 --reference coarse-spline.lta --init @blended.fs 2> tired.err
grep -q "exited 4 (accepted)" tired.err || { cat tired.err >&2; fail "accepted pieces not named"; }
"$examples/same-frames.sh" tired-single.fs tired-split.fs
expect_exit 4 "$examples/frame-parallel.sh" -j 2 -n 3 coarse-spline.lta never.fs -- \
  lta-reconstruct -q --max-iter 1 --reference coarse-spline.lta --init @blended.fs
expect_no_file never.fs

# Step 6: --init-as candidate marches from the keyframes (at 0, 10, 20) with the init shell as
# one more candidate start. A frame's bits then depend on its keyframe's frames, so the split
# cuts only between keyframe cells (-k): 0-5, 6-15, 16-20, so three pieces even when four are
# asked for. The result is the same at 1 and 2 threads.
lta-reconstruct -q --init blended.fs --init-as candidate coarse-spline.lta > march.fs
OMP_NUM_THREADS=1 lta-reconstruct -q --init blended.fs --init-as candidate coarse-spline.lta > march-one.fs
cmp -s march.fs march-one.fs || fail "--init-as candidate depends on the thread count"
"$examples/frame-parallel.sh" -j 2 -n 4 -k coarse-spline.lta march-split.fs -- \
  lta-reconstruct -q --reference coarse-spline.lta --init @blended.fs --init-as candidate
"$examples/same-frames.sh" march.fs march-split.fs

# Step 7: which start wins. From shells that are already solved (the marched result), every
# frame starts from its init shell (or that shell corrected by the previous frame's change,
# which is then nearly nothing) and stops at once; from the linear blend, which is poorer than
# the extrapolations, most frames start from the extrapolations.
lta-reconstruct --init march.fs --init-as candidate coarse-spline.lta -o again.fs 2> again.err
grep -q " 18 of 18 solved frames from their --init shells" again.err || { cat again.err >&2; fail "solved init shells lost to the extrapolations"; }
lta-reconstruct --init blended.fs --init-as candidate coarse-spline.lta -o /dev/null 2> blend.err
from_init=$(grep -c "(from init)" blend.err) || true
[ "$from_init" -lt 9 ] || { cat blend.err >&2; fail "the blend won $from_init of 18 starts"; }
grep -q "(from quadratic)" blend.err || fail "no frame started from a quadratic extrapolation"
# Init shells that are the solution plus per-vertex noise, the same at every time: the nearest
# solved frame's correction removes the noise exactly, so every frame but the first of each keyframe
# (1, 11 and 19: keyframe 10's left side solves 9 after 11, 8 after 12, ...) starts from its
# corrected init shell.
fstack unpack march.fs 'm-%02d.obj'
shifted=()
for t in $(seq -w 0 20); do
  awk '$1 == "v" { ++i; printf "v %.17g %.17g %.17g\n", $2 + 0.02 * sin(i), $3 + 0.02 * cos(1.7 * i), $4 + 0.02 * sin(2.3 * i); next } { print }' \
    "m-$t.obj" > "s-$t.obj"
  shifted+=("s-$t.obj")
done
fstack pack --not-key --at "$(seq -s, 0 20)" "${shifted[@]}" > shifted.fs
lta-reconstruct --init shifted.fs --init-as candidate coarse-spline.lta -o /dev/null 2> shifted.err
corrected=$(grep -c "(from corrected init)" shifted.err) || true
[ "$corrected" -eq 15 ] || { cat shifted.err >&2; fail "$corrected of 15 frames started from their corrected init shells"; }

# Step 8: without keyframe positions there is nothing to march from; -k refuses a periodic
# stack, whose keyframe cells wrap around its ends.
expect_error 3 "no keyframe carries positions to march from.*--init-as start" \
  lta-reconstruct --reference coarse-spline.lta --init early-init.fs --init-as candidate early.lta -o early.fs
expect_no_file early.fs
fstack generate hexagon | lta-encode | spline-solve > periodic.lta
expect_error 3 "periodic.lta: -k: a periodic stack's keyframe cells wrap around its ends" \
  "$examples/frame-parallel.sh" -k periodic.lta periodic.fs -- lta-reconstruct -q
expect_no_file periodic.fs
