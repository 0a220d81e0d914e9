# geodesic and shell-energy: a piecewise geodesic through the bar keyframes, its energy table
# (midpoint terms vanish on a geodesic away from the keyframes), exit codes, LΘA stacks.
source "$(dirname "$0")/lib.sh"

fstack generate bar > bar.fs
geodesic bar.fs > path.fs 2> geodesic.err
grep -q "segment 0..10 (K = 10)" geodesic.err || fail "no per-segment report"
fstack info path.fs | grep -q "frames: 21 (3 keyframes)" || { fstack info path.fs; fail "wrong frames"; }
head -c 2000 path.fs | grep -q "^param eta 0.001" || fail "eta not recorded"

shell-energy path.fs > energy.tsv
[ "$(head -1 energy.tsv)" = "$(printf 'k\ttime\tkey\tW_step\tW_midpoint\tE_sum\tF_sum')" ] || fail "header"
[ "$(wc -l < energy.tsv)" -eq 22 ] || fail "expected 21 rows"
# On a discrete geodesic each interior frame is the midpoint of its neighbours.
awk -F'\t' 'NR > 1 && $3 == 0 && $5 != "nan" && ($5 > 1e-12 || $5 < 0) { bad = 1 } END { exit bad }' energy.tsv ||
  fail "midpoint terms of a geodesic do not vanish"
# The keyframe in the middle is a corner: its midpoint term does not vanish.
awk -F'\t' 'NR > 1 && $2 == 10 && $5 < 1e-8 { exit 1 }' energy.tsv || fail "no corner at the keyframe"

# The LΘA energy of the same path.
lta-encode path.fs > path.lta
shell-energy path.lta > lta.tsv
[ "$(wc -l < lta.tsv)" -eq 22 ] || fail "LΘA table"

# The segments are solved in parallel: the same bits on one thread.
OMP_NUM_THREADS=1 geodesic bar.fs > path-one-thread.fs 2> /dev/null
expect_exit 0 fstack diff --tol 0 path.fs path-one-thread.fs

# A periodic stack: three segments, the last back to the first keyframe; frames 0..11 with
# the keyframes as given.
fstack generate hexagon > hexagon.fs
geodesic hexagon.fs > hexagon-path.fs 2> hexagon.err
grep -q "segment 8..12 (K = 4)" hexagon.err || fail "no closing segment"
fstack info hexagon-path.fs | grep -q "frames: 12 (3 keyframes)" || fail "periodic path frames"
fstack select --keys : hexagon-path.fs > hexagon-keys.fs
expect_exit 0 fstack diff --tol 0 hexagon.fs hexagon-keys.fs

# Not converged: exit 4, the best path is still written.
expect_error 4 "not converged" geodesic --max-iter 0 bar.fs -o partial.fs
fstack info partial.fs | grep -q "frames: 21" || fail "no best path after exit 4"

# Bad input and usage.
fstack select 0 bar.fs > one.fs
expect_error 3 "at least two keyframes" geodesic one.fs -o out.fs
expect_no_file out.fs
expect_error 2 "usage" geodesic --tol -1 bar.fs
expect_error 3 "no frame at time" geodesic --init one.fs bar.fs -o out.fs
expect_no_file out.fs

# Real data, when present: the finger with K = 2.
if have_shared_data finger; then
  data=$SHELLSPLINE_SHARED_DATA/finger
  fstack pack --at 0,2 --fixed "$data/fingerMask_indices.txt" "$data/finger0.ply" "$data/finger1.ply" > finger.fs
  geodesic finger.fs > finger-path.fs
  fstack info finger-path.fs | grep -q "frames: 3 (2 keyframes)" || fail "finger path"
fi
