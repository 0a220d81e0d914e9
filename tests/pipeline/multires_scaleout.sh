# Scale-out of prolongate: split over frame ranges with fstack select, run by GNU parallel,
# joined with fstack cat, it gives frames bit-identical to a single run
# (multires_scaleout_lta.sh does the same for lta-reconstruct).
examples="$(cd "$(dirname "$0")/../../examples" && pwd)"
source "$(dirname "$0")/lib.sh"

fstack generate bar > bar.fs
shell-decimate --vertices 120 --hierarchy h.txt bar.fs > coarse.fs

# The coarse keyframes blended linearly at every time 0..20: a coarse path without the spline
# tools, and an initial guess for lta-reconstruct.
fstack unpack coarse.fs 'c-%02d.obj'
meshes=()
for t in $(seq 0 20); do
  a=$(( t < 10 ? 0 : 10 ))
  awk -v s="$(awk -v t="$t" -v a="$a" 'BEGIN { print (t - a) / 10 }')" '
    FNR == NR { if ($1 == "v") { x[++n] = $2; y[n] = $3; z[n] = $4 }; next }
    $1 == "v" { ++m; printf "v %.17g %.17g %.17g\n", (1 - s) * x[m] + s * $2, (1 - s) * y[m] + s * $3, (1 - s) * z[m] + s * $4; next }
    { print }' "c-$(printf %02d "$a").obj" "c-$(printf %02d $((a + 10))).obj" > "p-$t.obj"
  meshes+=("p-$t.obj")
done
fstack pack --not-key --at "$(seq -s, 0 20)" "${meshes[@]}" > blended.fs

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
