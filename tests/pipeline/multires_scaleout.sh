# Scale-out of prolongate: split over frame ranges with fstack select, run by GNU parallel,
# joined with fstack cat, it gives frames bit-identical to a single run
# (multires_scaleout_lta.sh does the same for lta-reconstruct).
examples="$(cd "$(dirname "$0")/../../examples" && pwd)"
source "$(dirname "$0")/lib.sh"

# coarse.fs (h.txt) and blended.fs: a coarse path without the spline tools, and an initial
# guess for lta-reconstruct.
decimated_bar_with_blend

if command -v spline-solve > /dev/null && command -v lta-reconstruct > /dev/null; then
  lta-encode coarse.fs | spline-solve > coarse-spline.lta
  lta-reconstruct --init blended.fs coarse-spline.lta > path.fs
else
  cp blended.fs path.fs
fi

prolongate --fine bar.fs --hierarchy h.txt path.fs > single.fs
"$examples/frame-parallel.sh" -j 2 -n 3 path.fs split.fs -- prolongate -q --fine bar.fs --hierarchy h.txt
"$examples/same-frames.sh" single.fs split.fs
fstack info split.fs | grep -q "frames: 21" || fail "the joined stack lost frames"
